#!/usr/bin/env bash
# Rebuilds the shipped place-recognition vocabulary, data/vocabulary/seamesh_orb.vocab
# (how and why: docs/vocabulary.md), from the real underwater images in
# ../shared/data/underwater and a few synthetic dives made here by `seamesh synth`.
#
#   scripts/train_vocabulary.sh [--data DIR] [--out FILE] [--work DIR] [--seamesh BIN]
#                               [--k 10] [--levels 4] [--seed 1] [--every 3]
#
# Never add an evaluation sequence (tum_fr1_rpy_150 or any held-out dive) to the
# training set. u45 is left out on purpose: the tests use it as held-out real
# underwater images. The same inputs, k, levels and seed give the same file.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="$root/../shared/data"
out="$root/data/vocabulary/seamesh_orb.vocab"
work="$(mktemp -d -t seamesh_vocab.XXXXXX)"
seamesh="$root/build/bin/seamesh"
k=10
levels=4
seed=1
every=3
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seamesh) seamesh="$2"; shift 2 ;;
    --k) k="$2"; shift 2 ;;
    --levels) levels="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --every) every="$2"; shift 2 ;;
    *) echo "unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
uw="$data/underwater"
for d in uieb90/raw uieb90/reference euvp23/raw euvp23/reference; do
  [ -d "$uw/$d" ] || { echo "no folder '$uw/$d' (--data DIR)" >&2; exit 2; }
done
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
mkdir -p "$work"

# Synthetic dives: different scenes (seeds), paths and water; 120 frames at 5 fps
# (0.1 m apart at the default 0.5 m/s), every Nth kept, so the frames differ.
# "seed path water"
dives=("11 loop none" "12 lawnmower 3" "13 line 7" "14 loop 5" "15 lawnmower IB")
images=()
for dive in "${dives[@]}"; do
  read -r s path water <<<"$dive"
  dir="$work/synth_${s}_${path}_${water}"
  if [ ! -f "$dir/rgb.txt" ]; then
    "$seamesh" -q synth --out "$dir" --frames 120 --fps 5 --seed "$s" --path "$path" --water "$water"
  fi
  i=0
  for f in "$dir"/rgb/*.png; do
    if [ $((i % every)) -eq 0 ]; then images+=("$f"); fi
    i=$((i + 1))
  done
done
echo "training on $(find "$uw/uieb90" "$uw/euvp23" -name '*.png' -o -name '*.jpg' | wc -l) real underwater images and ${#images[@]} synthetic frames"
mkdir -p "$(dirname "$out")"
"$seamesh" vocab train "$uw/uieb90/raw" "$uw/uieb90/reference" "$uw/euvp23/raw" "$uw/euvp23/reference" \
  "${images[@]}" --out "$out" --k "$k" --levels "$levels" --seed "$seed"
"$seamesh" vocab info "$out"
