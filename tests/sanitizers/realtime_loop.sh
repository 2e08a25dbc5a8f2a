#!/usr/bin/env bash
# A loop closed in real-time mode (Tracker.RealtimeLoopClosureBesideTracking
# in tracking_test): renders a short synthetic loop once with a seamesh
# binary (360 frames at 320x240 and 15 fps, 1.5 laps of an 8 m circuit in
# Jerlov 5, where the odometry drifts a few centimetres: the last third
# flies over the first again, so that tracking goes on after the closure),
# then runs the test on it. tsan.sh runs it with its ThreadSanitizer build of tracking_test.
#
# A fourth argument names other tests of tracking_test to run on the same
# sequence (a gtest filter; ctest's tracking_realtime_merge passes
# Tracker.RealtimeMapMergeBesideTracking).
#
#   tests/sanitizers/realtime_loop.sh SEAMESH TRACKING_TEST WORK_DIR [FILTER]
set -euo pipefail
seamesh="$1"; tracking_test="$2"; work="$3"; filter="${4:-Tracker.RealtimeLoopClosureBesideTracking}"
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh'" >&2; exit 2; }
[ -x "$tracking_test" ] || { echo "no tracking_test at '$tracking_test'" >&2; exit 2; }
seq="$work/realtime_loop_seq"
if [ ! -f "$seq/rgb.txt" ]; then
  rm -rf "$seq"
  mkdir -p "$work"
  printf '%%YAML:1.0\nSynth.loop_laps: 1.5\n' > "$work/realtime_loop_synth.yaml"
  "$seamesh" -q synth --out "$seq" --settings "$work/realtime_loop_synth.yaml" --frames 360 --fps 15 --width 320 \
    --height 240 --water 5 --seed 3 \
    > "$work/realtime_loop_synth.log" 2>&1 || { cat "$work/realtime_loop_synth.log"; exit 1; }
fi
SEAMESH_LOOP_SEQUENCE="$seq" "$tracking_test" --gtest_filter="$filter"
