"""Every malformed checkpoint / weights file gives one clear error."""
import os
import subprocess
import sys
import tempfile
import unittest

import torch

from weights_converter import testdata
from weights_converter import checkpoint
from weights_converter.conversion import convert
from weights_converter import vkpw

CKPT = os.path.join(testdata.TINY, "model.pth.tar")
VKPW = os.path.join(testdata.TINY, "model.vkpw")


class MalformedTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.ck = torch.load(CKPT, map_location="cpu")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def sd(self):
        return {k: v.clone() for k, v in self.ck["model_state"].items()}

    def expect(self, obj, *fragments, config="tiny", raw=None):
        p = os.path.join(self.tmp.name, "bad.pth.tar")
        if raw is not None:
            with open(p, "wb") as f:
                f.write(raw)
        else:
            torch.save(obj, p)
        with self.assertRaises(checkpoint.CheckpointError) as cm:
            convert.convert(p, os.path.join(self.tmp.name, "out.vkpw"), config, "driller")
        msg = str(cm.exception)
        for f in fragments:
            self.assertIn(f, msg)
        return msg

    def test_truncated(self):
        with open(CKPT, "rb") as f:
            data = f.read()
        self.expect(None, "bad.pth.tar", "cannot read checkpoint", raw=data[:len(data) // 2])

    def test_wrong_shape(self):
        sd = self.sd()
        sd["psp_head.bottleneck.conv.weight"] = torch.zeros(16, 128, 3, 1)
        self.expect(sd, "misshapen keys (1)", "psp_head.bottleneck.conv.weight: checkpoint [16, 128, 3, 1]",
                    "expected [16, 128, 3, 3]")

    def test_missing_key(self):
        sd = self.sd()
        del sd["rndla_ds_stages.1.lfa.mlp2.bn.bn.running_var"]
        del sd["swin_ffb.norm2.bias"]
        msg = self.expect(sd, "missing keys (2)", "rndla_ds_stages.1.lfa.mlp2.bn.bn.running_var", "swin_ffb.norm2.bias")
        self.assertNotIn("unexpected", msg)

    def test_extra_key(self):
        sd = self.sd()
        sd["swin_ffb.absolute_pos_embed"] = torch.zeros(1, 10, 8)
        self.expect(sd, "unexpected keys (1)", "swin_ffb.absolute_pos_embed")

    def test_all_problems_in_one_error(self):
        sd = self.sd()
        del sd["kp_ofst_layer.3.conv.bias"]
        sd["extra.thing"] = torch.zeros(1)
        sd["swin_ffb.norm0.weight"] = torch.zeros(9)
        self.expect(sd, "missing keys (1)", "unexpected keys (1)", "misshapen keys (1)", "kp_ofst_layer.3.conv.bias",
                    "extra.thing", "swin_ffb.norm0.weight")

    def test_nan_weight(self):
        sd = self.sd()
        sd["rndla_up_stages.2.conv.weight"][0, 0, 0, 0] = float("nan")
        sd["swin_ffb.norm1.bias"][1] = float("inf")
        self.expect(sd, "non-finite", "rndla_up_stages.2.conv.weight", "swin_ffb.norm1.bias")

    def test_wrong_class_count(self):
        sd = self.sd()
        sd["rgbd_seg_layer.3.conv.weight"] = torch.zeros(22, 16, 1)
        sd["rgbd_seg_layer.3.conv.bias"] = torch.zeros(22)
        self.expect(sd, "wrong class count", "22 classes", "expects 2")

    def test_bad_relative_position_index(self):
        sd = self.sd()
        k = "swin_ffb.stages.3.blocks.1.attn.w_msa.relative_position_index"
        sd[k] = sd[k].flip(0).contiguous()
        self.expect(sd, "relative_position_index differs", k)

    def test_not_a_state_dict(self):
        self.expect({"epoch": 3, "model_state": {"a": 1}}, "not tensors")

    def test_missing_object(self):
        p = os.path.join(self.tmp.name, "ok.pth.tar")
        torch.save(self.ck, p)
        with self.assertRaises(convert.ConversionError) as cm:
            convert.convert(p, os.path.join(self.tmp.name, "o.vkpw"), "tiny", None)
        self.assertIn("--object", str(cm.exception))
        with self.assertRaises(convert.ConversionError) as cm:
            convert.convert(p, os.path.join(self.tmp.name, "o.vkpw"), "tiny", "banana")
        self.assertIn("unknown LineMod object 'banana'", str(cm.exception))

    def test_cli_exit_code(self):
        p = os.path.join(self.tmp.name, "trunc.pth.tar")
        with open(CKPT, "rb") as f:
            data = f.read()
        with open(p, "wb") as f:
            f.write(data[:1000])
        r = subprocess.run([sys.executable, testdata.script("conversion/convert.py"), p, "-o",
                            os.path.join(self.tmp.name, "x.vkpw"), "--config", "tiny", "--object", "ape"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("convert.py: error:", r.stderr)
        self.assertNotIn("Traceback", r.stderr)

    # ---- the .vkpw reader
    def test_vkpw_truncated(self):
        with open(VKPW, "rb") as f:
            data = f.read()
        p = os.path.join(self.tmp.name, "t.vkpw")
        with open(p, "wb") as f:
            f.write(data[:-100])
        with self.assertRaises(vkpw.FormatError) as cm:
            vkpw.load(p)
        self.assertIn("outside the data blob", str(cm.exception))
        self.assertIn("tensor kp_ofst_layer.3.conv.", str(cm.exception))
        with open(p, "wb") as f:
            f.write(data[:5])
        with self.assertRaises(vkpw.FormatError):
            vkpw.load(p)
        with open(p, "wb") as f:
            f.write(data[:8] + b"{not json" + data[17:])
        with self.assertRaises(vkpw.FormatError) as cm:
            vkpw.load(p)
        self.assertIn("not valid JSON", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
