#!/usr/bin/env bash
# A second SIGINT while the outputs are written (the first makes the run stop
# and write them): exit 130, and the folder holds one consistent set of
# complete files (the final one, the last checkpoint's, or none yet), never
# a mix of two.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
checked=0
for delay in 0.05 0.3 0.8 1.5; do
  out="$E2E_DIR/interrupt_twice_$delay"
  rm -rf "$out"
  "$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --out "$out" --enhance none --save-every 2 \
    > "$out.log" 2>&1 &
  pid=$!
  wait_for_file "$out/settings.yaml"
  sleep 2
  kill -INT $pid 2>/dev/null || true
  sleep "$delay"
  kill -INT $pid 2>/dev/null || true
  wait $pid
  rc=$?
  [ $rc -eq 0 ] && continue  # finished before the signals: nothing to check
  [ $rc -eq 130 ] || { cat "$out.log"; fail "delay $delay: exit $rc after two SIGINTs (want 130)"; }
  ls "$out" | grep -q '\.tmp\.' && fail "delay $delay: temporary files left in the output folder"
  left=$(ls "$out" | grep -v '^settings.yaml$' || true)
  if [ -f "$out/summary.json" ]; then
    # The final set.
    expect_files "$out" "${RUN_OUTPUTS[@]}"
  elif [ -n "$left" ]; then
    # A checkpoint's set (no summary or report: those come with the final write).
    expect_files "$out" trajectory.tum keyframes.tum timings.csv tracking.csv mesh.ply mesh.obj mesh.mtl scene.glb
  fi
  if [ -n "$left" ]; then
    check_tum "$out/trajectory.tum"
    python3 - "$out" <<'PY' || fail "delay $delay: the files are not one set"
import csv, json, os, sys
d = sys.argv[1]
poses = sum(1 for l in open(d + "/trajectory.tum") if l.strip() and not l.startswith("#"))
ok = sum(1 for r in csv.DictReader(open(d + "/tracking.csv")) if r["state"] == "OK")
rows = sum(1 for _ in open(d + "/timings.csv")) - 1
assert poses == ok, (poses, ok)
if os.path.exists(d + "/summary.json"):
    s = json.load(open(d + "/summary.json"))
    assert rows == s["processed"] + s["dropped"], (rows, s["processed"], s["dropped"])
    assert poses == s["tracked"], (poses, s["tracked"])
PY
  fi
  checked=$((checked + 1))
done
[ $checked -gt 0 ] || { echo "every run finished before the signals; nothing checked"; exit 77; }
echo "interrupt_twice ok ($checked runs checked)"
