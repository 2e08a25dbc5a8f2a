#!/usr/bin/env bash
# Long-dive benchmark (issue 19): one `seamesh run` over thousands of frames
# that revisit the same area, as a survey does. Prints, for each block of
# frames, the resident set (largest in the block, MB), the per-frame medians
# of tracking (with local mapping), mapping and the total (ms), the keyframes
# made and the mesh size; then the peak RSS, the growth of RSS and of the mesh
# per 1,000 frames after the first pass, the window's size in the last block
# against the first, and the last block's medians over the second block's
# (the flat-cost figures).
#
#   scripts/long_dive_bench.sh [--frames 10000] [--block 1000] [--data DIR --settings FILE]
#                              [--render 1500] [--path survey] [--passes 2] [--enhance M] [--extra "ARGS"]
#                              [--work DIR] [--seamesh BIN]
#
# Without --data, a dive of --render frames is rendered by `seamesh synth`
# (640x480, clear water; --path survey: --passes lawnmowers over one area,
# flown back and forth, each odd pass on the lines between the tracks; or
# --path lawnmower, one pass) and replayed back and forth to --frames frames
# (scripts/replay_dataset.py): rendering 10,000 frames would take longer
# than running them. --render equal to --frames renders the whole dive (no
# replay). With --data (a TUM-layout folder, e.g.
# ../shared/data/tum_fr1_rpy_150) the real frames are replayed the same way.
# Run on an otherwise idle machine.
set -euo pipefail
source "$(dirname "$0")/bench_args.sh"
data=""
settings=""
total=10000
block=1000
render=1500
path=survey
passes=2
enhance=none
work="$(mktemp -d -t seamesh_ldb.XXXXXX)"
while [ $# -gt 0 ]; do
  case "$1" in
    --frames) total="$2" ;;
    --block) block="$2" ;;
    --render) render="$2" ;;
    --path) path="$2" ;;
    --passes) passes="$2" ;;
    --enhance) enhance="$2" ;;
    --runs) echo "--runs: this benchmark makes one run" >&2; exit 2 ;;
    *) bench_common_arg "$1" "${2:-}" || { echo "unknown argument '$1' (see the header of $0)" >&2; exit 2; } ;;
  esac
  shift 2
done
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (Debian package 'time')" >&2; exit 2; }
mkdir -p "$work"
if [ -z "$data" ]; then
  # One folder per dive, so a --work kept from another path or length is not reused for this one.
  synth_args=(--path "$path")
  name="$path"
  if [ "$path" = survey ]; then
    synth_args+=(--passes "$passes")
    name="$path$passes"
  fi
  data="$work/dive_${name}_$render"
  if [ ! -f "$data/rgb.txt" ]; then
    echo "rendering a $render-frame $path dive (${synth_args[*]}) into $data ..." >&2
    "$seamesh" -q synth --out "$data" --frames "$render" "${synth_args[@]}" >&2
  fi
  [ -n "$settings" ] || settings="$data/settings.yaml"
fi
[ -d "$data" ] || { echo "no dataset at '$data' (--data DIR)" >&2; exit 2; }
[ -n "$settings" ] || settings="$root/settings/tum_fr1.yaml"
long="$work/long"
rm -rf "$long"
python3 "$root/scripts/replay_dataset.py" "$data" "$long" --frames "$total" >&2
out="$work/run"
rm -rf "$out"
args=(--settings "$settings" --enhance "$enhance")
# shellcheck disable=SC2206
[ -n "$extra_args" ] && args+=($extra_args)
echo "running $total frames ..." >&2
/usr/bin/time -f "%e %M" -o "$out.time" "$seamesh" -q run "$long" --out "$out" "${args[@]}" > "$out.log" 2>&1 \
  || { echo "run failed; see $out.log" >&2; tail -3 "$out.log" >&2; exit 1; }
python3 - "$out" "$block" <<'PY'
import csv, json, statistics, sys
out, block = sys.argv[1], int(sys.argv[2])
wall, peak_kb = open(out + ".time").read().split()
timing = {int(r["frame"]): r for r in csv.DictReader(open(out + "/timings.csv"))}
track = {int(r["frame"]): r for r in csv.DictReader(open(out + "/tracking.csv"))}
mapping = {int(r["frame"]): r for r in csv.DictReader(open(out + "/mapping.csv"))}
s = json.load(open(out + "/summary.json"))
n = max(timing) + 1
med = lambda v: statistics.median(v) if v else float("nan")
print("| frames | RSS max (MB) | tracking median (ms) | mapping median (ms) | total median (ms) | keyframes made | window triangles median | mesh triangles |")
print("|---|---|---|---|---|---|---|---|")
blocks = []
kfs = 0
for b0 in range(0, n, block):
    fr = [f for f in range(b0, min(n, b0 + block)) if f in timing and timing[f]["drop"] == "none"]
    rss = [float(timing[f]["rss_mb"]) for f in fr if float(timing[f]["rss_mb"]) > 0]
    tr = [float(timing[f]["track_ms"]) for f in fr]
    mp = [float(mapping[f]["time_ms"]) for f in fr if f in mapping]
    tot = [float(timing[f]["total_ms"]) for f in fr]
    kfs += sum(1 for f in fr if f in track and int(track[f]["keyframe"]) >= 0)
    win = [int(mapping[f]["window_triangles"]) for f in fr if f in mapping]
    tris = max((int(mapping[f]["triangles"]) for f in fr if f in mapping), default=0)
    blocks.append(dict(rss=max(rss, default=float("nan")), track=med(tr), map=med(mp), total=med(tot),
                       win=med(win) if win else 0, tris=tris))
    print("| %d-%d | %.0f | %.2f | %.2f | %.2f | %d | %d | %d |" % (b0, b0 + len(fr) - 1, blocks[-1]["rss"], med(tr), med(mp), med(tot), kfs,
                                                              med(win) if win else 0, tris))
print()
ate = s["ate"]["rmse"] if s.get("ate") else float("nan")
print("wall %.1f s, peak RSS %.0f MB (process, outputs included), ATE %.4f m, %d keyframes alive at the end, mesh %d vertices / %d triangles"
      % (float(wall), int(peak_kb) / 1024, ate, s["keyframes"], s["mesh"]["vertices"], s["mesh"]["triangles"]))
if len(blocks) >= 3:
    growth = (blocks[-1]["rss"] - blocks[1]["rss"]) / ((len(blocks) - 2) * block / 1000)
    print("RSS growth from block 2 to the last: %.1f MB per 1,000 frames" % growth)
    print("mesh growth from block 2 to the last: %.0f triangles per 1,000 frames; window triangles median, last block / first: %.2fx"
          % ((blocks[-1]["tris"] - blocks[1]["tris"]) / ((len(blocks) - 2) * block / 1000),
             blocks[-1]["win"] / max(blocks[0]["win"], 1)))
    print("last block / block 2: tracking %.2fx, mapping %.2fx, total %.2fx"
          % (blocks[-1]["track"] / blocks[1]["track"], blocks[-1]["map"] / blocks[1]["map"], blocks[-1]["total"] / blocks[1]["total"]))
PY
