#!/usr/bin/env bash
# `seamesh map` with poses from elsewhere (here the first 1.3 s of the ground
# truth, refined against the map): every output, trajectory.tum the poses the
# mesh was made with, and `eval map` of the saved mesh at those poses.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
out="$E2E_DIR/map_tum"
rm -rf "$out"
mkdir -p "$out"
awk '/^#/ { next } !t0 { t0 = $1 } $1 < t0 + 1.3' "$seq/groundtruth.txt" > "$out/poses.tum"
"$SEAMESH" map "$seq" --poses "$out/poses.tum" --settings "$root/settings/tum_fr1.yaml" \
  --set Mapping.refine_poses=true --out "$out/map" > "$E2E_DIR/map_tum.log" 2>&1 \
  || { cat "$E2E_DIR/map_tum.log"; fail "map exited non-zero"; }
grep -v '^\[' "$E2E_DIR/map_tum.log"
expect_files "$out/map" mesh.ply mesh.obj mesh.mtl mesh_atlas0.jpg scene.glb mapping.csv trajectory.tum settings.yaml
check_tum "$out/map/trajectory.tum"
frames=$(($(wc -l < "$out/map/mapping.csv") - 1))
[ "$frames" -ge 30 ] || fail "only $frames frames mapped"
[ "$(wc -l < "$out/map/trajectory.tum")" = "$frames" ] || fail "trajectory.tum should have one pose per mapped frame"
head -1 "$out/map/mapping.csv" | grep -q ",refine_points,refine_mm,refine_deg," || fail "mapping.csv lacks the refinement columns"
head -1 "$out/map/mapping.csv" | grep -q ",filled,rejected_sliver$" || fail "mapping.csv lacks the filled and rejected_sliver columns"
# The refinement was applied (the correction columns are not all zero).
awk -F, 'NR > 1 && $19 > 0 { n++ } END { exit !(n > 0) }' "$out/map/mapping.csv" || fail "no frame was refined"
"$SEAMESH" -q eval map "$seq" --poses "$out/map/trajectory.tum" --settings "$root/settings/tum_fr1.yaml" \
  --mesh "$out/map/mesh.obj" --json "$out/eval.json" > /dev/null || fail "eval map of the saved mesh"
python3 - "$out/eval.json" <<'PY' || fail "the saved mesh does not render where its trajectory puts it"
import json, sys
f = json.load(open(sys.argv[1]))["fidelity"]
assert f["views"] >= 6, f["views"]
assert f["median_coverage"] > 0.6, f["median_coverage"]
assert f["median_depth_err_cm"] < 2.0, f["median_depth_err_cm"]
PY
# --render-frames: exactly the listed frames are rendered, each with its own
# figures; a bad token is named (also through the deprecated --frames LIST).
"$SEAMESH" -q eval map "$seq" --poses "$out/map/trajectory.tum" --settings "$root/settings/tum_fr1.yaml" \
  --mesh "$out/map/mesh.obj" --render-frames 0-2,20 --json "$out/eval_frames.json" > /dev/null || fail "eval map --render-frames"
python3 - "$out/eval_frames.json" <<'PY' || fail "eval map --render-frames: wrong per-frame figures"
import json, sys
per = json.load(open(sys.argv[1]))["fidelity"]["per_view"]
assert [v["frame"] for v in per] == [0, 1, 2, 20], [v["frame"] for v in per]
for v in per:
    for k in ("stamp", "coverage", "median_depth_err_cm", "mean_depth_err_cm", "p90_depth_err_cm"):
        assert k in v, k
PY
if "$SEAMESH" -q eval map "$seq" --poses "$out/map/trajectory.tum" --settings "$root/settings/tum_fr1.yaml" \
  --mesh "$out/map/mesh.obj" --frames 0-2,x > "$out/bad_frames.log" 2>&1; then fail "eval map accepted --frames 0-2,x"; fi
grep -q "'x'" "$out/bad_frames.log" || fail "eval map --frames did not name the bad token"
echo "map_tum ok"
