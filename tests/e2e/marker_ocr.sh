#!/usr/bin/env bash
# Marker legibility (issue 20, target: tesseract reads at least 90 % of the
# labels of a clean dive in frontal renders from 1.2 m), on two short clean
# dives (seeds 1 and 2, 12 markers) through scripts/marker_bench.sh.
#   marker_ocr.sh scene   the ground-truth scene: checks the render + OCR pipeline (must reach 90 %)
#   marker_ocr.sh map     the mesh `seamesh map` makes with ground-truth poses: the issue's target
#                         itself (registered as e2e_marker_ocr_mapped_target, label issue20_target)
# Skips (77) where tesseract is not installed.
source "$(dirname "$0")/common.sh"
case_name=${1:?scene or map}
command -v tesseract > /dev/null || skip "tesseract not installed (Debian: tesseract-ocr)"
work="$E2E_DIR/marker_ocr_$case_name"
rm -rf "$work"
bash "$root/scripts/marker_bench.sh" --seamesh "$SEAMESH" --frames 150 --seeds "1 2" --water none \
  --cases "$case_name" --work "$work" > "$work.log" 2>&1 || { cat "$work.log"; fail "marker_bench.sh failed"; }
cat "$work.log"
read -r read seen < <(awk -v c="$case_name" '$1 == "RESULT" && $4 == c { r += $5; s += $6 } END { print r + 0, s + 0 }' "$work.log")
[ "$seen" -ge 8 ] || fail "only $seen markers seen by the two dives (the check needs most of the 12)"
recall=$(awk -v a="$read" -v b="$seen" 'BEGIN { printf "%.1f", 100 * a / b }')
echo "marker recall ($case_name): $read of $seen = $recall %"
if [ "$case_name" = map ]; then
  awk -v a="$read" -v b="$seen" 'BEGIN { exit !(a >= 0.9 * b) }' ||
    fail "issue 20 target not met yet: tesseract reads $recall % of the labels in the mapped mesh (target 90 %)"
else
  awk -v a="$read" -v b="$seen" 'BEGIN { exit !(a >= 0.9 * b) }' ||
    fail "the ground-truth scene's renders give $recall % (< 90 %): the render/OCR pipeline itself is broken"
fi
echo "marker_ocr $case_name: OK"
