"""Unit tests of the reference pre-processing and of Swin helper semantics."""
import unittest

import numpy as np
import torch

from weights_converter.reference import config as C
from weights_converter.reference import model as M
from weights_converter.reference import preprocess as PP


def plane_depth(H, W, K, n, c):
    fx, fy, cx, cy = K
    v, u = np.mgrid[0:H, 0:W]
    d = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u, float)], -1)
    return c / (d @ n)


class PreprocessTest(unittest.TestCase):
    def test_normals_on_plane(self):
        K = (572.4114, 573.57043, 325.2611, 242.04899)
        n = np.array([0.0, -0.5, -1.0]); n /= np.linalg.norm(n)
        z = plane_depth(60, 80, K, n, -800.0)                      # mm
        dep = np.round(z).astype(np.uint16)
        nrm = PP.depth_normal(dep, K[0], K[1])
        inner = nrm[8:-8, 8:-8].reshape(-1, 3)
        self.assertTrue(np.all(inner[:, 2] < 0), "normals must point to the camera")
        # normalSpeed's image-space approximation: n ~ (fx dz/du, fy dz/dv, -z)
        gu = np.gradient(z, axis=1)[8:-8, 8:-8].reshape(-1)
        gv = np.gradient(z, axis=0)[8:-8, 8:-8].reshape(-1)
        e = np.stack([K[0] * gu, K[1] * gv, -z[8:-8, 8:-8].reshape(-1)], 1)
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        err = np.degrees(np.arccos(np.clip((inner * e).sum(1) / np.linalg.norm(inner, axis=1), -1, 1)))
        self.assertLess(np.median(err), 2.0)
        # border (5 px top/left, 6 px bottom/right) stays zero before the median; corners after it
        self.assertTrue(np.all(nrm[0] == 0) and np.all(nrm[:, -1] == 0))
        self.assertEqual(nrm.shape, (60, 80, 3))
        self.assertEqual(nrm.dtype, np.float32)

    def test_normals_invalid_and_far(self):
        dep = np.full((40, 40), 1000, np.uint16)
        dep[15:25, 15:25] = 0
        dep[0:12, :] = 2500                                         # beyond distance threshold
        nrm = PP.depth_normal(dep, 500.0, 500.0)
        self.assertTrue(np.all(nrm[19:21, 19:21] == 0))
        self.assertTrue(np.all(nrm[5:10, 10:30] == 0))
        self.assertTrue(np.allclose(nrm[30, 30], [0, 0, -1]))

    def test_angles_and_scaling(self):
        nrm = np.zeros((4, 4, 3), np.float32)
        nrm[0, 0] = [0, 0, -1]; nrm[0, 1] = [1, 0, 0]; nrm[1, 1] = [0.6, 0.0, -0.8]
        a = PP.pseudo_nrm_angle(nrm)
        self.assertTrue(np.all(a[3, 3] == 360))                     # invalid sentinel
        np.testing.assert_allclose(a[0, 0], [90, 90, 180], atol=1e-4)
        u8 = PP.scale_pseudo(a)
        self.assertTrue(np.all(u8[3, 3] == 255))
        self.assertEqual(u8[0, 1, 0], 0)                            # per-channel min -> 0
        self.assertEqual(u8[0, 0, 0], 254)                          # per-channel max -> 254
        self.assertEqual(u8.dtype, np.uint8)

    def test_fill_closes_holes(self):
        d = np.full((60, 80), 0.9, np.float32)
        d[20:24, 30:35] = 0
        out = PP.fill_in_multiscale(d, 3.0)
        self.assertTrue(np.all(out[20:24, 30:35] > 0.85))
        self.assertEqual(out.dtype, np.float32)
        d2 = d.copy(); d2[:10, 40] = 0                              # column top stays empty
        self.assertTrue(np.all(PP.fill_in_multiscale(d2, 3.0)[:5, 40] > 0))  # filled from neighbours
        d3 = np.zeros((30, 30), np.float32); d3[20:, :] = 0.9       # above first valid row: not filled
        self.assertTrue(np.all(PP.fill_in_multiscale(d3, 3.0)[:10] == 0))

    def test_sampling_seeded_and_wrap(self):
        valid = np.zeros(5000, bool); valid[::3] = True
        a = PP.sample_points(valid, 1000, np.random.RandomState(5))
        b = PP.sample_points(valid, 1000, np.random.RandomState(5))
        np.testing.assert_array_equal(a, b)
        self.assertEqual(len(np.unique(a)), 1000)
        self.assertTrue(np.all(valid[a]))
        w = PP.sample_points(valid, 2000, np.random.RandomState(5))  # 1667 valid -> wrap padding
        self.assertEqual(len(w), 2000)
        self.assertEqual(len(np.unique(w)), 1667)
        with self.assertRaises(ValueError):
            PP.sample_points(np.ones(399, bool), 100, np.random.RandomState(0))

    def test_knn_exact_with_duplicates(self):
        rng = np.random.RandomState(1)
        pts = rng.rand(700, 3).astype(np.float32)
        pts[10] = pts[3]                                            # duplicate point
        idx = PP.knn(pts, pts, 16)
        d = ((pts[:, None, :].astype(np.float64) - pts[None].astype(np.float64)) ** 2).sum(-1)
        ref = np.lexsort((np.broadcast_to(np.arange(700), d.shape), d), axis=1)[:, :16]
        np.testing.assert_array_equal(idx, ref)
        self.assertEqual(list(idx[10, :2]), [3, 10])                # tie -> lower index first
        self.assertTrue(np.all(idx[np.arange(700) != 10, 0] == np.arange(700)[np.arange(700) != 10]))

    def test_multilevel(self):
        rng = np.random.RandomState(2)
        cld = rng.rand(1024, 3).astype(np.float32)
        lv = PP.multilevel_indices(cld, 16, (4, 4, 4, 4))
        self.assertEqual(lv["cld_nei_idx3"].shape, (16, 16))
        self.assertEqual(lv["cld_sub_idx3"].shape, (4, 16))
        self.assertEqual(lv["cld_sub_idx0"].shape, (256, 16))
        np.testing.assert_array_equal(lv["cld_sub_idx0"], lv["cld_nei_idx0"][:256])
        np.testing.assert_array_equal(lv["cld_xyz1"], cld[:256])
        np.testing.assert_array_equal(lv["cld_interp_idx0"][:256, 0], np.arange(256))

    def test_backprojection(self):
        K = np.array([[500.0, 0, 40], [0, 510.0, 30], [0, 0, 1]])
        d = np.zeros((60, 80), np.float32); d[30, 50] = 1.5
        xyz = PP.dpt_2_pcld(d, K)
        np.testing.assert_allclose(xyz[30, 50], [(50 - 40) * 1.5 / 500, 0.0, 1.5], rtol=1e-6)
        self.assertTrue(np.all(xyz[0, 0] == 0))

    def test_shift_mask_and_merge_order(self):
        m = M.shift_attn_mask(14, 14, 7, 3)
        self.assertEqual(tuple(m.shape), (4, 49, 49))
        self.assertTrue(torch.all(m[0] == 0))                       # top-left window: one region
        self.assertEqual(set(m[3].unique().tolist()), {0.0, -100.0})
        pm = M.PatchMerging(1, 2, 1e-5)
        x = torch.arange(4.0).view(1, 4, 1)                         # 2x2 grid, C=1
        with torch.no_grad():
            pm.norm.weight.fill_(1); pm.norm.bias.zero_()
            pm.reduction.weight.copy_(torch.tensor([[1.0, 0, 0, 0], [0, 1.0, 0, 0]]))
            y, hw = pm(x, (2, 2))
        self.assertEqual(hw, (1, 1))
        self.assertLess(y[0, 0, 0], y[0, 0, 1])                     # order (0,0),(0,1),(1,0),(1,1)
        y2, hw2 = pm(torch.zeros(1, 15 * 4, 1), (15, 4))            # odd height: corner padding
        self.assertEqual(hw2, (8, 2))

    def test_full_preprocess_tiny(self):
        cfg = C.get_config("tiny")
        dep = np.full((120, 160), 900, np.uint16)
        dep[40:80, 60:100] = 850
        pre = PP.preprocess(dep, (572.4, 573.6, 80, 60), cfg, 3)
        self.assertEqual(pre["cld_angle_nrm"].shape, (1, 9, 1024))
        self.assertEqual(pre["cld_nei_idx3"].shape, (1, 16, 16))
        self.assertEqual(pre["cld_sub_idx3"].shape, (1, 4, 16))
        self.assertEqual(pre["nrm_angles"].shape, (1, 3, 120, 160))
        with self.assertRaises(ValueError):
            PP.preprocess(np.zeros((10, 10), np.uint16), (1, 1, 1, 1), cfg, 0)


if __name__ == "__main__":
    unittest.main()
