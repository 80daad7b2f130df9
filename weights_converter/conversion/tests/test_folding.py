"""BN folding + GEMM layouts: the forward computed only from .vkpw tensors equals the
unfolded PyTorch reference (fp32 tight, fp16 loose)."""
import os
import tempfile
import unittest

import numpy as np
import torch

from weights_converter import testdata
from weights_converter.conversion import convert
from weights_converter import vkpw
from weights_converter.reference import config as C
from weights_converter.reference import model as M
from weights_converter.reference import vkpw_forward as V

CKPT = os.path.join(testdata.TINY, "model.pth.tar")


class FoldingTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        g, _ = vkpw.load(os.path.join(testdata.TINY, "golden.safetensors"))
        cls.inp = testdata.golden_inputs(g)
        cls.cfg = C.get_config("tiny")
        m = M.SwinDePose(cls.cfg)
        m.load_state_dict(torch.load(CKPT)["model_state"])
        m.eval()
        with torch.no_grad():
            cls.ref = m(cls.inp)
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def run_vkpw(self, fp16):
        p = os.path.join(self.tmp.name, "m%d.vkpw" % fp16)
        convert.convert(CKPT, p, "tiny", "driller", fp16=fp16)
        T, _ = vkpw.load(p)
        with torch.no_grad():
            return V.VkpwNet(T, self.cfg).forward(self.inp)

    def test_fp32(self):
        out = self.run_vkpw(False)
        self.assertEqual(set(out), set(self.ref))
        for k, r in self.ref.items():
            r = r.numpy()
            rel = np.abs(out[k].numpy() - r).max() / np.abs(r).max()
            self.assertLess(rel, 1e-4, k)

    def test_fp16(self):
        out = self.run_vkpw(True)
        for k in ("swin.out3", "uper.out", "rndla.dec3", "head.pred_kp_ofs"):
            r = self.ref[k].numpy()
            rel = np.abs(out[k].numpy() - r).max() / np.abs(r).max()
            self.assertLess(rel, 5e-2, k)

    def test_fold_single_conv(self):
        """The folding formula on one RConv with bias-free conv and eps 1e-6 / 1e-5."""
        torch.manual_seed(0)
        for bn_name, eps, act in (("bn", 1e-6, "lrelu"), ("normlayer", 1e-5, "relu")):
            rc = M.RConv(7, 5, 1, True, act, eps, bn_name=bn_name)
            bn = getattr(rc, bn_name).bn
            with torch.no_grad():
                bn.weight.uniform_(0.5, 1.5); bn.bias.normal_(); bn.running_mean.normal_(); bn.running_var.uniform_(0.1, 3)
            rc.eval()
            sd = {"x." + k: v for k, v in rc.state_dict().items()}
            w = sd["x.conv.weight"].double()[:, :, 0]
            g, b = sd["x.%s.bn.weight" % bn_name].double(), sd["x.%s.bn.bias" % bn_name].double()
            mu, var = sd["x.%s.bn.running_mean" % bn_name].double(), sd["x.%s.bn.running_var" % bn_name].double()
            s = g / torch.sqrt(var + eps)
            x = torch.randn(1, 7, 11)
            y = torch.einsum("bcn,co->bon", x.double(), (w * s[:, None]).T) + (b - mu * s).view(1, -1, 1)
            y = torch.relu(y) if act == "relu" else torch.nn.functional.leaky_relu(y, 0.2)
            np.testing.assert_allclose(y.numpy(), rc(x).detach().double().numpy(), rtol=1e-5, atol=1e-6)


if __name__ == "__main__":
    unittest.main()
