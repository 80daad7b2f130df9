#!/bin/bash
# A missing or mismatched colour image, index file or angle image file must give exit code 1 and a one-line
# error naming the problem.   usage: expect_input_error.sh VKPOSE EXAMPLE_DIR RGB_GOLDEN_DIR CASE
# (EXAMPLE_DIR: a model on the normal-angle image; RGB_GOLDEN_DIR: make_golden.py --config tiny_rgb)
set -u
vkpose=$1 example=$2 rgb=$3 case=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
repo=$(cd "$(dirname "$0")/../.." && pwd)
rgb_args=(--model "$rgb/model.vkpw" --depth "$rgb/depth.png" --camera "$rgb/camera.json")
indices() {  # indices PYTHON_STATEMENT: the golden's index tensors, edited, to $tmp/idx.safetensors
  $py -c "import sys; sys.path.insert(0, '$repo'); import numpy as np; from weights_converter import vkpw
T, _ = vkpw.load('$rgb/golden.safetensors')
T = {n: v.astype(np.int32) for n, v in T.items() if '_idx' in n}
$1
vkpw.save('$tmp/idx.safetensors', T)"
}
angles() {  # angles PYTHON_STATEMENT: the golden's pre.nrm_angles, edited, to $tmp/angles.safetensors
  $py -c "import sys; sys.path.insert(0, '$repo'); import numpy as np; from weights_converter import vkpw
T, _ = vkpw.load('$rgb/golden.safetensors')
T = {'pre.nrm_angles': T['pre.nrm_angles']}
$1
vkpw.save('$tmp/angles.safetensors', T)"
}
case $case in
  color_missing) args=(estimate "${rgb_args[@]}"); want="--color" ;;
  color_not_used)
    args=(estimate --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json"
          --color "$rgb/color.png"); want="normal-angle image" ;;
  color_wrong_size)
    $py -c "import numpy as np, cv2; cv2.imwrite('$tmp/small.png', np.zeros((60,80,3),np.uint8))"
    args=(estimate "${rgb_args[@]}" --color "$tmp/small.png"); want="80x60" ;;
  color_not_colour)
    $py -c "import numpy as np, cv2; cv2.imwrite('$tmp/grey.png', np.zeros((120,160),np.uint8))"
    args=(estimate "${rgb_args[@]}" --color "$tmp/grey.png"); want="grey.png" ;;
  indices_missing_tensor)
    indices "del T['pre.cld_interp_idx2']"
    args=(dump "${rgb_args[@]}" --color "$rgb/color.png" --indices "$tmp/idx.safetensors" --out "$tmp/dump.safetensors")
    want="pre.cld_interp_idx2" ;;
  indices_out_of_range)
    indices "T['pre.cld_nei_idx1'][0, 3, 2] = 10**6"
    args=(dump "${rgb_args[@]}" --color "$rgb/color.png" --indices "$tmp/idx.safetensors" --out "$tmp/dump.safetensors")
    want="pre.cld_nei_idx1 holds index 1000000" ;;
  indices_wrong_dtype)
    indices "T['pre.cld_sub_idx0'] = T['pre.cld_sub_idx0'].astype(np.int64)"
    args=(dump "${rgb_args[@]}" --color "$rgb/color.png" --indices "$tmp/idx.safetensors" --out "$tmp/dump.safetensors")
    want="pre.cld_sub_idx0" ;;
  angles_wrong_dtype)
    angles "T['pre.nrm_angles'] = T['pre.nrm_angles'].astype(np.int32)"
    args=(dump "${rgb_args[@]}" --color "$rgb/color.png" --angles "$tmp/angles.safetensors" --out "$tmp/dump.safetensors")
    want="pre.nrm_angles" ;;
  angles_colour_model)  # the colour model's pre.nrm_angles holds its colour image: nothing to replay
    angles ""
    args=(dump "${rgb_args[@]}" --color "$rgb/color.png" --angles "$tmp/angles.safetensors" --out "$tmp/dump.safetensors")
    want="no angle image to replay" ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
out=$("$vkpose" "${args[@]}" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 1 ] || { echo "FAIL: exit code $rc, expected 1"; exit 1; }
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || { echo "FAIL: the error is not one line"; exit 1; }
printf '%s' "$out" | grep -qF -- "$want" || { echo "FAIL: the error does not mention '$want'"; exit 1; }
[ ! -e "$tmp/dump.safetensors" ] || { echo "FAIL: an output was written"; exit 1; }
echo "ok"
