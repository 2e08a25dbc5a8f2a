#!/usr/bin/env bash
# Throughput of the whole system (issue 24): `seamesh run`, sequential unless
# --extra "--realtime", repeated, on a dataset. Prints per run and as medians
# over the runs: wall time and frames per second, CPU time per frame (user +
# sys of the process) and the cores it kept busy (CPU / wall), peak RSS, the
# frames dropped, the latency from arrival to pose, and per stage (enhance,
# track incl. local mapping in sequential mode, map, total) the median, mean
# and 99th percentile ms/frame from timings.csv, with the tracker's time split
# into tracking alone and local mapping (tracking.csv).
#
#   scripts/throughput_bench.sh [--data DIR] [--settings FILE] [--enhance M] [--runs 3] [--frames A:B]
#                               [--extra "ARGS"] [--work DIR] [--seamesh BIN]
#
# Wall and CPU time are of the whole process: loading, every stage, and writing
# the outputs (report and previews included). Run on an otherwise idle
# machine; to compare two binaries, run both here back to back.
set -euo pipefail
source "$(dirname "$0")/bench_args.sh"
enhance=physical
runs=3
work="$(mktemp -d -t seamesh_tpb.XXXXXX)"
while [ $# -gt 0 ]; do
  case "$1" in
    --enhance) enhance="$2" ;;
    *) bench_common_arg "$1" "${2:-}" || { echo "unknown argument '$1' (see the header of $0)" >&2; exit 2; } ;;
  esac
  shift 2
done
bench_common_check
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (Debian package 'time')" >&2; exit 2; }
args=(--enhance "$enhance" "${common_args[@]}")
mkdir -p "$work"
for i in $(seq "$runs"); do
  out="$work/run$i"
  rm -rf "$out"
  /usr/bin/time -f "%e %U %S %M" -o "$out.time" "$seamesh" -q run "$data" --out "$out" "${args[@]}" > "$out.log" 2>&1 \
    || { echo "run $i failed; see $out.log" >&2; tail -3 "$out.log" >&2; exit 1; }
done
python3 - "$work" "$runs" <<'PY'
import csv, json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
def q(v, p):
    v = sorted(v)
    x = p * (len(v) - 1); i = int(x)
    return v[i] + (x - i) * (v[i + 1] - v[i]) if i + 1 < len(v) else v[-1]
rows = []
for i in range(1, runs + 1):
    wall, user, sys_, rss_kb = open(f"{work}/run{i}.time").read().split()
    s = json.load(open(f"{work}/run{i}/summary.json"))
    t = [r for r in csv.DictReader(open(f"{work}/run{i}/timings.csv")) if r["drop"] in ("none", "mapping_behind")]
    n = len(t)
    st = {k: [float(r[k]) for r in t] for k in ("enhance_ms", "track_ms", "map_ms", "total_ms")}
    # tracking.csv splits the tracker's time: the frame's tracking alone, and
    # the local mapping that sequential mode runs inline after it.
    tr = [r for r in csv.DictReader(open(f"{work}/run{i}/tracking.csv")) if r.get("track_ms", "") not in ("", "nan")]
    st["tracking_only_ms"] = [float(r["track_ms"]) for r in tr]
    st["local_mapping_ms"] = [float(r["local_mapping_ms"]) for r in tr]
    lat = [float(r["latency_ms"]) for r in t]
    rows.append(dict(wall=float(wall), fps=n / float(wall), cpu=1e3 * (float(user) + float(sys_)) / n,
                     cores=(float(user) + float(sys_)) / float(wall), dropped=s.get("dropped", 0),
                     lat_med=statistics.median(lat), lat_p99=q(lat, 0.99),
                     rss=int(rss_kb) / 1024, ate=s["ate"]["rmse"] if s["ate"] else float("nan"),
                     **{k + "_" + m: f(v) for k, v in st.items()
                        for m, f in (("med", statistics.median), ("mean", statistics.mean), ("p99", lambda v: q(v, 0.99)))}))
    r = rows[-1]
    print("run %d: wall %.2f s, %.1f fps, CPU %.1f ms/frame (%.2f cores), peak RSS %.0f MB, ATE %.4f m, dropped %d, "
          "total ms/frame median %.2f mean %.2f p99 %.2f"
          % (i, r["wall"], r["fps"], r["cpu"], r["cores"], r["rss"], r["ate"], r["dropped"], r["total_ms_med"],
             r["total_ms_mean"], r["total_ms_p99"]))
med = lambda k: statistics.median(r[k] for r in rows)
print()
print("| wall (s) | fps | CPU ms/frame | cores | peak RSS (MB) | ATE (m) | dropped | latency median / p99 (ms) |")
print("|---|---|---|---|---|---|---|---|")
print("| %.2f | %.1f | %.1f | %.2f | %.0f | %.4f | %g | %.1f / %.1f |" % (med("wall"), med("fps"), med("cpu"), med("cores"),
      med("rss"), med("ate"), med("dropped"), med("lat_med"), med("lat_p99")))
print()
print("| stage | median ms | mean ms | p99 ms |")
print("|---|---|---|---|")
for k in ("enhance_ms", "tracking_only_ms", "local_mapping_ms", "track_ms", "map_ms", "total_ms"):
    print("| %s | %.2f | %.2f | %.2f |" % (k[:-3], med(k + "_med"), med(k + "_mean"), med(k + "_p99")))
PY
