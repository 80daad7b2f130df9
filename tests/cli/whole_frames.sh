#!/bin/bash
# The bundled model on whole 640x480 frames it has never seen (synth.py's test stream, seed 3,
# chosen before the first run): proposals, network, refinement and verification must place the
# ape within ADD(S) 0.1 d in at least 5 of 6 frames, and find nothing in 2 frames of the same
# generator without the ape.   usage: whole_frames.sh VKPOSE REPO
set -eu
vkpose=$1 repo=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$repo/weights_converter/training/make_testset.py" --object ape --frame 640x480 --frames 6 --negatives 2 \
  --stream test --seed 3 --out "$tmp/frames"
"$vkpose" eval --model "$repo/examples/ape/model.vkpw" --bop "$tmp/frames" --negatives negatives.json \
  --out "$tmp/results.csv" | tee "$tmp/eval.txt"
/usr/bin/python3 - "$tmp/eval.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
verified = re.search(r"^verified\s+([\d.]+)", text, re.M)
fp = re.search(r"^false positives: (\d+) of (\d+)", text, re.M)
if not verified or not fp:
    sys.exit("FAIL: no 'verified' row or false-positive line in the eval output")
within = round(float(verified.group(1)) * 6 / 100)
print("within 0.1 d: %d of 6 (at least 5); false positives: %s of %s (none allowed)" % (within, fp.group(1), fp.group(2)))
if within < 5 or int(fp.group(1)) != 0:
    sys.exit("FAIL")
PY
echo ok
