#!/usr/bin/python3
"""Times the PyTorch reference's image branch on this machine, for tools/bench's ratio.

    bench_reference.py CHECKPOINT [--size HxW] [--threads T] [--repeat R]

Prints one JSON line: median milliseconds of Swin-T, UPerHead, the upsample + gather at N
points, and their total, plus the BLAS torch uses (the ratio is only meaningful with
OpenBLAS: `apt-get install libopenblas0-pthread`).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from convert import load_checkpoint, resolve_config  # noqa: E402
from reference.model import SwinDePose, resize  # noqa: E402


def blas_name():
    try:
        with open("/proc/self/maps") as f:
            maps = f.read()
    except OSError:
        return "unknown"
    for name in ("openblas", "mkl", "blis"):
        if name in maps:
            return name
    return "reference (netlib)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("--size", default="480x640")
    ap.add_argument("--points", type=int, default=19200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    torch.set_num_threads(a.threads)
    h, w = (int(v) for v in a.size.lower().split("x"))
    state, _ = load_checkpoint(a.checkpoint)
    model = SwinDePose(resolve_config(None, state)).eval()
    model.load_state_dict(state)
    x = torch.from_numpy(np.random.default_rng(0).integers(0, 256, (1, 3, h, w)).astype(np.float32))
    choose = torch.from_numpy(np.random.default_rng(1).choice(h * w, a.points, replace=False)).long()
    times = {"swin": [], "uper": [], "sample": []}
    with torch.no_grad():
        for i in range(a.repeat + 1):  # the first run warms up
            t0 = time.perf_counter()
            feats = model.swin_ffb(x)
            t1 = time.perf_counter()
            up = model.psp_head(feats)
            t2 = time.perf_counter()
            full = resize(up, (h, w)).view(1, up.shape[1], -1)
            emb = full[:, :, choose].contiguous()
            t3 = time.perf_counter()
            if i:
                times["swin"].append(t1 - t0)
                times["uper"].append(t2 - t1)
                times["sample"].append(t3 - t2)
    med = {k: 1000 * float(np.median(v)) for k, v in times.items()}
    med["total"] = sum(med.values())
    med["threads"] = a.threads
    med["blas"] = blas_name()
    print(json.dumps(med))


if __name__ == "__main__":
    main()
