#!/usr/bin/env bash
# `seamesh run BAG` on a bag written from the TUM folder (TUM's bag topic
# layout) gives the same trajectory as `seamesh run` on the folder; `bag info`
# says which topics it uses; bad topics and files fail naming them.
source "$(dirname "$0")/common.sh"
: "${SEAMESH_TEST_BAG:?path of seamesh_test_bag}"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
tmp="$E2E_DIR/bag_run"
rm -rf "$tmp" && mkdir -p "$tmp"
settings="$root/settings/tum_fr1.yaml"
n=60
"$SEAMESH_TEST_BAG" "$seq" "$settings" "$tmp/tum.bag" $n || fail "writing the test bag"

"$SEAMESH" bag info "$tmp/tum.bag" > "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "bag info"; }
cat "$tmp/info.txt"
grep -q "^/camera/rgb/image_color .*sensor_msgs/Image .* $n .*colour" "$tmp/info.txt" || fail "bag info: colour topic row"
grep -q "^/tf .*ground truth (world -> openni_rgb_optical_frame)" "$tmp/info.txt" || fail "bag info: tf ground truth"
grep -q "would use colour /camera/rgb/image_color, depth /camera/depth/image, camera /camera/rgb/camera_info" \
  "$tmp/info.txt" || fail "bag info: the choice"

# The same run through the folder and through the bag (camera from the settings in both).
"$SEAMESH" run "$seq" --settings "$settings" --out "$tmp/folder" --frames 0:$n --enhance none > "$tmp/folder.log" 2>&1 \
  || { cat "$tmp/folder.log"; fail "folder run"; }
"$SEAMESH" run "$tmp/tum.bag" --settings "$settings" --out "$tmp/bag" --enhance none \
  --rgb-topic /camera/rgb/image_color --depth-topic /camera/depth/image --gt-topic /tf > "$tmp/bag.log" 2>&1 \
  || { cat "$tmp/bag.log"; fail "bag run"; }
grep -v '^\[' "$tmp/bag.log"
expect_files "$tmp/bag" "${RUN_OUTPUTS[@]}" groundtruth_aligned.tum
check_tum "$tmp/bag/trajectory.tum"
same_trajectory "$tmp/folder/trajectory.tum" "$tmp/bag/trajectory.tum" 50 "bag = folder" \
  || fail "the bag and the folder give different trajectories"
python3 - "$tmp/folder/summary.json" "$tmp/bag/summary.json" <<'PY' || fail "the bag and the folder give different ATE"
import json, sys
fa, fb = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert abs(fa["ate"]["rmse"] - fb["ate"]["rmse"]) < 1e-6, (fa["ate"], fb["ate"])
print(f"bag ATE {fb['ate']['rmse']:.4f} m")
PY

# Without camera settings the camera comes from the bag's CameraInfo.
"$SEAMESH" run "$tmp/tum.bag" --out "$tmp/bag_info_cam" --enhance none --frames 0:10 > "$tmp/cam.log" 2>&1 \
  || { cat "$tmp/cam.log"; fail "bag run with the camera from CameraInfo"; }
grep -q "camera: the bag's CameraInfo" "$tmp/cam.log" || fail "the camera did not come from CameraInfo"

# Clear errors naming the topic or the file.
expect_error "/camera/rgb/nope" "$SEAMESH" run "$tmp/tum.bag" --settings "$settings" --out "$tmp/x" --rgb-topic /camera/rgb/nope
expect_error "is sensor_msgs/CameraInfo" "$SEAMESH" run "$tmp/tum.bag" --settings "$settings" --out "$tmp/x" \
  --depth-topic /camera/rgb/camera_info
printf 'not a bag\n' > "$tmp/junk.bag"
expect_error "$tmp/junk.bag" "$SEAMESH" run "$tmp/junk.bag" --settings "$settings" --out "$tmp/x"
expect_error "$tmp/junk.bag" "$SEAMESH" bag info "$tmp/junk.bag"
# A copy with new colour images needs a folder: refused, naming the bag.
expect_error "is a file: a copy with new colour images needs a folder dataset" \
  "$SEAMESH" degrade "$tmp/tum.bag" --water 3 --out "$tmp/degraded"
# A stereo bag (left, right, no depth): depth comes from the pair, and the
# run equals the same pair read from the folder (whose settings force the
# stereo stage on).
"$SEAMESH" -q synth --out "$tmp/stereo_dive" --stereo 0.12 --frames 30 > "$tmp/synth.log" 2>&1 \
  || { cat "$tmp/synth.log"; fail "synth --stereo"; }
"$SEAMESH_TEST_BAG" "$tmp/stereo_dive" "$tmp/stereo_dive/settings.yaml" "$tmp/stereo.bag" 30 rgb8 none \
  || fail "writing the stereo bag"
"$SEAMESH" bag info "$tmp/stereo.bag" | grep -q "depth from the stereo pair, right /camera/right/image_color" \
  || fail "bag info does not show the stereo pair"
for src in stereo_dive stereo.bag; do
  "$SEAMESH" -q run "$tmp/$src" --settings "$tmp/stereo_dive/settings.yaml" --out "$tmp/run_$src" > "$tmp/$src.log" 2>&1 || { cat "$tmp/$src.log"; fail "run $src"; }
done
same_trajectory "$tmp/run_stereo_dive/trajectory.tum" "$tmp/run_stereo.bag/trajectory.tum" 25 "stereo bag = stereo folder" \
  || fail "the stereo bag and the stereo folder give different trajectories"
grep -q "stereo depth" "$tmp/stereo.bag.log" || { cat "$tmp/stereo.bag.log"; fail "the stereo bag's run made no stereo depth"; }
echo "bag_run ok"
