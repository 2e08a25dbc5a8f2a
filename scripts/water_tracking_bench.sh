#!/usr/bin/env bash
# The paper's Table III on our data: full-system ATE with no enhancement, the
# physical and the classic one, on a sequence degraded by every water family
# (docs/water_models.md), Jerlov types and noise seeds.
#
#   scripts/water_tracking_bench.sh [--data DIR] [--families "jaffe revised uwcnn"] [--types "5 7 9"]
#                                   [--seeds "1 2 3"] [--range-scale 2] [--methods "none physical classic"]
#                                   [--work DIR] [--seamesh BIN] [--jobs 2] [--set KEY=VALUE]...
#
# Prints one row per family, type and seed (ATE RMSE after SE(3) alignment, and
# tracked / frames), then the median ATE per family, type and method. --set
# passes a settings override to every run (e.g. Enhance.forward_scatter_rule=ratio). Each run
# is a real `seamesh run` over the whole sequence (about 10 s of 2-core time).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="$root/../shared/data/tum_fr1_rpy_150"
families="jaffe revised uwcnn"
types="5 7 9"
seeds="1 2 3"
scale=2
methods="none physical classic"
work="$(mktemp -d -t seamesh_wtb.XXXXXX)"
seamesh="$root/build/bin/seamesh"
jobs=2
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --families) families="$2"; shift 2 ;;
    --types) types="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --range-scale) scale="$2"; shift 2 ;;
    --methods) methods="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --seamesh) seamesh="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -d "$data" ] || { echo "no dataset at '$data' (--data DIR)" >&2; exit 2; }
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
settings="$root/settings/tum_fr1.yaml"
mkdir -p "$work"
echo "work folder: $work"

# One run: prints "family type seed method ate tracked frames".
one() {
  local fam=$1 type=$2 seed=$3 method=$4 deg="$work/deg_${1}_${2}_s${3}" out="$work/run_${1}_${2}_s${3}_${4}"
  "$seamesh" -q run "$deg" --settings "$settings" --out "$out" --overwrite --enhance "$method" ${sets[@]+"${sets[@]}"} \
    > "$out.log" 2>&1 ||
    { echo "$fam $type $seed $method FAILED"; return; }
  local ate tracked frames
  ate=$(tr -d ' \n' < "$out/summary.json" | sed -n 's/.*"ate":{[^}]*"rmse":\([0-9.eE+-]*\).*/\1/p')
  tracked=$(tr -d ' \n' < "$out/summary.json" | sed -n 's/.*"tracked":\([0-9]*\).*/\1/p')
  frames=$(tr -d ' \n' < "$out/summary.json" | sed -n 's/.*"frames":\([0-9]*\).*/\1/p')
  echo "$fam $type $seed $method ${ate:-nan} $tracked $frames"
}

results="$work/results.txt"
: > "$results"
for fam in $families; do
  for type in $types; do
    for seed in $seeds; do
      "$seamesh" -q degrade "$data" --water "$type" --model "$fam" --range-scale "$scale" --seed "$seed" \
        --out "$work/deg_${fam}_${type}_s${seed}" --overwrite > /dev/null
      n=0
      for m in $methods; do
        one "$fam" "$type" "$seed" "$m" >> "$results" &
        n=$((n + 1))
        if [ "$n" -ge "$jobs" ]; then wait; n=0; fi
      done
      wait
    done
  done
done

echo
echo "family type seed method ATE_m tracked/frames"
sort -k1,1 -k2,2n -k3,3n -k4,4 "$results" | awk '{printf "%-8s %-4s %-4s %-9s %s %s/%s\n", $1, $2, $3, $4, $5, $6, $7}'
echo
echo "median ATE (m) over seeds, with the fewest frames tracked in any seed:"
awk -v methods="$methods" '
  { key = $1 " " $2; v[key, $4] = v[key, $4] " " $5; if (!((key, $4) in mn) || $6 < mn[key, $4]) mn[key, $4] = $6; n[key, $4]++; keys[key] = 1; fr = $7 }
  function median(s,   a, k, i, j, t) { k = split(s, a, " "); for (i = 1; i <= k; i++) for (j = i + 1; j <= k; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
    return k % 2 ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2 }
  END { m = split(methods, ms, " "); printf "%-14s", "family type"; for (i = 1; i <= m; i++) printf "%22s", ms[i]; printf "\n";
    for (key in keys) { printf "%-14s", key; for (i = 1; i <= m; i++) printf "%14.4f (%3d/%d)", median(v[key, ms[i]]), mn[key, ms[i]], fr; printf "\n" } }' "$results" | sort
