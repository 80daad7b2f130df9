#!/bin/bash
# The lavapipe vector width vkpose chooses and reports (engine/vector_width.h): 512 bits set by
# vkpose where the CPU and OS support AVX-512 (this checks /proc/cpuinfo's flags, which Linux
# shows only for the state it saves), Mesa's default elsewhere, the user's LP_NATIVE_VECTOR_WIDTH
# always, and Mesa's shader cache folder per width.
#   usage: vector_width.sh VKPOSE   (VKPOSE_DEVICE selects lavapipe)
set -eu
vkpose=$1
expect() {  # expect WHAT REGEX: `vkpose info`'s driver line must match REGEX
  local line
  line=$(echo "$out" | grep '^  driver: ' || true)
  echo "$1: $line"
  echo "$line" | grep -qE "$2" || { echo "FAIL: $1: expected /$2/"; exit 1; }
}
flags=$(grep -m1 '^flags' /proc/cpuinfo)
avx512=1
for f in avx512f avx512dq avx512bw avx512vl; do [[ " $flags " == *" $f "* ]] || avx512=0; done
out=$(env -u LP_NATIVE_VECTOR_WIDTH "$vkpose" info)
if [ "$avx512" = 1 ]; then
  expect "AVX-512 host, no user value" 'llvmpipe, Mesa [0-9]+\.[0-9]+\.[0-9]+[^,]*, 512-bit vectors \(LP_NATIVE_VECTOR_WIDTH=512 set by vkpose \(AVX-512 host\)\)$'
else
  expect "host without AVX-512, no user value" "llvmpipe, Mesa [0-9]+\.[0-9]+\.[0-9]+[^,]*, (128|256)-bit vectors \(Mesa's default\)$"
fi
out=$(LP_NATIVE_VECTOR_WIDTH=256 "$vkpose" info)
expect "user value 256" 'llvmpipe, Mesa [0-9.]+[^,]*, 256-bit vectors \(LP_NATIVE_VECTOR_WIDTH=256 from the environment\)$'
out=$(LP_NATIVE_VECTOR_WIDTH=512 "$vkpose" info)
expect "user value 512" 'llvmpipe, Mesa [0-9.]+[^,]*, 512-bit vectors \(LP_NATIVE_VECTOR_WIDTH=512 from the environment\)$'
# Mesa's shader cache: a folder per width (llvmpipe's keys leave the width out), inside the
# user's MESA_SHADER_CACHE_DIR when one is set; Mesa fills it.
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
for width in 256 512; do
  out=$(env -u MESA_SHADER_CACHE_DIR XDG_CACHE_HOME="$cache" LP_NATIVE_VECTOR_WIDTH=$width "$vkpose" info)
  line=$(echo "$out" | grep '^  Mesa shader cache: ' || true)
  echo "width $width: $line"
  [ "$line" = "  Mesa shader cache: $cache/vkpose/mesa-lavapipe-$width-bits (per vector width, set by vkpose)" ] ||
    { echo "FAIL: width $width: expected $cache/vkpose/mesa-lavapipe-$width-bits"; exit 1; }
  [ -n "$(ls -A "$cache/vkpose/mesa-lavapipe-$width-bits" 2>/dev/null)" ] ||
    { echo "FAIL: Mesa left $cache/vkpose/mesa-lavapipe-$width-bits empty"; exit 1; }
done
out=$(MESA_SHADER_CACHE_DIR="$cache/mine" LP_NATIVE_VECTOR_WIDTH=256 "$vkpose" info)
echo "$out" | grep -qxF "  Mesa shader cache: $cache/mine/vkpose-lavapipe-256-bits (per vector width, set by vkpose)" ||
  { echo "FAIL: the user's MESA_SHADER_CACHE_DIR does not hold the folder"; echo "$out"; exit 1; }
echo ok
