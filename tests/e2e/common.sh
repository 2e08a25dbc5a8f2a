# Shared helpers of the end-to-end scripts.
set -uo pipefail
: "${SEAMESH:?path of the seamesh binary}"
: "${E2E_DIR:?scratch folder}"
DATA="${SEAMESH_DATA_DIR:-}"
# The repository (settings/ and the like are read from here).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
mkdir -p "$E2E_DIR"
fail() { echo "FAIL: $*" >&2; exit 1; }
skip() { echo "SKIP: $*"; exit 77; }
need_data() { [ -d "$1" ] || skip "test data missing: $1"; }
# Waits up to 30 s for a run to have written the non-empty file $1 (its start).
wait_for_file() {
  for _ in $(seq 1 300); do
    [ -s "$1" ] && return 0
    sleep 0.1
  done
}
expect_files() {
  local dir=$1; shift
  for f in "$@"; do [ -s "$dir/$f" ] || fail "$dir/$f missing or empty"; done
}
# Every line of a TUM file has exactly 8 columns and no trailing space.
check_tum() {
  awk 'NF != 8 { print FILENAME ":" NR ": " NF " columns"; bad=1 } / $/ { print FILENAME ":" NR ": trailing space"; bad=1 } END { exit bad }' "$1" \
    || fail "$1 is not a valid TUM file"
}
# Two TUM files hold the same poses, line by line, to 1e-6 in every column,
# and at least $3 of them; prints "$4: N poses, largest difference D".
same_trajectory() {
  python3 - "$1" "$2" "$3" "$4" <<'PY'
import sys
def rows(p): return [list(map(float, l.split())) for l in open(p) if l.strip() and not l.startswith('#')]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
assert len(a) == len(b) and len(a) >= int(sys.argv[3]), (len(a), len(b))
worst = max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
assert worst < 1e-6, worst
print(f"{sys.argv[4]}: {len(a)} poses, largest difference {worst:.2e}")
PY
}
json_get() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); v=d
for k in sys.argv[2].split('.'): v=v[k]
print(v)" "$1" "$2"; }
# (scene_raw.glb too when the run enhanced its images: see expect_raw_glb.)
RUN_OUTPUTS=(trajectory.tum keyframes.tum mesh.ply mesh.obj mesh.mtl scene.glb timings.csv tracking.csv
             mapping.csv settings.yaml summary.json report.html)
# A small TUM-layout copy of dataset $1 in $2: its first $3 frames (the
# images, rgb.txt, depth.txt, and the ground truth up to the last stamp).
make_small_tum() {
  local src=$1 dst=$2 n=$3 list f
  mkdir -p "$dst/rgb" "$dst/depth"
  for list in rgb depth; do
    grep -v '^#' "$src/$list.txt" | head -n "$n" > "$dst/$list.txt"
    while read -r _ f; do cp "$src/$f" "$dst/$f" && chmod u+w "$dst/$f"; done < "$dst/$list.txt"
  done
  local t1
  t1=$(tail -n 1 "$dst/rgb.txt" | cut -d' ' -f1)
  awk -v t1="$t1" '/^#/ || $1 <= t1 + 0.1' "$src/groundtruth.txt" > "$dst/groundtruth.txt"
}
# The colour image of frame $2 (0-based) of the TUM folder $1.
tum_rgb_path() { echo "$1/$(grep -v '^#' "$1/rgb.txt" | sed -n "$(($2 + 1))p" | cut -d' ' -f2)"; }
# make_small_tum, then frame $4's colour image replaced by a file that is not
# a PNG; prints that image's path.
make_small_tum_with_bad_frame() {
  make_small_tum "$1" "$2" "$3"
  local bad
  bad=$(tum_rgb_path "$2" "$4")
  rm -f "$bad" && printf 'not a png\n' > "$bad"
  echo "$bad"
}
# expect_error "<text the message must contain>" cmd...: the command exits 1
# and its output holds the text (scratch: the caller's $tmp folder).
expect_error() {
  local want=$1; shift
  "$@" > "$tmp/out.txt" 2>&1
  local rc=$?
  [ $rc -eq 1 ] || { cat "$tmp/out.txt"; fail "exit $rc (want 1) for: $*"; }
  grep -qF -- "$want" "$tmp/out.txt" || { cat "$tmp/out.txt"; fail "message lacks '$want' for: $*"; }
}
# The raw-textured GLB exists exactly when the run of $1 enhanced (method $2 not "none").
expect_raw_glb() {
  if [ "$2" = none ]; then
    [ -e "$1/scene_raw.glb" ] && fail "$1: scene_raw.glb written without enhancement (a copy of scene.glb)"
  else
    [ -s "$1/scene_raw.glb" ] || fail "$1: scene_raw.glb missing after enhancement $2"
  fi
  return 0
}
