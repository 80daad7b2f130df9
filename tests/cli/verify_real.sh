#!/bin/bash
# verify.py on a real sensor frame with a random official-layout checkpoint: every stage of
# vkpose against the PyTorch reference (the network on the reference's replayed indices).
#   usage: verify_real.sh VKPOSE CONFIG DEPTH_PNG MM_PER_UNIT fx,fy,cx,cy [verify.py options...]
set -eu
vkpose=$1 config=$2 depth=$3 scale=$4 camera=$5
shift 5
repo=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$repo/weights_converter/random_checkpoint.py" --config "$config" --seed 11 -o "$tmp/ckpt.pth.tar" > /dev/null
/usr/bin/python3 "$repo/weights_converter/verify.py" "$tmp/ckpt.pth.tar" --config "$config" --depth "$depth" \
    --depth-scale "$scale" --camera "$camera" --vkpose "$vkpose" "$@"
