#!/usr/bin/env bash
# SIGINT in the middle of a run: exit 130 and a complete, consistent output folder.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
out="$E2E_DIR/interrupt"
rm -rf "$out"
"$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --out "$out" --enhance none > "$E2E_DIR/interrupt.log" 2>&1 &
pid=$!
# Wait until tracking is under way, then interrupt.
wait_for_file "$out/settings.yaml"
sleep 2
kill -INT $pid
wait $pid
rc=$?
cat "$E2E_DIR/interrupt.log" | grep -v '^\[' || true
if [ $rc -eq 0 ]; then
  echo "the run finished before the signal arrived; nothing to check"; exit 77
fi
[ $rc -eq 130 ] || fail "exit $rc after SIGINT (want 130)"
expect_files "$out" "${RUN_OUTPUTS[@]}"
check_tum "$out/trajectory.tum"
[ "$(json_get "$out/summary.json" interrupted)" = True ] || fail "summary.json does not say interrupted"
n=$(json_get "$out/summary.json" processed)
[ "$n" -lt 150 ] || fail "processed $n frames, expected fewer than 150"
[ "$(wc -l < "$out/timings.csv")" = $((n + 1)) ] || fail "timings.csv rows != processed frames"
ls "$out" | grep -q '\.tmp\.' && fail "temporary files left behind"
echo "interrupt ok ($n frames)"
