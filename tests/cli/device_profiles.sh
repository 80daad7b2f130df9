#!/bin/bash
# Device profiles through the command line.
#   device_profiles.sh VKPOSE list                  `vkpose info --profiles`: one a line, name first
#   device_profiles.sh VKPOSE unknown               an unknown VKPOSE_DEVICE_PROFILE: one-line error
#   device_profiles.sh VKPOSE example DIR PROFILE   the bundled example under PROFILE: the same pose
#                                                   as without a profile (1 mm, 0.5 degrees)
#   device_profiles.sh VKPOSE refusal DIR PROFILE   a profile the kernels do not fit: a one-line
#                                                   error naming op, shader, limit, both numbers
set -eu
vkpose=$1 mode=$2
# one_line_error CMD...: CMD must fail with exactly one line on stderr, left in $out.
one_line_error() {
  set +e
  out=$("$@" 2>&1 > /dev/null); local rc=$?
  set -e
  echo "$out"
  [ "$rc" -ne 0 ] || { echo "FAIL: exit code 0"; exit 1; }
  [ "$(echo "$out" | wc -l)" -eq 1 ] || { echo "FAIL: not one line"; exit 1; }
}
case $mode in
  list)
    out=$("$vkpose" info --profiles)
    echo "$out"
    for name in rpi4 rpi5 mali-g610 adreno-740 jetson-orin radv-rdna3 intel-anv vulkan-1.1-minimum; do
      echo "$out" | grep -q "^$name " || { echo "FAIL: no line starting with '$name'"; exit 1; }
    done
    # The one profile whose numbers were not read from a driver says so; the others do not.
    [ "$(echo "$out" | grep -c 'unverified')" = 1 ] && echo "$out" | grep -q '^jetson-orin .*(unverified' ||
      { echo "FAIL: jetson-orin, and only it, must say that its numbers are unverified"; exit 1; } ;;
  unknown)
    one_line_error env VKPOSE_DEVICE_PROFILE=rpi3 "$vkpose" info
    echo "$out" | grep -q "VKPOSE_DEVICE_PROFILE=rpi3.*valid: rpi4, rpi5, .*vulkan-1.1-minimum" ||
      { echo "FAIL: the error does not list the valid names"; exit 1; } ;;
  example)
    example=$3 profile=$4
    tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
    run() { "$vkpose" estimate --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json"; }
    (unset VKPOSE_DEVICE_PROFILE; run) > "$tmp/plain.json"
    VKPOSE_DEVICE_PROFILE=$profile run > "$tmp/profile.json"
    /usr/bin/python3 - "$tmp/plain.json" "$tmp/profile.json" "$profile" <<'PY'
import json, sys
import numpy as np
a, b = (json.load(open(p))["objects"] for p in sys.argv[1:3])
assert len(a) == len(b), "different object lists"
for x, y in zip(a, b):
    if x["found"] != y["found"]:
        sys.exit("FAIL: %s found %s without the profile, %s with it" % (x["name"], x["found"], y["found"]))
    if not x["found"]:
        continue
    dt = np.linalg.norm(np.array(x["t"]) - np.array(y["t"]))
    dr = np.array(x["R"]).T @ np.array(y["R"])
    angle = np.degrees(np.arccos(np.clip((np.trace(dr) - 1) / 2, -1, 1)))
    print("%s under %s: t differs by %.4f mm, R by %.4f degrees" % (x["name"], sys.argv[3], dt * 1000, angle))
    if dt > 0.001 or angle > 0.5:
        sys.exit("FAIL: the profile changes the pose beyond 1 mm / 0.5 degrees")
PY
    ;;
  refusal)
    example=$3 profile=$4
    one_line_error env VKPOSE_DEVICE_PROFILE="$profile" "$vkpose" estimate --model "$example/model.vkpw" \
      --depth "$example/depth.png" --camera "$example/camera.json"
    # Refused either by the pipeline store (what a kernel needs) or by the recorder (a dispatch's
    # limits); both name the profile, the kernel, the limit and both numbers.
    echo "$out" | grep -qE "device profile '$profile' \(emulated on '[^']+'\) cannot run kernel '[a-z0-9_.]+': needs [0-9]+ .*; the device's max[A-Za-z]+(\[[0-9]\])? is [0-9]+\$|op '[^']+' \(shader [a-z0-9_.]+\): .* [0-9]+ exceeds max[A-Za-z]+(\[[0-9]\])? = [0-9]+ on device profile '$profile'" ||
      { echo "FAIL: the refusal does not name the op, the limit and both numbers"; exit 1; } ;;
  *) echo "unknown mode $mode"; exit 2 ;;
esac
echo ok
