"""Conversion of official-format, module.-prefixed and bare checkpoints; file layout."""
import json
import os
import struct
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

from weights_converter import testdata
from weights_converter import checkpoint
from weights_converter.conversion import convert
from weights_converter import vkpw
from weights_converter.reference import config as C

CKPT = os.path.join(testdata.TINY, "model.pth.tar")


class ConvertTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.ck = torch.load(CKPT, map_location="cpu")
        cls.sd = cls.ck["model_state"]

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def path(self, n):
        return os.path.join(self.tmp.name, n)

    def convert_obj(self, obj, name, **kw):
        p = self.path(name + ".pth.tar")
        torch.save(obj, p)
        out = self.path(name + ".vkpw")
        convert.convert(p, out, "tiny", "driller", **kw)
        return vkpw.load(out)

    def test_official_prefixed_bare_identical(self):
        T0, m0 = self.convert_obj(self.ck, "official")
        T1, _ = self.convert_obj({k_: v for k_, v in self.ck.items() if k_ != "model_state"} |
                                 {"model_state": {"module." + k: v for k, v in self.sd.items()}}, "prefixed")
        T2, _ = self.convert_obj(dict(self.sd), "bare")
        for T in (T1, T2):
            self.assertEqual(list(T0), list(T))
            for k in T0:
                np.testing.assert_array_equal(T0[k], T[k], k)
        self.assertEqual(m0["vkpose.format"], "1")
        self.assertEqual(m0["vkpose.dtype"], "F32")

    def test_matches_committed_vkpw(self):
        T, meta = vkpw.load(os.path.join(testdata.TINY, "model.vkpw"))
        self.assertEqual(meta["vkpose.source_sha256"], checkpoint.sha256_file(CKPT))
        T0, _ = self.convert_obj(self.ck, "again")
        self.assertEqual(list(T0), list(T))
        for k in T:
            np.testing.assert_array_equal(T0[k], T[k], k)

    def test_layout(self):
        T, meta = self.convert_obj(self.ck, "layout")
        sd = self.sd
        q = "swin_ffb.stages.0.blocks.0.attn.w_msa.qkv.weight"
        np.testing.assert_array_equal(T[q], sd[q].numpy().T)
        pe = "swin_ffb.patch_embed.projection.weight"
        self.assertEqual(T[pe].shape, (4, 4, 3, 8))
        np.testing.assert_array_equal(T[pe], sd[pe].numpy().transpose(2, 3, 1, 0))
        b = "psp_head.fpn_bottleneck.conv.weight"
        self.assertEqual(T[b].shape, (3, 3, 64, 16))
        l = "psp_head.lateral_convs.1.conv.weight"
        np.testing.assert_array_equal(T[l], sd[l].numpy()[:, :, 0, 0].T)
        self.assertEqual(T["rndla_pre_stages.conv.weight"].shape, (9, 8))
        self.assertEqual(T["rndla_pre_stages.conv.bias"].shape, (8,))
        self.assertEqual(T["rgbd_seg_layer.0.conv.weight"].shape, (32, 16))
        self.assertIn("rgbd_seg_layer.0.conv.bias", T)
        self.assertEqual(T["swin_ffb.stages.1.blocks.1.attn.w_msa.relative_position_bias_table"].shape, (169, 2))
        for k in T:
            self.assertFalse(k.endswith("relative_position_index") or "num_batches_tracked" in k
                             or ".bn." in k or "normlayer" in k or "conv_seg" in k, k)
        # metadata
        cfg = json.loads(meta["vkpose.config"])
        self.assertEqual(cfg, C.get_config("tiny"))
        self.assertTrue(json.loads(meta["vkpose.layout"])["bn_folded"])
        objs = json.loads(meta["vkpose.objects"])
        self.assertEqual(objs[0]["name"], "driller")
        self.assertEqual(objs[0]["id"], 8)
        self.assertEqual(np.array(objs[0]["keypoints"]).shape, (8, 3))
        self.assertAlmostEqual(objs[0]["diameter"], 0.26147, places=4)
        self.assertFalse(objs[0]["symmetric"])
        self.assertEqual(json.loads(meta["vkpose.class_names"]), ["background", "driller"])

    def test_file_structure(self):
        p = os.path.join(testdata.TINY, "model.vkpw")
        with open(p, "rb") as f:
            buf = f.read()
        (hl,) = struct.unpack("<Q", buf[:8])
        self.assertEqual((8 + hl) % 64, 0)
        hdr = json.loads(buf[8:8 + hl].decode("utf-8"))
        hdr.pop("__metadata__")
        spans = sorted(tuple(e["data_offsets"]) for e in hdr.values())
        self.assertEqual([tuple(e["data_offsets"]) for e in hdr.values()], spans, "not in offset order")
        for (b0, e0), (b1, e1) in zip(spans, spans[1:]):
            self.assertLessEqual(e0, b1)
        for b, e in spans:
            self.assertEqual(b % 64, 0)
        self.assertEqual(spans[-1][1], len(buf) - 8 - hl)
        self.assertTrue(all(e["dtype"] == "F32" for e in hdr.values()))

    def test_fp16(self):
        T, meta = self.convert_obj(self.ck, "half", fp16=True)
        T32, _ = self.convert_obj(self.ck, "full")
        self.assertEqual(meta["vkpose.dtype"], "F16")
        for k, v in T.items():
            want = np.float16 if (k.endswith(".weight") and v.ndim >= 2) else np.float32
            self.assertEqual(v.dtype, want, k)
            np.testing.assert_allclose(v.astype(np.float32), T32[k], rtol=2e-3, atol=1e-4, err_msg=k)

    def test_objects_ycb(self):
        objs, names = convert.objects_metadata(C.get_config("ycb"))
        self.assertEqual(len(objs), 21)
        self.assertEqual(names[1], "002_master_chef_can")
        self.assertEqual([o["class_index"] for o in objs if o["symmetric"]], [13, 16, 19, 20, 21])
        self.assertTrue(all(o["radius"] > 0 and o["diameter"] > 0 for o in objs))

    def test_cli(self):
        out = self.path("cli.vkpw")
        r = subprocess.run([sys.executable, testdata.script("conversion/convert.py"), CKPT, "-o", out,
                            "--config", "tiny", "--object", "driller"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.isfile(out))


if __name__ == "__main__":
    unittest.main()
