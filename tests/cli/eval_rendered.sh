#!/bin/bash
# vkpose eval on a small BOP-format dataset rendered by tools/render_scene (2 images of the LM-O
# ape at ground-truth poses of LM-O scene 2): it must write a valid BOP'19 CSV, one row per
# found object per image, and print the ADD(S) table.
#   usage: eval_rendered.sh VKPOSE RENDER_SCENE DATA_DIR MODEL
set -eu
vkpose=$1 render=$2 data=$3 model=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bop=$tmp/bop
mkdir -p "$bop/test/000002/depth"
cp -r "$data/lmo/models_eval" "$bop/models_eval"
K=572.4114,573.57043,5.2611,122.04899   # the bundled example's camera: a 160x120 window of LineMod's
poses=("0.87547542,0.47867615,-0.06858282,0.3746311,-0.76110463,-0.52974822,-0.30574968,0.43803819,-0.84552592 161.68945982,-113.74032768,1112.83112737"
       "0.70710678,0.70710678,0,0.5,-0.5,-0.70710678,-0.5,0.5,-0.70710678 124,-103,950")
gt="{" cams="{" targets="[" info="{"
for im in 0 1; do
  set -- ${poses[$im]}
  "$render" --mesh "$data/lmo/models/obj_000001.ply" --obj-id 1 --camera $K --size 160x120 \
            --R "$1" --t "$2" --floor auto --seed $im --out "$tmp/r$im" > /dev/null
  cp "$tmp/r$im/depth.png" "$bop/test/000002/depth/$(printf %06d $im).png"
  sep=$([ $im -eq 0 ] && echo "" || echo ",")
  gt+="$sep\"$im\": $(/usr/bin/python3 -c "import json; print(json.dumps(json.load(open('$tmp/r$im/scene_gt.json'))['0']))")"
  cams+="$sep\"$im\": {\"cam_K\": [572.4114, 0.0, 5.2611, 0.0, 573.57043, 122.04899, 0.0, 0.0, 1.0], \"depth_scale\": 1.0}"
  targets+="$sep{\"im_id\": $im, \"inst_count\": 1, \"obj_id\": 1, \"scene_id\": 2}"
  info+="$sep\"$im\": [{\"visib_fract\": 1.0}]"
done
echo "$gt}" > "$bop/test/000002/scene_gt.json"
echo "$cams}" > "$bop/test/000002/scene_camera.json"
echo "$targets]" > "$bop/test_targets_bop19.json"
echo "$info}" > "$bop/test/000002/scene_gt_info.json"

"$vkpose" eval --model "$model" --bop "$bop" --out "$tmp/results.csv"
head -1 "$tmp/results.csv" | grep -q "^scene_id,im_id,obj_id,score,R,t,time" || { echo "FAIL: CSV header"; exit 1; }
rows=$(($(wc -l < "$tmp/results.csv") - 1))
[ "$rows" -ge 1 ] && [ "$rows" -le 2 ] || { echo "FAIL: $rows result rows for 2 images"; exit 1; }
# The CSV must be readable by the scorer.
"$vkpose" score --bop "$bop" --results "$tmp/results.csv" --errors add,adi > /dev/null
echo "ok: $rows rows"
