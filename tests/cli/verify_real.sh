#!/bin/bash
# verify.py on a real sensor frame with a random official-layout checkpoint (seed
# $VKPOSE_CHECKPOINT_SEED, default 11; its BatchNorm statistics and background logit calibrated on
# the frame, 5 % of the points voted on, unless $VKPOSE_CHECKPOINT_UNCALIBRATED=1): every stage of
# vkpose against the PyTorch reference (the network on the reference's replayed indices and angle
# image).
#   usage: verify_real.sh VKPOSE CONFIG DEPTH_PNG MM_PER_UNIT fx,fy,cx,cy INPUT [COLOR_PNG] -- [verify.py options...]
set -eu
vkpose=$1 config=$2 depth=$3 scale=$4 camera=$5 input=$6
shift 6
color=()
if [ "$1" != "--" ]; then color=(--color "$1"); shift; fi
shift  # --
repo=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
calibration=(--calibrate-on "$depth" --depth-scale "$scale" --camera "$camera" "${color[@]}")
if [ "${VKPOSE_CHECKPOINT_UNCALIBRATED:-0}" = 1 ]; then calibration=(); fi
/usr/bin/python3 "$repo/weights_converter/verification/random_checkpoint.py" --config "$config" --input "$input" \
    --seed "${VKPOSE_CHECKPOINT_SEED:-11}" -o "$tmp/ckpt.pth.tar" "${calibration[@]}" > /dev/null
/usr/bin/python3 "$repo/weights_converter/verification/verify.py" "$tmp/ckpt.pth.tar" --config "$config" --input "$input" \
    --depth "$depth" --depth-scale "$scale" --camera "$camera" --vkpose "$vkpose" "${color[@]}" "$@"
