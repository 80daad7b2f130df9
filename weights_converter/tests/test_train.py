#!/usr/bin/python3
"""train.py on the tiny configuration: the loss falls, a paused run resumes to the same weights,
and the checkpoint converts to a .vkpw whose GEMM-only forward matches the trained network."""
import io
import os
import tempfile
import unittest

import numpy as np
import torch

import _common  # noqa: F401
import convert
import losses
import train
import train_data
import vkpw
from reference import config as C
from reference import model as M
from reference import vkpw_forward as V

ARGS = ["--config", "tiny", "--object", "ape", "--steps", "10", "--batch", "2", "--frames", "2", "--lr", "3e-3",
        "--seed", "5", "--log-every", "100"]


def run(out, *extra):
    return train.train(train.parse_args(ARGS + ["--out", out] + list(extra)), log=io.StringIO())


class TrainTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.a = os.path.join(cls.tmp.name, "a")
        cls.history = run(cls.a)
        cls.ckpt = torch.load(os.path.join(cls.a, "ape.pth.tar"), map_location="cpu")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_loss_falls(self):
        self.assertEqual(len(self.history), 10)
        self.assertLess(np.mean(self.history[-2:]), 0.7 * self.history[0], self.history)

    def test_official_checkpoint_fields(self):
        self.assertEqual(set(self.ckpt), {"model_state", "epoch", "it", "best_prec", "optimizer_state", "amp"})
        self.assertEqual(self.ckpt["it"], 10)

    def test_resume_gives_the_same_weights(self):
        b = os.path.join(self.tmp.name, "b")
        self.assertEqual(len(run(b, "--stop-at", "4")), 4)
        self.assertEqual(len(run(b)), 6)
        sd = torch.load(os.path.join(b, "ape.pth.tar"), map_location="cpu")["model_state"]
        for k, v in self.ckpt["model_state"].items():
            self.assertTrue(torch.equal(v, sd[k]), k)

    def test_converts_and_runs(self):
        cfg = C.get_config("tiny")
        path = os.path.join(self.tmp.name, "ape.vkpw")
        convert.convert(os.path.join(self.a, "ape.pth.tar"), path, os.path.join(self.a, "config.json"), "ape")
        batch = train_data.load_batch(cfg, os.path.join(self.a, "cache"), [0], "ape")
        m = M.SwinDePose(cfg)
        m.load_state_dict(self.ckpt["model_state"])
        m.eval()
        with torch.no_grad():
            ref = m(batch)
            out = V.VkpwNet(vkpw.load(path)[0], cfg).forward(batch)
        for k in ("head.pred_rgbd_segs", "head.pred_kp_ofs", "head.pred_ctr_ofs"):
            r = ref[k].numpy()
            self.assertTrue(np.isfinite(r).all(), k)
            self.assertLess(np.abs(out[k].numpy() - r).max() / np.abs(r).max(), 1e-4, k)

    def test_checkpoint_holds_the_balanced_network(self):
        """The input scales fold into the saved weights: a plain model loaded from effective_state
        computes what the scaled training model computes, and loading it back restores the weights."""
        cfg = C.get_config("tiny")
        batch = train_data.load_batch(cfg, os.path.join(self.a, "cache"), [0, 1], "ape")
        torch.manual_seed(3)
        trained = M.SwinDePose(cfg)
        train.fast_pointwise_convs(trained)
        train.balance_inputs(trained, batch)
        scales = torch.cat([m.input_scale.view(-1) for m in train.input_layers(trained)])
        self.assertTrue((scales <= 1 / 16).any() and (scales >= 16).any(), scales)  # angles; neighbour offsets
        plain = M.SwinDePose(cfg)
        plain.load_state_dict(train.effective_state(trained))
        trained.eval()
        plain.eval()
        with torch.no_grad():
            a, b = trained(batch), plain(batch)
        for k in ("rndla.fc0", "head.pred_kp_ofs", "head.pred_ctr_ofs"):
            self.assertLess((a[k] - b[k]).abs().max().item(), 1e-5 * b[k].abs().max().item() + 1e-7, k)
        again = M.SwinDePose(cfg)
        train.fast_pointwise_convs(again)
        train.balance_inputs(again, batch)
        train.load_effective_state(again, train.effective_state(trained))
        for k, v in trained.state_dict().items():
            self.assertTrue(torch.equal(v, again.state_dict()[k]), k)

    def test_offset_loss_is_the_official_mean_over_object_points(self):
        pred = torch.zeros(1, 1, 4, 3)
        target = torch.tensor([[[1.0, 2, 3]], [[5, 5, 5]], [[-1, 0, 0]], [[9, 9, 9]]])[None]  # [1,4,1,3]
        labels = torch.tensor([[1, 0, 1, 0]])
        self.assertAlmostEqual(losses.offset_l1(pred, target, labels).item(), (6 + 1) / (2 + 1e-3), places=5)


if __name__ == "__main__":
    unittest.main()
