#!/bin/bash
# Hostile input (issue 15): every case must end in a one-line "vkpose <cmd>: error: ..." naming
# the problem and a non-zero exit (or, for the warning and --help cases, what they promise),
# and must leave its input untouched.   usage: hostile_input.sh VKPOSE REPO CASE
set -u
vkpose=$1 repo=$2 case=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
tiny=$repo/tests/data/tiny model=$repo/tests/data/tiny/model.vkpw depth=$repo/tests/data/tiny/depth.png
camera=$repo/tests/data/tiny/camera.json bop=$repo/tests/data/lmo
patch() { $py "$repo/tests/cli/patch_model.py" "$model" "$tmp/m.vkpw" "$@" || exit 2; }
png() {  # png PATH H W NUMPY_STATEMENT (on d, uint16)
  $py -c "import numpy as np, cv2; d=np.zeros(($2,$3),np.uint16); $4; cv2.imwrite('$1', d)" || exit 2
}
fail() { echo "FAIL: $*"; exit 1; }
# expect_error WANT CMD...: exit code 1, one line on stderr containing "error: ...WANT"; stdout
# goes to $stdout (default a file)
stdout=$tmp/out
expect_error() {
  local want=$1; shift
  timeout 300 "$vkpose" "$@" > "$stdout" 2> "$tmp/err"
  local rc=$?
  cat "$tmp/err"
  [ $rc -eq 1 ] || fail "exit code $rc, expected 1"
  grep -q "error: .*$want" "$tmp/err" || fail "message does not mention '$want'"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "more than one line on stderr"
}
est=(estimate --model "$model" --depth "$depth" --camera "$camera")
case $case in
  # ---- model metadata (one validation at load, the same from every command)
  config_fill_max_depth_nan) patch --edit 'config["fill_max_depth"] = float("nan")'
    expect_error "m.vkpw vkpose.config: 'fill_max_depth' = nan, allowed: a finite number in (0, 100]" info --model "$tmp/m.vkpw" ;;
  config_fill_max_depth_huge) patch --edit 'config["fill_max_depth"] = 1e300'
    expect_error "'fill_max_depth' = 1e+300, allowed" estimate --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" ;;
  config_meanshift_bw_zero) patch --edit 'config["meanshift_bw"] = 0'
    expect_error "'meanshift_bw' = 0, allowed: a finite number in \[0.0001, 1\]" estimate --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" ;;
  config_meanshift_bw_inf) patch --edit 'config["meanshift_bw"] = float("inf")'
    expect_error "'meanshift_bw' = inf" info --model "$tmp/m.vkpw" ;;
  config_meanshift_bw_nan) patch --edit 'config["meanshift_bw"] = float("nan")'
    expect_error "'meanshift_bw' = nan" estimate --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" ;;
  config_depths_huge) patch --edit 'config["depths"] = [100000000, 2, 2, 2]'
    expect_error "'depths\[0\]' = 100000000, allowed: an integer in \[1, 64\]" info --model "$tmp/m.vkpw" ;;
  config_dataset_unknown) patch --edit 'config["dataset"] = "kitti"'
    expect_error "'dataset' = \"kitti\", allowed: \"linemod\" or \"ycb\"" info --model "$tmp/m.vkpw" ;;
  object_keypoint_nan) patch --edit 'objects[0]["keypoints"][3][1] = float("nan")'
    expect_error "vkpose.objects: 'objects\[0\] ('driller').keypoints\[3\]\[1\]' = nan" estimate --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" ;;
  object_diameter_zero) patch --edit 'objects[0]["diameter"] = 0'
    expect_error "'objects\[0\] ('driller').diameter' = 0, allowed: a finite number in (0, 10\]" info --model "$tmp/m.vkpw" ;;
  json_escaped_name) patch --edit 'objects[0]["name"] = "dri\"ll\\er"'
    "$vkpose" estimate --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" > "$tmp/out" || fail "exit code $?"
    $py -c "import json, sys; o = json.load(open(sys.argv[1]))['objects'][0]; assert o['name'] == 'dri\"ll\\\\er', o" "$tmp/out" ||
      fail "the pose JSON is not valid JSON naming the object" ;;
  # ---- the container's own rules and its checksum
  container_misaligned) patch --misalign
    expect_error "m.vkpw: tensor '.*': data offset [0-9]* is not 64-byte aligned" info --model "$tmp/m.vkpw" ;;
  container_missing_key)
    $py - "$model" "$tmp/m.vkpw" <<'PY' || exit 2
import json, struct, sys
buf = open(sys.argv[1], "rb").read()
(hl,) = struct.unpack("<Q", buf[:8])
h = json.loads(buf[8:8 + hl])
del h["kp_ofst_layer.3.conv.bias"]["data_offsets"]
hb = json.dumps(h, separators=(",", ":")).encode()
hb += b" " * ((-(8 + len(hb))) % 64)
open(sys.argv[2], "wb").write(struct.pack("<Q", len(hb)) + hb + buf[8 + hl:])
PY
    expect_error "m.vkpw: tensor 'kp_ofst_layer.3.conv.bias': missing key 'data_offsets'" info --model "$tmp/m.vkpw" ;;
  verify_checksum) patch --checksum
    "$vkpose" info --model "$tmp/m.vkpw" --verify | grep -q "data sha256 [0-9a-f]\{64\} verified" || fail "--verify of an intact file"
    $py -c "import sys; b = bytearray(open(sys.argv[1], 'rb').read()); b[-5] ^= 1; open(sys.argv[1], 'wb').write(b)" "$tmp/m.vkpw"
    "$vkpose" info --model "$tmp/m.vkpw" > /dev/null || fail "a low-bit flip is finite, only --verify can see it"
    expect_error "m.vkpw: data checksum mismatch" info --model "$tmp/m.vkpw" --verify ;;
  verify_no_checksum) expect_error "model.vkpw: no data checksum recorded" info --model "$model" --verify ;;
  # ---- honest exit codes
  stdout_full_info) stdout=/dev/full; expect_error "cannot write the output to stdout (No space left on device)" info --model "$model" ;;
  stdout_closed_score)
    printf 'scene_id,im_id,obj_id,score,R,t,time\n2,3,1,1,1 0 0 0 1 0 0 0 1,0 0 1000,-1\n' > "$tmp/r.csv"
    "$vkpose" score --bop "$bop" --results "$tmp/r.csv" --errors add >&- 2> "$tmp/err"
    rc=$?; cat "$tmp/err"
    [ $rc -eq 1 ] || fail "exit code $rc with stdout closed"
    grep -q "error: cannot write the output to stdout" "$tmp/err" || fail "no message" ;;
  stdout_full_estimate) stdout=/dev/full; expect_error "cannot write the output to stdout" "${est[@]}" ;;
  results_directory) mkdir "$tmp/r.csv"; expect_error "r.csv: results file is a directory, not a regular file" score --bop "$bop" --results "$tmp/r.csv" ;;
  results_dev_zero) expect_error "/dev/zero: results file is a device, not a regular file" score --bop "$bop" --results /dev/zero ;;
  results_empty | results_header_only)
    if [ "$case" = results_empty ]; then : > "$tmp/r.csv"; else echo "scene_id,im_id,obj_id,score,R,t,time" > "$tmp/r.csv"; fi
    "$vkpose" score --bop "$bop" --results "$tmp/r.csv" --errors add > "$tmp/out" 2> "$tmp/err" || fail "exit code $?"
    cat "$tmp/err"
    grep -q "warning: .*r.csv holds no estimates" "$tmp/err" || fail "no warning" ;;
  results_trailing_comma)
    printf 'scene_id,im_id,obj_id,score,R,t,time\n2,3,1,1,1 0 0 0 1 0 0 0 1,0 0 1000,-1,\n' > "$tmp/r.csv"
    expect_error "r.csv:2: a line must have 7 comma-separated fields, this has 8" score --bop "$bop" --results "$tmp/r.csv" ;;
  results_hex)
    printf 'scene_id,im_id,obj_id,score,R,t,time\n2,3,0x1,1,1 0 0 0 1 0 0 0 1,0 0 1000,-1\n' > "$tmp/r.csv"
    expect_error "r.csv:2: obj_id '0x1' is not an integer" score --bop "$bop" --results "$tmp/r.csv" ;;
  overlay_is_input)
    cp "$depth" "$tmp/d.png"; sum=$(sha256sum < "$tmp/d.png")
    expect_error "overlay $tmp/d.png is the --depth input; refusing to overwrite it" estimate --model "$model" --depth "$tmp/d.png" --camera "$camera" --overlay "$tmp/d.png"
    [ "$(sha256sum < "$tmp/d.png")" = "$sum" ] || fail "the input was changed" ;;
  dump_out_is_model)
    cp "$model" "$tmp/m.vkpw"
    expect_error "out $tmp/m.vkpw is the --model input" dump --model "$tmp/m.vkpw" --depth "$depth" --camera "$camera" --out "$tmp/m.vkpw" ;;
  model_fifo) mkfifo "$tmp/m.vkpw"; expect_error "m.vkpw: weights/tensor file is a FIFO, not a regular file" info --model "$tmp/m.vkpw" ;;
  depth_fifo) mkfifo "$tmp/d.png"; expect_error "d.png: depth image is a FIFO" "${est[@]/$depth/$tmp/d.png}" ;;
  camera_directory) mkdir "$tmp/cam.json"; expect_error "cam.json: JSON file is a directory" "${est[@]/$camera/$tmp/cam.json}" ;;
  # ---- input edge cases
  depth_50_pixels) png "$tmp/d.png" 120 160 "d.flat[::300] = 800; d.flat[50*300:] = 0"
    expect_error "only 50 valid depth pixels in (0, 3 m\]" "${est[@]/$depth/$tmp/d.png}" ;;
  depth_399_pixels) png "$tmp/d.png" 120 160 "d.flat[:399] = 800"
    expect_error "only 399 valid depth pixels in (0, 3 m\] (399 non-zero at 1 mm per unit); the model needs at least 400" "${est[@]/$depth/$tmp/d.png}" ;;
  depth_65m) png "$tmp/d.png" 120 160 "d[:] = 65000"
    expect_error "has no valid depth pixels in (0, 3 m\] (19200 non-zero" "${est[@]/$depth/$tmp/d.png}" ;;
  depth_tiff) $py -c "import numpy as np, cv2; cv2.imwrite('$tmp/d.tiff', np.full((120,160),800,np.uint16))" || exit 2
    expect_error "d.tiff: depth image is not a PNG file" "${est[@]/$depth/$tmp/d.tiff}" ;;
  depth_dicom) cp "$repo/tests/fuzz/regressions/depth_png/dicom_decoder_assert" "$tmp/d.png"  # aborted in OpenCV's DICOM reader
    expect_error "d.png: depth image is not a PNG file" "${est[@]/$depth/$tmp/d.png}" ;;
  depth_wrong_size) png "$tmp/d.png" 30 40 "d[:] = 800"  # other sizes are mapped (any camera) up to a 2x upscale
    small=("${est[@]/$depth/$tmp/d.png}")  # and a camera that does not state a size
    expect_error "the depth image is 40x30, the model takes 160x120: covering it needs an upscale by 4, at most 2 is allowed" "${small[@]/$camera/572,573,20,15}" ;;
  camera_fx_huge) expect_error "camera focal length fx = 1e+300, allowed: \[1, 100000\] pixels" "${est[@]/$camera/1e300,573,80,60}" ;;
  camera_name_too_long) long=$(printf 'x%.0s' $(seq 5000))
    expect_error "camera 'x*': neither a file nor 'fx,fy,cx,cy'" "${est[@]/$camera/$long}" ;;
  camera_hex) expect_error "bad number '0x10'" "${est[@]/$camera/0x10,573,80,60}" ;;
  camera_trailing_comma) expect_error "trailing comma" "${est[@]/$camera/572,573,80,60,}" ;;
  camera_json_hex) echo '{"fx": 0x10, "fy": 573, "cx": 80, "cy": 60}' > "$tmp/cam.json"
    expect_error "cam.json: malformed JSON at byte 8" "${est[@]/$camera/$tmp/cam.json}" ;;
  depth_scale_trailing) expect_error "option --depth-scale expects a finite decimal number, got '1,'" "${est[@]}" --depth-scale 1, ;;
  seed_negative) expect_error "option --seed expects an integer in \[0, 4294967295\], got '-1'" "${est[@]}" --seed -1 ;;
  seed_2_32) expect_error "got '4294967296'" "${est[@]}" --seed 4294967296 ;;
  seed_fraction) expect_error "got '0.5'" "${est[@]}" --seed 0.5 ;;
  repeated_option) expect_error "option --camera is given twice" "${est[@]}" --camera "$camera" ;;  # --depth repeats: a stream
  repeated_option_score) expect_error "option --results is given twice" score --bop "$bop" --results a.csv --results b.csv ;;
  help)
    for c in estimate eval score bench dump info tune; do
      out=$("$vkpose" $c --help) || fail "$c --help: exit code $?"
      echo "$out" | head -1 | grep -q "^usage: vkpose $c " || fail "$c --help does not print its usage"
    done ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
echo ok
