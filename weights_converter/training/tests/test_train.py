"""train.py on the tiny configuration: the loss falls, a paused run resumes to the same weights,
the checkpoint converts to a .vkpw whose GEMM-only forward matches the trained network, the
validation score picks the saved weights, training frames are redrawn every epoch, and the GPU
command's code path (resident frames, time limit) runs on the CPU."""
import contextlib
import io
import json
import os
import tempfile
import unittest

import numpy as np
import torch

from weights_converter.conversion import convert
from weights_converter.training import losses
from weights_converter.training import train
from weights_converter.training import train_data
from weights_converter.training import validation
from weights_converter import vkpw
from weights_converter.reference import config as C
from weights_converter.reference import model as M
from weights_converter.reference import vkpw_forward as V

ARGS = ["--config", "tiny", "--object", "ape", "--steps", "10", "--batch", "2", "--frames", "2", "--lr", "3e-3",
        "--seed", "5", "--log-every", "100", "--val-frames", "2"]


def run(out, *extra):
    return train.train(train.parse_args(ARGS + ["--out", out] + list(extra)), log=io.StringIO())


def training_batch(cache, indices):
    """The epoch-0 training samples `indices` of the ARGS run as a network batch."""
    cfg = C.get_config("tiny")
    frames = [train_data.training_sample(cfg, 5, i, 0, 1, cache) for i in indices]
    return train_data.network_batch(cfg, train_data.stack(frames), *train_data.object_keypoints("ape"))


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
        batch = training_batch(os.path.join(self.a, "cache"), [0])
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
        batch = training_batch(os.path.join(self.a, "cache"), [0, 1])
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


class EpochTest(unittest.TestCase):
    """A training frame is rendered once; every epoch redraws its sensor effects and points."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.cfg = C.get_config("tiny")

    def tearDown(self):
        self.tmp.cleanup()

    def sample(self, epoch):
        return train_data.training_sample(self.cfg, 5, 3, epoch, 1, self.tmp.name)

    def test_epochs_redraw_noise_and_points_of_one_render(self):
        first = self.sample(0)
        self.assertEqual(os.listdir(self.tmp.name), ["clean_000003.npz"])
        again, later = self.sample(0), self.sample(1)
        for k, v in first.items():
            self.assertTrue(np.array_equal(v, again[k]), k)
        self.assertFalse(np.array_equal(first["choose"], later["choose"]))
        self.assertFalse(np.array_equal(first["cld_angle_nrm"], later["cld_angle_nrm"]))
        for k in ("R", "t_m"):
            self.assertTrue(np.array_equal(first[k], later[k]), k)


class ScoreTest(unittest.TestCase):
    """The validation score: exact offsets give the true pose; offsets 5 cm off miss it."""

    def test_exact_and_shifted_offsets(self):
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        b = training_batch(tmp.name, [0, 1])
        self.assertTrue(((b["labels"] > 0).sum(1) >= 20).all())
        seg = torch.stack([1 - b["labels"], b["labels"]], 1).float()
        out = {"head.pred_rgbd_segs": seg, "head.pred_kp_ofs": b["kp_targ_ofst"].permute(0, 2, 1, 3),
               "head.pred_ctr_ofs": b["ctr_targ_ofst"][:, None]}
        scorer = validation.Scorer("ape", C.get_config("tiny"), torch.device("cpu"))
        add, kp = scorer.frame_errors(out, b)
        self.assertLess(add.max().item(), 1e-3)
        self.assertLess(kp.max().item(), 1e-5)
        self.assertEqual(validation.Scorer.summary(add.numpy(), kp.numpy())["acc"], 1.0)
        shifted = dict(out, **{k: out[k] + 0.05 for k in ("head.pred_kp_ofs", "head.pred_ctr_ofs")})
        add, _ = scorer.frame_errors(shifted, b)
        self.assertGreater(add.min().item(), 0.4)            # 5 cm * sqrt(3) / 102 mm


class GpuCommandTest(unittest.TestCase):
    """The GPU command's code path (resident frames, renderer pool, time limit, validation,
    conversion) as a dry run on the CPU, and --device cuda without CUDA."""

    def test_dry_run(self):
        with tempfile.TemporaryDirectory() as out:
            log = io.StringIO()
            a = train.parse_args(["--config", "tiny", "--object", "ape", "--out", out, "--device", "cpu",
                                  "--render-workers", "2", "--batch", "2", "--steps", "2", "--val-frames", "2",
                                  "--minutes", "1"])
            self.assertEqual(len(train.train(a, log=log)), 2)
            for name in ("ape.pth.tar", "best.pth.tar", "last.pth.tar", "val.json", "ape.vkpw", "config.json"):
                self.assertTrue(os.path.exists(os.path.join(out, name)), name)
            with open(os.path.join(out, "val.json")) as f:
                self.assertEqual(set(json.load(f)["2"]), {"acc", "mean_add_d", "kp_loss"})
            self.assertTrue(log.getvalue().splitlines()[-1].startswith("train.py: ape tiny on cpu: step 2 "))
            self.assertEqual(torch.load(os.path.join(out, "best.pth.tar"))["it"], 2)

    @unittest.skipIf(torch.cuda.is_available(), "CUDA is available here")
    def test_cuda_without_cuda_is_a_one_line_error(self):
        with tempfile.TemporaryDirectory() as out:
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                rc = train.main(["--config", "tiny", "--out", os.path.join(out, "run"), "--device", "cuda"])
            self.assertEqual(rc, 2)
            self.assertEqual(len(err.getvalue().strip().splitlines()), 1, err.getvalue())
            self.assertIn("CUDA is not available", err.getvalue())
            self.assertFalse(os.path.exists(os.path.join(out, "run")))


if __name__ == "__main__":
    unittest.main()
