"""Committed tiny golden set: completeness, reproducibility (same seed -> identical
tensors), consistency with the reference model and post-processing."""
import json
import os
import tempfile
import unittest

import numpy as np
import torch

from weights_converter import testdata
from weights_converter.verification import make_golden
from weights_converter import vkpw
from weights_converter.reference import config as C
from weights_converter.reference import model as M
from weights_converter.reference import pipeline
from weights_converter.reference import postprocess as P

GOLD = os.path.join(testdata.TINY, "golden.safetensors")

EXPECTED = (["input.depth_raw", "input.camera", "pre.depth_filled", "pre.normals", "pre.angles_deg",
             "pre.nrm_angles", "pre.choose", "pre.cld_angle_nrm"] +
            ["pre.cld_%s%d" % (n, i) for i in range(4) for n in ("xyz", "nei_idx", "sub_idx", "interp_idx")] +
            ["net." + k for k in pipeline.NET_ORDER] +
            ["post.mask", "post.mask_refined", "post.class_ids", "post.kp3d", "post.poses",
             "gt.point_cls", "gt.class_ids", "gt.poses"])


def quiet(*a):
    pass


class GoldenTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.g, cls.meta = vkpw.load(GOLD)
        cls.tmp = tempfile.TemporaryDirectory()
        cls.a = make_golden.build("tiny", 0, os.path.join(cls.tmp.name, "a"), log=quiet)
        cls.b = make_golden.build("tiny", 0, os.path.join(cls.tmp.name, "b"), log=quiet)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_files_and_size(self):
        total = 0
        for f in ("model.pth.tar", "model.vkpw", "golden.safetensors", "depth.png", "camera.json", "choose.bin"):
            p = os.path.join(testdata.TINY, f)
            self.assertTrue(os.path.isfile(p), f)
            total += os.path.getsize(p)
        self.assertLess(total, 5 * 1024 * 1024)
        self.assertEqual(list(self.g), EXPECTED)
        # the committed golden set (pinned by tests/data/SHA256SUMS) predates the registry's input_camera
        self.assertEqual(json.loads(self.meta["vkpose.config"]),
                         {k: v for k, v in C.get_config("tiny").items() if k != "input_camera"})
        ch = np.fromfile(os.path.join(testdata.TINY, "choose.bin"), "<i4")
        np.testing.assert_array_equal(ch, self.g["pre.choose"][0, 0])

    def test_same_seed_identical(self):
        self.assertEqual(list(self.a), list(self.b))
        for k in self.a:
            np.testing.assert_array_equal(self.a[k], self.b[k], k)
        for f in ("golden.safetensors", "model.vkpw", "depth.png", "choose.bin"):
            with open(os.path.join(self.tmp.name, "a", f), "rb") as fa, open(os.path.join(self.tmp.name, "b", f), "rb") as fb:
                self.assertEqual(fa.read(), fb.read(), f)

    def test_other_seed_differs(self):
        c = make_golden.build("tiny", 1, os.path.join(self.tmp.name, "c"), log=quiet)
        self.assertFalse(np.array_equal(c["pre.choose"], self.a["pre.choose"]))
        self.assertFalse(np.array_equal(c["net.swin.out0"], self.a["net.swin.out0"]))

    def test_regenerated_matches_committed(self):
        """Across machines: integers exact, floats to float32 round-off."""
        for k, v in self.g.items():
            r = self.a[k]
            self.assertEqual(v.shape, r.shape, k)
            if k in ("pre.nrm_angles",):
                self.assertLessEqual(np.mean(v != r), 1e-3, k)
            elif v.dtype.kind in "iu" and not k.startswith("post.mask"):
                np.testing.assert_array_equal(v, r, k)
            elif v.dtype.kind == "f":
                np.testing.assert_allclose(r, v, rtol=1e-3, atol=1e-4 * max(1.0, float(np.abs(v).max())), err_msg=k)

    def test_reference_reproduces_committed(self):
        m = M.SwinDePose("tiny")
        m.load_state_dict(torch.load(os.path.join(testdata.TINY, "model.pth.tar"))["model_state"])
        m.eval()
        with torch.no_grad():
            out = m(testdata.golden_inputs(self.g))
        for k in pipeline.NET_ORDER:
            r = self.g["net." + k]
            rel = np.abs(out[k].numpy() - r).max() / np.abs(r).max()
            self.assertLess(rel, 1e-4, k)

    def test_postprocess_reproduces_committed(self):
        _, meta = vkpw.load(os.path.join(testdata.TINY, "model.vkpw"))
        objs = json.loads(meta["vkpose.objects"])
        pre = {"cld_angle_nrm": self.g["pre.cld_angle_nrm"]}
        out = {k: torch.from_numpy(self.g["net." + k]) for k in ("head.pred_rgbd_segs", "head.pred_ctr_ofs", "head.pred_kp_ofs")}
        post = pipeline.postprocess(C.get_config("tiny"), pre, out, objs)
        np.testing.assert_array_equal(post["post.mask"], self.g["post.mask"])
        np.testing.assert_allclose(post["post.kp3d"], self.g["post.kp3d"], atol=1e-5)
        self.assertLess(P.rotation_error_deg(post["post.poses"][0], self.g["post.poses"][0]), 1e-2)

    def test_pose_near_ground_truth(self):
        """The fitted heads make the whole chain meaningful: pose close to the rendered one."""
        p, gt = self.g["post.poses"][0], self.g["gt.poses"][0]
        self.assertLess(P.rotation_error_deg(p, gt), 5.0)
        self.assertLess(np.linalg.norm(p[:, 3] - gt[:, 3]), 0.02)
        self.assertGreater(int((self.g["post.mask"] == 1).sum()), 50)


if __name__ == "__main__":
    unittest.main()
