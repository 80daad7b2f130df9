#!/bin/bash
# The LineMod model inside device-memory budgets (VKPOSE_DEVICE_MEMORY_MIB): 512 MiB runs the
# whole pipeline with Winograd; 330 MiB leaves no room for Winograd's weights, so the direct
# convolutions run and give the same pose; 200 MiB is refused in one line naming the need and the
# budget, with nothing on stdout.   usage: memory_budget.sh VKPOSE GOLDEN_LM_DIR
set -u
vkpose=$1 golden=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run=(estimate --model "$golden/model.vkpw" --depth "$golden/depth.png" --camera "$golden/camera.json" --timings)
for mib in 512 330 200; do
  VKPOSE_DEVICE_MEMORY_MIB=$mib "$vkpose" "${run[@]}" > "$tmp/$mib.json" 2> "$tmp/$mib.err"
  echo $? > "$tmp/$mib.rc"
done
grep -h "device memory" "$tmp/512.err" "$tmp/330.err"
/usr/bin/python3 - "$tmp" <<'PY'
import json, re, sys
tmp = sys.argv[1]
rc = {m: int(open(f"{tmp}/{m}.rc").read()) for m in (512, 330, 200)}
err = {m: open(f"{tmp}/{m}.err").read() for m in (512, 330, 200)}
assert rc[512] == 0 and rc[330] == 0, (rc, err[512][-2000:], err[330][-2000:])
assert "3x3 convolutions Winograd" in err[512] and "(budget: 512 MiB)" in err[512], err[512][-1500:]
assert "3x3 convolutions direct" in err[330] and "(budget: 330 MiB)" in err[330], err[330][-1500:]
for m in (512, 330):
    peak = float(re.search(r"device memory: .* peak ([0-9.]+) MiB", err[m]).group(1))
    assert peak <= m, (m, peak)
a, b = (json.load(open(f"{tmp}/{m}.json"))["objects"][0] for m in (512, 330))
assert a["found"] and b["found"], (a, b)
dt = max(abs(x - y) for x, y in zip(a["t"], b["t"]))
dR = max(abs(x - y) for ra, rb in zip(a["R"], b["R"]) for x, y in zip(ra, rb))
assert dt < 1e-4 and dR < 1e-3, (dt, dR, a, b)
lines = err[200].strip().splitlines()
assert rc[200] == 1 and len(lines) == 1, (rc[200], err[200])
assert re.search(r"does not fit the device's memory budget, even without Winograd convolutions: graph 'swindepose' "
                 r"needs [0-9.]+ MiB of device memory \(weights [0-9.]+ MiB, activations [0-9.]+ MiB.*the budget of "
                 r"200\.0 MiB", lines[0]), lines[0]
assert open(f"{tmp}/200.json").read() == "", "stdout written on a refusal"
print(f"memory budgets: ok (512 MiB Winograd, 330 MiB direct: pose within {dt:.1e} m, {dR:.1e}; 200 MiB refused)")
PY
