#!/usr/bin/python3
"""verify.py: clear failure without the engine, stage comparison, exit codes (with a
stand-in 'vkpose' that replays the golden tensors)."""
import os
import stat
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import _common
import verify
import vkpw

VERIFY = os.path.join(_common.WC, "verify.py")
GOLD = os.path.join(_common.TINY, "golden.safetensors")

FAKE = r'''#!/usr/bin/python3
import sys
sys.path.insert(0, %(wc)r)
import numpy as np, vkpw
a = sys.argv[1:]
assert a[0] == "dump", a
opt = dict(zip(a[1::2], a[2::2]))
for k in ("--model", "--depth", "--camera", "--choose", "--out"):
    assert k in opt, k
T, _ = vkpw.load(%(gold)r)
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
            f.write(FAKE % {"wc": _common.WC, "gold": GOLD, "perturb": perturb})
        os.chmod(p, os.stat(p).st_mode | stat.S_IEXEC)
        return p

    def run_verify(self, *args):
        return subprocess.run([sys.executable, VERIFY] + list(args), capture_output=True, text=True)

    def test_missing_binary(self):
        r = self.run_verify("--golden", _common.TINY, "--vkpose", "/nonexistent/vkpose")
        self.assertEqual(r.returncode, 2)
        self.assertIn("vkpose executable not found at /nonexistent/vkpose", r.stderr)
        r = self.run_verify(os.path.join(_common.TINY, "model.pth.tar"), "--depth", os.path.join(_common.TINY, "depth.png"),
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

    def test_golden_mode(self):
        r = self.run_verify("--golden", _common.TINY, "--vkpose", self.fake(False))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("net.head.pred_kp_ofs", r.stdout)
        r = self.run_verify("--golden", _common.TINY, "--vkpose", self.fake(True))
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("net.uper.out", r.stdout)

    def test_checkpoint_mode(self):
        """Full path: convert + reference run from depth.png with seed 0 reproduces the golden set."""
        r = self.run_verify(os.path.join(_common.TINY, "model.pth.tar"), "--depth", os.path.join(_common.TINY, "depth.png"),
                            "--camera", os.path.join(_common.TINY, "camera.json"), "--config", "tiny",
                            "--object", "driller", "--seed", "0", "--vkpose", self.fake(False))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("all stages within tolerance", r.stdout)


if __name__ == "__main__":
    unittest.main()
