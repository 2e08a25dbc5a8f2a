#!/usr/bin/env bash
# End-to-end tracking on `seamesh synth`'s generator, so the tracker is
# checked with an ATE bound on any machine (no ../shared data needed): every
# frame tracked, and the trajectory within a few millimetres of the exact
# ground truth, sequentially and with local mapping in its own thread.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/track_synth"
rm -rf "$tmp" && mkdir -p "$tmp"

# $1 name, $2 bound on the ATE rmse (m), the rest: synth flags.
check_track() {
  local name=$1 bound=$2; shift 2
  "$SEAMESH" -q synth --out "$tmp/$name" --frames 150 "$@" > "$tmp/$name.synth.log" 2>&1 ||
    { cat "$tmp/$name.synth.log"; fail "synth $name failed"; }
  for mode in sequential realtime; do
    local out="$tmp/$name.$mode" flag=""
    [ "$mode" = realtime ] && flag=--realtime
    "$SEAMESH" -q track "$tmp/$name" --settings "$tmp/$name/settings.yaml" --out "$out" $flag > "$out.log" 2>&1 ||
      { cat "$out.log"; fail "track $name ($mode) exited non-zero"; }
    check_tum "$out/trajectory.tum"
    local ok
    ok=$(awk -F, 'NR > 1 && $3 == "OK"' "$out/tracking.csv" | wc -l)
    [ "$ok" = 150 ] || fail "$name ($mode): $ok of 150 frames tracked"
    "$SEAMESH" eval ate "$tmp/$name/groundtruth.txt" "$out/trajectory.tum" > "$out.ate" 2>&1 ||
      { cat "$out.ate"; fail "eval ate $name ($mode) failed"; }
    local rmse
    rmse=$(awk '$1 == "rmse" { print $2 }' "$out.ate")
    [ -n "$rmse" ] || { cat "$out.ate"; fail "no rmse in the ATE output"; }
    awk -v r="$rmse" -v b="$bound" 'BEGIN { exit !(r < b) }' || fail "$name ($mode): ATE rmse $rmse m, bound $bound m"
    echo "$name ($mode): 150/150 tracked, ATE rmse $rmse m (bound $bound m)"
  done
}

# The demo's scene (loop over the seabed, 640x480); and another seed on a
# straight survey line at 320x240, where fewer pixels hold the texture.
check_track loop 0.01 --seed 1
check_track line 0.025 --seed 2 --path line --width 320 --height 240

# track takes run's dataset options: --frames A:B (the rows are those frames),
# --set (a typo is refused), and DATASET/settings.yaml when --settings is absent.
"$SEAMESH" -q track "$tmp/loop" --out "$tmp/range" --frames 20:80 --set Tracking.min_inliers=25 > "$tmp/range.log" 2>&1 ||
  { cat "$tmp/range.log"; fail "track --frames 20:80 exited non-zero"; }
awk -F, 'NR > 1 { print $1 }' "$tmp/range/tracking.csv" > "$tmp/range.frames"
[ "$(head -1 "$tmp/range.frames")" = 20 ] && [ "$(tail -1 "$tmp/range.frames")" = 79 ] && [ "$(wc -l < "$tmp/range.frames")" = 60 ] ||
  fail "track --frames 20:80 did not track frames 20..79"
grep -q "Tracking.min_inliers: 25" "$tmp/range/settings.yaml" || fail "track --set did not reach the settings"
expect_error "did you mean 'Tracking.min_inliers'" "$SEAMESH" track "$tmp/loop" --out "$tmp/typo" --set Tracking.min_inlier=25
echo "track_synth ok"
