#!/usr/bin/python3
"""Times the PyTorch reference on this machine, for vkpose's ratios.

    bench_reference.py CHECKPOINT [--size HxW] [--threads T] [--repeat R]
        the image branch on a random angle image (tools/bench's BM_ImageBranch ratio): median
        milliseconds of Swin-T, UPerHead, the upsample + gather at N points, and their total
    bench_reference.py CHECKPOINT --frame DEPTH.png --camera fx,fy,cx,cy [--depth-scale MM]
                       [--config NAME] [--threads T] [--repeat R]
        the whole forward pass on a real frame (vkpose bench --compare-pytorch): the reference's
        preprocessing (not timed), then the median forward pass with its stages (image branch,
        point branch, heads, and the resize / gather / concat between them)

Prints one JSON line with the times, the thread count and the BLAS torch uses, with OpenBLAS's
core (the ratio is only meaningful with OpenBLAS, `apt-get install libopenblas0-pthread`, and
with OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE unset: they force a slower kernel).
"""
import argparse
import ctypes
import json
import os
import sys
import time

import numpy as np
import torch

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))
from weights_converter import checkpoint  # noqa: E402
from weights_converter.reference.model import resize  # noqa: E402


def blas_library():
    """(name, path) of the BLAS this process has mapped."""
    try:
        with open("/proc/self/maps") as f:
            paths = [line.split()[-1] for line in f if "/" in line]
    except OSError:
        return "unknown", None
    for name in ("openblas", "mkl", "blis"):
        for path in paths:
            if name in os.path.basename(path):
                return name, path
    return "reference (netlib)", None


def blas_name():
    return blas_library()[0]


def openblas_core():
    """The kernel OpenBLAS chose (openblas_get_corename), or None."""
    name, path = blas_library()
    if name != "openblas":
        return None
    try:
        lib = ctypes.CDLL(path)
        lib.openblas_get_corename.restype = ctypes.c_char_p
        return lib.openblas_get_corename().decode()
    except (OSError, AttributeError):
        return None


class StageTimer:
    """Wall time of the network's stages through forward hooks on its modules."""

    def __init__(self, model, stages):
        self.ms = {name: 0.0 for name in stages}
        for name, modules in stages.items():
            for m in modules:
                m.register_forward_pre_hook(self._start)
                m.register_forward_hook(lambda mod, inp, out, name=name: self._stop(name))

    def _start(self, mod, inp):
        self.t0 = time.perf_counter()

    def _stop(self, name):
        self.ms[name] += 1000 * (time.perf_counter() - self.t0)

    def reset(self):
        self.ms = {k: 0.0 for k in self.ms}


def bench_frame(a, model, cfg):
    import cv2
    from weights_converter.reference import preprocess as PP
    depth = cv2.imread(a.frame, cv2.IMREAD_UNCHANGED)
    if depth is None or depth.dtype != np.uint16 or depth.ndim != 2:
        sys.exit(f"{a.frame}: not a single-channel 16-bit PNG")
    unit_mm = cfg["depth_to_m"] * 1000
    if a.depth_scale != unit_mm:  # to the model's unit, as vkpose does
        depth = np.clip(np.round(depth.astype(np.float64) * a.depth_scale / unit_mm), 0, 65535).astype(np.uint16)
    K = [float(v) for v in a.camera.split(",")]
    inputs = PP.to_torch_inputs(PP.preprocess(depth, K, cfg, 0))
    heads = [model.rgbd_seg_layer, model.ctr_ofst_layer, model.kp_ofst_layer]
    timer = StageTimer(model, {
        "image branch (Swin-T + UPerHead)": [model.swin_ffb, model.psp_head],
        "point branch (RandLA-Net)": [model.rndla_pre_stages, *model.rndla_ds_stages, *model.rndla_up_stages],
        "heads": heads})
    forward, stages = [], []
    with torch.no_grad():
        for i in range(a.repeat + 1):  # the first run warms up
            timer.reset()
            t0 = time.perf_counter()
            model(inputs)
            forward.append(1000 * (time.perf_counter() - t0))
            stages.append(dict(timer.ms))
    forward, stages = forward[1:], stages[1:]
    med = lambda v: float(np.median(v))  # noqa: E731
    out = {"forward_ms": med(forward), "runs_ms": forward,
           "stages_ms": {k: med([s[k] for s in stages]) for k in stages[0]}}
    out["stages_ms"]["resize, gather, concat (the rest)"] = out["forward_ms"] - sum(out["stages_ms"].values())
    return out


def bench_image_branch(a, model):
    h, w = (int(v) for v in a.size.lower().split("x"))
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
    return med


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("--config", default=None, help="configuration name or JSON (default: from the class count)")
    ap.add_argument("--size", default="480x640")
    ap.add_argument("--points", type=int, default=19200)
    ap.add_argument("--frame", help="a depth PNG: time the whole forward pass on it")
    ap.add_argument("--camera", help="fx,fy,cx,cy of --frame")
    ap.add_argument("--depth-scale", type=float, default=1.0, help="millimetres per unit of --frame")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--text", action="store_true",
                    help="with --frame: a readable table, its last line 'forward_ms <median>', instead of JSON")
    a = ap.parse_args(argv)
    if a.frame and not a.camera:
        ap.error("--frame needs --camera fx,fy,cx,cy")
    torch.set_num_threads(a.threads)
    model, cfg = checkpoint.load_model(a.checkpoint, a.config)
    out = bench_frame(a, model, cfg) if a.frame else bench_image_branch(a, model)
    out["threads"] = a.threads
    out["blas"] = blas_name()
    out["blas_core"] = openblas_core()
    out["openblas_env"] = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE") if k in os.environ}
    if a.frame and a.text:
        print_table(out)
    else:
        print(json.dumps(out))


def print_table(out):
    env = ", ".join(f"{k}={v}" for k, v in out["openblas_env"].items()) or "OPENBLAS_CORETYPE, OPENBLAS_L2_SIZE unset"
    core = f", core {out['blas_core']}" if out["blas_core"] else ""
    runs = ", ".join(f"{v:.1f}" for v in out["runs_ms"])
    print(f"PyTorch {torch.__version__} reference, {out['threads']} threads, {out['blas']}{core} ({env}):")
    print(f"  forward pass: {out['forward_ms']:.1f} ms (median of {len(out['runs_ms'])}; runs {runs} ms)")
    for name, ms in out["stages_ms"].items():
        print(f"    {name:<36} {ms:8.1f} ms")
    print(f"forward_ms {out['forward_ms']:.3f}")


if __name__ == "__main__":
    main()
