#!/usr/bin/env bash
# `seamesh demo` end to end on a short synthetic dive: both runs write every
# output, both track every frame, and the ATE is that of a working tracker.
source "$(dirname "$0")/common.sh"
out="$E2E_DIR/demo"
rm -rf "$out"
"$SEAMESH" demo --frames 90 --out "$out" > "$E2E_DIR/demo.log" 2>&1 || { cat "$E2E_DIR/demo.log"; fail "demo exited non-zero"; }
cat "$E2E_DIR/demo.log" | grep -v '^\[' 
grep -q "ATE RMSE" "$E2E_DIR/demo.log" || fail "demo did not print ATE"
for run in none physical; do
  expect_files "$out/$run" "${RUN_OUTPUTS[@]}" groundtruth_aligned.tum
  expect_raw_glb "$out/$run" "$run"
  check_tum "$out/$run/trajectory.tum"
  [ "$(json_get "$out/$run/summary.json" tracked)" = 90 ] || fail "$run: not every frame tracked"
  python3 - "$out/$run/summary.json" <<'PY' || fail "$run: ATE too large"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["ate"] is not None and d["ate"]["rmse"] < 0.05, d["ate"]
assert d["mesh"]["vertices"] > 500, d["mesh"]
PY
  # The two previews are different views (from the first keyframe, from above), not two near-identical orbits.
  python3 - "$out/$run/previews" <<'PY' || fail "$run: previews"
import sys
a, b = (open(sys.argv[1] + "/preview_%d.png" % k, "rb").read() for k in (0, 1))
assert a != b, "the two previews are the same image"
PY
done
echo "demo ok"
