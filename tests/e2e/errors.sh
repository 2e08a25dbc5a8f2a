#!/usr/bin/env bash
# Bad input: a clear message naming the file or key, a non-zero exit, no crash.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/errors"
rm -rf "$tmp" && mkdir -p "$tmp"
expect_error "/nonexistent/dataset" "$SEAMESH" run /nonexistent/dataset --out "$tmp/o1"
mkdir -p "$tmp/empty"
expect_error "rgb.txt" "$SEAMESH" run "$tmp/empty" --out "$tmp/o2"
printf '%%YAML:1.0\nCamera.fx: 500\n' > "$tmp/bad.yaml"
seq="$DATA/tum_fr1_rpy_150"
if [ -d "$seq" ]; then
  expect_error "Camera.fy" "$SEAMESH" run "$seq" --settings "$tmp/bad.yaml" --out "$tmp/o3"
  expect_error "Enhance.method" "$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --enhance bogus --out "$tmp/o4"
  expect_error "Mapping.lp_px" "$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --set Mapping.lp_px=-3 --out "$tmp/o5"
  # A typo in --set is an error naming --set and the key meant, before anything is written.
  expect_error "did you mean 'Mapping.lp_px'" "$SEAMESH" run "$seq" --settings "$root/settings/tum_fr1.yaml" --set Mapping.lpx=40 --out "$tmp/o7"
  [ -e "$tmp/o7" ] && fail "a run refused on its --set still created its output folder"
  expect_error "did you mean 'Mapping.lp_px'" "$SEAMESH" map "$seq" --poses "$seq/groundtruth.txt" --settings "$root/settings/tum_fr1.yaml" --set Mapping.lpx=40 --out "$tmp/o8"
  # Images larger than the camera: the same clean exit 1 in both modes (real-time
  # mode used to abort with SIGABRT, its threads still joinable).
  for mode in "" --realtime; do
    expect_error "is 640x480 but the camera in the settings is 320x480" "$SEAMESH" run "$seq" \
      --settings "$root/settings/tum_fr1.yaml" --set Camera.width=320 --frames 0:10 $mode --out "$tmp/o6$mode"
  done
fi
# Exit codes: the command line's own errors are bad input (1), like any other.
expect_error "unknown command 'bogus'" "$SEAMESH" bogus
expect_error "DATASET is required" "$SEAMESH" run
expect_error "not expected" "$SEAMESH" run "$tmp/empty" --out "$tmp/o9" --no-such-flag
# The global flags may follow the command.
"$SEAMESH" settings --check "$root/settings/tum_fr1.yaml" -q > "$tmp/q.txt" 2>&1 || { cat "$tmp/q.txt"; fail "-q after the command was refused"; }
printf '1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n' > "$tmp/bad.tum"
expect_error "bad.tum:2" "$SEAMESH" eval ate "$tmp/bad.tum" "$tmp/bad.tum"
echo "errors ok"
