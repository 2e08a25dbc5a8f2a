#!/usr/bin/env bash
# Loop closing end to end on `seamesh synth`'s generator (no ../shared data
# needed): a loop circuit flown 1.15 times in type-5 water at 320x240, where
# the odometry drifts a few centimetres. With loop closing the run must close
# at least one loop, every closure must join two frames whose ground-truth
# cameras are within 1.5 m (a true revisit), and the ATE must not be worse
# than without it. The outputs name each closure (summary.json,
# tracking.csv's event column) and keep the online trajectory.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/loop_synth"
rm -rf "$tmp" && mkdir -p "$tmp"
"$SEAMESH" -q synth --out "$tmp/seq" --frames 450 --fps 15 --width 320 --height 240 --water 5 --seed 3 \
  > "$tmp/synth.log" 2>&1 || { cat "$tmp/synth.log"; fail "synth failed"; }
for lc in 0 1; do
  "$SEAMESH" -q run "$tmp/seq" --out "$tmp/run$lc" --enhance none --set Tracking.loop_closing=$lc \
    > "$tmp/run$lc.log" 2>&1 || { cat "$tmp/run$lc.log"; fail "run (loop_closing $lc) exited non-zero"; }
  check_tum "$tmp/run$lc/trajectory_online.tum"
done
[ "$(json_get "$tmp/run0/summary.json" loop_closing.enabled)" = False ] || fail "loop_closing 0 still reports enabled"
[ "$(json_get "$tmp/run0/summary.json" loop_closing.loops)" = 0 ] || fail "loops closed with loop closing off"
python3 - "$tmp/seq" "$tmp/run0/summary.json" "$tmp/run1/summary.json" "$tmp/run1/tracking.csv" <<'PY' || fail "loop closing check failed"
import csv, json, math, sys
seq, off, on, tracking = sys.argv[1:]
stamps = [float(l.split()[0]) for l in open(seq + "/rgb.txt") if l.strip() and not l.startswith("#")]
gt = [list(map(float, l.split()[:4])) for l in open(seq + "/groundtruth.txt") if l.strip() and not l.startswith("#")]
def centre(frame):
    t = stamps[frame]
    return min(gt, key=lambda g: abs(g[0] - t))[1:]
a, b = json.load(open(off)), json.load(open(on))
lc = b["loop_closing"]
assert lc["enabled"], "loop closing did not run (no vocabulary found?)"
closures = lc["closures"]
assert lc["loops"] >= 1 and len(closures) == lc["loops"] + lc["merges"], f"no loop closed: {lc}"
for c in closures:
    d = math.dist(centre(c["frame"]), centre(c["matched_frame"]))
    assert d < 1.5, f"false loop: frame {c['frame']} matched frame {c['matched_frame']}, {d:.2f} m apart"
    assert c["inliers"] > 0 and c["time_ms"] > 0 and len(c["query_position"]) == 3, c
events = {int(r["frame"]): r["event"] for r in csv.DictReader(open(tracking)) if r["event"]}
assert len(events) == len(closures) and set(events.values()) <= {"loop", "merge"}, events
ate_off, ate_on = a["ate"]["rmse"], b["ate"]["rmse"]
assert ate_on <= ate_off, f"ATE with loop closing {ate_on:.4f} m > without {ate_off:.4f} m"
print(f"{len(closures)} closure(s), ATE {ate_off:.4f} -> {ate_on:.4f} m")
PY
# Real time: the closer runs in its own thread; the run must end cleanly
# with consistent outputs (whether a loop closes depends on the drops).
"$SEAMESH" -q run "$tmp/seq" --out "$tmp/rt" --enhance none --realtime > "$tmp/rt.log" 2>&1 ||
  { cat "$tmp/rt.log"; fail "real-time run exited non-zero"; }
check_tum "$tmp/rt/trajectory.tum"
check_tum "$tmp/rt/trajectory_online.tum"
echo "real time: $(json_get "$tmp/rt/summary.json" loop_closing.loops) loop(s)"
