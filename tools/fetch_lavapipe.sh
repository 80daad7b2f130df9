#!/usr/bin/env bash
# Unpacks Mesa 25.0.7's lavapipe from Debian 12's bookworm-backports into BUILD_DIR/mesa-25.0.7/
# (default build/), next to the system's driver and without touching it: apt runs with its own
# source list, state and cache under that folder, the .deb files are unpacked with dpkg-deb -x,
# and of the driver's dependencies only those the system lacks or has too old are fetched.
# Idempotent: a complete folder is left as it is. Usage: tools/fetch_lavapipe.sh [BUILD_DIR]
#
# Result: mesa-25.0.7/lvp_icd.json (the driver), mesa-25.0.7/env.sh (source it: VK_ICD_FILENAMES
# and LD_LIBRARY_PATH), mesa-25.0.7/run (runs a command on that driver: run build/vkpose info).
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=${1:-build}
mkdir -p "$build_dir"
dir=$(cd "$build_dir" && pwd)/mesa-25.0.7
version_prefix=25.0.7
arch=$(dpkg --print-architecture)
multiarch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || gcc -print-multiarch)
lib_dir=$dir/root/usr/lib/$multiarch
icd=$dir/lvp_icd.json

fail() {
  echo "tools/fetch_lavapipe.sh: $*" >&2
  echo "tools/fetch_lavapipe.sh: Mesa $version_prefix's lavapipe comes from deb.debian.org (bookworm-backports);" \
       "the tests on the second lavapipe need it (network access once, then $dir is reused)" >&2
  exit 1
}

if [[ -f $dir/complete ]]; then
  echo "Mesa $version_prefix lavapipe: $dir (already unpacked)"
  exit 0
fi
rm -rf "$dir"
mkdir -p "$dir/apt/state/lists/partial" "$dir/apt/cache/archives/partial" "$dir/debs" "$dir/root"
touch "$dir/apt/state/status"  # an empty package database: nothing counts as installed for apt
echo "deb [arch=$arch signed-by=/usr/share/keyrings/debian-archive-keyring.gpg]" \
     "http://deb.debian.org/debian bookworm-backports main" > "$dir/apt/sources.list"
apt_options=(
  -o "Dir::Etc::SourceList=$dir/apt/sources.list" -o "Dir::Etc::SourceParts=-"
  -o "Dir::State=$dir/apt/state" -o "Dir::State::status=$dir/apt/state/status"
  -o "Dir::Cache=$dir/apt/cache" -o "Debug::NoLocking=1"
  -o "APT::Sandbox::User=$(id -un)" -o "Acquire::Retries=3"
)
apt-get "${apt_options[@]}" -q update > "$dir/apt/update.log" 2>&1 ||
  fail "apt-get update of bookworm-backports failed ($(tail -n 1 "$dir/apt/update.log"))"

candidate=$(apt-cache "${apt_options[@]}" show mesa-vulkan-drivers 2>/dev/null | sed -n 's/^Version: //p' | head -n 1)
[[ $candidate == "$version_prefix"* ]] ||
  fail "bookworm-backports offers mesa-vulkan-drivers '${candidate:-none}', not $version_prefix"

# The driver's dependencies that the installed system does not satisfy (missing or too old).
packages=("mesa-vulkan-drivers=$candidate")
depends=$(apt-cache "${apt_options[@]}" show "mesa-vulkan-drivers=$candidate" | sed -n 's/^Depends: //p' | head -n 1)
IFS=',' read -ra entries <<< "$depends"
for entry in "${entries[@]}"; do
  entry=${entry%%|*}  # the first alternative
  name=$(awk '{print $1}' <<< "$entry")
  name=${name%%:*}
  relation=$(sed -n 's/.*(\(.*\)).*/\1/p' <<< "$entry")
  installed=$(dpkg-query -W -f='${Version}' "$name:$arch" 2>/dev/null || dpkg-query -W -f='${Version}' "$name" 2>/dev/null || true)
  if [[ -z $installed ]] ||
     { [[ -n $relation ]] && ! dpkg --compare-versions "$installed" "${relation%% *}" "${relation#* }"; }; then
    packages+=("$name")
  fi
done
echo "Mesa $version_prefix lavapipe: fetching ${packages[*]}"
(cd "$dir/debs" && apt-get "${apt_options[@]}" -q download "${packages[@]}" > "$dir/apt/download.log" 2>&1) ||
  fail "apt-get download ${packages[*]} failed ($(tail -n 1 "$dir/apt/download.log"))"
for deb in "$dir"/debs/*.deb; do dpkg-deb -x "$deb" "$dir/root"; done

[[ -f $lib_dir/libvulkan_lvp.so ]] || fail "the package has no $lib_dir/libvulkan_lvp.so"
if LD_LIBRARY_PATH=$lib_dir ldd "$lib_dir/libvulkan_lvp.so" | grep -q 'not found'; then
  fail "libvulkan_lvp.so still misses libraries: $(LD_LIBRARY_PATH=$lib_dir ldd "$lib_dir/libvulkan_lvp.so" | grep 'not found' | tr '\n' ' ')"
fi
api_version=$(sed -n 's/.*"api_version": *"\([^"]*\)".*/\1/p' "$dir/root/usr/share/vulkan/icd.d/lvp_icd.json")
cat > "$icd" <<EOF
{
    "file_format_version": "1.0.0",
    "ICD": {
        "library_path": "$lib_dir/libvulkan_lvp.so",
        "api_version": "$api_version"
    }
}
EOF
cat > "$dir/env.sh" <<EOF
# Source this to run Vulkan programs on Mesa $candidate's lavapipe (tools/fetch_lavapipe.sh).
export VK_ICD_FILENAMES=$icd
export LD_LIBRARY_PATH=$lib_dir\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}
EOF
cat > "$dir/run" <<EOF
#!/usr/bin/env bash
# Runs a command on Mesa $candidate's lavapipe (tools/fetch_lavapipe.sh): run build/vkpose info
source "$dir/env.sh"
exec "\$@"
EOF
chmod +x "$dir/run"
echo "$candidate" > "$dir/complete"
echo "Mesa $candidate lavapipe: $icd (env: $dir/env.sh, wrapper: $dir/run)"
