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

# With EuRoC's own cam0/sensor.yaml and cam1/sensor.yaml (cam1 0.12 m to the right of cam0, both
# mounted at a tilt in the body frame, no distortion): rectified from them, the camera and Camera.bf
# taken from them when the settings lack them, and the whole dive tracks as the folder run does.
rm -rf "$tmp/euroc" && mkdir -p "$euroc/cam0/data" "$euroc/cam1/data"
for cam in cam0 cam1; do echo "#timestamp [ns],filename" > "$euroc/$cam/data.csv"; done
for f in $(ls "$dive/rgb"); do
  t=$(python3 -c "print(round(float('${f%.png}') * 1e9))")
  cp "$dive/rgb/$f" "$euroc/cam0/data/$t.png"; cp "$dive/right/$f" "$euroc/cam1/data/$t.png"
  echo "$t,$t.png" >> "$euroc/cam0/data.csv"; echo "$t,$t.png" >> "$euroc/cam1/data.csv"
done
python3 - "$dive/settings.yaml" "$euroc" <<'PY'
import math, re, sys
vals = {}
for line in open(sys.argv[1]):
    m = re.match(r"^Camera\.(fx|fy|cx|cy|width|height):\s*([-0-9.eE+]+)", line)
    if m: vals[m.group(1)] = float(m.group(2))
c, s = math.cos(0.3), math.sin(0.3)
R = [[c, 0, s], [0, 1, 0], [-s, 0, c]]  # camera axes in the body frame
t0 = [0.05, -0.02, 0.1]
t1 = [t0[i] + R[i][0] * 0.12 for i in range(3)]  # 0.12 m along the camera's x
for cam, t in (("cam0", t0), ("cam1", t1)):
    data = [R[0][0], R[0][1], R[0][2], t[0], R[1][0], R[1][1], R[1][2], t[1],
            R[2][0], R[2][1], R[2][2], t[2], 0.0, 0.0, 0.0, 1.0]
    with open(f"{sys.argv[2]}/{cam}/sensor.yaml", "w") as f:
        f.write("%YAML:1.0\nsensor_type: camera\ncomment: seamesh synth\nT_BS:\n  cols: 4\n  rows: 4\n")
        f.write("  data: [" + ", ".join(f"{x:.12g}" for x in data[:8]) + ",\n         "
                + ", ".join(f"{x:.12g}" for x in data[8:]) + "]\n")
        f.write(f"rate_hz: 30\nresolution: [{int(vals['width'])}, {int(vals['height'])}]\ncamera_model: pinhole\n")
        f.write(f"intrinsics: [{vals['fx']}, {vals['fy']}, {vals['cx']}, {vals['cy']}] #fu, fv, cu, cv\n")
        f.write("distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n")
PY
grep -v '^StereoDepth\|^Camera\.\(fx\|fy\|cx\|cy\|width\|height\|bf\):' "$dive/settings.yaml" > "$tmp/euroc_nocam.yaml"
"$SEAMESH" run "$tmp/euroc" --settings "$tmp/euroc_nocam.yaml" --out "$tmp/euroc_out" > "$tmp/euroc_out.log" 2>&1 ||
  { cat "$tmp/euroc_out.log"; fail "run on the EuRoC folder with sensor.yaml failed"; }
grep -q "sensor.yaml" "$tmp/euroc_out.log" || { cat "$tmp/euroc_out.log"; fail "the run does not say the calibration came from sensor.yaml"; }
bf=$(sed -n 's/^Camera.bf: *//p' "$tmp/euroc_out/settings.yaml")
awk -v bf="$bf" 'BEGIN { exit !(bf > 62.9 && bf < 63.1) }' || fail "Camera.bf from sensor.yaml is '$bf', not fx x 0.12 = 63"
"$SEAMESH" -q eval ate "$tmp/euroc_out/trajectory.tum" "$out/trajectory.tum" --json "$tmp/euroc_ate.json" > /dev/null ||
  fail "eval ate of the EuRoC run against the folder run"
python3 - "$tmp/euroc_ate.json" <<'PY' || fail "the EuRoC run is more than 5 mm ATE from the folder run"
import json, sys
a = json.load(open(sys.argv[1]))
print(f"EuRoC with sensor.yaml vs the folder run: ATE rmse {a['rmse'] * 1000:.2f} mm over {a['matched']} poses")
assert a["matched"] >= 50 and a["rmse"] < 0.005, a
PY
echo "stereo_synth ok"
