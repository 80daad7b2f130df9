#!/bin/bash
# verify.py on a real sensor frame with a random official-layout checkpoint (its background logit
# calibrated on the frame: 5 % of the points are voted on): every stage of vkpose against the
# PyTorch reference (the network on the reference's replayed indices).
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
/usr/bin/python3 "$repo/weights_converter/verification/random_checkpoint.py" --config "$config" --input "$input" --seed 11 \
    -o "$tmp/ckpt.pth.tar" --calibrate-on "$depth" --depth-scale "$scale" --camera "$camera" "${color[@]}" > /dev/null
/usr/bin/python3 "$repo/weights_converter/verification/verify.py" "$tmp/ckpt.pth.tar" --config "$config" --input "$input" \
    --depth "$depth" --depth-scale "$scale" --camera "$camera" --vkpose "$vkpose" "${color[@]}" "$@"
