"""The forward pass and the training loss create every tensor on their input's device.

Everything runs on torch.device("meta") (shapes and dtypes only, no data): a tensor the forward
builds on the CPU meets the meta inputs in some operation and raises "found at least two
devices", which is how the shift-window mask broke training on CUDA. Needs no GPU."""
import unittest

import torch

from weights_converter.training import losses
from weights_converter.training import train
from weights_converter.reference import config as C
from weights_converter.reference import model as M

META = torch.device("meta")


def meta_batch(cfg, b=2):
    """Network inputs and training targets of the right shapes and dtypes, on the meta device."""
    n = cfg["n_points"]
    k = cfg["randla_k"]

    def f32(*shape):
        return torch.empty(*shape, device=META)

    def i64(*shape):
        return torch.empty(*shape, device=META, dtype=torch.int64)
    batch = {"nrm_angles": f32(b, 3, cfg["img_h"], cfg["img_w"]), "cld_angle_nrm": f32(b, 9, n),
             "choose": i64(b, 1, n), "labels": i64(b, n),
             "kp_targ_ofst": f32(b, n, cfg["n_kps"], 3), "ctr_targ_ofst": f32(b, n, 3)}
    for i, r in enumerate(cfg["randla_sub_ratio"]):
        batch["cld_xyz%d" % i] = f32(b, n, 3)
        batch["cld_nei_idx%d" % i] = i64(b, n, k)
        batch["cld_sub_idx%d" % i] = i64(b, n // r, k)
        batch["cld_interp_idx%d" % i] = i64(b, n, 1)
        n //= r
    return batch


class DeviceTest(unittest.TestCase):
    def setUp(self):
        self.cfg = C.get_config("tiny")
        self.batch = meta_batch(self.cfg)

    def test_reference_forward_stays_on_the_input_device(self):
        out = M.SwinDePose(self.cfg).to(META)(self.batch)
        for k, v in out.items():
            self.assertEqual(v.device, META, k)

    def test_training_forward_and_loss_stay_on_the_input_device(self):
        model = M.SwinDePose(self.cfg).to(META)
        train.fast_pointwise_convs(model)
        train.balance_inputs(model, self.batch)
        loss, terms = losses.total(model(self.batch), self.batch)
        self.assertEqual(loss.device, META)


if __name__ == "__main__":
    unittest.main()
