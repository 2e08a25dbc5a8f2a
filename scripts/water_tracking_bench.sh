#!/usr/bin/env bash
# The paper's Table III on our data: full-system ATE with no enhancement, the
# physical and the classic one, on a sequence degraded by every water family
# (docs/water_models.md), Jerlov types and noise seeds.
#
#   scripts/water_tracking_bench.sh [--data DIR] [--families "jaffe revised uwcnn"] [--types "5 7 9"]
#                                   [--seeds "1 2 3"] [--range-scale 2] [--methods "none physical classic"]
#                                   [--work DIR] [--seamesh BIN] [--jobs 2] [--set KEY=VALUE]...
#
# Prints one row per family, type and seed (ATE RMSE after SE(3) alignment,
# tracked / frames, and with `none` among the methods the ATE over only the
# frames none tracked), then the median ATE per family, type and method, and
# the median over none's frames. --set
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

# ATE of each other method's run over only the frames the `none` run of the
# same cell tracked (its trajectory cut to none's stamps, aligned on those):
# where `none` loses the hard stretches, the two RMSEs cover different frames.
# One line per method: "same FAM TYPE SEED METHOD ATE".
on_none_frames() {
  local fam=$1 type=$2 seed=$3 base="$work/run_${1}_${2}_s${3}" m cut ate
  [ -f "${base}_none/trajectory.tum" ] || return 0
  for m in $methods; do
    [ "$m" = none ] && continue
    [ -f "${base}_$m/trajectory.tum" ] || continue
    cut="${base}_$m.on_none.tum"
    awk 'NR == FNR { if ($1 !~ /^#/) s[sprintf("%.4f", $1)] = 1; next } $1 ~ /^#/ || (sprintf("%.4f", $1) in s)' \
      "${base}_none/trajectory.tum" "${base}_$m/trajectory.tum" > "$cut"
    ate=$("$seamesh" -q eval ate "$cut" "$work/deg_${fam}_${type}_s${seed}/groundtruth.txt" --json "$cut.json" > /dev/null 2>&1 &&
      tr -d ' \n' < "$cut.json" | sed -n 's/.*"rmse":\([0-9.eE+-]*\).*/\1/p')
    echo "same $fam $type $seed $m ${ate:-nan}"
  done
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
      on_none_frames "$fam" "$type" "$seed" >> "$results"
    done
  done
done

echo
echo "family type seed method ATE_m tracked/frames ATE_m_on_none's_frames"
grep -v '^same ' "$results" | sort -k1,1 -k2,2n -k3,3n -k4,4 | while read -r f t s m a tr fr; do
  same=$(awk -v f="$f" -v t="$t" -v s="$s" -v m="$m" '$1 == "same" && $2 == f && $3 == t && $4 == s && $5 == m { print $6 }' "$results")
  printf "%-8s %-4s %-4s %-9s %s %s/%s %s\n" "$f" "$t" "$s" "$m" "$a" "$tr" "$fr" "${same:--}"
done
echo
echo "median ATE (m) over seeds, with the fewest frames tracked in any seed:"
# The median of a space-separated list, shared by both summaries.
median_fn='function median(s,   a, k, i, j, t) { k = split(s, a, " "); for (i = 1; i <= k; i++) for (j = i + 1; j <= k; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
  return k % 2 ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2 }
'
grep -v '^same ' "$results" | awk -v methods="$methods" "$median_fn"'
  { key = $1 " " $2; v[key, $4] = v[key, $4] " " $5; if (!((key, $4) in mn) || $6 < mn[key, $4]) mn[key, $4] = $6; n[key, $4]++; keys[key] = 1; fr = $7 }
  END { m = split(methods, ms, " "); printf "%-14s", "family type"; for (i = 1; i <= m; i++) printf "%22s", ms[i]; printf "\n";
    for (key in keys) { printf "%-14s", key; for (i = 1; i <= m; i++) printf "%14.4f (%3d/%d)", median(v[key, ms[i]]), mn[key, ms[i]], fr; printf "\n" } }' | sort
if grep -q '^same ' "$results"; then
  echo
  echo "median ATE (m) over seeds, on the frames the none run of each seed tracked:"
  awk "$median_fn"'$1 == "same" { key = $2 " " $3; v[key, $5] = v[key, $5] " " $6; keys[key] = 1; ms[$5] = 1 }
    END { for (key in keys) { printf "%-14s", key; for (m in ms) printf "  %s %.4f", m, median(v[key, m]); printf "\n" } }' "$results" | sort
fi
