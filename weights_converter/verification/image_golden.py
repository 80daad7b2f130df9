#!/usr/bin/python3
"""Golden tensors of the image branch alone, at any input size.

    image_golden.py CHECKPOINT --size HxW --out golden.safetensors [--seed S] [--source golden.safetensors]

Runs the reference Swin-T + UPerHead + upsample/gather on an angle image of the requested
size (a crop, tiled if needed, of the source golden set's angle image; uniform random 0..255
without a source) and N = min(1024, H*W) random pixels, and writes `pre.nrm_angles`,
`pre.choose`, `net.swin.out0..3`, `net.uper.psp_out`, `net.uper.out`, `net.img.nrm_emb_c`.
Used by the parity tests at sizes that are not multiples of the window (e.g. 97x131, 200x200).
"""
import argparse
import os
import sys

import numpy as np
import torch

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))
from weights_converter import vkpw  # noqa: E402
from weights_converter import checkpoint  # noqa: E402
from weights_converter.reference.model import resize  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("--size", required=True, help="HxW")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--source", help="golden.safetensors whose pre.nrm_angles is cropped")
    a = ap.parse_args(argv)
    h, w = (int(v) for v in a.size.lower().split("x"))
    model, _ = checkpoint.load_model(a.checkpoint)
    rng = np.random.default_rng(a.seed)
    if a.source:
        src = vkpw.load(a.source)[0]["pre.nrm_angles"][0]  # [3, H0, W0] u8
        reps = (1, -(-h // src.shape[1]), -(-w // src.shape[2]))
        img = np.tile(src, reps)[:, :h, :w]
    else:
        img = rng.integers(0, 256, size=(3, h, w)).astype(np.uint8)
    n = min(1024, h * w)
    choose = rng.choice(h * w, size=n, replace=False).astype(np.int32)
    with torch.no_grad():
        x = torch.from_numpy(img.astype(np.float32))[None]
        dump = {}
        feats = model.swin_ffb(x, dump=dump)
        up = model.psp_head(feats, dump=dump)
        full = resize(up, (h, w)).view(1, up.shape[1], -1)
        emb = full[:, :, torch.from_numpy(choose).long()]
    out = {"pre.nrm_angles": img[None], "pre.choose": choose.reshape(1, 1, n)}
    for i, f in enumerate(feats):
        out["net.swin.out%d" % i] = f.numpy()
    out["net.uper.psp_out"] = dump["uper.psp_out"].numpy()
    out["net.uper.out"] = up.numpy()
    out["net.img.nrm_emb_c"] = emb.contiguous().numpy()
    vkpw.save(a.out, out, {"vkpose.golden": "image_branch", "size": "%dx%d" % (h, w)})


if __name__ == "__main__":
    main()
