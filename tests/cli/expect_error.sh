#!/bin/bash
# A bad input must give exit code 1, a one-line "vkpose <cmd>: error: ..." naming the problem,
# and write nothing.   usage: expect_error.sh VKPOSE EXAMPLE_DIR CASE
set -u
vkpose=$1 example=$2 case=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
model=$example/model.vkpw depth=$example/depth.png camera=$example/camera.json
hw=$($py -c "import json; c=json.load(open('$camera')); print('%d,%d' % (c['height'], c['width']))")
write_png() {  # write_png PATH VALUE_EXPRESSION (numpy, uint16, the example's size)
  $py -c "import numpy as np, cv2; d=np.zeros(($hw),np.uint16); $2; cv2.imwrite('$1', d)"
}
case $case in
  missing_depth) args=(estimate --model "$model" --depth "$tmp/nope.png" --camera "$camera"); want="nope.png" ;;
  missing_model) args=(estimate --model "$tmp/nope.vkpw" --depth "$depth" --camera "$camera"); want="nope.vkpw" ;;
  eight_bit_png)
    $py -c "import numpy as np, cv2; cv2.imwrite('$tmp/grey.png', np.full(($hw),9,np.uint8))"
    args=(estimate --model "$model" --depth "$tmp/grey.png" --camera "$camera"); want="16-bit" ;;
  colour_png)
    $py -c "import numpy as np, cv2; cv2.imwrite('$tmp/rgb.png', np.zeros(($hw,3),np.uint8))"
    args=(estimate --model "$model" --depth "$tmp/rgb.png" --camera "$camera"); want="channels" ;;
  malformed_camera)
    echo '{"fx": 572.4, "fy": ' > "$tmp/cam.json"
    args=(estimate --model "$model" --depth "$depth" --camera "$tmp/cam.json"); want="cam.json" ;;
  camera_size_mismatch)
    echo '{"fx": 572.4, "fy": 573.6, "cx": 160, "cy": 120, "width": 321, "height": 241}' > "$tmp/cam.json"
    args=(estimate --model "$model" --depth "$depth" --camera "$tmp/cam.json"); want="321x241" ;;
  all_zero_depth)
    write_png "$tmp/zero.png" "pass"
    args=(estimate --model "$model" --depth "$tmp/zero.png" --camera "$camera"); want="no valid depth" ;;
  bad_camera_values)
    args=(estimate --model "$model" --depth "$depth" --camera "0,573,325,242"); want="focal" ;;
  unknown_option) args=(estimate --model "$model" --depth "$depth" --camera "$camera" --frobnicate 1); want="frobnicate" ;;
  truncated_model)
    head -c 5000 "$model" > "$tmp/cut.vkpw"
    args=(estimate --model "$tmp/cut.vkpw" --depth "$depth" --camera "$camera"); want="cut.vkpw" ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
out=$("$vkpose" "${args[@]}" --overlay "$tmp/overlay.png" 2>&1)
rc=$?
echo "$out"
[ $rc -eq 1 ] || { echo "FAIL: exit code $rc, expected 1"; exit 1; }
echo "$out" | grep -q "error: .*$want" || { echo "FAIL: message does not mention '$want'"; exit 1; }
[ "$(echo "$out" | wc -l)" -eq 1 ] || { echo "FAIL: more than one line of output"; exit 1; }
[ ! -e "$tmp/overlay.png" ] || { echo "FAIL: an overlay was written"; exit 1; }
echo "ok"
