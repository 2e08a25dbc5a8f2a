#!/usr/bin/env bash
# Stereo end to end on `seamesh synth --stereo` (no ../shared data needed):
# the dive's depth comes from its rendered right camera, `run` tracks and
# meshes it, `eval depth` scores the stereo depth against the rendered depth,
# and a stereo run on a dataset without Camera.bf is refused naming the key.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/stereo_synth"
rm -rf "$tmp" && mkdir -p "$tmp"
dive="$tmp/dive"
"$SEAMESH" -q synth --out "$dive" --frames 60 --stereo 0.12 --water 5 --seed 3 > "$tmp/synth.log" 2>&1 ||
  { cat "$tmp/synth.log"; fail "synth --stereo failed"; }
expect_files "$dive" right/1000000000.000000.png disparity/1000000000.000000.tiff settings.yaml
grep -q '^Camera.bf: 63.0' "$dive/settings.yaml" || fail "settings.yaml lacks Camera.bf = fx x baseline"

"$SEAMESH" -q eval depth "$dive" --every 10 --json "$tmp/depth.json" > "$tmp/depth.log" 2>&1 ||
  { cat "$tmp/depth.log"; fail "eval depth failed"; }
cat "$tmp/depth.log"
within=$(python3 -c "import json; print(1 - json.load(open('$tmp/depth.json'))['bad_5pct'])")
density=$(json_get "$tmp/depth.json" density)
awk -v w="$within" -v d="$density" 'BEGIN { exit !(w > 0.9 && d > 0.5) }' ||
  fail "stereo depth: $within of the pixels within 5 %, density $density"

out="$tmp/run"
"$SEAMESH" -q run "$dive" --out "$out" > "$out.log" 2>&1 || { cat "$out.log"; fail "run on the stereo dive failed"; }
expect_files "$out" "${RUN_OUTPUTS[@]}"
check_tum "$out/trajectory.tum"
grep -q "stereo depth" "$out.log" || { cat "$out.log"; fail "the run's summary does not mention stereo depth"; }
[ "$(json_get "$out/summary.json" tracked)" -ge 50 ] ||
  fail "fewer than 50 of 60 frames tracked on stereo depth"
grep -q 'StereoDepth.enable: "on"' "$out/settings.yaml" || fail "the effective settings do not record StereoDepth.enable"

# degrade writes left images only: refused on a stereo pair rather than pairing degraded with clean.
expect_error "stereo pair" "$SEAMESH" degrade "$dive" --water 7 --out "$tmp/degraded"

# No Camera.bf: refused, naming the key.
grep -v '^Camera.bf' "$dive/settings.yaml" > "$tmp/no_bf.yaml"
expect_error "Camera.bf" "$SEAMESH" run "$dive" --settings "$tmp/no_bf.yaml" --out "$tmp/no_bf"

# The same pairs as a EuRoC folder (cam0/ + cam1/, stamps in ns): read as stereo, and refused without a
# calibration, since EuRoC's images are raw.
euroc="$tmp/euroc/mav0"
mkdir -p "$euroc/cam0/data" "$euroc/cam1/data"
for cam in cam0 cam1; do echo "#timestamp [ns],filename" > "$euroc/$cam/data.csv"; done
n=0
for f in $(ls "$dive/rgb" | head -3); do
  t=$((1000000000000000000 + n * 50000000)); n=$((n + 1))
  cp "$dive/rgb/$f" "$euroc/cam0/data/$t.png"; cp "$dive/right/$f" "$euroc/cam1/data/$t.png"
  echo "$t,$t.png" >> "$euroc/cam0/data.csv"; echo "$t,$t.png" >> "$euroc/cam1/data.csv"
done
grep -v '^StereoDepth' "$dive/settings.yaml" > "$tmp/euroc.yaml"
expect_error "not rectified" "$SEAMESH" run "$tmp/euroc" --settings "$tmp/euroc.yaml" --out "$tmp/euroc_out"
echo "stereo_synth ok"
