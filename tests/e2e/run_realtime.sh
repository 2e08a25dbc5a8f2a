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
check_tum "$out/trajectory.tum"
check_tum "$out/keyframes.tum"
[ "$(json_get "$out/summary.json" mode)" = realtime ] || fail "summary.json mode is not realtime"
[ "$(json_get "$out/summary.json" frames)" = 90 ] || fail "summary frames != 90"
grep -q "checkpoint: map written" "$E2E_DIR/run_realtime.log" || fail "no checkpoint was written during the real-time run"
ls "$out" | grep -q '\.tmp\.' && fail "temporary files left behind"
# Every frame is accounted for: tracked through, or dropped before tracking.
python3 - "$out/summary.json" "$out/timings.csv" <<'PY' || fail "frame accounting or ATE wrong"
import json, sys
s = json.load(open(sys.argv[1]))
rows = sum(1 for _ in open(sys.argv[2])) - 1
assert s["processed"] + s["dropped"] == 90, (s["processed"], s["dropped"])
assert rows == s["processed"], (rows, s["processed"])
# Frames may be dropped on a loaded machine, but the trajectory stays usable.
assert s["tracked"] >= 0.8 * s["processed"], (s["tracked"], s["processed"])
assert s["ate"] is not None and s["ate"]["rmse"] < 0.06, s["ate"]
PY
echo "run_realtime ok"
