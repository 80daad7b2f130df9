#!/bin/bash
# tools/device_bundle.sh and the bundle's device_check.sh on this machine: the bundle built (fast
# compression), then run in a clean environment (env -i: no variables but PATH and HOME, only the
# bundle's libraries) with --quick on lavapipe: one table with the device, driver, C++ tests
# (none failed), the tuner's state and both frame times; and with no Vulkan driver, exit 1 with
# a message that says so.   usage: device_bundle.sh REPO BUILD
set -eu
repo=$1 build=$2
bundle=$build/device_bundle
home=$(mktemp -d)
trap 'rm -rf "$home"' EXIT
"$repo/tools/device_bundle.sh" "$bundle" --build "$build" --fast
for f in device_check.sh payload.tar.xz unpack/xz MANIFEST.txt; do
  [ -e "$bundle/$f" ] || { echo "FAIL: the bundle has no $f"; exit 1; }
done
if tar -tJf "$bundle/payload.tar.xz" | grep -E 'libvulkan_|_icd\.' ; then
  echo "FAIL: the bundle carries a Vulkan driver"; exit 1
fi

set +e
env -i PATH=/usr/bin:/bin HOME="$home" "$bundle/device_check.sh" --bundle "$bundle" --allow-cpu --quick > "$home/table.txt" 2> "$home/log.txt"
rc=$?
set -e
cat "$home/log.txt" "$home/table.txt"
[ "$rc" = 0 ] || { echo "FAIL: device_check.sh --bundle exited $rc"; exit 1; }
check() { grep -qE "$1" "$home/table.txt" || { echo "FAIL: no table row /$1/"; exit 1; }; }
check '^\| device +\| llvmpipe'
check '^\| driver +\| llvmpipe, Mesa [0-9.]+, (128|256|512)-bit vectors'
check '^\| validation layer +\| /.*/device_check\.[^/]+/bundle/lib/\./libVkLayer_khronos_validation\.so'
check '^\| tests +\| [1-9][0-9]* passed, 0 failed, [0-9]+ skipped of [0-9]+ C\+\+ tests'
check '^\| vkpose tune +\| (ran|not available)'
check '^\| frame time fp32 \(one after another\) +\| [0-9.]+ ms per frame'
check '^\| frame time fp16 \(one after another\) +\| [0-9.]+ ms per frame'

set +e
env -i PATH=/usr/bin:/bin HOME="$home" VK_ICD_FILENAMES=/nonexistent/icd.json "$bundle/device_check.sh" --bundle "$bundle" \
  --allow-cpu --quick > "$home/table.txt" 2> "$home/log.txt"
rc=$?
set -e
cat "$home/log.txt"
[ "$rc" = 1 ] || { echo "FAIL: without a Vulkan driver device_check.sh exited $rc, not 1"; exit 1; }
grep -q "no Vulkan device found" "$home/log.txt" && grep -q "install the GPU's Vulkan driver" "$home/log.txt" ||
  { echo "FAIL: the message does not say that no Vulkan driver is installed"; exit 1; }
echo ok
