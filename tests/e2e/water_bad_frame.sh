#!/usr/bin/env bash
# `seamesh degrade` / `seamesh enhance` on a dataset whose frame 12 is a
# corrupt PNG: exit 1 naming the frame, and no half-written dataset under
# --out (a new folder does not appear; an existing one keeps its files).
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/seamesh_water_bad_frame.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
bad=$(make_small_tum_with_bad_frame "$seq" "$tmp/data" 20 12)
mkdir -p "$tmp/out"
expect_failure() {  # expect_failure NAME OUT cmd...
  local name=$1 out=$2; shift 2
  "$@" > "$tmp/$name.log" 2>&1
  local rc=$?
  [ $rc -eq 1 ] || { cat "$tmp/$name.log"; fail "$name: exit $rc (want 1)"; }
  grep -q "frame 12.*$(basename "$bad")" "$tmp/$name.log" || { cat "$tmp/$name.log"; fail "$name: the message does not name frame 12 and its file"; }
  [ ! -e "$out" ] || { ls -R "$out" | head; fail "$name: '$out' exists after a failed run"; }
  ls -A "$tmp/out" | grep -q partial && fail "$name: temporary folder left behind"
  return 0
}
expect_failure degrade "$tmp/out/degraded" "$SEAMESH" degrade "$tmp/data" --water 7 --out "$tmp/out/degraded"
expect_failure enhance "$tmp/out/enhanced" "$SEAMESH" enhance "$tmp/data" --enhance classic --out "$tmp/out/enhanced"
# A plain folder of images (no dataset layout) with the same corrupt image:
# nothing appears under --out, and an existing --out keeps its files.
mkdir -p "$tmp/images"
for i in 10 11 12 13; do cp "$(tum_rgb_path "$tmp/data" $i)" "$tmp/images/"; done
"$SEAMESH" enhance "$tmp/images" --enhance classic --out "$tmp/out/plain" > "$tmp/plain.log" 2>&1 && fail "enhance of a folder with a corrupt image succeeded"
grep -q "$(basename "$bad")" "$tmp/plain.log" || { cat "$tmp/plain.log"; fail "plain enhance: the message does not name the corrupt image"; }
[ ! -e "$tmp/out/plain" ] || { ls -A "$tmp/out/plain"; fail "plain enhance: '$tmp/out/plain' exists after a failed run"; }
ls -A "$tmp/out" | grep -q partial && fail "plain enhance: temporary folder left behind"
mkdir -p "$tmp/out/plain_existing" && echo mine > "$tmp/out/plain_existing/notes.txt"
"$SEAMESH" enhance "$tmp/images" --enhance classic --out "$tmp/out/plain_existing" --overwrite > "$tmp/plain2.log" 2>&1 && fail "plain enhance into an existing folder succeeded"
[ "$(ls -A "$tmp/out/plain_existing")" = notes.txt ] || { ls -A "$tmp/out/plain_existing"; fail "the existing folder was changed by a failed plain enhance"; }
# An existing --out keeps what it held, and gets no list of missing images:
# without --overwrite it is refused; with it, it is cleared only once every
# frame has been written, so a failed degrade leaves it as it was.
mkdir -p "$tmp/out/existing" && echo mine > "$tmp/out/existing/notes.txt"
expect_error "--overwrite" "$SEAMESH" degrade "$tmp/data" --water 7 --out "$tmp/out/existing"
"$SEAMESH" degrade "$tmp/data" --water 7 --out "$tmp/out/existing" --overwrite > "$tmp/existing.log" 2>&1 && fail "degrade into an existing folder succeeded"
[ "$(ls -A "$tmp/out/existing")" = notes.txt ] || { ls -A "$tmp/out/existing"; fail "the existing folder was changed by a failed degrade"; }
# The same commands succeed once the frame is good again, and the dataset is whole.
cp "$(tum_rgb_path "$seq" 12)" "$bad"
"$SEAMESH" -q degrade "$tmp/data" --water 7 --out "$tmp/out/degraded" || fail "degrade of the repaired copy failed"
expect_files "$tmp/out/degraded" rgb.txt depth.txt groundtruth.txt water.yaml
while read -r _ f; do [ -s "$tmp/out/degraded/$f" ] || fail "degraded copy lacks $f"; done < <(grep -v '^#' "$tmp/out/degraded/rgb.txt")
ls -A "$tmp/out" | grep -q partial && fail "temporary folder left behind after a good degrade"
cp "$bad" "$tmp/images/"
"$SEAMESH" -q enhance "$tmp/images" --enhance classic --out "$tmp/out/plain_existing" --overwrite || fail "plain enhance of the repaired folder failed"
[ "$(ls "$tmp/out/plain_existing" | grep -c '\.png$')" -eq 4 ] || { ls -A "$tmp/out/plain_existing"; fail "plain enhance did not write the 4 images"; }
expect_files "$tmp/out/plain_existing" enhance_settings.yaml
ls -A "$tmp/out" | grep -q partial && fail "temporary folder left behind after a good plain enhance"
echo "water_bad_frame ok"
