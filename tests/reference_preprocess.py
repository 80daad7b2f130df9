"""Reference preprocessing of one real depth frame, for tests/test_preprocess_real.cpp.

  reference_preprocess.py --depth PNG --unit mm|0.1mm|<metres per unit> --fx FX --fy FY --cx CX --cy CY --out DIR

Runs weights_converter/reference/preprocess.py on the frame and writes raw little-endian
arrays: filled.f32 (the filled depth as the C++ fill_depth returns it: mm for 'mm', 0.1 mm for
'0.1mm', metres for a numeric unit), normals.f32 [H,W,3], angles.f32 [H,W,3], codes.u8 [H,W,3],
xyz.f32 [H,W,3] (the official float64 back-projection of every pixel, cast to float32).
"""
import argparse
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from weights_converter.reference import preprocess as PP  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--depth", required=True)
ap.add_argument("--unit", required=True)
ap.add_argument("--fx", type=float, required=True)
ap.add_argument("--fy", type=float, required=True)
ap.add_argument("--cx", type=float, required=True)
ap.add_argument("--cy", type=float, required=True)
ap.add_argument("--out", required=True)
a = ap.parse_args()

raw = cv2.imread(a.depth, cv2.IMREAD_UNCHANGED)
if raw is None or raw.dtype != np.uint16:
    sys.exit("%s: not a 16-bit PNG" % a.depth)
if a.unit == "mm":                      # linemod path (official linemod/linemod_dataset.py Dataset.get_item: fill_missing, uint16)
    filled = PP.fill_missing(raw, 1000.0).astype(np.uint16)
    depth_mm, out = filled, filled.astype(np.float32)
    dpt_m = filled.astype(np.float32) / 1000.0
elif a.unit == "0.1mm":                 # ycb path (official ycb/ycb_dataset.py Dataset.get_item: cam_scale = factor_depth)
    filled = PP.fill_missing(raw, np.float32(10000))
    depth_mm, out = (filled / 10).astype(np.uint16), filled
    dpt_m = filled.astype(np.float32) / np.float32(10000)
else:                                   # any other sensor: fill in metres, normals on mm
    filled = PP.fill_in_multiscale((raw * float(a.unit)).astype(np.float32), 3.0)
    depth_mm, out = (filled * 1000).astype(np.uint16), filled
    dpt_m = filled.astype(np.float32)
nrm = PP.depth_normal(depth_mm, a.fx, a.fy)
angles = PP.pseudo_nrm_angle(nrm)
os.makedirs(a.out, exist_ok=True)
np.ascontiguousarray(out, np.float32).tofile(os.path.join(a.out, "filled.f32"))
np.ascontiguousarray(nrm, np.float32).tofile(os.path.join(a.out, "normals.f32"))
np.ascontiguousarray(angles, np.float32).tofile(os.path.join(a.out, "angles.f32"))
np.ascontiguousarray(PP.scale_pseudo(angles), np.uint8).tofile(os.path.join(a.out, "codes.u8"))
K = np.array([[a.fx, 0, a.cx], [0, a.fy, a.cy], [0, 0, 1]], np.float64)
np.ascontiguousarray(PP.dpt_2_pcld(dpt_m, K), np.float32).tofile(os.path.join(a.out, "xyz.f32"))
