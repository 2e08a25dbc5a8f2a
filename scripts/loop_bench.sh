#!/usr/bin/env bash
# Loop-closure benchmark (issue 21): ATE with and without loop closing on a
# long synthetic survey that comes back over its start, false loops (the
# precision target) on it, on a lawnmower over a uniform seabed (repeated
# structure) and on a real sequence, and the mesh where the loop meets.
#
#   scripts/loop_bench.sh [--frames 2000] [--fps 10] [--speed 1.0] [--laps 2] [--water 7] [--path loop]
#                         [--uniform-frames 900] [--real DIR] [--real-settings FILE] [--skip CASES]
#                         [--eval-every 10] [--extra "ARGS"] [--work DIR] [--seamesh BIN]
#                         [--modes "false true"] [--realtime] [--window 50]
#
# Cases (each a `seamesh synth` sequence, rendered once into --work, or a real one):
#   survey   --path (loop: --laps laps) of --frames frames at --fps and --speed m/s in Jerlov --water:
#            at the defaults 200 m of path, the second lap over the first
#   uniform  a lawnmower of --uniform-frames frames over `--seabed uniform` (one texture tile repeated,
#            no rocks or markers), same fps, speed and water
#   real     --real (default ../shared/data/tum_fr1_rpy_150) with --real-settings (settings/tum_fr1.yaml)
# --skip "uniform real" leaves cases out.
#
# Each case is run twice, `--set Tracking.loop_closing=false` and `=true`
# (when this build has no such key, once, without it: the tracker of today).
# Per run it prints the ATE RMSE (summary.json, SE(3)-aligned), the loops and
# merges of summary.json's loop_closing, the false closures and the recall,
# all judged on the ground-truth poses of a closure's `frame` and `matched_frame`:
#   their views OVERLAP when, on a synthetic seabed (z-up world, seabed near
#   z = 0), at least 30 % of the first view's seabed (a 5x5 grid of rays hit
#   with z = 0) lies in the second image; on other data (no known surface),
#   when the camera centres are at most 1.5 m and the optical axes at most 60
#   degrees apart. A closure whose views do not overlap is FALSE. A REVISIT is
#   a maximal run of frames whose view overlaps a frame's at least 20 s
#   earlier; recall = revisits holding a true closure / revisits.
# For the survey it also prints the mesh target: `seamesh eval map` median
# depth error at the revisited frames against the frames not revisited
# (their ratio must be at most 1.2), from eval map's per-view figures
# (`--render-frames LIST`, or the older `--frames LIST`, when eval map has
# it, else every --eval-every-th frame).
# --modes picks the Tracking.loop_closing values run (default both).
#
# --realtime runs `seamesh run --realtime` (the closer in its own thread,
# beside tracking; the real-time target: during a closure no frame's
# tracking time exceeds 2x the median). Per run it then also prints, from
# tracking.csv and summary.json, the median track_ms over the run, the
# largest track_ms during each closure (from --window frames before the
# closure's frame to --window frames after its global BA ended, or after the
# frame tracking.csv's event column marks, which is when the run saw the
# closure finish), and their ratio (target: at most 2); as a control for a
# loaded machine, the largest track_ms over as many frames just before that
# span, against the median; and the closer's own figure, the longest it held
# the map lock at a stretch, wall and CPU time (from the run's log).
# Ends with a summary table. Run on an otherwise idle machine.
set -euo pipefail
source "$(dirname "$0")/bench_args.sh"
frames_n=2000
fps=10
speed=1.0
laps=2
water=7
path=loop
uniform_frames=900
real="$root/../shared/data/tum_fr1_rpy_150"
real_settings="$root/settings/tum_fr1.yaml"
skip=""
eval_every=10
modes_arg=""
realtime=0
window=50
work="$(mktemp -d -t seamesh_loop.XXXXXX)"
while [ $# -gt 0 ]; do
  case "$1" in
    --realtime) realtime=1; shift; continue ;;
    --modes) modes_arg="$2" ;;
    --window) window="$2" ;;
    --frames) frames_n="$2" ;;
    --fps) fps="$2" ;;
    --speed) speed="$2" ;;
    --laps) laps="$2" ;;
    --water) water="$2" ;;
    --path) path="$2" ;;
    --uniform-frames) uniform_frames="$2" ;;
    --real) real="$2" ;;
    --real-settings) real_settings="$2" ;;
    --skip) skip="$2" ;;
    --eval-every) eval_every="$2" ;;
    --data | --settings | --runs) echo "$1: this benchmark makes its own cases (see --real, --real-settings)" >&2; exit 2 ;;
    *) bench_common_arg "$1" "${2:-}" || { echo "unknown argument '$1' (see the header of $0)" >&2; exit 2; } ;;
  esac
  shift 2
done
[ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
mkdir -p "$work"
skipped() { case " $skip " in *" $1 "*) return 0 ;; *) return 1 ;; esac; }

# Whether this build knows Tracking.loop_closing (the loop closer's key).
if "$seamesh" -q settings --defaults 2>/dev/null | grep "Tracking.loop_closing" > /dev/null; then
  modes="${modes_arg:-false true}"
else
  modes="none"
  echo "note: this seamesh has no Tracking.loop_closing key (loop closer not merged): one run per case, without loop closing" >&2
fi
# Whether eval map takes --render-frames LIST (per-frame evaluation; older
# builds named it --frames).
frames_opt=--render-frames
"$seamesh" eval map --help 2>&1 | grep -q -- "--render-frames" || frames_opt=--frames
if "$seamesh" eval map --help 2>&1 | grep -q -- "$frames_opt"; then eval_frames=1; else
  eval_frames=0
  echo "note: this seamesh's eval map has no --frames option: the mesh figures use every ${eval_every}th frame's per-view figures" >&2
fi

synth() {  # synth NAME ARGS...: renders once into $work/NAME
  local name="$1"
  shift
  if [ ! -f "$work/$name/rgb.txt" ]; then
    echo "rendering $name ..." >&2
    "$seamesh" -q synth --out "$work/$name" "$@" >&2
  fi
}

cases=()
if ! skipped survey; then
  printf '%%YAML:1.0\nSynth.loop_laps: %s\n' "$laps" > "$work/survey.yaml"
  synth survey --settings "$work/survey.yaml" --frames "$frames_n" --fps "$fps" --speed "$speed" --water "$water" \
    --path "$path"
  cases+=("survey|$work/survey|$work/survey/settings.yaml")
fi
if ! skipped uniform; then
  synth uniform --frames "$uniform_frames" --fps "$fps" --speed "$speed" --water "$water" --path lawnmower \
    --seabed uniform
  cases+=("uniform|$work/uniform|$work/uniform/settings.yaml")
fi
if ! skipped real; then
  [ -d "$real" ] || { echo "no real sequence at '$real' (--real DIR, or --skip real)" >&2; exit 2; }
  cases+=("real|$real|$real_settings")
fi

# The closures, false ones, revisits and recall of one run, as one line of key=value.
closure_check() {  # closure_check DATA SETTINGS OUT
  python3 - "$1" "$2" "$3" <<'PY'
import bisect, csv, json, math, os, sys
data, settings, out = sys.argv[1], sys.argv[2], sys.argv[3]
MAX_DIST_M, MAX_ANGLE_DEG, MIN_GAP_S, MIN_OVERLAP = 1.5, 60.0, 20.0, 0.3

def rot(qx, qy, qz, qw):  # R_world_cam, rows
    return ((1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
            (2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
            (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)))

gt, synthetic = [], False
for line in open(os.path.join(data, "groundtruth.txt")):
    synthetic |= line.startswith("#") and "seamesh synth" in line
    v = line.split()
    if not v or v[0].startswith("#"):
        continue
    t, x, y, z, qx, qy, qz, qw = map(float, v[:8])
    gt.append((t, (x, y, z), rot(qx, qy, qz, qw)))
gt.sort()
stamps = [g[0] for g in gt]
cam = {}
for line in open(settings):
    k, _, v = line.partition(":")
    if k.strip() in ("Camera.fx", "Camera.fy", "Camera.cx", "Camera.cy", "Camera.width", "Camera.height"):
        cam[k.strip()[7:]] = float(v.split()[0])

def gt_at(stamp):
    i = bisect.bisect_left(stamps, stamp)
    best = min((j for j in (i - 1, i) if 0 <= j < len(gt)), key=lambda j: abs(stamps[j] - stamp))
    return gt[best] if abs(stamps[best] - stamp) < 0.05 else None

def ground_points(p):  # a 5x5 grid of the image's rays hitting the seabed plane z = 0 (synthetic world: z up)
    pts = []
    for i in range(5):
        for j in range(5):
            u, v = cam["width"] * (i + 0.5) / 5, cam["height"] * (j + 0.5) / 5
            d_cam = ((u - cam["cx"]) / cam["fx"], (v - cam["cy"]) / cam["fy"], 1.0)
            d = [sum(p[2][r][k] * d_cam[k] for k in range(3)) for r in range(3)]
            if d[2] < -1e-6:
                s = -p[1][2] / d[2]
                pts.append([p[1][r] + s * d[r] for r in range(3)])
    return pts

def seen_by(p, pts):  # fraction of world points inside camera p's image
    if not pts:
        return 0.0
    n = 0
    for w in pts:
        rel = [w[r] - p[1][r] for r in range(3)]
        c = [sum(p[2][r][k] * rel[r] for r in range(3)) for k in range(3)]  # R^T (w - t)
        if c[2] > 0.1:
            u, v = cam["fx"] * c[0] / c[2] + cam["cx"], cam["fy"] * c[1] / c[2] + cam["cy"]
            n += 0 <= u < cam["width"] and 0 <= v < cam["height"]
    return n / len(pts)

def overlap(a, b):
    """Whether the views of gt poses a and b overlap: on a synthetic seabed, at least 30 % of a's
    view of the seabed plane lies in b's image; elsewhere (no known surface) the centres are at most
    1.5 m and the optical axes at most 60 degrees apart. Returns (verdict, what)."""
    if synthetic and cam:
        f = seen_by(b, ground_points(a))
        return f >= MIN_OVERLAP, "%.0f %% of the view shared" % (100 * f)
    d = math.dist(a[1], b[1])
    c = sum(a[2][r][2] * b[2][r][2] for r in range(3))
    ang = math.degrees(math.acos(max(-1.0, min(1.0, c))))
    return d <= MAX_DIST_M and ang <= MAX_ANGLE_DEG, "%.2f m, %.0f deg apart" % (d, ang)

frame_stamp = {int(r["frame"]): float(r["stamp"]) for r in csv.DictReader(open(os.path.join(out, "timings.csv")))}
summary = json.load(open(os.path.join(out, "summary.json")))
lc = summary.get("loop_closing") or {}
closures = lc.get("closures") or []
false_n, true_frames, unknown = 0, [], 0
for c in closures:
    stamp = c.get("stamp")
    q = gt_at(stamp if isinstance(stamp, (int, float)) else frame_stamp.get(c.get("frame"), float("nan")))
    m = gt_at(frame_stamp.get(c.get("matched_frame"), float("nan")))
    if q is None or m is None:
        unknown += 1
        continue
    ok, what = overlap(q, m)
    if ok:
        true_frames.append(c.get("frame"))
    else:
        false_n += 1
        print("false %s at frame %s -> %s: %s" % (c.get("kind"), c.get("frame"), c.get("matched_frame"), what), file=sys.stderr)

# Revisits over the frames the run saw (every STEP-th, for speed), from ground truth.
STEP = max(1, len(frame_stamp) // 400)
seen = sorted(f for f in frame_stamp if gt_at(frame_stamp[f]) is not None)[::STEP]
poses = [(f, gt_at(frame_stamp[f])) for f in seen]
revisited = []
for i, (f, p) in enumerate(poses):
    for g, r in poses[:i]:
        if p[0] - r[0] < MIN_GAP_S:
            break
        if overlap(p, r)[0]:
            revisited.append(f)
            break
runs = []
for f in revisited:
    if runs and f - runs[-1][1] <= 3 * STEP:
        runs[-1][1] = f
    else:
        runs.append([f, f])
hit = sum(1 for a, b in runs if any(t is not None and a - 3 * STEP <= t <= b + 3 * STEP for t in true_frames))
ate = (summary.get("ate") or {}).get("rmse", float("nan"))
# Frames tracking.csv marks with a loop or merge event (its last column; absent before loop closing).
events = sum(1 for r in csv.DictReader(open(os.path.join(out, "tracking.csv"))) if r.get("event") in ("loop", "merge"))
print("ate=%.4f loops=%d merges=%d closures=%d events=%d false=%d unchecked=%d revisits=%d recalled=%d revisited_n=%d enabled=%s revisited_frames=%s"
      % (ate, lc.get("loops", 0), lc.get("merges", 0), len(closures), events, false_n, unknown, len(runs), hit, len(revisited) * STEP,
         lc.get("enabled", "n/a"), ",".join(str(f) for a, b in runs for f in range(a, b + 1))))
PY
}

# The mesh target on one run: median of eval map's per-view depth errors at
# revisited frames and at the others.
mesh_check() {  # mesh_check DATA SETTINGS OUT REVISITED_LIST
  local data="$1" settings="$2" out="$3" revisited="$4" json="$3/eval_map.json"
  local sel=(--every "$eval_every")
  if [ "$eval_frames" = 1 ]; then
    # The revisited frames and as many others, evenly spread.
    local list
    list=$(python3 - "$out/timings.csv" "$revisited" <<'PY'
import csv, sys
frames = [int(r["frame"]) for r in csv.DictReader(open(sys.argv[1]))]
rev = set(int(f) for f in sys.argv[2].split(",") if f)
rev_l = sorted(rev)[::2]
others = [f for f in frames if all(abs(f - r) > 30 for r in rev)]
step = max(1, len(others) // max(1, len(rev_l)))
print(",".join(str(f) for f in sorted(rev_l + others[::step])))
PY
)
    sel=("$frames_opt" "$list")
  fi
  local mesh="$out/mesh.obj"
  [ -f "$mesh" ] || mesh="$out/mesh.ply"
  "$seamesh" -q eval map "$data" --settings "$settings" --poses "$out/trajectory.tum" --mesh "$mesh" \
    "${sel[@]}" --json "$json" > "$out/eval_map.log" 2>&1 \
    || { echo "mesh=eval-map-failed"; tail -2 "$out/eval_map.log" >&2; return 0; }
  python3 - "$json" "$revisited" <<'PY'
import json, statistics, sys
j = json.load(open(sys.argv[1]))
rev = set(int(f) for f in sys.argv[2].split(",") if f)
per = j["fidelity"].get("per_view", [])
near = lambda f: any(abs(f - r) <= 2 for r in rev)
a = [v["median_depth_err_cm"] for v in per if near(v["frame"]) and v.get("median_depth_err_cm") is not None]
b = [v["median_depth_err_cm"] for v in per if not near(v["frame"]) and v.get("median_depth_err_cm") is not None]
med = lambda v: statistics.median(v) if v else float("nan")
ratio = med(a) / med(b) if a and b and med(b) > 0 else float("nan")
print("depth_revisited_cm=%.3f depth_other_cm=%.3f views_revisited=%d views_other=%d ratio=%.2f" % (med(a), med(b), len(a), len(b), ratio))
PY
}

# Real-time mode: tracking time around each closure against the median.
realtime_check() {  # realtime_check OUT LOG WINDOW
  python3 - "$1" "$2" "$3" <<'PY'
import csv, json, math, os, re, statistics, sys
out, log_path, window = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = list(csv.DictReader(open(os.path.join(out, "tracking.csv"))))
ms = {int(r["frame"]): float(r["track_ms"]) for r in rows if r.get("track_ms") not in (None, "")}
stamps = sorted(float(r["stamp"]) for r in rows)
dt = statistics.median(b - a for a, b in zip(stamps, stamps[1:])) if len(stamps) > 1 else 0.1
med = statistics.median(ms.values()) if ms else float("nan")
closures = (json.load(open(os.path.join(out, "summary.json"))).get("loop_closing") or {}).get("closures") or []
marked = [int(r["frame"]) for r in rows if r.get("event") in ("loop", "merge")]
last = max(ms) if ms else 0
worst, at, control, per = 0.0, -1, 0.0, []
for c in closures:
    # The span of the correction: WINDOW frames before the closure's keyframe
    # to WINDOW frames after its global BA ended (time_ms + global_ba_ms later),
    # or after the frame tracking.csv marks (whichever is later).
    start = c["frame"] - window
    end = c["frame"] + int(math.ceil((c.get("time_ms", 0) + c.get("global_ba_ms", 0)) / 1000.0 / dt)) + window
    end = max([end] + [m + window for m in marked if m >= c["frame"]])
    span = {f: v for f, v in ms.items() if start <= f <= end}
    f = max(span, key=span.get) if span else -1
    # A control: the same number of frames just before the span.
    before = [v for g, v in ms.items() if start - (end - start) <= g < start]
    per.append("%d-%d:%.1f@%d" % (start, min(end, last), span.get(f, float("nan")), f))
    if span and span[f] > worst:
        worst, at = span[f], f
    control = max([control] + before)
log = open(log_path).read()
holds = re.findall(r"held the map lock at most ([0-9.]+) ms at a stretch \(([^;]*); at most ([0-9.]+) ms of CPU", log)
ratio = worst / med if closures and med > 0 else float("nan")
print("track_ms_median=%.2f closures_rt=%d max_near_ms=%.1f max_near_frame=%d ratio_rt=%.2f control_max_ms=%.1f control_ratio=%.2f"
      " spans=%s longest_lock_ms=%s longest_lock_cpu_ms=%s"
      % (med, len(closures), worst, at, ratio, control, control / med if med > 0 else float("nan"), ",".join(per) or "-",
         ",".join(h[0] for h in holds) or "-", ",".join(h[2] for h in holds) or "-"))
for h in holds:
    print("closer: held the map lock at most %s ms (%s), %s ms of CPU time" % h, file=sys.stderr)
PY
}

rows=()
for c in "${cases[@]}"; do
  IFS='|' read -r name data settings <<< "$c"
  for mode in $modes; do
    out="$work/run_${name}_${mode}"
    rm -rf "$out"
    args=(--settings "$settings" --out "$out")
    [ "$mode" != none ] && args+=(--set "Tracking.loop_closing=$mode")
    [ "$realtime" = 1 ] && args+=(--realtime)
    # shellcheck disable=SC2206
    [ -n "$extra_args" ] && args+=($extra_args)
    echo "running $name, loop closing $mode ..." >&2
    start=$(date +%s)
    quiet=-q
    [ "$realtime" = 1 ] && quiet=""  # the closer's log line (its longest hold of the map lock)
    # shellcheck disable=SC2086
    "$seamesh" $quiet run "$data" "${args[@]}" > "$out.log" 2>&1 \
      || { echo "run failed; see $out.log" >&2; tail -3 "$out.log" >&2; rows+=("$name|$mode|run failed"); continue; }
    wall=$(( $(date +%s) - start ))
    line=$(closure_check "$data" "$settings" "$out")
    revisited=$(sed -n 's/.*revisited_frames=\([0-9,]*\).*/\1/p' <<< "$line")
    mesh=""
    [ "$name" = survey ] && [ "$realtime" = 0 ] && mesh=$(mesh_check "$data" "$settings" "$out" "$revisited")
    [ "$realtime" = 1 ] && mesh=$(realtime_check "$out" "$out.log" "$window")
    echo "$name loop_closing=$mode wall=${wall}s ${line%% revisited_frames=*} $mesh"
    rows+=("$name|$mode|${wall}|${line%% revisited_frames=*}|$mesh")
  done
done

echo
if [ "$realtime" = 1 ]; then
  echo "| case | loop closing | wall (s) | ATE RMSE (m) | loops | merges | median track_ms | max during a closure (frame) | ratio (target <= 2) | control: max just before / median | closer's longest map-lock hold, wall / CPU (ms) |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
  for r in "${rows[@]}"; do
    IFS='|' read -r name mode wall line mesh <<< "$r"
    if [ "$wall" = "run failed" ]; then echo "| $name | $mode | run failed | | | | | | | | |"; continue; fi
    get() { sed -n "s/.*\b$1=\([^ ]*\).*/\1/p" <<< "$line $mesh"; }
    echo "| $name | $mode | $wall | $(get ate) | $(get loops) | $(get merges) | $(get track_ms_median) |" \
         "$(get max_near_ms) ($(get max_near_frame)) | $(get ratio_rt) | $(get control_ratio) | $(get longest_lock_ms) / $(get longest_lock_cpu_ms) |"
  done
  exit 0
fi
echo "| case | loop closing | wall (s) | ATE RMSE (m) | loops | merges | false closures | recall (revisits) | depth err revisited / other (cm) | ratio |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for r in "${rows[@]}"; do
  IFS='|' read -r name mode wall line mesh <<< "$r"
  if [ "$wall" = "run failed" ]; then echo "| $name | $mode | run failed | | | | | | | |"; continue; fi
  get() { sed -n "s/.*\b$1=\([^ ]*\).*/\1/p" <<< "$line $mesh"; }
  echo "| $name | $mode | $wall | $(get ate) | $(get loops) | $(get merges) | $(get false) (of $(get closures)) |" \
       "$(get recalled) / $(get revisits) | $(get depth_revisited_cm) / $(get depth_other_cm) | $(get ratio) |"
done
