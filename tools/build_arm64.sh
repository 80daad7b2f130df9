#!/usr/bin/env bash
# Cross-builds vkpose for arm64 (aarch64-linux-gnu) into build-arm64/ (idempotent; CI runs it).
#   1. installs crossbuild-essential-arm64, qemu-user-static (and lintian, for the package checks) if missing;
#   2. prepares an arm64 sysroot, build-arm64/sysroot, from Debian's arm64 packages: a private apt
#      configuration (build-arm64/apt: arch arm64, empty dpkg status) resolves the dependency
#      closure of the -dev packages below, the .deb files are cached in build-arm64/debs (a rerun
#      downloads nothing) and unpacked with dpkg -x; absolute symlinks are made relative and the
#      alternatives that maintainer scripts would have set (libblas.so.3, liblapack.so.3) are made;
#   3. cross-compiles the library, the CLI (vkpose), vkpose_tests and the tools with
#      cmake/toolchains/aarch64-linux-gnu.cmake (shaders compiled once, by the host's glslang).
# The system's apt state and its amd64 packages are left alone (multiarch -dev packages of OpenCV
# would remove python3-torch and the amd64 OpenCV -dev packages). Usage:
#   tools/build_arm64.sh [extra cmake args]     environment: JOBS (default 2), VKPOSE_ARM64_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
src=$PWD
out=${VKPOSE_ARM64_DIR:-$src/build-arm64}
jobs=${JOBS:-2}
sysroot=$out/sysroot
mkdir -p "$out"
t0=$(date +%s)

# ---- 1. host tools ---------------------------------------------------------------------------
tools/install_packages.sh crossbuild-essential-arm64 qemu-user-static lintian  # lintian: tests/arm64/check_packages.sh

# ---- 2. the arm64 sysroot ----------------------------------------------------------------------
# What is linked against or run under qemu: its whole dependency closure.
closure=(
  libc6-dev libstdc++-12-dev libgcc-12-dev linux-libc-dev  # the C/C++ runtime the cross gcc links
  libvulkan-dev libeigen3-dev libgtest-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  mesa-vulkan-drivers vulkan-validationlayers  # lavapipe and the Khronos layer, to run under qemu
)
# Only unpacked, without their dependencies: libopencv-dev holds OpenCV's CMake package, whose
# OpenCVModules-release.cmake checks that every module's library exists; the modules vkpose does not
# link (their own dependencies include Qt, VTK, GDAL's, ...) are there for that check only.
no_deps=(
  libopencv-dev libopencv-calib3d406 libopencv-contrib406 libopencv-dnn406 libopencv-features2d406
  libopencv-flann406 libopencv-highgui406 libopencv-ml406 libopencv-objdetect406 libopencv-photo406
  libopencv-shape406 libopencv-stitching406 libopencv-superres406 libopencv-video406 libopencv-videoio406
  libopencv-videostab406 libopencv-viz406
)
stamp_text="$(printf '%s\n' "${closure[@]}" -- "${no_deps[@]}")"
if [ ! -f "$sysroot/.vkpose-sysroot" ] || [ "$(cat "$sysroot/.vkpose-sysroot")" != "$stamp_text" ]; then
  ts=$(date +%s)
  apt_dir=$out/apt
  debs=$out/debs
  mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache" "$apt_dir/state" "$apt_dir/sources.list.d" "$debs/partial"
  : > "$apt_dir/state/status"
  keyring=/usr/share/keyrings/debian-archive-keyring.gpg
  cat > "$apt_dir/sources.list" <<EOF
deb [arch=arm64 signed-by=$keyring] http://deb.debian.org/debian bookworm main
deb [arch=arm64 signed-by=$keyring] http://deb.debian.org/debian bookworm-updates main
deb [arch=arm64 signed-by=$keyring] http://deb.debian.org/debian-security bookworm-security main
EOF
  apt_opts=(
    -o APT::Architecture=arm64 -o APT::Architectures::=arm64
    -o Dir::Etc::SourceList="$apt_dir/sources.list" -o Dir::Etc::SourceParts="$apt_dir/sources.list.d"
    -o Dir::State="$apt_dir/state" -o Dir::State::Status="$apt_dir/state/status"
    -o Dir::State::Lists="$apt_dir/lists" -o Dir::Cache="$apt_dir/cache" -o Dir::Cache::Archives="$debs"
    -o Debug::NoLocking=1 -o APT::Sandbox::User=root -o Acquire::Languages=none
    -o APT::Install-Recommends=0 -o APT::Get::Download-Only=1
  )
  # The index is fetched once; delete build-arm64/apt/lists to refresh it.
  if ! ls "$apt_dir"/lists/*_Packages* > /dev/null 2>&1; then
    apt-get "${apt_opts[@]}" update -qq
  fi
  # Resolve and download the closure (files already in $debs are not downloaded again).
  apt-get "${apt_opts[@]}" install -y -qq "${closure[@]}" > "$out/apt-closure.log"
  (cd "$debs" && for p in "${no_deps[@]}"; do
     ls "${p}"_*_arm64.deb > /dev/null 2>&1 || apt-get "${apt_opts[@]}" download -qq "$p:arm64"
   done)
  # The closure as apt resolved it (simulated against the empty status), to unpack exactly these
  # files and not stale versions left in the cache: "Inst NAME (VERSION SUITE [ARCH]) [...]".
  mapfile -t want < <(apt-get "${apt_opts[@]}" install -y -s -qq "${closure[@]}" |
                      sed -n 's/^Inst \([^ ]*\) (\([^ ]*\) .*\[\([a-z0-9]*\)\]).*/\1_\2_\3.deb/p' | sed 's/:/%3a/')
  [ ${#want[@]} -gt 0 ] || { echo "build_arm64.sh: apt resolved no packages (see $out/apt-closure.log)" >&2; exit 1; }
  rm -rf "$sysroot"
  mkdir -p "$sysroot"
  n=0
  for f in "${want[@]}"; do
    [ -f "$debs/$f" ] || { echo "build_arm64.sh: $f is not in $debs" >&2; exit 1; }
    dpkg -x "$debs/$f" "$sysroot"
    n=$((n + 1))
  done
  for p in "${no_deps[@]}"; do dpkg -x "$(ls "$debs/${p}"_*_arm64.deb | tail -1)" "$sysroot"; n=$((n + 1)); done
  # Absolute symlinks point into the host's /: make them relative, inside the sysroot.
  while IFS= read -r -d '' link; do
    target=$(readlink "$link")
    case $target in
      /*) ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$sysroot$target")" "$link" ;;
    esac
  done < <(find "$sysroot" -type l -print0)
  # update-alternatives (a maintainer script, not run by dpkg -x) would provide these.
  lib=$sysroot/usr/lib/aarch64-linux-gnu
  for a in blas/libblas.so.3 lapack/liblapack.so.3 blas/libblas.so lapack/liblapack.so; do
    [ -e "$lib/$a" ] && [ ! -e "$lib/$(basename "$a")" ] && ln -s "$a" "$lib/$(basename "$a")"
  done
  # lavapipe's ICD file, with its library inside the sysroot (run_under_qemu.sh uses it).
  mkdir -p "$out/icd"
  sed "s|\"library_path\": *\"[^\"]*/libvulkan_lvp.so\"|\"library_path\": \"$lib/libvulkan_lvp.so\"|" \
    "$sysroot/usr/share/vulkan/icd.d/lvp_icd.aarch64.json" > "$out/icd/lvp_icd.aarch64.json"
  printf '%s' "$stamp_text" > "$sysroot/.vkpose-sysroot"
  echo "build_arm64.sh: sysroot of $n packages ($(du -sh "$sysroot" | cut -f1)) in $(( $(date +%s) - ts )) s"
fi

# A dpkg database of the sysroot's packages (build-arm64/dpkg), for dpkg-shlibdeps when CPack
# computes the arm64 package's Depends (DPKG_ADMINDIR): each package's file list with the
# sysroot's prefix (that is where dpkg-shlibdeps finds the libraries), its shlibs and symbols.
admin=$out/dpkg
if [ ! -f "$admin/.done" ] || [ "$admin/.done" -ot "$sysroot/.vkpose-sysroot" ]; then
  rm -rf "$admin"
  mkdir -p "$admin/info" "$admin/updates"
  printf 'amd64\narm64\n' > "$admin/arch"
  echo 1 > "$admin/info/format"  # multiarch file names (pkg:arm64.list for Multi-Arch: same)
  : > "$admin/status"
  ctl=$(mktemp -d)
  for deb in $(cd "$out/debs" && ls *.deb); do
    base=${deb%.deb}; name=${base%%_*}; rest=${base#*_}; arch=${rest##*_}
    rm -rf "$ctl"/*
    dpkg-deb -e "$out/debs/$deb" "$ctl"
    ma=$(sed -n 's/^Multi-Arch: *//p' "$ctl/control")
    key=$name; [ "$ma" = same ] && key=$name:$arch
    { grep -v '^ ' "$ctl/control" | grep -v '^Status:' ; echo "Status: install ok installed"; echo; } >> "$admin/status"
    dpkg-deb -c "$out/debs/$deb" | awk '{print $6}' | sed 's|^\./$|/.|; s|^\./|/|; s|/$||' |
      sed "s|^/|$sysroot/|" > "$admin/info/$key.list"
    for f in shlibs symbols; do [ -f "$ctl/$f" ] && cp "$ctl/$f" "$admin/info/$key.$f"; done
  done
  rm -rf "$ctl"
  touch "$admin/.done"
fi

# ---- 3. cross build ---------------------------------------------------------------------------
tb=$(date +%s)
cmake -S "$src" -B "$out" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_TOOLCHAIN_FILE="$src/cmake/toolchains/aarch64-linux-gnu.cmake" -DVKPOSE_ARM64_SYSROOT="$sysroot" \
  -DVKPOSE_BUILD_PYTHON=OFF -DVKPOSE_BUILD_BENCHMARKS=OFF -DVKPOSE_BUILD_TESTS=ON -DVKPOSE_BUILD_TOOLS=ON \
  "$@" > "$out/configure.log" || { cat "$out/configure.log"; exit 1; }
cmake --build "$out" -j"$jobs" --target vkpose vkpose_tests render_scene
echo "build_arm64.sh: cross build in $(( $(date +%s) - tb )) s (total $(( $(date +%s) - t0 )) s): $out/vkpose, $out/vkpose_tests, $out/tools/"
