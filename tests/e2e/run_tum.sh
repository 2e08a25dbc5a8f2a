#!/usr/bin/env bash
# `seamesh run` on the real TUM sequence writes every output, consistently.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
out="$E2E_DIR/run_tum"
rm -rf "$out"
"$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --out "$out" --frames 0:80 --enhance classic \
  > "$E2E_DIR/run_tum.log" 2>&1 || { cat "$E2E_DIR/run_tum.log"; fail "run exited non-zero"; }
grep -v '^\[' "$E2E_DIR/run_tum.log"
expect_files "$out" "${RUN_OUTPUTS[@]}" groundtruth_aligned.tum previews/preview_0.png
expect_raw_glb "$out" classic
check_tum "$out/trajectory.tum"
check_tum "$out/keyframes.tum"
[ "$(json_get "$out/summary.json" frames)" = 80 ] || fail "summary frames != 80"
[ "$(wc -l < "$out/timings.csv")" = 81 ] || fail "timings.csv should have a header and 80 rows"
# Provenance: which build, which command, which settings, which frames.
python3 - "$out/summary.json" "$root/settings/tum_fr1.yaml" <<'PY' || fail "summary.json provenance"
import json, sys
s = json.load(open(sys.argv[1])); p = s["provenance"]
assert p["version"] and p["git_commit"], p
assert "run" in p["command_line"] and "--frames 0:80" in p["command_line"], p["command_line"]
assert p["settings"] == sys.argv[2], (p["settings"], sys.argv[2])
assert p["start_time_utc"].endswith("Z") and p["cpus"] >= 1, p
assert s["frame_range"] == {"first": 0, "last": 80}, s["frame_range"]
assert s["peak_rss_mb"] > 10, s["peak_rss_mb"]
assert s["map_size"]["voxels_1cm_estimated"] in (True, False), s["map_size"]
PY
# The report fits the run: ground truth of frames 0..79 only, RPE, ATE over
# time, the enhancement comparison (classic differs from raw), two framed previews.
python3 - "$out" "$seq" <<'PY' || fail "report does not fit the run"
import json, sys
out, seq = sys.argv[1], sys.argv[2]
stamps = [float(l.split()[0]) for l in open(seq + "/rgb.txt") if l.strip() and not l.startswith("#")][:80]
gt = [float(l.split()[0]) for l in open(out + "/groundtruth_aligned.tum") if l.strip() and not l.startswith("#")]
assert gt and min(gt) >= stamps[0] - 0.0100001 and max(gt) <= stamps[-1] + 0.0100001, (min(gt), max(gt), stamps[0], stamps[-1])
s = json.load(open(out + "/summary.json"))
for k in ("delta_1_frame", "delta_1_s"):
    r = s["rpe"][k]
    assert r is not None and r["pairs"] > 0 and r["trans_m"]["rmse"] > 0 and r["rot_deg"]["rmse"] > 0, (k, r)
html = open(out + "/report.html").read()
for needle in ('id="rpe"', "ATE over time", "Top view coloured by ATE", 'id="features"', "with enhancement</text>",
               "From above, framed to the mesh", "first keyframe"):
    assert needle in html, needle
a, b = (open(out + "/previews/preview_%d.png" % k, "rb").read() for k in (0, 1))
assert a != b, "the two previews are the same image"
PY
grep -q "written by seamesh " "$out/settings.yaml" || fail "settings.yaml does not say which seamesh wrote it"
head -1 "$out/timings.csv" | grep -qx "frame,stamp,enhance_ms,track_ms,map_ms,total_ms,latency_ms,queue_depth,drop,rss_mb" || fail "timings.csv header"
# The trajectory is evaluated the same way by `seamesh eval ate`.
"$SEAMESH" -q eval ate "$out/trajectory.tum" "$seq/groundtruth.txt" --json "$out/ate.json" > /dev/null || fail "eval ate"
python3 - "$out/ate.json" "$out/summary.json" <<'PY' || fail "ATE differs between run and eval ate, or is too large"
import json, sys
a = json.load(open(sys.argv[1])); s = json.load(open(sys.argv[2]))
assert abs(a["rmse"] - s["ate"]["rmse"]) < 1e-9, (a["rmse"], s["ate"]["rmse"])
assert a["rmse"] < 0.06, a["rmse"]
PY
# The effective settings read back as settings.
"$SEAMESH" -q run "$seq" --settings "$out/settings.yaml" --out "$out/again" --frames 0:5 > /dev/null 2>&1 \
  || fail "the written settings.yaml does not read back"
echo "run_tum ok"
