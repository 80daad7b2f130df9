#!/bin/bash
# The lavapipe vector width vkpose chooses and reports (engine/vector_width.h): 512 bits set by
# vkpose where the CPU and OS support AVX-512 (this checks /proc/cpuinfo's flags, which Linux
# shows only for the state it saves), Mesa's default elsewhere, the user's LP_NATIVE_VECTOR_WIDTH
# always.   usage: vector_width.sh VKPOSE   (VKPOSE_DEVICE selects lavapipe)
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
  expect "AVX-512 host, no user value" 'llvmpipe, Mesa [0-9]+\.[0-9]+\.[0-9]+, 512-bit vectors \(LP_NATIVE_VECTOR_WIDTH=512 set by vkpose \(AVX-512 host\)\)$'
else
  expect "host without AVX-512, no user value" "llvmpipe, Mesa [0-9]+\.[0-9]+\.[0-9]+, (128|256)-bit vectors \(Mesa's default\)$"
fi
out=$(LP_NATIVE_VECTOR_WIDTH=256 "$vkpose" info)
expect "user value 256" 'llvmpipe, Mesa [0-9.]+, 256-bit vectors \(LP_NATIVE_VECTOR_WIDTH=256 from the environment\)$'
out=$(LP_NATIVE_VECTOR_WIDTH=512 "$vkpose" info)
expect "user value 512" 'llvmpipe, Mesa [0-9.]+, 512-bit vectors \(LP_NATIVE_VECTOR_WIDTH=512 from the environment\)$'
echo ok
