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
expect_files() {
  local dir=$1; shift
  for f in "$@"; do [ -s "$dir/$f" ] || fail "$dir/$f missing or empty"; done
}
# Every line of a TUM file has exactly 8 columns and no trailing space.
check_tum() {
  awk 'NF != 8 { print FILENAME ":" NR ": " NF " columns"; bad=1 } / $/ { print FILENAME ":" NR ": trailing space"; bad=1 } END { exit bad }' "$1" \
    || fail "$1 is not a valid TUM file"
}
json_get() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); v=d
for k in sys.argv[2].split('.'): v=v[k]
print(v)" "$1" "$2"; }
RUN_OUTPUTS=(trajectory.tum keyframes.tum mesh.ply mesh.obj mesh.mtl scene.glb scene_raw.glb timings.csv tracking.csv
             mapping.csv settings.yaml summary.json report.html)
