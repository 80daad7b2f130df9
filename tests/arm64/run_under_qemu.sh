#!/bin/bash
# The arm64 cross build (tools/build_arm64.sh) under user-mode qemu with the sysroot's arm64
# lavapipe: one step per call, so that each is its own CTest test (cmake/arm64_tests.cmake).
#   run_under_qemu.sh ARM64_DIR REPO STEP [ARGS]
# Steps:
#   info                      vkpose info finds lavapipe (arm64 llvmpipe), under the validation layer
#   gtest FILTER              vkpose_tests --gtest_filter=FILTER (vk_test.cpp turns the layer on)
#   profile NAME FILTER       the same under VKPOSE_DEVICE_PROFILE=NAME
#   hostile CASE              tests/cli/hostile_input.sh CASE with the arm64 vkpose
#   example NATIVE_VKPOSE DIR the arm64 and the native vkpose estimate on DIR/{model.vkpw,depth.png,
#                             camera.json}: every pose within 1 mm / 0.5 deg (compare_poses.py)
set -u
ARM64_DIR=$1 repo=$2 step=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
. "$here/qemu_env.sh"
start=$(date +%s)
finish() { echo "arm64 $step: exit $1 after $(( $(date +%s) - start )) s under qemu"; exit "$1"; }
case $step in
  info)
    out=$(VKPOSE_VALIDATION=1 arm64 "$ARM64_DIR/vkpose" info 2>&1); rc=$?
    echo "$out"
    [ $rc -eq 0 ] || finish $rc
    echo "$out" | grep -q "selected device .*llvmpipe" || { echo "FAIL: lavapipe not selected"; finish 1; }
    finish 0 ;;
  gtest)
    arm64 "$ARM64_DIR/vkpose_tests" --gtest_filter="$1" --gtest_brief=1
    finish $? ;;
  profile)
    VKPOSE_DEVICE_PROFILE=$1 arm64 "$ARM64_DIR/vkpose_tests" --gtest_filter="$2" --gtest_brief=1
    finish $? ;;
  hostile)
    ARM64_DIR=$ARM64_DIR VKPOSE_VALIDATION=1 bash "$repo/tests/cli/hostile_input.sh" "$here/vkpose_qemu" "$repo" "$1"
    rc=$?
    # hostile_input.sh wants exit code 1 and one line; a crash under qemu (signal) is > 128.
    finish $rc ;;
  example)
    native=$1 dir=$2 tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
    args=(estimate --model "$dir/model.vkpw" --depth "$dir/depth.png" --camera "$dir/camera.json")
    # The native vkpose with the host's Vulkan driver and layer (not qemu_env.sh's arm64 ones).
    env -u VK_ICD_FILENAMES -u VK_DRIVER_FILES -u VK_LAYER_PATH -u XDG_CACHE_HOME VKPOSE_VALIDATION=1 "$native" "${args[@]}" > "$tmp/amd64.json" || { echo "FAIL: native vkpose exit $?"; finish 1; }
    VKPOSE_VALIDATION=1 arm64 "$ARM64_DIR/vkpose" "${args[@]}" > "$tmp/arm64.json" || { echo "FAIL: arm64 vkpose exit $?"; finish 1; }
    echo "--- amd64:"; cat "$tmp/amd64.json"; echo "--- arm64:"; cat "$tmp/arm64.json"
    /usr/bin/python3 "$here/compare_poses.py" "$tmp/amd64.json" "$tmp/arm64.json"
    finish $? ;;
  *) echo "run_under_qemu.sh: unknown step '$step'"; exit 2 ;;
esac
