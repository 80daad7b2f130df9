#!/bin/bash
# The real-GPU check: runs the test suite on the machine's first non-CPU Vulkan device, `vkpose
# tune` where this vkpose has it, benchmarks a model there in fp32 and fp16 and prints one table
# (device, driver, tests passed/failed, tuning, frame times). Two ways:
#
#   tools/device_check.sh [--build DIR] [--allow-cpu] [--frames N] [--no-tests]
#       from this source tree: builds vkpose (what tools/setup.sh installs is needed), runs the
#       whole CTest suite, benchmarks the LineMod golden model (480x640, random weights).
#   BUNDLE/device_check.sh --bundle BUNDLE [--allow-cpu] [--frames N] [--no-tests] [--quick]
#       on a machine with only a GPU driver (no compiler, no packages, no network): the folder
#       tools/device_bundle.sh made. Runs the C++ suite (vkpose_tests, under the bundled Khronos
#       validation layer; the tests whose data the bundle leaves out are listed in its
#       MANIFEST.txt) and benchmarks the bundled example (examples/ape). Only the bundle's
#       libraries are used (LD_LIBRARY_PATH is set to them); the Vulkan driver is the machine's.
#
# --allow-cpu  use the first device even when it is a CPU driver (lavapipe): a dry run that
#              shows the table's format; its numbers are not GPU numbers.
# --no-tests   skip the tests (the table then says so).
# --quick      (bundle) a few C++ test suites instead of all, a short tune and one benchmark frame.
# Exits 1 when there is no (non-CPU, without --allow-cpu) Vulkan device, or the build or a
# benchmark fails, 2 when tests failed.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$here/../build bundle="" frames=10 allow_cpu=0 run_tests=1 quick=0
while [ $# -gt 0 ]; do
  case $1 in
    --allow-cpu) allow_cpu=1 ;;
    --build) build=$2; shift ;;
    --bundle) bundle=$(cd "$2" && pwd); shift ;;
    --frames) frames=$2; shift ;;
    --no-tests) run_tests=0 ;;
    --quick) quick=1 ;;
    *) echo "device_check.sh: unknown option '$1' (see the header of $0)" >&2; exit 1 ;;
  esac
  shift
done
[ "$quick" = 0 ] || [ -n "$bundle" ] || { echo "device_check.sh: --quick needs --bundle" >&2; exit 1; }
log=$(mktemp -d /tmp/device_check.XXXXXX)
echo "device_check: logs in $log" >&2

if [ -n "$bundle" ]; then
  [ -f "$bundle/payload.tar.xz" ] || { echo "device_check: $bundle is not a bundle of tools/device_bundle.sh" >&2; exit 1; }
  work=$log/bundle
  mkdir -p "$work"
  LD_LIBRARY_PATH=$bundle/unpack "$bundle/unpack/xz" -dc "$bundle/payload.tar.xz" | tar -x -C "$work"
  export LD_LIBRARY_PATH=$work/lib VK_ADD_LAYER_PATH=$work/lib VKPOSE_TEST_DATA_DIR=$work/data
  vkpose=$work/bin/vkpose
  model=$work/examples/ape
  [ "$quick" = 0 ] || frames=1
else
  repo=$(cd "$here/.." && pwd)
  launcher=()
  command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  if ! { cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" &&
         cmake --build "$build" -j"$(nproc)"; } > "$log/build.txt" 2>&1; then
    tail -20 "$log/build.txt" >&2
    echo "device_check: the build failed ($log/build.txt)" >&2
    exit 1
  fi
  vkpose=$build/vkpose
  # The LineMod golden model (random weights, full 480x640 frame): the golden.lm test makes it.
  model=$build/golden/lm
  if [ ! -f "$model/model.vkpw" ]; then
    /usr/bin/python3 "$repo/weights_converter/verification/make_golden.py" --config lm --seed 7 --out "$model" > "$log/golden.txt" 2>&1
  fi
fi

# "device N: NAME (TYPE)" lines of `vkpose info --all`; the first whose type is not CPU.
if ! all=$(VKPOSE_VALIDATION=0 "$vkpose" info --all 2>&1); then
  echo "$all" >&2
  echo "device_check: vkpose found no Vulkan device: install the GPU's Vulkan driver (its ICD manifest in" \
       "/usr/share/vulkan/icd.d or /etc/vulkan/icd.d)" >&2
  exit 1
fi
devices=$(echo "$all" | grep -E '^device [0-9]+: ' || true)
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
export VKPOSE_DEVICE=$(echo "$pick" | sed -E 's/^device ([0-9]+): .*/\1/')
info=$(VKPOSE_VALIDATION=0 "$vkpose" info)
device=$(echo "$info" | sed -nE 's/^selected device [0-9]+: (.*)$/\1/p')
driver=$(echo "$info" | sed -nE 's/^  driver: (.*)$/\1/p')
vulkan=$(echo "$info" | sed -nE 's/^  Vulkan ([^,]*), driver .*$/\1/p')

tests="not run (--no-tests)"
layer="not needed (--no-tests)"
status=0
if [ "$run_tests" = 1 ]; then
  # The Khronos validation layer the tests run under, as the loader found it (the bundle's own).
  layer=$(VK_LOADER_DEBUG=layer VKPOSE_VALIDATION=1 "$vkpose" info 2>&1 |
    sed -nE 's/.*Insert instance layer "VK_LAYER_KHRONOS_validation" \((.*)\)$/\1/p' | head -1)
  layer=${layer:-"not found: the tests cannot run"}
  set +e
  if [ -n "$bundle" ]; then
    skip=$(grep -v '^#' "$work/skipped_tests.txt" | paste -sd: -)
    only='*'
    # --quick: the CPU-side units and, under validation, the GEMM kernels and one golden parity.
    [ "$quick" = 1 ] && only='VectorWidth.*:DriverReport.*:DeviceProfiles.*:VkTest.Profile*:VkTest.Gemm*:Golden/RandlaParity.*'
    "$work/bin/vkpose_tests" --gtest_filter="$only-$skip" > "$log/tests.txt" 2>&1
    rc=$?
    ran=$(sed -nE 's/^\[==========\] ([0-9]+) tests? from .* ran.*/\1/p' "$log/tests.txt" | tail -1)
    passed=$(sed -nE 's/^\[  PASSED  \] ([0-9]+) tests?.*/\1/p' "$log/tests.txt" | tail -1)
    skipped=$(sed -nE 's/^\[  SKIPPED \] ([0-9]+) tests?.*/\1/p' "$log/tests.txt" | tail -1)
    if [ -n "$ran" ]; then
      tests="${passed:-0} passed, $((ran - ${passed:-0} - ${skipped:-0})) failed, ${skipped:-0} skipped of $ran C++ tests ($([ "$quick" = 1 ] && echo "--quick subset; ")the bundle leaves out $(grep -vc '^#' "$work/skipped_tests.txt") data-dependent patterns)"
    else
      tests="vkpose_tests did not finish (exit $rc, $log/tests.txt)"
    fi
  else
    ctest --test-dir "$build" --output-on-failure > "$log/tests.txt" 2>&1
    rc=$?
    summary=$(grep -E 'tests passed, [0-9]+ tests failed out of' "$log/tests.txt" | tail -1 || true)
    if [ -n "$summary" ]; then
      total=$(echo "$summary" | sed -E 's/.* out of ([0-9]+).*/\1/')
      failed=$(echo "$summary" | sed -E 's/.* ([0-9]+) tests failed.*/\1/')
      tests="$((total - failed)) passed, $failed failed of $total (ctest)"
    else
      tests="ctest did not finish (exit $rc, $log/tests.txt)"
    fi
  fi
  set -e
  [ "$rc" = 0 ] || status=2
fi

# The tuner, where this vkpose has one.
if "$vkpose" --help | grep -q '^  tune '; then
  # --quick: two tiles or variants a shape, one timed run each.
  tune_limits=()
  [ "$quick" = 1 ] && tune_limits=(--max-candidates 2 --repetitions 1)
  if VKPOSE_VALIDATION=0 "$vkpose" tune --model "$model/model.vkpw" ${tune_limits[@]+"${tune_limits[@]}"} > "$log/tune.txt" 2>&1; then
    tune="ran ($log/tune.txt)"
  else
    tune="failed ($log/tune.txt)"
    status=2
  fi
else
  tune="not available (this vkpose has no tune command)"
fi

# bench PRECISION: "MS ms per frame (first pose MS ms)", or why not.
bench() {
  local out=$log/bench_$1.txt
  if ! VKPOSE_VALIDATION=0 "$vkpose" bench --model "$model/model.vkpw" --depth "$model/depth.png" \
       --camera "$model/camera.json" --frames "$frames" --precision "$1" > "$out" 2>&1; then
    if grep -q "16-bit storage" "$out"; then echo "not supported by the device"; return; fi
    cat "$out" >&2
    echo "device_check: vkpose bench --precision $1 failed" >&2
    return 1
  fi
  local per_frame first
  per_frame=$(sed -nE 's/.*one frame after another: [0-9.]+ frames\/s \(([0-9.]+) ms per frame.*/\1/p' "$out" | head -1)
  first=$(sed -nE 's/.*first pose ([0-9]+) ms after.*/\1/p' "$out" | head -1)
  echo "$per_frame ms per frame (first pose $first ms after start)"
}
fp32=$(bench fp32) || exit 1
fp16=$(bench fp16) || exit 1

row() { printf '| %-40s | %s |\n' "$1" "$2"; }
echo
row "device" "$device"
row "---" "---"
row "Vulkan" "$vulkan"
row "driver" "$driver"
row "validation layer" "$layer"
row "tests" "$tests"
row "vkpose tune" "$tune"
row "model" "$(basename "$model"), frames per run: $frames"
row "frame time fp32 (one after another)" "$fp32"
row "frame time fp16 (one after another)" "$fp16"
sed -n '/^one more frame, per stage/,/^$/p' "$log/bench_fp32.txt" | grep ' ms' |
  sed -E 's/^ *(.*[^ ]) +([0-9.]+) ms.*$/\1|\2/' | while IFS='|' read -r stage ms; do
    row "fp32 $stage" "$ms ms"
  done
exit $status
