#!/bin/bash
# The README's main job on the bundled example: pose JSON on stdout, per-stage timings on
# stderr, and an overlay PNG.   usage: estimate_example.sh VKPOSE EXAMPLE_DIR OUT_DIR
set -eu
vkpose=$1 example=$2 out=$3
rm -f "$out/example_overlay.png"
"$vkpose" estimate --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json" \
  --overlay "$out/example_overlay.png" --timings > "$out/example.json" 2> "$out/example_timings.txt"
cat "$out/example.json" "$out/example_timings.txt"
grep -q '"name": "ape"' "$out/example.json" || { echo "FAIL: no ape in the JSON"; exit 1; }
/usr/bin/python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$out/example.json" || { echo "FAIL: invalid JSON"; exit 1; }
for stage in "image branch" "point branch" "voting" "keypoint fit"; do
  grep -q "$stage" "$out/example_timings.txt" || { echo "FAIL: no '$stage' timing"; exit 1; }
done
[ -s "$out/example_overlay.png" ] || { echo "FAIL: no overlay"; exit 1; }
echo ok
