#!/usr/bin/env bash
# `seamesh run --realtime`: frames arrive at their recorded rate through the
# player, tracking and mapping threads; checkpoints are written from the
# mapping thread; the output folder is complete and consistent.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
out="$E2E_DIR/run_realtime"
rm -rf "$out"
"$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --out "$out" --frames 0:90 --enhance none \
  --realtime --save-every 3 > "$E2E_DIR/run_realtime.log" 2>&1 || { cat "$E2E_DIR/run_realtime.log"; fail "run exited non-zero"; }
grep -v '^\[' "$E2E_DIR/run_realtime.log"
expect_files "$out" "${RUN_OUTPUTS[@]}" groundtruth_aligned.tum
expect_raw_glb "$out" none
check_tum "$out/trajectory.tum"
check_tum "$out/keyframes.tum"
[ "$(json_get "$out/summary.json" mode)" = realtime ] || fail "summary.json mode is not realtime"
[ "$(json_get "$out/summary.json" frames)" = 90 ] || fail "summary frames != 90"
grep -q "checkpoint: map written" "$E2E_DIR/run_realtime.log" || fail "no checkpoint was written during the real-time run"
ls "$out" | grep -q '\.tmp\.' && fail "temporary files left behind"
# Every frame is accounted for: a row in timings.csv, tracked through or
# dropped before tracking with its reason.
python3 - "$out/summary.json" "$out/timings.csv" <<'PY' || fail "frame accounting or ATE wrong"
import csv, json, sys
s = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == 90, len(rows)
assert [int(r["frame"]) for r in rows] == list(range(90)), "timings.csv rows not one per frame, in order"
assert s["processed"] + s["dropped"] == 90, (s["processed"], s["dropped"])
d = s["drops"]
assert d["forced"] == 0 and d["tracking_behind"] == s["dropped"], d
assert sum(r["drop"] == "tracking_behind" for r in rows) == d["tracking_behind"], d
assert sum(r["drop"] == "mapping_behind" for r in rows) == d["mapping_behind"], d
# At the recorded rate live mode keeps up: a pose for nearly every frame,
# none lost, and the accuracy of the offline run (0.012 m on these frames;
# the bound leaves room for a loaded machine).
assert s["tracked"] >= 0.9 * 90, (s["tracked"], d)
assert s["lost"] == 0, s["lost"]
assert s["ate"] is not None and s["ate"]["rmse"] < 0.03, s["ate"]
lat = s["latency_ms"]
assert 0 < lat["median"] <= lat["p99"], lat
PY
# --enhance none: the report compares nothing with enhancement, and keeps the rest.
python3 - "$out/report.html" <<'PY' || fail "report.html of a run without enhancement"
import sys
html = open(sys.argv[1]).read()
assert 'id="features"' not in html and "with enhancement" not in html, "enhancement comparison left in"
for needle in ('id="timing"', 'id="trajectory"', 'id="ate"', 'id="rpe"', "ATE over time"):
    assert needle in html, needle
PY
echo "run_realtime ok"
