#!/usr/bin/env bash
# A bad frame in the middle of a run (frame 12 of 20 is a corrupt PNG), in the
# mode given as $1 (sequential or realtime):
#   --on-bad-frame stop (the default): exit 1 naming the frame and file, and a
#     complete output folder for frames 0..11 with the error in summary.json;
#   --on-bad-frame skip: a warning naming the frame, exit 0, the frame counted
#     in summary.json's skipped_frames and in the printed summary.
source "$(dirname "$0")/common.sh"
mode=${1:?sequential or realtime}
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/seamesh_bad_frame.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
bad=$(make_small_tum_with_bad_frame "$seq" "$tmp/data" 20 12)
extra=()
[ "$mode" = realtime ] && extra=(--realtime)
run() {  # run OUT LOG [options...]
  local out=$1 log=$2; shift 2
  "$SEAMESH" run "$tmp/data" --settings "$root/settings/tum_fr1.yaml" --out "$out" --enhance none "${extra[@]}" "$@" \
    > "$log" 2>&1
}

run "$tmp/stop" "$tmp/stop.log"
rc=$?
[ $rc -eq 1 ] || { cat "$tmp/stop.log"; fail "$mode, stop: exit $rc (want 1)"; }
grep -q "error.*frame 12.*$(basename "$bad")" "$tmp/stop.log" || { cat "$tmp/stop.log"; fail "$mode, stop: the message does not name frame 12 and its file"; }
expect_files "$tmp/stop" "${RUN_OUTPUTS[@]}"
check_tum "$tmp/stop/trajectory.tum"
ls "$tmp/stop" | grep -q '\.tmp\.' && fail "$mode, stop: temporary files left behind"
python3 - "$tmp/stop/summary.json" "$tmp/stop/timings.csv" "$mode" <<'PY' || fail "$mode, stop: summary.json wrong"
import json, sys
s = json.load(open(sys.argv[1]))
rows = sum(1 for _ in open(sys.argv[2])) - 1
assert s["error"] is not None and s["error"]["frame"] == 12, s["error"]
assert "frame 12" in s["error"]["message"], s["error"]
assert s["skipped_frames"] == 0 and not s["interrupted"], s
# Frames 0..11 went through (real-time mode may drop some of them).
assert s["processed"] + s["dropped"] == 12, (s["processed"], s["dropped"])
if sys.argv[3] == "sequential": assert s["processed"] == 12, s["processed"]
assert rows == s["processed"] + s["dropped"] and s["tracked"] >= 1, (rows, s)  # dropped frames have a row too
assert s["mesh"]["vertices"] > 0, s["mesh"]
PY

run "$tmp/skip" "$tmp/skip.log" --on-bad-frame skip || { cat "$tmp/skip.log"; fail "$mode, skip: exit $? (want 0)"; }
grep -q "warn.*frame 12.*$(basename "$bad")" "$tmp/skip.log" || { cat "$tmp/skip.log"; fail "$mode, skip: no warning naming frame 12 and its file"; }
grep -q "1 skipped" "$tmp/skip.log" || { cat "$tmp/skip.log"; fail "$mode, skip: the printed summary does not count the skipped frame"; }
expect_files "$tmp/skip" "${RUN_OUTPUTS[@]}"
python3 - "$tmp/skip/summary.json" <<'PY' || fail "$mode, skip: summary.json wrong"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["skipped_frames"] == 1 and s["error"] is None, s
assert s["processed"] + s["dropped"] == 19, (s["processed"], s["dropped"])
PY
echo "bad_frame $mode ok"
