"""Mean shift, Kabsch and the LM / YCB pose paths."""
import unittest

import numpy as np
import torch

from weights_converter.reference import postprocess as P


def rand_rot(rng):
    q = rng.randn(4); q /= np.linalg.norm(q)
    a, b, c, d = q
    return np.array([[a*a+b*b-c*c-d*d, 2*(b*c-a*d), 2*(b*d+a*c)],
                     [2*(b*c+a*d), a*a-b*b+c*c-d*d, 2*(c*d-a*b)],
                     [2*(b*d-a*c), 2*(c*d+a*b), a*a-b*b-c*c+d*d]])


class PostTest(unittest.TestCase):
    def test_meanshift_mode_and_inliers(self):
        rng = np.random.RandomState(0)
        a = np.concatenate([rng.randn(60, 3) * 0.005 + [0.1, 0.2, 1.0], rng.randn(30, 3) * 0.005 + [0.3, 0.2, 1.0],
                            rng.rand(10, 3)])
        c, inl = P.MeanShiftTorch(0.04).fit(torch.tensor(a, dtype=torch.float32))
        np.testing.assert_allclose(c.numpy(), [0.1, 0.2, 1.0], atol=3e-3)
        self.assertEqual(int(inl[:60].sum()), 60)
        self.assertEqual(int(inl[60:90].sum()), 0)

    def test_kabsch(self):
        rng = np.random.RandomState(1)
        A = rng.randn(9, 3) * 0.05
        for _ in range(5):
            R = rand_rot(rng); t = rng.randn(3)
            T = P.best_fit_transform(A, A @ R.T + t)
            np.testing.assert_allclose(T[:, :3], R, atol=1e-9)
            np.testing.assert_allclose(T[:, 3], t, atol=1e-9)
        # mirrored target: the reflection fix still returns a proper rotation
        T = P.best_fit_transform(A, A * [1, 1, -1])
        self.assertAlmostEqual(np.linalg.det(T[:, :3]), 1.0, places=9)

    def _scene(self, rng, kps, ctr, R, t, n=200, noise=0.002):
        pts = rng.randn(n, 3) * 0.03 + t
        ctr_of = (pts - (R @ ctr + t))[None] + rng.randn(1, n, 3) * noise
        kp_of = pts[None] - (kps @ R.T + t)[:, None, :] + rng.randn(8, n, 3) * noise
        return pts, ctr_of, kp_of

    def test_lm_pose(self):
        rng = np.random.RandomState(2)
        kps = rng.randn(8, 3) * 0.04; ctr = rng.randn(3) * 0.01
        R = rand_rot(rng); t = np.array([0.05, -0.02, 0.9])
        pts, ctr_of, kp_of = self._scene(rng, kps, ctr, R, t)
        seg = np.zeros((2, 200)); seg[1, :150] = 1                   # 150 object points
        r = P.poses_lm(pts, seg, ctr_of, kp_of, kps, ctr)
        self.assertLess(P.rotation_error_deg(r["pose"], R), 2.0)
        self.assertLess(np.linalg.norm(r["pose"][:, 3] - t), 0.003)
        r0 = P.poses_lm(pts, np.zeros((2, 200)), ctr_of, kp_of, kps, ctr)   # nothing segmented
        np.testing.assert_array_equal(r0["pose"], np.identity(4)[:3])

    def test_ycb_refinement(self):
        rng = np.random.RandomState(3)
        kps = rng.randn(8, 3) * 0.04; ctr = np.zeros(3)
        R1, t1 = rand_rot(rng), np.array([0.0, 0.0, 1.0])
        R2, t2 = rand_rot(rng), np.array([0.3, 0.0, 1.0])
        p1, c1, k1 = self._scene(rng, kps, ctr, R1, t1, 100)
        p2, c2, k2 = self._scene(rng, kps, ctr, R2, t2, 100)
        pts = np.concatenate([p1, p2]); ctr_of = np.concatenate([c1, c2], 1); kp_of = np.concatenate([k1, k2], 1)
        seg = np.zeros((22, 200)); seg[3, :100] = 1; seg[7, 100:] = 1
        seg[3, 100:110] = 2                                          # 10 points of object 2 mislabelled as 3
        r = P.poses_ycb(pts, seg, ctr_of, kp_of, {3: (kps, ctr), 7: (kps, ctr)}, {3: 0.05, 7: 0.05})
        self.assertEqual(list(r["class_ids"]), [3, 7])
        self.assertEqual(int((r["mask"] == 3).sum()), 110)
        self.assertEqual(int((r["mask_refined"] == 3).sum()), 100)  # centre-cluster filter relabels them
        self.assertLess(P.rotation_error_deg(r["poses"][0], R1), 2.0)
        self.assertLess(P.rotation_error_deg(r["poses"][1], R2), 2.0)


if __name__ == "__main__":
    unittest.main()
