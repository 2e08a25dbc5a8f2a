#!/usr/bin/env bash
# SIGINT (and SIGTERM) part-way through the commands that write a dataset or
# a folder of images: synth, degrade, enhance (a dataset and a plain image
# folder) and render. Each stops, exits 130 and leaves --out as it was (not
# created; an existing one with its files), with no temporary folder beside
# it; track, as run, writes the outputs of the frames it tracked. A command
# that finished before the signal exits 0 and is not checked.
source "$(dirname "$0")/common.sh"
seq="$DATA/tum_fr1_rpy_150"
need_data "$seq"
tmp="$E2E_DIR/interrupt_commands"
rm -rf "$tmp" && mkdir -p "$tmp/out"
checked=0
# interrupt NAME SIGNAL DELAY_S OUT cmd...: start, wait, signal, check.
interrupt() {
  local name=$1 sig=$2 delay=$3 out=$4; shift 4
  "$@" > "$tmp/$name.log" 2>&1 &
  local pid=$!
  sleep "$delay"
  kill -"$sig" $pid 2> /dev/null
  wait $pid
  local rc=$?
  if [ $rc -eq 0 ]; then
    echo "$name: finished before the signal"
    return 0
  fi
  [ $rc -eq 130 ] || { tail -5 "$tmp/$name.log"; fail "$name: exit $rc after SIG$sig (want 130)"; }
  grep -q "interrupted" "$tmp/$name.log" || { tail -5 "$tmp/$name.log"; fail "$name: no message says it was interrupted"; }
  ls -A "$tmp/out" | grep -q partial && { ls -A "$tmp/out"; fail "$name: temporary folder left beside --out"; }
  if [ -f "$out.before" ]; then
    [ "$(ls -A "$out")" = "$(cat "$out.before")" ] || { ls -A "$out"; fail "$name: the existing --out was changed"; }
  else
    [ ! -e "$out" ] || { ls -A "$out" | head; fail "$name: '$out' exists after the interrupted command"; }
  fi
  echo "$name: stopped by SIG$sig, --out as it was"
  checked=$((checked + 1))
}
interrupt synth INT 4 "$tmp/out/synth" "$SEAMESH" synth --out "$tmp/out/synth" --frames 400 --width 320 --height 240
interrupt synth_term TERM 4 "$tmp/out/synth_t" "$SEAMESH" synth --out "$tmp/out/synth_t" --frames 400 --width 320 --height 240
interrupt degrade INT 3 "$tmp/out/degraded" "$SEAMESH" degrade "$seq" --water 7 --out "$tmp/out/degraded"
mkdir -p "$tmp/out/existing" && echo mine > "$tmp/out/existing/notes.txt"
ls -A "$tmp/out/existing" > "$tmp/out/existing.before"
interrupt degrade_existing INT 3 "$tmp/out/existing" "$SEAMESH" degrade "$seq" --water 7 --out "$tmp/out/existing" --overwrite
interrupt enhance INT 3 "$tmp/out/enhanced" "$SEAMESH" enhance "$seq" --enhance classic --out "$tmp/out/enhanced"
mkdir -p "$tmp/images" && cp "$seq"/rgb/*.png "$tmp/images/"
interrupt enhance_plain INT 2 "$tmp/out/plain" "$SEAMESH" enhance "$tmp/images" --enhance classic --out "$tmp/out/plain"
# render: many views of a small mesh (the ground-truth scene of a tiny dive).
"$SEAMESH" -q synth --out "$tmp/scene_dive" --frames 2 --width 64 --height 48 --scene-mesh "$tmp/scene.obj" > /dev/null 2>&1 \
  || fail "synth --scene-mesh for the render case"
python3 - "$tmp/poses.tum" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    for i in range(3000):
        f.write(f"{i * 0.1:.3f} {0.001 * i:.4f} 0 3 1 0 0 0\n")
PY
interrupt render INT 3 "$tmp/out/render" "$SEAMESH" render "$tmp/scene.obj" --poses "$tmp/poses.tum" \
  --settings "$tmp/scene_dive/settings.yaml" --out "$tmp/out/render"
# track, as run: stops at the next frame and writes the outputs of the frames tracked so far.
"$SEAMESH" track "$seq" --settings "$root/settings/tum_fr1.yaml" --out "$tmp/out/track" > "$tmp/track.log" 2>&1 &
pid=$!
wait_for_file "$tmp/out/track/settings.yaml"
sleep 2
kill -INT $pid
wait $pid
rc=$?
if [ $rc -ne 0 ]; then
  [ $rc -eq 130 ] || { tail -5 "$tmp/track.log"; fail "track: exit $rc after SIGINT (want 130)"; }
  expect_files "$tmp/out/track" trajectory.tum keyframes.tum tracking.csv summary.json report.html settings.yaml
  python3 - "$tmp/out/track" <<'PY' || fail "track: the interrupted outputs are not one set"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
rows = list(csv.DictReader(open(d + "/tracking.csv")))
poses = sum(1 for l in open(d + "/trajectory.tum") if l.strip() and not l.startswith("#"))
assert s["interrupted"] is True and 0 < s["processed"] < 150, s
assert len(rows) == s["processed"], (len(rows), s["processed"])
assert poses == sum(1 for r in rows if r["state"] == "OK") == s["tracked"], (poses, s["tracked"])
print(f"track: stopped by SIGINT after {s['processed']} frames, outputs for them")
PY
  checked=$((checked + 1))
fi
[ $checked -gt 0 ] || { echo "every command finished before its signal; nothing checked"; exit 77; }
echo "interrupt_commands ok ($checked commands stopped)"
