#!/usr/bin/env bash
# Live mode against the offline run (issue 27): `seamesh run --realtime` at
# playback rates R (R times faster than recorded, standing in for a slower
# computer), repeated, against the sequential run on the same data.
#
#   scripts/realtime_bench.sh [--data DIR] [--settings FILE] [--rates "1 1.5 2 3"] [--runs 5]
#                             [--methods "none physical"] [--frames A:B] [--extra "ARGS"] [--work DIR]
#                             [--seamesh BIN]
#
# --extra passes run arguments to every run, sequential and live: with
# --extra "--drop-every 3" both track the same frames (every third dropped),
# so the rows compare live and offline tracking on the same frame subset.
#
# Prints one row per run, then per method and rate the medians over the runs:
# ATE RMSE (SE(3)), its ratio to the sequential run, frames with a pose, drops
# by reason (before tracking: tracking_behind; meshing: mapping_behind), frames
# lost (tracking failed), and latency from frame arrival to pose (median and
# 99th percentile). Runs one at a time: real-time figures need the machine.
set -euo pipefail
source "$(dirname "$0")/bench_args.sh"
rates="1 1.5 2 3"
runs=5
methods="none physical"
work="$(mktemp -d -t seamesh_rtb.XXXXXX)"
while [ $# -gt 0 ]; do
  case "$1" in
    --rates) rates="$2" ;;
    --methods) methods="$2" ;;
    *) bench_common_arg "$1" "${2:-}" || { echo "unknown argument '$1' (see the header of $0)" >&2; exit 2; } ;;
  esac
  shift 2
done
bench_common_check
extra=("${common_args[@]}")

run_one() {  # label, then run arguments
  local label="$1"; shift
  local out="$work/$label"
  rm -rf "$out"
  if ! "$seamesh" -q run "$data" --out "$out" "${extra[@]}" "$@" > "$out.log" 2>&1; then
    echo "run $label failed; see $out.log" >&2
    tail -3 "$out.log" >&2
    exit 1
  fi
  echo "$out"
}

mkdir -p "$work"
list="$work/runs.txt"
: > "$list"
for m in $methods; do
  o="$(run_one "$m-seq" --enhance "$m")" || exit 1
  echo "$m sequential $o" >> "$list"
  for r in $rates; do
    for i in $(seq "$runs"); do
      o="$(run_one "$m-r$r-$i" --enhance "$m" --realtime --set "Pipeline.rate=$r")" || exit 1
      echo "$m $r $o" >> "$list"
    done
  done
done

python3 - "$list" <<'PY'
import json, statistics, sys
rows = []
for line in open(sys.argv[1]):
    method, rate, out = line.split()
    s = json.load(open(out + "/summary.json"))
    ate = s["ate"]["rmse"] if s["ate"] else float("nan")
    # Binaries from before the drop reasons and latency (for a before/after) have only the totals.
    d = s.get("drops", {"tracking_behind": s["dropped"], "mapping_behind": s.get("map_dropped", 0)})
    lat = s.get("latency_ms", {"median": float("nan"), "p99": float("nan")})
    rows.append(dict(method=method, rate=rate, ate=ate, frames=s["frames"], tracked=s["tracked"], lost=s["lost"],
                     behind=d["tracking_behind"], mapping=d["mapping_behind"], lat=lat["median"], p99=lat["p99"],
                     wall=s["wall_s"]))
print("%-9s %-10s %8s %9s %6s %7s %8s %5s %8s %8s" % ("method", "rate", "ATE m", "tracked", "lost", "behind",
                                                       "mapping", "", "lat ms", "p99 ms"))
for r in rows:
    print("%-9s %-10s %8.4f %4d/%-4d %6d %7d %8d %5s %8.1f %8.1f" % (r["method"], r["rate"], r["ate"], r["tracked"],
          r["frames"], r["lost"], r["behind"], r["mapping"], "", r["lat"], r["p99"]))
print()
print("medians over the runs of each rate; ratio = median ATE / sequential ATE")
print("| method | rate | runs | ATE (m) | ratio | with a pose | lost | dropped before tracking | meshing dropped | latency median (ms) | latency p99 (ms) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
med = statistics.median
for m in dict.fromkeys(r["method"] for r in rows):
    seq = [r for r in rows if r["method"] == m and r["rate"] == "sequential"][0]
    for rate in dict.fromkeys(r["rate"] for r in rows if r["method"] == m):
        g = [r for r in rows if r["method"] == m and r["rate"] == rate]
        a = med(x["ate"] for x in g)
        print("| %s | %s | %d | %.4f | %.2f | %.1f %% | %g | %g | %g | %.1f | %.1f |" % (
            m, rate, len(g), a, a / seq["ate"], 100 * med(x["tracked"] / x["frames"] for x in g),
            med(x["lost"] for x in g), med(x["behind"] for x in g), med(x["mapping"] for x in g),
            med(x["lat"] for x in g), med(x["p99"] for x in g)))
PY
