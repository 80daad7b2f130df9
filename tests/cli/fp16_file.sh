#!/bin/bash
# A weights file written by convert.py --fp16 (conv/linear weights stored as F16) loads and runs
# in both precisions, and an fp32 file runs in fp16 (converted at load): the poses of the tiny
# golden frame agree within a millimetre and a tenth of a degree with the fp32 file's fp32 pose,
# and the fp16 runs are not that pose bit for bit.   usage: fp16_file.sh VKPOSE PYTHON TINY_DIR
set -eu
vkpose=$1 python=$2 tiny=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here=$(cd "$(dirname "$0")/../.." && pwd)
"$python" "$here/weights_converter/conversion/convert.py" "$tiny/model.pth.tar" --config tiny --object driller --fp16 -o "$tmp/half.vkpw" > /dev/null
run() { "$vkpose" estimate --model "$1" --depth "$tiny/depth.png" --camera "$tiny/camera.json" --precision "$2" > "$tmp/$3.json"; }
run "$tiny/model.vkpw" fp32 f32_f32
run "$tiny/model.vkpw" fp16 f32_f16
run "$tmp/half.vkpw" fp16 f16_f16
run "$tmp/half.vkpw" fp32 f16_f32
"$python" - "$tmp" "$tiny/model.vkpw" <<'PY'
import json, math, os, sys
tmp, full = sys.argv[1], sys.argv[2]
half_size, full_size = os.path.getsize(f"{tmp}/half.vkpw"), os.path.getsize(full)
assert half_size < 0.6 * full_size, (half_size, full_size)
pose = {k: json.load(open(f"{tmp}/{k}.json"))["objects"][0] for k in ("f32_f32", "f32_f16", "f16_f16", "f16_f32")}
want = pose["f32_f32"]
assert want["found"], want
for k in ("f32_f16", "f16_f16", "f16_f32"):
    p = pose[k]
    assert p["found"], (k, p)
    dt = math.dist(p["t"], want["t"]) * 1000
    trace = sum(p["R"][i][j] * want["R"][i][j] for i in range(3) for j in range(3))
    deg = math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1) / 2))))
    assert dt < 1.0 and deg < 0.1, (k, dt, deg)
    assert p["t"] != want["t"], (k, "identical to the fp32 pose: was anything fp16?")
    print(f"{k}: {dt:.3f} mm, {deg:.4f} deg from the fp32 file's fp32 pose")
print(f"fp16 file: {half_size} bytes against {full_size}")
PY
