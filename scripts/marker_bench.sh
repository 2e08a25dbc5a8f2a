#!/usr/bin/env bash
# Marker legibility (issue 20): synthesises dives, maps them, renders every
# marker frontally from 1.2 m with `seamesh render --markers`, and reads the
# renders with tesseract. Prints per case the recall: labels read / markers
# the dive saw.
#
#   scripts/marker_bench.sh [--frames 300] [--seeds "1 2"] [--water "none 7"] [--cases "scene map run"]
#                           [--path loop] [--distance 1.2] [--work DIR] [--seamesh BIN] [--reuse]
#                           [--map-args "ARGS"]
#
# --reuse: keep the dives, maps and runs already in --work (only render and read again).
# --map-args: extra arguments of `seamesh map` and `seamesh run`, e.g. "--set Mapping.atlas_jpeg_quality=70".
#
# Cases (per seed and water):
#   scene  the ground-truth synthetic scene (`synth --scene-mesh`): an upper
#          bound that checks the render + OCR pipeline itself (water-independent,
#          so only run with the first water type)
#   map    `seamesh map` with the ground-truth poses (water: --enhance physical, the default method)
#   run    the whole `seamesh run` (its default enhancement), views moved into its frame by SE(3) alignment
# Seen: the whole labelled face inside some frame of the dive, within 5 m
# and 60 degrees of its normal (`seamesh render --seen-by`; occlusion not
# checked). Read: the label is a word of tesseract's output on OUT/ocr/NNNNNN.png
# (the face's label line alone, binarised: render/marker_ocr.h), page
# segmentation mode 7 (one text line: that is what the cut holds; the modes
# that look for a layout, 3/4/11, drop a short line now and then), whitelist
# = the label alphabet (synth/scene.cc's letters and the digits 0-9).
# Output lines: `RESULT seed water case read seen recall_pct`. Exit 3 when tesseract is missing.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
frames=300
seeds="1 2"
waters="none 7"
cases="scene map run"
path=loop
distance=1.2
work="$(mktemp -d -t seamesh_markers.XXXXXX)"
seamesh="$root/build/bin/seamesh"
reuse=0
map_args=""
while [ $# -gt 0 ]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --water) waters="$2"; shift 2 ;;
    --cases) cases="$2"; shift 2 ;;
    --path) path="$2"; shift 2 ;;
    --distance) distance="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seamesh) seamesh="$2"; shift 2 ;;
    --reuse) reuse=1; shift ;;
    --map-args) map_args="$2"; shift 2 ;;
    *) echo "unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
command -v tesseract > /dev/null || { echo "tesseract not found (Debian: apt-get install tesseract-ocr)" >&2; exit 3; }
whitelist="ACEFHKLMNPRTUVXYZ0123456789"
mkdir -p "$work"
echo "marker_bench: frames $frames, path $path, seeds $seeds, water $waters, cases $cases, distance $distance m; work $work"

# ocr_recall RENDER_DIR: prints "read seen" over the seen markers of RENDER_DIR/markers.csv.
ocr_recall() {
  local dir=$1 read=0 seen=0 idx kind label code s n text
  while IFS=, read -r idx kind label code s n; do
    [ "$idx" = index ] && continue
    [ "$s" = 1 ] || continue
    seen=$((seen + 1))
    text=""
    [ -f "$dir/ocr/$(printf %06d "$idx").png" ] &&
      text=$(tesseract "$dir/ocr/$(printf %06d "$idx").png" - --psm 7 -c tessedit_char_whitelist=$whitelist 2> /dev/null | tr '\n' ' ')
    if printf ' %s ' "$text" | grep -q " $label "; then read=$((read + 1)); fi
    echo "  $(basename "$dir") marker $idx $label: read '$(echo $text)'" >&2
  done < "$dir/markers.csv"
  echo "$read $seen"
}

report() {  # seed water case dir
  local r
  r=$(ocr_recall "$4")
  set -- "$1" "$2" "$3" $r
  echo "RESULT $1 $2 $3 $4 $5 $(awk -v a="$4" -v b="$5" 'BEGIN { printf "%.1f", b ? 100 * a / b : 0 }')"
}

for seed in $seeds; do
  first=1
  for water in $waters; do
    d="$work/s${seed}_w${water}"
    scene_opt=()
    [ $first = 1 ] && [[ " $cases " == *" scene "* ]] && scene_opt=(--scene-mesh "$d/scene/scene.obj")
    [ $reuse = 1 ] && [ -s "$d/dive/settings.yaml" ] && { [ ${#scene_opt[@]} = 0 ] || [ -s "$d/scene/scene.obj" ]; } ||
    "$seamesh" -q synth --out "$d/dive" --frames "$frames" --seed "$seed" --path "$path" --water "$water" "${scene_opt[@]}" > "$d.synth.log" 2>&1 ||
      { cat "$d.synth.log"; exit 1; }
    dive="$d/dive"
    render() {  # mesh out [extra]
      local mesh=$1 out=$2; shift 2
      "$seamesh" -q render "$mesh" --markers "$dive/markers.csv" --seen-by "$dive/groundtruth.txt" --distance "$distance" \
        --settings "$dive/settings.yaml" --out "$out" --overwrite "$@" > "$out.log" 2>&1 || { cat "$out.log"; exit 1; }
    }
    if [ ${#scene_opt[@]} -gt 0 ]; then
      render "$d/scene/scene.obj" "$d/r_scene"
      report "$seed" "$water" scene "$d/r_scene"
    fi
    if [[ " $cases " == *" map "* ]]; then
      enhance=none
      [ "$water" != none ] && enhance=physical
      [ $reuse = 1 ] && [ -s "$d/map/mesh.obj" ] ||
      # shellcheck disable=SC2086
      "$seamesh" -q map "$dive" --poses "$dive/groundtruth.txt" --settings "$dive/settings.yaml" --enhance "$enhance" \
        --out "$d/map" $map_args > "$d/map.log" 2>&1 || { cat "$d/map.log"; exit 1; }
      render "$d/map" "$d/r_map"
      report "$seed" "$water" map "$d/r_map"
    fi
    if [[ " $cases " == *" run "* ]]; then
      [ $reuse = 1 ] && [ -s "$d/run/mesh.obj" ] ||
      # shellcheck disable=SC2086
      "$seamesh" -q run "$dive" --settings "$dive/settings.yaml" --out "$d/run" $map_args > "$d/run.log" 2>&1 || { cat "$d/run.log"; exit 1; }
      render "$d/run" "$d/r_run" --map-trajectory "$d/run/trajectory.tum"
      report "$seed" "$water" run "$d/r_run"
    fi
    first=0
  done
done
