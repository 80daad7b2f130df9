#!/bin/bash
# The real sensor frames in tests/data show no ape: the bundled ape model must report it not
# found on each (whatever the camera: Kinect, Xtion, SR300, stereo), with a reason, and exit 0.
#   usage: real_frames_absent.sh VKPOSE REPO
set -eu
vkpose=$1 repo=$2 data=$2/tests/data
frames=(
  "real/pcl_kinect_milk_scene/depth_mm.png 1 525,525,319.5,239.5"
  "ycbv/real_frames/000001-depth.png 0.1 1066.778,1067.487,312.9869,241.3109"
  "real/visp_castle_sr300/depth_raw_0000.png 0.124986647 476.053619,476.053497,311.484558,246.283234"
  "real/pcl_stereo_table_mug/depth_0p1mm.png 0.1 964.3587,964.3586,319.8071,223.3641"
)
for f in "${frames[@]}"; do
  set -- $f
  json=$("$vkpose" estimate --model "$repo/examples/ape/model.vkpw" --depth "$data/$1" --depth-scale "$2" --camera "$3")
  /usr/bin/python3 -c "
import json, sys
o = [o for o in json.loads(sys.argv[1])['objects'] if o['name'] == 'ape'][0]
print('%s: found %s (%s, score %.2f)' % (sys.argv[2], o['found'], o.get('reason', ''), o['score']))
sys.exit('FAIL: the ape was found in a frame without it' if o['found'] else 0)" "$json" "$1"
done
echo ok
