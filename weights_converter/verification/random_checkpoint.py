#!/usr/bin/python3
"""Write an official-format SwinDePose checkpoint with seeded random weights.

    random_checkpoint.py --config lm|ycb|tiny|... --seed S -o model.pth.tar
                         [--calibrate-on D.png --camera fx,fy,cx,cy [--depth-scale MM] [--color C.png]]

The state_dict has the official keys, order, shapes and dtypes (tests/data/official); weights are
drawn as make_golden.py draws them (fan-in scaled). For verify.py on frames of one's own: parity
does not need trained weights, but it needs the activations of a trained network. With
--calibrate-on, as make_golden.py does, the BatchNorm statistics are those of that frame
(perturbed), so every stage stays O(1) instead of growing by orders of magnitude, and the
background logit is raised so that FOREGROUND_FRACTION of the points are voted on (random heads
label nearly every point as object; the O(M^2) MeanShift over all of them would be the run).
"""
import argparse
import os
import sys

import numpy as np
import torch

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter import checkpoint  # noqa: E402
from weights_converter.verification import make_golden  # noqa: E402
from weights_converter.reference import config as C  # noqa: E402
from weights_converter.reference import model as M  # noqa: E402
from weights_converter.reference import preprocess as PP  # noqa: E402
from weights_converter.reference import render as R  # noqa: E402

FOREGROUND_FRACTION = 0.05


def random_model(cfg, seed):
    gen = torch.Generator().manual_seed(seed)
    model = M.SwinDePose(cfg)
    make_golden.randomize(model, gen)
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                m.running_mean.copy_(0.1 * torch.randn(m.running_mean.shape, generator=gen))
                m.running_var.copy_(0.5 + torch.rand(m.running_var.shape, generator=gen))
    return model.eval()


def calibrate_on_frame(model, cfg, depth_raw, K, seed, color=None):
    """BatchNorm statistics from the frame; background logit raised so that FOREGROUND_FRACTION
    of the frame's points are objects."""
    pre = PP.preprocess(depth_raw, K, cfg, 0, color=color)
    make_golden.calibrate_bn(model, PP.to_torch_inputs(pre), torch.Generator().manual_seed(seed + 1))
    with torch.no_grad():
        seg = model(PP.to_torch_inputs(pre))["head.pred_rgbd_segs"][0].double().numpy()
        margin = seg[1:].max(0) - seg[0]
        model.rgbd_seg_layer[3].conv.bias[0] += float(np.quantile(margin, 1.0 - FOREGROUND_FRACTION))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", required=True, choices=sorted(C.CONFIGS))
    ap.add_argument("--input", choices=("angles", "rgb"), default="angles", help="what the image branch sees")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--calibrate-on", metavar="DEPTH_PNG")
    ap.add_argument("--camera", help="fx,fy,cx,cy of the calibration frame")
    ap.add_argument("--depth-scale", type=float, default=None, help="mm per depth unit (default: the model's unit)")
    ap.add_argument("--color", help="the calibration frame's colour image (--input rgb)")
    a = ap.parse_args(argv)
    cfg = C.get_config(a.config, image_modality="rgb" if a.input == "rgb" else "normal_angles")
    model = random_model(cfg, a.seed)
    if a.calibrate_on:
        if not a.camera:
            ap.error("--calibrate-on needs --camera")
        unit_mm = cfg["depth_to_m"] * 1000.0
        raw = R.load_png_u16(a.calibrate_on).astype(np.float64)
        depth = np.clip(np.round(raw * (a.depth_scale or unit_mm) / unit_mm), 0, 65535).astype(np.uint16)
        color = None
        if a.input == "rgb":
            import cv2
            color = np.ascontiguousarray(cv2.imread(a.color, cv2.IMREAD_COLOR)[:, :, ::-1])
        calibrate_on_frame(model, cfg, depth, [float(v) for v in a.camera.split(",")], a.seed, color)
    checkpoint.save(a.output, model.state_dict())
    print("wrote %s (config %s, seed %d)" % (a.output, a.config, a.seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
