#!/bin/bash
# The Debian packages of cmake/packaging.cmake (issue 28).
#   check_packages.sh amd64 BUILD REPO NATIVE_VKPOSE   cpack in the native build; fields, lintian; the
#                                                     package unpacked into a scratch root (dpkg -x)
#                                                     runs vkpose estimate on the example (equal to
#                                                     the build tree's vkpose) and imports the module
#   check_packages.sh arm64 ARM64_DIR REPO            cpack in the cross build (Depends from the
#                                                     sysroot's packages); fields, contents, ELF
#                                                     machine, lintian; its vkpose runs under qemu
set -euo pipefail
arch=$1 build=$2 repo=$3
here=$(cd "$(dirname "$0")" && pwd)
start=$(date +%s)
fail() { echo "FAIL: $*"; exit 1; }
version=$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build/CMakeCache.txt")
rm -rf "$build/packages"
env=()
[ "$arch" = arm64 ] && env=(DPKG_ADMINDIR="$build/dpkg")  # tools/build_arm64.sh made it from the sysroot
(cd "$build" && env "${env[@]}" cpack -G DEB -B "$build/packages" > "$build/cpack.log" 2>&1) ||
  { cat "$build/cpack.log"; fail "cpack"; }
deb=$build/packages/vkpose_${version}_${arch}.deb
[ -f "$deb" ] || { ls "$build/packages"; fail "no $deb"; }
echo "$deb ($(du -h "$deb" | cut -f1)), cpack in $(( $(date +%s) - start )) s"
dpkg-deb -f "$deb" Package Version Architecture Depends Recommends Section
[ "$(dpkg-deb -f "$deb" Architecture)" = "$arch" ] || fail "Architecture is not $arch"
depends=$(dpkg-deb -f "$deb" Depends)
want=(libc6 libstdc++6 libvulkan1 libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406)
[ "$arch" = amd64 ] && want+=(python3 python3-numpy)
for d in "${want[@]}"; do
  echo "$depends" | tr ',' '\n' | grep -q "^ *$d\( \|$\)" || fail "Depends lacks $d"
done
[ "$(dpkg-deb -f "$deb" Recommends)" = mesa-vulkan-drivers ] || fail "Recommends is not mesa-vulkan-drivers"
contents=$(dpkg-deb -c "$deb" | awk '{print $6}')
for f in ./usr/bin/vkpose ./usr/lib/libvkpose.a ./usr/lib/libvkpose_pipeline.a ./usr/lib/libvkpose_models.a ./usr/lib/libvkpose_engine.a ./usr/lib/libvkpose_base.a \
         ./usr/include/vkpose/vkpose.h ./usr/include/vkpose/error.h ./usr/include/vkpose/version.h ./usr/lib/cmake/vkpose/vkposeConfig.cmake \
         ./usr/lib/cmake/vkpose/vkposeTargets.cmake ./usr/share/doc/vkpose/copyright; do
  echo "$contents" | grep -qx "$f" || fail "the package lacks $f"
done
if [ "$arch" = amd64 ]; then
  echo "$contents" | grep -q '^./usr/lib/python3/dist-packages/vkpose\..*\.so$' || fail "no Python module"
fi
# lintian: every tag it prints is either fixed or overridden (cmake/debian/vkpose.lintian-overrides,
# each override explained there); errors and warnings fail.
lintian --tag-display-limit 0 "$deb" > "$build/lintian.txt" 2>&1 || true
cat "$build/lintian.txt"
! grep -qE '^[EW]: ' "$build/lintian.txt" || fail "lintian reports errors or warnings"

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
dpkg -x "$deb" "$root"
machine=$(readelf -h "$root/usr/bin/vkpose" | sed -n 's/^ *Machine: *//p')
echo "usr/bin/vkpose: $machine"
! grep -rl "$build\|$repo" "$root/usr/lib/cmake" || fail "the CMake package names the build machine's paths"
ex=$repo/examples/ape
args=(estimate --model "$ex/model.vkpw" --depth "$ex/depth.png" --camera "$ex/camera.json")
if [ "$arch" = amd64 ]; then
  native=$4
  [ "$machine" = "Advanced Micro Devices X86-64" ] || fail "usr/bin/vkpose is not x86-64"
  # From the scratch root (its binary is static in vkpose's own code; the system provides the rest).
  "$root/usr/bin/vkpose" "${args[@]}" > "$root/packaged.json" || fail "the packaged vkpose failed"
  "$native" "${args[@]}" > "$root/build.json" || fail "the build tree's vkpose failed"
  cmp "$root/build.json" "$root/packaged.json" || fail "the packaged vkpose's poses differ from the build tree's"
  echo "the packaged vkpose's JSON equals the build tree's"
  PYTHONPATH=$root/usr/lib/python3/dist-packages /usr/bin/python3 -c \
    "import vkpose, sys; print('Python module:', vkpose.__file__); assert vkpose.__file__.startswith(sys.argv[1])" "$root" ||
    fail "the packaged Python module does not import"
else
  [ "$machine" = AArch64 ] || fail "usr/bin/vkpose is not AArch64"
  ARM64_DIR=$build
  . "$here/qemu_env.sh"
  arm64 "$root/usr/bin/vkpose" info --model "$repo/tests/data/tiny/model.vkpw" | head -3 ||
    fail "the packaged arm64 vkpose does not run under qemu"
fi
echo "ok ($(( $(date +%s) - start )) s)"
