#!/usr/bin/python3
"""Write an official-format SwinDePose checkpoint with seeded random weights.

    random_checkpoint.py --config lm|ycb|tiny|... --seed S -o model.pth.tar

The state_dict has the official keys, order, shapes and dtypes (tests/data/official); weights are
drawn as make_golden.py draws them (fan-in scaled, BatchNorm statistics perturbed), so that a
real frame gives O(1) activations through every stage. For verify.py on frames of one's own:
parity does not need trained weights.
"""
import argparse
import os
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import make_golden  # noqa: E402
from reference import config as C  # noqa: E402
from reference import model as M  # noqa: E402


def random_checkpoint(cfg_name, seed, path):
    cfg = C.get_config(cfg_name)
    gen = torch.Generator().manual_seed(seed)
    model = M.SwinDePose(cfg)
    make_golden.randomize(model, gen)
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                m.running_mean.copy_(0.1 * torch.randn(m.running_mean.shape, generator=gen))
                m.running_var.copy_(0.5 + torch.rand(m.running_var.shape, generator=gen))
    torch.save({"epoch": 0, "it": 0, "best_prec": 1e9, "model_state": model.state_dict(),
                "optimizer_state": None, "amp": None}, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", required=True, choices=sorted(C.CONFIGS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)
    random_checkpoint(a.config, a.seed, a.output)
    print("wrote %s (config %s, seed %d)" % (a.output, a.config, a.seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
