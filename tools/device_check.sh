#!/bin/bash
# The real-GPU check: builds vkpose, runs the whole test suite on the machine's first non-CPU
# Vulkan device, benchmarks the LineMod golden model there and prints one table (device, driver,
# tests passed/failed, per-stage ms, frames/s).
#
#   tools/device_check.sh [--allow-cpu] [--build DIR] [--frames N] [--no-tests]
#
# --allow-cpu  use the first device even when it is a CPU driver (lavapipe): a dry run that
#              shows the table's format; its numbers are not GPU numbers.
# --no-tests   skip the test suite (the table then says so).
# Needs what tools/setup.sh installs (and the GPU's Vulkan driver). Exits 1 when there is no
# non-CPU Vulkan device (without --allow-cpu) or the build or the benchmark fails, 2 when tests
# failed.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=$repo/build frames=10 allow_cpu=0 run_tests=1
while [ $# -gt 0 ]; do
  case $1 in
    --allow-cpu) allow_cpu=1 ;;
    --build) build=$2; shift ;;
    --frames) frames=$2; shift ;;
    --no-tests) run_tests=0 ;;
    *) echo "device_check.sh: unknown option '$1' (see the header of $0)" >&2; exit 1 ;;
  esac
  shift
done
log=$(mktemp -d /tmp/device_check.XXXXXX)
echo "device_check: logs in $log" >&2

launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if ! { cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" &&
       cmake --build "$build" -j"$(nproc)"; } > "$log/build.txt" 2>&1; then
  tail -20 "$log/build.txt" >&2
  echo "device_check: the build failed ($log/build.txt)" >&2
  exit 1
fi
vkpose=$build/vkpose

# "device N: NAME (TYPE)" lines of `vkpose info --all`; the first whose type is not CPU.
devices=$(VKPOSE_VALIDATION=0 "$vkpose" info --all | grep -E '^device [0-9]+: ' || true)
pick=$(echo "$devices" | grep -v '(CPU)$' | head -1 || true)
if [ -z "$pick" ]; then
  if [ "$allow_cpu" = 1 ]; then
    pick=$(echo "$devices" | head -1)
    echo "device_check: no GPU; --allow-cpu: dry run on '$pick' (not a GPU measurement)" >&2
  else
    echo "device_check: no non-CPU Vulkan device among:" >&2
    echo "${devices:-  (none)}" >&2
    echo "device_check: install the GPU's Vulkan driver, or pass --allow-cpu for a dry run on lavapipe" >&2
    exit 1
  fi
fi
index=$(echo "$pick" | sed -E 's/^device ([0-9]+): .*/\1/')
export VKPOSE_DEVICE=$index
info=$("$vkpose" info)
device=$(echo "$info" | sed -nE 's/^selected device [0-9]+: (.*)$/\1/p')
driver=$(echo "$info" | sed -nE 's/^  Vulkan ([^,]*), driver (.*)$/Vulkan \1, \2/p')

tests="not run (--no-tests)"
status=0
if [ "$run_tests" = 1 ]; then
  set +e
  ctest --test-dir "$build" --output-on-failure > "$log/ctest.txt" 2>&1
  rc=$?
  set -e
  summary=$(grep -E 'tests passed, [0-9]+ tests failed out of' "$log/ctest.txt" | tail -1 || true)
  if [ -n "$summary" ]; then
    total=$(echo "$summary" | sed -E 's/.* out of ([0-9]+).*/\1/')
    failed=$(echo "$summary" | sed -E 's/.* ([0-9]+) tests failed.*/\1/')
    tests="$((total - failed)) passed, $failed failed of $total"
  else
    tests="ctest did not finish (exit $rc, $log/ctest.txt)"
  fi
  [ "$rc" = 0 ] || status=2
fi

# The LineMod golden model (random weights, full 480x640 frame): the golden.lm test makes it.
golden=$build/golden/lm
if [ ! -f "$golden/model.vkpw" ]; then
  /usr/bin/python3 "$repo/weights_converter/verification/make_golden.py" --config lm --seed 7 --out "$golden" > "$log/golden.txt" 2>&1
fi
VKPOSE_VALIDATION=0 "$vkpose" bench --model "$golden/model.vkpw" --depth "$golden/depth.png" \
  --camera "$golden/camera.json" --frames "$frames" > "$log/bench.txt" 2>&1 ||
  { cat "$log/bench.txt" >&2; echo "device_check: vkpose bench failed" >&2; exit 1; }
fps=$(sed -nE 's/.*: ([0-9.]+) frames\/s.*/\1/p' "$log/bench.txt" | head -1)

printf '\n| %-44s | %s |\n| %-44s | %s |\n' "device" "$device" "---" "---"
printf '| %-44s | %s |\n' "driver" "$driver" "tests" "$tests"
sed -n '/^mean per stage:/,/^$/p' "$log/bench.txt" | grep ' ms' |
  sed -E 's/^(.*[^ ]) +([0-9.]+) ms *(.*)$/\1|\2|\3/' | while IFS='|' read -r stage ms where; do
    printf '| %-44s | %s ms |\n' "$stage${where:+ ($where)}" "$ms"
  done
printf '| %-44s | %s |\n' "frames/s (LineMod golden, $frames frames)" "$fps"
exit $status
