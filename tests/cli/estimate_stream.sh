#!/bin/bash
# vkpose estimate on several frames: a directory (sorted) and repeated --depth give one JSON line
# per frame naming its file, each equal to the one-frame run of that file.
#   usage: estimate_stream.sh VKPOSE depth EXAMPLE_DIR   depth model; piped: no progress bar
#          estimate_stream.sh VKPOSE tty EXAMPLE_DIR     on a terminal (script(1)): the progress bar
#          estimate_stream.sh VKPOSE color GOLDEN_DIR    colour model: --color paired with --depth
set -eu
vkpose=$1 mode=$2 dir=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
mkdir "$tmp/frames" "$tmp/colors"
cp "$dir/depth.png" "$tmp/frames/b.png"
# a second frame: the first with its left quarter missing (and its colour image mirrored)
$py -c "import cv2,sys; d=cv2.imread(sys.argv[1],-1); d[:, :d.shape[1]//4]=0; cv2.imwrite(sys.argv[2], d)" "$dir/depth.png" "$tmp/frames/a.png"
if [ "$mode" = color ]; then
  cp "$dir/color.png" "$tmp/colors/b.png"
  $py -c "import cv2,sys; cv2.imwrite(sys.argv[2], cv2.imread(sys.argv[1])[:, ::-1])" "$dir/color.png" "$tmp/colors/a.png"
  color() { echo --color "$tmp/colors/$1.png"; }
else
  color() { :; }
fi
run=(estimate --model "$dir/model.vkpw" --camera "$dir/camera.json")
case $mode in
  depth)
    "$vkpose" "${run[@]}" --depth "$tmp/frames" > "$tmp/dir.jsonl" 2> "$tmp/dir.err"
    [ ! -s "$tmp/dir.err" ] || { cat "$tmp/dir.err"; echo "FAIL: stderr is not a terminal, yet something was written"; exit 1; } ;;
  tty)
    # script(1) gives the command a terminal; its stdout (the JSON) goes to a file, the terminal
    # (stderr) to the typescript.
    script -qefc "'$vkpose' ${run[*]} --depth '$tmp/frames' > '$tmp/dir.jsonl'" "$tmp/typescript" > /dev/null
    grep -q '\[###############...............\] 1/2' "$tmp/typescript" || { cat -v "$tmp/typescript"; echo "FAIL: no 1/2 bar"; exit 1; }
    grep -q '\[##############################\] 2/2' "$tmp/typescript" || { cat -v "$tmp/typescript"; echo "FAIL: no 2/2 bar"; exit 1; }
    echo "progress bar on a terminal: ok" ;;
  color)
    "$vkpose" "${run[@]}" --depth "$tmp/frames" --color "$tmp/colors" > "$tmp/dir.jsonl" ;;
esac
"$vkpose" "${run[@]}" --depth "$tmp/frames/a.png" $(color a) --depth "$tmp/frames/b.png" $(color b) > "$tmp/list.jsonl"
for f in a b; do "$vkpose" "${run[@]}" --depth "$tmp/frames/$f.png" $(color $f) > "$tmp/$f.json"; done
cat "$tmp/dir.jsonl"
$py - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
for name in ("dir", "list"):
    lines = open(f"{tmp}/{name}.jsonl").read().splitlines()
    assert len(lines) == 2, f"{name}: {len(lines)} lines"
    for line, f in zip(lines, "ab"):
        got = json.loads(line)
        want = json.load(open(f"{tmp}/{f}.json"))
        assert got.pop("file") == f"{tmp}/frames/{f}.png", got
        assert got == want, (name, f, got, want)
a, b = (json.load(open(f"{tmp}/{f}.json")) for f in "ab")
assert a != b, "the two frames gave the same poses: the test could not tell them apart"
print("stream: ok")
PY
