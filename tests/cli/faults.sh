#!/bin/bash
# Driver faults injected on cue ($VKPOSE_INJECT_FAULT, engine/fault_injection.h) through the
# command line: exit code 1 and one line naming the failure; nothing written half (no overlay, no
# results CSV, no partial cache file); the JSON lines of the frames before a failed one complete.
#   usage: faults.sh VKPOSE EXAMPLE_DIR LMO_DATA_DIR CASE
set -u
vkpose=$1 example=$2 lmo=$3 case=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME=$tmp/cache
run=(--model "$example/model.vkpw" --camera "$example/camera.json")
fail() { echo "FAIL: $*"; cat "$tmp/err"; exit 1; }
expect_failure() {  # expect_failure WANT_IN_STDERR (the command ran with stderr in $tmp/err)
  [ "$rc" -eq 1 ] || fail "exit code $rc, expected 1"
  [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "stderr is not one line"
  grep -q -- "$1" "$tmp/err" || fail "stderr does not say '$1'"
  ! ls -a "$tmp/cache/vkpose" 2>/dev/null | grep -q tmp || fail "a partial cache file was left: $(ls "$tmp/cache/vkpose")"
}
case $case in
  lost_device_overlay)
    # The first submission: the estimator's weight upload. No frame, no overlay.
    VKPOSE_INJECT_FAULT=submit:1 "$vkpose" estimate "${run[@]}" --depth "$example/depth.png" --overlay "$tmp/o.png" \
      > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure VK_ERROR_DEVICE_LOST
    [ ! -e "$tmp/o.png" ] && [ ! -s "$tmp/out" ] || fail "something was written" ;;
  timeout_overlay)
    VKPOSE_INJECT_FAULT=wait:1 "$vkpose" estimate "${run[@]}" --depth "$example/depth.png" --overlay "$tmp/o.png" \
      > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure "did not finish within"
    [ ! -e "$tmp/o.png" ] && [ ! -s "$tmp/out" ] || fail "something was written" ;;
  out_of_memory)
    # From the 2nd allocation on, every one fails: no build fits.
    VKPOSE_INJECT_FAULT=alloc:2 "$vkpose" estimate "${run[@]}" --depth "$example/depth.png" > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure VK_ERROR_OUT_OF_DEVICE_MEMORY ;;
  lost_device_stream)
    # Four frames; the device is lost at the 6th submission (the weight upload is the 1st, each
    # frame submits once per window, 4 here): in frame 1. The frames before it each printed one
    # whole JSON line, the error names the failed one.
    # the frames before it each printed one whole JSON line, the error names the failed one.
    mkdir "$tmp/frames"
    for f in a b c d; do cp "$example/depth.png" "$tmp/frames/$f.png"; done
    VKPOSE_INJECT_FAULT=submit:6 "$vkpose" estimate "${run[@]}" --depth "$tmp/frames" > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure VK_ERROR_DEVICE_LOST
    failed=$(grep -o 'frame [0-9]*' "$tmp/err" | head -1 | cut -d' ' -f2)
    [ -n "$failed" ] || fail "the error names no frame"
    [ "$(wc -l < "$tmp/out")" -eq "$failed" ] || fail "$(wc -l < "$tmp/out") JSON lines before frame $failed"
    /usr/bin/python3 -c "import json,sys; [json.loads(l) for l in open(sys.argv[1])]" "$tmp/out" || fail "a JSON line is cut"
    echo "lost at frame $failed, $failed whole JSON lines before it" ;;
  lost_device_eval)
    # vkpose eval writes its results CSV only when every frame ran; the 2nd submission is the
    # first window of its one image.
    bop=$tmp/bop
    mkdir -p "$bop/test/000002/depth"
    cp -r "$lmo/models_eval" "$bop/models_eval"
    cp "$lmo/test/000002/scene_gt.json" "$lmo/test/000002/scene_gt_info.json" "$lmo/test/000002/scene_camera.json" "$bop/test/000002/"
    cp "$example/depth.png" "$bop/test/000002/depth/000003.png"
    echo '[{"im_id": 3, "inst_count": 1, "obj_id": 1, "scene_id": 2}]' > "$bop/test_targets_bop19.json"
    VKPOSE_INJECT_FAULT=submit:2 "$vkpose" eval --model "$example/model.vkpw" --bop "$bop" --out "$tmp/results.csv" \
      > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure VK_ERROR_DEVICE_LOST
    grep -q "000003.png" "$tmp/err" || fail "the error does not name the image"
    [ -z "$(ls "$tmp" | grep results)" ] || fail "a results file was written: $(ls "$tmp")" ;;
  bad_value)
    VKPOSE_INJECT_FAULT=submit "$vkpose" estimate "${run[@]}" --depth "$example/depth.png" > "$tmp/out" 2> "$tmp/err"; rc=$?
    expect_failure "VKPOSE_INJECT_FAULT='submit': expected submit:K, alloc:K or wait:K" ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
echo "ok: $case"
