#!/bin/bash
# `vkpose tune` on the bundled example (two candidates a shape, one timed run each: seconds), then
# what the tuning file does to bench and estimate: bench says it was used (and counts the shapes
# whose choice it changes), estimate gives the
# pose it gives without it (1 mm, 0.5 degrees, as the device profiles), and a stale or corrupt
# file means the rules and exactly one warning line, never a failure.
#   usage: tune.sh VKPOSE EXAMPLE_DIR
set -eu
vkpose=$1 example=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
model=(--model "$example/model.vkpw")
frame=(--depth "$example/depth.png" --camera "$example/camera.json")

"$vkpose" tune "${model[@]}" --tuning "$tmp/tuning.json" --max-candidates 2 --repetitions 1 > "$tmp/tune.txt" 2> "$tmp/tune.err"
cat "$tmp/tune.txt"
grep -Eq '^shape +default +best +default +best +speed-up' "$tmp/tune.txt" || { echo "FAIL: no table header"; exit 1; }
grep -Eq '^gemm [0-9]+x[0-9]+x[0-9]+.* TM[0-9]+ .*x$' "$tmp/tune.txt" || { echo "FAIL: no GEMM row"; exit 1; }
grep -Eq '^attention .*x$' "$tmp/tune.txt" || { echo "FAIL: no attention row"; exit 1; }
grep -Eq '^conv3x3 .*(winograd|direct) .*x$' "$tmp/tune.txt" || { echo "FAIL: no Winograd-or-direct row"; exit 1; }
grep -Eq '^total: [0-9]+ shapes' "$tmp/tune.txt" || { echo "FAIL: no total"; exit 1; }
grep -q 'candidates timed' "$tmp/tune.err" || { echo "FAIL: no progress on stderr"; cat "$tmp/tune.err"; exit 1; }
/usr/bin/python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$tmp/tuning.json" || { echo "FAIL: invalid tuning file"; exit 1; }
ls "$tmp" | grep -q '\.tmp' && { echo "FAIL: a temporary file was left"; exit 1; }

"$vkpose" bench "${model[@]}" "${frame[@]}" --frames 1 --tuning "$tmp/tuning.json" > "$tmp/bench.txt"
line=$(grep '^  tuning: ' "$tmp/bench.txt") || { echo "FAIL: bench does not say whether a tuning was used"; exit 1; }
echo "$line"
[[ $line =~ tuning:\ $tmp/tuning.json,\ ([0-9]+)\ of\ ([0-9]+)\ shapes ]] || { echo "FAIL: the tuning was not used"; exit 1; }
tuned=${BASH_REMATCH[1]} shapes=${BASH_REMATCH[2]}
# The file holds exactly the table's shapes whose best is not the rules' choice; the network's
# shapes among them are the ones bench counts (the table also has the direct convolutions' GEMMs).
changed=$(/usr/bin/python3 - "$tmp/tune.txt" "$tmp/tuning.json" <<'PY'
import json, sys
rows = [l for l in open(sys.argv[1]) if l.startswith(("gemm ", "attention ", "conv3x3 "))]
changed = sum(l[45:73].strip() != l[74:102].strip() for l in rows)
(d,) = json.load(open(sys.argv[2]))["devices"]
stored = len(d["gemm"]) + len(d["attention"]) + len(d["conv3x3"])
if stored != changed:
    sys.exit("FAIL: the file holds %d choices, the table changes %d shapes" % (stored, changed))
print(changed)
PY
) || { echo "$changed"; exit 1; }
[ "$tuned" -le "$changed" ] && [ "$tuned" -le "$shapes" ] ||
  { echo "FAIL: the tuning covers $tuned of $shapes shapes, $changed changed"; exit 1; }
"$vkpose" bench "${model[@]}" "${frame[@]}" --frames 1 --no-tuning | grep -q '^  tuning: none (rules)$' ||
  { echo "FAIL: bench --no-tuning does not say 'none (rules)'"; exit 1; }

"$vkpose" estimate "${model[@]}" "${frame[@]}" --no-tuning > "$tmp/rules.json"
"$vkpose" estimate "${model[@]}" "${frame[@]}" --tuning "$tmp/tuning.json" > "$tmp/tuned.json"
/usr/bin/python3 - "$tmp/rules.json" "$tmp/tuned.json" <<'PY'
import json, sys
import numpy as np
a, b = (json.load(open(p))["objects"] for p in sys.argv[1:3])
assert len(a) == len(b), "different object lists"
for x, y in zip(a, b):
    if x["found"] != y["found"]:
        sys.exit("FAIL: %s found %s with the rules, %s tuned" % (x["name"], x["found"], y["found"]))
    if not x["found"]:
        continue
    dt = np.linalg.norm(np.array(x["t"]) - np.array(y["t"]))
    dr = np.array(x["R"]).T @ np.array(y["R"])
    angle = np.degrees(np.arccos(np.clip((np.trace(dr) - 1) / 2, -1, 1)))
    print("%s tuned: t differs by %.4f mm, R by %.4f degrees" % (x["name"], dt * 1000, angle))
    if dt > 0.001 or angle > 0.5:
        sys.exit("FAIL: the tuning changes the pose beyond 1 mm / 0.5 degrees")
PY

# A file of another build (stale) and a broken one (corrupt): the rules' pose, one warning line.
sed 's/"shaders": "[0-9a-f]*"/"shaders": "0000000000000000"/' "$tmp/tuning.json" > "$tmp/stale.json"
head -c 100 "$tmp/tuning.json" > "$tmp/corrupt.json"
for kind in stale corrupt; do
  "$vkpose" estimate "${model[@]}" "${frame[@]}" --tuning "$tmp/$kind.json" > "$tmp/$kind.out" 2> "$tmp/$kind.err" ||
    { echo "FAIL: a $kind tuning file fails the run"; cat "$tmp/$kind.err"; exit 1; }
  cat "$tmp/$kind.err"
  [ "$(grep -c 'warning' "$tmp/$kind.err")" = 1 ] && grep -q "warning: .*using the kernel rules" "$tmp/$kind.err" ||
    { echo "FAIL: a $kind tuning file gives not exactly one warning line"; exit 1; }
  cmp -s "$tmp/$kind.out" "$tmp/rules.json" || { echo "FAIL: a $kind tuning file does not give the rules' pose"; exit 1; }
done
echo ok
