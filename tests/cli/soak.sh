#!/bin/bash
# The short soak (vkpose bench --soak, src/cli/soak.h): passes when the command exits 0 and printed
# its growth line; the command exits 1 when memory grew beyond the limit after the warm-up or
# threads accumulated.
#   usage: soak.sh VKPOSE EXAMPLE_DIR FRAMES WARMUP MAX_GROWTH_MIB
set -u
vkpose=$1 example=$2 frames=$3 warmup=$4 limit=$5
out=$(mktemp)
trap 'rm -f "$out"' EXIT
"$vkpose" bench --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json" \
  --soak "$frames" --soak-warmup "$warmup" --max-growth-mib "$limit" > "$out" 2>&1
rc=$?
cat "$out"
grep -Eq "growth after frame $warmup: RSS [0-9.]+ MiB, device memory [0-9.]+ MiB, threads [0-9]+$" "$out" ||
  { echo "FAIL: no growth line"; exit 1; }
[ "$rc" -eq 0 ] || { echo "FAIL: exit code $rc"; exit 1; }
