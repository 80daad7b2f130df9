#!/bin/bash
# The LineMod model inside device-memory budgets (VKPOSE_DEVICE_MEMORY_MIB), precision auto: 512 MiB
# runs the whole pipeline in fp32 with Winograd; 330 MiB leaves no room for Winograd's weights, so
# the direct convolutions run and give the same pose; 200 MiB is too small for fp32, so fp16
# storage runs and gives the pose within a millimetre; 100 MiB is refused in one line naming the
# need and the budget, with nothing on stdout.   usage: memory_budget.sh VKPOSE GOLDEN_LM_DIR
set -u
vkpose=$1 golden=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run=(estimate --model "$golden/model.vkpw" --depth "$golden/depth.png" --camera "$golden/camera.json" --timings)
for mib in 512 330 200 100; do
  VKPOSE_DEVICE_MEMORY_MIB=$mib "$vkpose" "${run[@]}" > "$tmp/$mib.json" 2> "$tmp/$mib.err"
  echo $? > "$tmp/$mib.rc"
done
grep -h "device memory" "$tmp/512.err" "$tmp/330.err" "$tmp/200.err"
/usr/bin/python3 - "$tmp" <<'PY'
import json, re, sys
tmp = sys.argv[1]
budgets = (512, 330, 200, 100)
rc = {m: int(open(f"{tmp}/{m}.rc").read()) for m in budgets}
err = {m: open(f"{tmp}/{m}.err").read() for m in budgets}
assert rc[512] == 0 and rc[330] == 0 and rc[200] == 0, (rc, err[512][-2000:], err[330][-2000:], err[200][-2000:])
for m, storage, convs in ((512, "fp32", "Winograd"), (330, "fp32", "direct"), (200, "fp16", "direct")):
    assert f"device memory ({storage} storage)" in err[m] and f"3x3 convolutions {convs}" in err[m], err[m][-1500:]
    assert f"(budget: {m} MiB)" in err[m], err[m][-1500:]
    peak = float(re.search(r"device memory \(\w+ storage\): .* peak ([0-9.]+) MiB", err[m]).group(1))
    assert peak <= m, (m, peak)
a, b, c = (json.load(open(f"{tmp}/{m}.json"))["objects"][0] for m in (512, 330, 200))
assert a["found"] and b["found"] and c["found"], (a, b, c)
def diff(p, q):
    return (max(abs(x - y) for x, y in zip(p["t"], q["t"])),
            max(abs(x - y) for rp, rq in zip(p["R"], q["R"]) for x, y in zip(rp, rq)))
dt, dR = diff(a, b)
assert dt < 1e-4 and dR < 1e-3, (dt, dR, a, b)
dt16, dR16 = diff(a, c)
assert dt16 < 1e-3 and dR16 < 5e-3, (dt16, dR16, a, c)
lines = err[100].strip().splitlines()
assert rc[100] == 1 and len(lines) == 1, (rc[100], err[100])
assert re.search(r"does not fit the device's memory budget in fp16, even without Winograd convolutions: graph "
                 r"'swindepose' needs [0-9.]+ MiB of device memory \(weights [0-9.]+ MiB, activations [0-9.]+ MiB.*the "
                 r"budget of 100\.0 MiB", lines[0]), lines[0]
assert open(f"{tmp}/100.json").read() == "", "stdout written on a refusal"
print(f"memory budgets: ok (512 MiB fp32 Winograd, 330 MiB direct: pose within {dt:.1e} m, {dR:.1e}; 200 MiB fp16: "
      f"within {dt16:.1e} m, {dR16:.1e}; 100 MiB refused)")
PY
