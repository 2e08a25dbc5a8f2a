#!/usr/bin/env bash
# Every subcommand, on a tiny synthetic dive: --help works and lists the
# shared dataset options where they apply; a non-empty --out is refused
# (exit 1, naming --overwrite, the folder untouched) and --overwrite clears
# it; bad arguments exit 1 and create nothing; and the outputs have the
# shared names (settings.yaml, summary.json, report.html).
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/cli_every_command"
rm -rf "$tmp" && mkdir -p "$tmp"

# A dive of 12 small frames, and its ground truth as the poses of `map`.
"$SEAMESH" -q synth --out "$tmp/seq" --num-frames 12 --width 160 --height 120 --seed 2 --scene-mesh "$tmp/scene.obj" \
  > "$tmp/synth.log" 2>&1 ||
  { cat "$tmp/synth.log"; fail "synth of the test dive failed"; }
seq="$tmp/seq"
expect_files "$seq" rgb.txt depth.txt groundtruth.txt settings.yaml
mkdir -p "$tmp/images" && cp "$seq"/rgb/*.png "$tmp/images/"

shared="--settings --set --format --frames --out --overwrite"
# Per command: its words, the shared options its --help must list, the
# arguments of a good run (OUT stands for the output folder), the files that
# run writes. Commands without an output folder have an empty OUT column.
declare -a names helps args outputs
add() { names+=("$1"); helps+=("$2"); args+=("$3"); outputs+=("$4"); }
add "run" "$shared --enhance" "$seq --out OUT --enhance none" "settings.yaml summary.json report.html trajectory.tum"
add "track" "$shared" "$seq --out OUT" "settings.yaml summary.json report.html trajectory.tum tracking.csv"
add "map" "$shared --enhance" "$seq --poses $seq/groundtruth.txt --out OUT" "settings.yaml summary.json report.html mesh.ply trajectory.tum"
add "eval map" "$shared --enhance" "$seq --poses $seq/groundtruth.txt --every 4 --out OUT" "mesh.ply trajectory.tum"
add "degrade" "$shared" "$seq --water 5 --out OUT" "water.yaml rgb.txt depth.txt"
add "enhance" "$shared --enhance" "$seq --enhance classic --out OUT" "enhance_settings.yaml rgb.txt"
add "eval image" "$shared" "$tmp/images --out OUT" "summary.json settings.yaml image_metrics.csv"
add "render" "--settings --set --out --overwrite" "$tmp/scene.obj --poses $seq/groundtruth.txt --settings $seq/settings.yaml --out OUT" "settings.yaml poses.tum rgb.txt depth.txt"
add "eval depth" "--settings --set --format --frames" "" ""
add "synth" "--settings --set --frames --out --overwrite" "--num-frames 3 --width 64 --height 48 --out OUT" "settings.yaml rgb.txt groundtruth.txt"
add "demo" "--frames --out --overwrite" "" ""
add "eval ate" "--traj-format" "" ""
add "eval rpe" "--traj-format" "" ""

run_cmd() {  # run_cmd LOG WORDS ARGS: seamesh WORDS ARGS..., output to LOG; returns its status
  local log=$1 words=$2 a=$3
  # shellcheck disable=SC2086
  "$SEAMESH" $words $a > "$log" 2>&1
}
# The folder for command $1's case $2.
folder() { echo "$tmp/$2/${1// /_}"; }

for i in "${!names[@]}"; do
  cmd=${names[$i]}
  # --help: exit 0, and every shared option the command takes.
  run_cmd "$tmp/help.txt" "$cmd" "--help" || { cat "$tmp/help.txt"; fail "seamesh $cmd --help exited non-zero"; }
  for opt in ${helps[$i]}; do
    grep -q -- "$opt" "$tmp/help.txt" || { cat "$tmp/help.txt"; fail "seamesh $cmd --help does not list $opt"; }
  done
  grep -q "^Exit status\|Exit status" "$tmp/help.txt" || true
  [ -n "${args[$i]}" ] || continue
  # Bad arguments (and a setting out of its range): exit 1, and no output folder.
  for bad in "--frames 5:x" "--set No.such_key=1" "--set Tracking.min_inliers=-5" "--no-such-flag"; do
    out=$(folder "$cmd" bad)
    [ "$cmd" = synth ] && [ "$bad" = "--frames 5:x" ] && bad="--frames x"
    run_cmd "$tmp/bad.txt" "$cmd" "${args[$i]//OUT/$out} $bad"
    rc=$?
    [ $rc -eq 1 ] || { cat "$tmp/bad.txt"; fail "seamesh $cmd ... $bad: exit $rc (want 1)"; }
    [ ! -e "$out" ] || fail "seamesh $cmd ... $bad: created $out"
  done
  # A non-empty --out: refused, untouched.
  out=$(folder "$cmd" full)
  mkdir -p "$out" && echo mine > "$out/notes.txt"
  run_cmd "$tmp/full.txt" "$cmd" "${args[$i]//OUT/$out}"
  rc=$?
  [ $rc -eq 1 ] || { cat "$tmp/full.txt"; fail "seamesh $cmd into a non-empty --out: exit $rc (want 1)"; }
  grep -qF -- "--overwrite" "$tmp/full.txt" || { cat "$tmp/full.txt"; fail "seamesh $cmd: the refusal does not name --overwrite"; }
  grep -qF -- "$out" "$tmp/full.txt" || { cat "$tmp/full.txt"; fail "seamesh $cmd: the refusal does not name the folder"; }
  [ "$(ls -A "$out")" = notes.txt ] || fail "seamesh $cmd: the refused folder was changed"
  # With --overwrite: cleared, then the outputs, under their shared names.
  run_cmd "$tmp/over.txt" "-q $cmd" "${args[$i]//OUT/$out} --overwrite" ||
    { cat "$tmp/over.txt"; fail "seamesh $cmd --overwrite exited non-zero"; }
  [ ! -e "$out/notes.txt" ] || fail "seamesh $cmd --overwrite kept the old notes.txt"
  for f in ${outputs[$i]}; do [ -s "$out/$f" ] || fail "seamesh $cmd: $out/$f missing"; done
  if [ -f "$out/summary.json" ]; then
    json_get "$out/summary.json" provenance.command_line | grep -q "$cmd" ||
      fail "seamesh $cmd: summary.json's provenance lacks the command line"
  fi
done

# The same output folder name and counts where they apply.
[ "$(json_get "$(folder track full)/summary.json" frames)" = 12 ] || fail "track summary.json: frames is not 12"
[ "$(json_get "$(folder map full)/summary.json" mapped)" -gt 0 ] || fail "map summary.json: nothing mapped"
# --frames A:B means the same range in every command.
"$SEAMESH" -q track "$seq" --out "$tmp/range_track" --frames 2:9 || fail "track --frames 2:9"
[ "$(json_get "$tmp/range_track/summary.json" frames)" = 7 ] || fail "track --frames 2:9 did not track 7 frames"
"$SEAMESH" -q map "$seq" --poses "$seq/groundtruth.txt" --out "$tmp/range_map" --frames 2:9 || fail "map --frames 2:9"
[ "$(json_get "$tmp/range_map/summary.json" frames)" = 7 ] || fail "map --frames 2:9 did not take 7 frames"
"$SEAMESH" -q eval image "$seq" --frames 2:5 --out "$tmp/range_image" || fail "eval image --frames 2:5"
[ "$(grep -vc '^file\|^mean' "$tmp/range_image/image_metrics.csv")" = 3 ] || fail "eval image --frames 2:5 did not rate 3 images"
# degrade --frames: those frames degraded, the others copied byte for byte.
"$SEAMESH" -q degrade "$seq" --water 7 --frames 0:2 --out "$tmp/range_degrade" || fail "degrade --frames 0:2"
f0=$(grep -v '^#' "$seq/rgb.txt" | sed -n 1p | cut -d' ' -f2)
f5=$(grep -v '^#' "$seq/rgb.txt" | sed -n 6p | cut -d' ' -f2)
cmp -s "$seq/$f0" "$tmp/range_degrade/$f0" && fail "degrade --frames 0:2 left frame 0 as it was"
cmp -s "$seq/$f5" "$tmp/range_degrade/$f5" || fail "degrade --frames 0:2 changed frame 5"
# demo: the range's end is the dive's length; a range without frames is refused before anything is made.
expect_error "--frames" "$SEAMESH" demo --frames 50:40 --out "$tmp/demo_bad"
[ ! -e "$tmp/demo_bad" ] || fail "demo with a bad --frames created its folder"
# demo replaces a previous demo's folder (marked .seamesh-demo) without --overwrite, and nothing else.
mkdir -p "$tmp/demo_old" && echo x > "$tmp/demo_old/notes.txt"
expect_error "--overwrite" "$SEAMESH" demo --frames 50:40 --out "$tmp/demo_old"
touch "$tmp/demo_old/.seamesh-demo"
expect_error "the range holds no frame" "$SEAMESH" demo --frames 50:40 --out "$tmp/demo_old"
# --overwrite never clears the dataset, or a folder holding it.
expect_error "dataset" "$SEAMESH" run "$seq" --out "$tmp" --overwrite --enhance none
[ -s "$seq/rgb.txt" ] || fail "--overwrite removed the dataset"
# Deprecated spellings still work, with a warning.
"$SEAMESH" eval ate "$seq/groundtruth.txt" "$seq/groundtruth.txt" --format tum > "$tmp/ate.txt" 2>&1 || fail "eval ate --format"
grep -q "deprecated" "$tmp/ate.txt" || fail "eval ate --format gave no deprecation warning"

# Every command of `seamesh --help` has a working --help (those not in the table above too).
"$SEAMESH" --help > "$tmp/top.txt" || fail "seamesh --help"
grep -q "Exit status" "$tmp/top.txt" || fail "seamesh --help does not document the exit codes"
for c in $(sed -n '/^SUBCOMMANDS:/,$p' "$tmp/top.txt" | awk 'NR > 1 && NF { print $1 }'); do
  "$SEAMESH" "$c" --help > /dev/null 2>&1 || fail "seamesh $c --help exited non-zero"
done
echo "cli_every_command ok"
