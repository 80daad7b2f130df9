"""verify.py: clear failure without the engine, stage comparison, exit codes (with a
stand-in 'vkpose' that replays the golden tensors)."""
import os
import stat
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from weights_converter import testdata
from weights_converter.verification import verify
from weights_converter import vkpw

VERIFY = testdata.script("verification/verify.py")
GOLD = os.path.join(testdata.TINY, "golden.safetensors")

FAKE = r'''#!/usr/bin/python3
import sys
sys.path.insert(0, %(repo)r)
import numpy as np
from weights_converter import vkpw
a = sys.argv[1:]
assert a[0] == "dump", a
opt = dict(zip(a[1::2], a[2::2]))
for k in ("--model", "--depth", "--camera", "--choose", "--indices", "--out"):
    assert k in opt, k
T, _ = vkpw.load(%(gold)r)
I, _ = vkpw.load(opt["--indices"])  # the reference's indices, replayed
for n in T:
    if "_idx" in n:
        assert np.array_equal(I[n], T[n]) and I[n].dtype == np.int32, n
A, _ = vkpw.load(opt["--angles"])  # and its angle image (the tiny model sees angles)
assert np.array_equal(A["pre.nrm_angles"], T["pre.nrm_angles"]) and A["pre.nrm_angles"].dtype == np.uint8
if %(perturb)r:
    T["net.uper.out"] = T["net.uper.out"] * 1.01
vkpw.save(opt["--out"], T)
'''


class VerifyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.g, _ = vkpw.load(GOLD)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fake(self, perturb):
        p = os.path.join(self.tmp.name, "vkpose_%d" % perturb)
        with open(p, "w") as f:
            f.write(FAKE % {"repo": testdata.REPO, "gold": GOLD, "perturb": perturb})
        os.chmod(p, os.stat(p).st_mode | stat.S_IEXEC)
        return p

    def run_verify(self, *args):
        return subprocess.run([sys.executable, VERIFY] + list(args), capture_output=True, text=True)

    def test_missing_binary(self):
        r = self.run_verify("--golden", testdata.TINY, "--vkpose", "/nonexistent/vkpose")
        self.assertEqual(r.returncode, 2)
        self.assertIn("vkpose executable not found at /nonexistent/vkpose", r.stderr)
        r = self.run_verify(os.path.join(testdata.TINY, "model.pth.tar"), "--depth", os.path.join(testdata.TINY, "depth.png"),
                            "--camera", "1,1,1,1", "--vkpose", "/nonexistent/vkpose")
        self.assertEqual(r.returncode, 2)
        self.assertIn("not found", r.stderr)

    def test_compare(self):
        self.assertEqual(verify.compare(self.g, self.g, out=lambda *a: None), 0)
        d = dict(self.g)
        d["net.swin.out2"] = d["net.swin.out2"] + 0.01 * np.abs(d["net.swin.out2"]).max()
        del d["pre.cld_nei_idx1"]
        p = d["post.poses"].copy(); p[0, 0, 3] += 0.01; d["post.poses"] = p
        lines = []
        self.assertEqual(verify.compare(self.g, d, out=lines.append), 3)
        text = "\n".join(lines)
        self.assertIn("pre.cld_nei_idx1", text)
        self.assertIn("MISSING", text)
        self.assertIn("10.000 mm  FAIL", text)

    def test_tolerance_rule(self):
        """Angle codes off by one are preprocessing parity: they explain elements of the engine's
        own point cloud beyond rtol (within the bound), never a network stage's or a pose's, as
        the network ran on the reference's codes."""
        lines = []
        scale = np.abs(self.g["pre.cld_angle_nrm"]).max()
        d = dict(self.g)
        cld = d["pre.cld_angle_nrm"].copy(); cld.flat[7] += 2e-3 * scale; d["pre.cld_angle_nrm"] = cld
        self.assertEqual(verify.compare(self.g, d, out=lines.append), 1)  # one element, no discrete difference
        self.assertIn("preprocessing: 0 of %d angle codes differ (" % self.g["pre.nrm_angles"].size, "\n".join(lines))
        c = d["pre.nrm_angles"].copy(); c.flat[123] = c.flat[123] + 1 if c.flat[123] < 255 else 254
        d["pre.nrm_angles"] = c
        lines = []
        self.assertEqual(verify.compare(self.g, d, out=lines.append), 0)  # explained by the reported code
        self.assertIn("preprocessing: 1 of %d angle codes differ, by at most 1" % c.size, "\n".join(lines))
        cld = cld.copy(); cld.flat[7] += 0.1 * scale; d["pre.cld_angle_nrm"] = cld
        self.assertEqual(verify.compare(self.g, d, out=lambda *a: None), 1)  # beyond the bound
        d["pre.cld_angle_nrm"] = self.g["pre.cld_angle_nrm"]
        e = d["net.rndla.enc1"].copy(); e.flat[7] += 2e-3 * np.abs(e).max(); d["net.rndla.enc1"] = e
        self.assertEqual(verify.compare(self.g, d, out=lambda *a: None), 1)  # a network stage: no allowance
        d["net.rndla.enc1"] = self.g["net.rndla.enc1"]
        p = d["post.poses"].copy(); p[0, 0, 3] += 0.006; d["post.poses"] = p
        self.assertEqual(verify.compare(self.g, d, out=lambda *a: None), 1)  # 6 mm: a pose gets none either
        d["post.poses"] = self.g["post.poses"]
        c = c.copy(); c.flat[500] = (int(c.flat[500]) + 2) % 256; d["pre.nrm_angles"] = c
        self.assertEqual(verify.compare(self.g, d, out=lambda *a: None), 1)  # a code off by 2 is no rounding

    def test_neighbour_rows(self):
        """Any differing neighbour row fails; one that only reorders equidistant points is named a tie."""
        d = dict(self.g)
        n = d["pre.cld_nei_idx0"].copy()
        n[0, 5, [3, 4]] = n[0, 5, [4, 3]]  # same set, other order
        d["pre.cld_nei_idx0"] = n
        lines = []
        self.assertEqual(verify.compare(self.g, d, out=lines.append), 1)
        self.assertIn("pre.cld_nei_idx0", "\n".join(l for l in lines if "FAIL" in l))

    def test_golden_mode(self):
        r = self.run_verify("--golden", testdata.TINY, "--vkpose", self.fake(False))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("net.head.pred_kp_ofs", r.stdout)
        r = self.run_verify("--golden", testdata.TINY, "--vkpose", self.fake(True))
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("net.uper.out", r.stdout)

    def test_checkpoint_mode(self):
        """Full path: convert + reference run from depth.png with seed 0 reproduces the golden set."""
        r = self.run_verify(os.path.join(testdata.TINY, "model.pth.tar"), "--depth", os.path.join(testdata.TINY, "depth.png"),
                            "--camera", os.path.join(testdata.TINY, "camera.json"), "--config", "tiny",
                            "--object", "driller", "--seed", "0", "--vkpose", self.fake(False))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("all stages within tolerance", r.stdout)


if __name__ == "__main__":
    unittest.main()
