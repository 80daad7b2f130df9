#!/bin/bash
# The bundled trained example against its ground truth: fails when the weights or the pipeline
# regress. Issue 11's goal: ADD < 0.1 diameter (the bundled weights reach 7.1 mm = 0.07 d with a
# 6.5 mm translation error; README, "Trained example and accuracy"); the translation within 10 mm.
# The overlay must show the ground-truth box (yellow) given by --gt.
#   usage: example_accuracy.sh VKPOSE EXAMPLE_DIR DATA_DIR
set -eu
vkpose=$1 example=$2 data=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$vkpose" estimate --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json" \
  --overlay "$tmp/overlay.png" --gt "$example/scene_gt.json" > "$tmp/pose.json"
/usr/bin/python3 -c "import cv2, sys; im = cv2.imread(sys.argv[1]); sys.exit(0 if ((im == (0, 255, 255)).all(-1)).sum() > 100 else 'FAIL: no ground-truth box in the overlay')" "$tmp/overlay.png"
/usr/bin/python3 - "$tmp/pose.json" "$example/scene_gt.json" "$data/lmo" <<'PY'
import json, sys
import numpy as np
pose, gt, lmo = sys.argv[1:4]
est = [o for o in json.load(open(pose))["objects"] if o["id"] == 1 and o["found"]]
if not est:
    sys.exit("FAIL: the ape was not found")
g = json.load(open(gt))["0"][0]
with open(lmo + "/models/obj_000001.ply") as f:  # ASCII, mm
    lines = f.read().split("\n")
nv = int(next(l for l in lines if l.startswith("element vertex")).split()[-1])
start = lines.index("end_header") + 1
v = np.array([l.split()[:3] for l in lines[start:start + nv]], float) / 1000.0
Re, te = np.array(est[0]["R"]), np.array(est[0]["t"])
Rg, tg = np.array(g["cam_R_m2c"]).reshape(3, 3), np.array(g["cam_t_m2c"]) / 1000.0
add = np.linalg.norm((v @ Re.T + te) - (v @ Rg.T + tg), axis=1).mean()
d = json.load(open(lmo + "/models_eval/models_info.json"))["1"]["diameter"] / 1000.0
dt = np.linalg.norm(te - tg)
print("ADD %.1f mm = %.3f diameter (limit 0.1), t error %.1f mm (limit 10)" % (add * 1000, add / d, dt * 1000))
if add >= 0.1 * d or dt >= 0.010:
    sys.exit("FAIL: the example pose is not within ADD 0.1 d and 10 mm of its ground truth")
PY
echo ok
