"""checkpoint.py: reading and writing official-format checkpoints, resolving --config."""
import json
import os
import tempfile
import unittest

import torch

from weights_converter import checkpoint as CK
from weights_converter import testdata

CKPT = os.path.join(testdata.TINY, "model.pth.tar")


class ResolveConfigTest(unittest.TestCase):
    def test_name_dict_and_json_file(self):
        self.assertEqual(CK.resolve_config("tiny")["name"], "tiny")
        cfg = CK.resolve_config("tiny")
        copy = CK.resolve_config(cfg)
        copy["depths"].append(9)
        self.assertNotEqual(copy["depths"], cfg["depths"])      # a copy, not the caller's dict
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "cfg.json")
            with open(path, "w") as f:
                json.dump(cfg, f)
            self.assertEqual(CK.resolve_config(path), cfg)

    def test_class_count(self):
        self.assertEqual(CK.resolve_config(None, {"rgbd_seg_layer.3.conv.weight": torch.zeros(2, 16, 1)})["name"], "lm")
        self.assertEqual(CK.resolve_config(None, {"rgbd_seg_layer.3.conv.weight": torch.zeros(22, 16, 1)})["name"], "ycb")
        for sd in (None, {"rgbd_seg_layer.3.conv.weight": torch.zeros(5, 16, 1)}):
            with self.assertRaisesRegex(CK.CheckpointError, "pass --config"):
                CK.resolve_config(None, sd)

    def test_bad_specs(self):
        with self.assertRaisesRegex(CK.CheckpointError, "unknown config 'banana'"):
            CK.resolve_config("banana")
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "cfg.json")
            with open(path, "w") as f:
                f.write("{not json")
            with self.assertRaisesRegex(CK.CheckpointError, "cfg.json: cannot read the configuration"):
                CK.resolve_config(path)
            with self.assertRaisesRegex(CK.CheckpointError, "missing.json: cannot read the configuration"):
                CK.resolve_config(os.path.join(d, "missing.json"))


class CheckpointFileTest(unittest.TestCase):
    def test_save_then_load(self):
        sd, _ = CK.load_state_dict(CKPT)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "ck.pth.tar")
            CK.save(path, {"module." + k: v for k, v in sd.items()}, epoch=3, it=42, best_prec=0.5)
            self.assertEqual(os.listdir(d), ["ck.pth.tar"])      # no temporary file left behind
            raw = torch.load(path)
            self.assertEqual(sorted(raw), ["amp", "best_prec", "epoch", "it", "model_state", "optimizer_state"])
            self.assertEqual((raw["epoch"], raw["it"], raw["best_prec"]), (3, 42, 0.5))
            back, sha = CK.load_state_dict(path)                 # `module.` stripped
            self.assertEqual(list(back), list(sd))
            self.assertTrue(all(torch.equal(back[k], sd[k]) for k in sd))
            self.assertEqual(sha, CK.sha256_file(path))

    def test_load_model(self):
        model, cfg = CK.load_model(CKPT, "tiny")
        self.assertEqual(cfg["name"], "tiny")
        self.assertFalse(model.training)
        sd, _ = CK.load_state_dict(CKPT)
        self.assertTrue(all(torch.equal(v, sd[k]) for k, v in model.state_dict().items()))
        # 2 classes alone say lm, whose network the tiny weights do not fit: one clear error
        with self.assertRaisesRegex(CK.CheckpointError, "does not match the SwinDePose 'lm' configuration"):
            CK.load_model(CKPT)

    def test_missing_file(self):
        with self.assertRaisesRegex(CK.CheckpointError, "nope.pth.tar: no such file"):
            CK.load_state_dict(os.path.join(testdata.TINY, "nope.pth.tar"))


if __name__ == "__main__":
    unittest.main()
