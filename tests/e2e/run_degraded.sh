#!/usr/bin/env bash
# Degrade the TUM sequence (Jerlov type 7), then run on it with physical enhancement.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
deg="$E2E_DIR/tum_type7"
out="$E2E_DIR/run_degraded"
rm -rf "$deg" "$out"
"$SEAMESH" -q degrade "$seq" --water 7 --out "$deg" --seed 3 || fail "degrade exited non-zero"
expect_files "$deg" rgb.txt depth.txt groundtruth.txt water.yaml
"$SEAMESH" run "$deg" --settings "$root/settings/tum_fr1.yaml" --out "$out" --frames 0:60 --enhance physical \
  > "$E2E_DIR/run_degraded.log" 2>&1 || { cat "$E2E_DIR/run_degraded.log"; fail "run exited non-zero"; }
grep -v '^\[' "$E2E_DIR/run_degraded.log"
expect_files "$out" "${RUN_OUTPUTS[@]}"
check_tum "$out/trajectory.tum"
echo "run_degraded ok"
