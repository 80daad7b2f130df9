# Sourced by the arm64 scripts: runs arm64 programs of a cross build under qemu-aarch64-static with
# the arm64 libraries and lavapipe of its sysroot (tools/build_arm64.sh).  Needs ARM64_DIR.
#   arm64 PROGRAM ARGS...   runs build-arm64's PROGRAM under qemu
sysroot=$ARM64_DIR/sysroot
[ -f "$sysroot/.vkpose-sysroot" ] || { echo "no arm64 sysroot in $ARM64_DIR (run tools/build_arm64.sh)" >&2; exit 1; }
qemu=$(command -v qemu-aarch64-static || command -v qemu-aarch64) || { echo "qemu-aarch64-static is not installed" >&2; exit 1; }
lib=$sysroot/usr/lib/aarch64-linux-gnu
# lavapipe's ICD file with its library path inside the sysroot; the older and the newer loader
# variable; the Khronos layer's manifest (it names its library without a path: LD_LIBRARY_PATH).
export VK_ICD_FILENAMES=$ARM64_DIR/icd/lvp_icd.aarch64.json VK_DRIVER_FILES=$ARM64_DIR/icd/lvp_icd.aarch64.json
export VK_LAYER_PATH=$sysroot/usr/share/vulkan/explicit_layer.d
export QEMU_LD_PREFIX=$sysroot
# Its own pipeline cache (the amd64 lavapipe has the same vendor and device id).
export XDG_CACHE_HOME=$ARM64_DIR/cache
arm64_ld_path=$sysroot/lib/aarch64-linux-gnu:$lib:$lib/blas:$lib/lapack
arm64() { LD_LIBRARY_PATH=$arm64_ld_path "$qemu" -L "$sysroot" "$@"; }
