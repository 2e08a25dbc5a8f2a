# The arguments the run benchmarks share (sourced by realtime_bench.sh and
# throughput_bench.sh): --data DIR, --settings FILE, --runs N, --frames A:B,
# --extra "ARGS", --work DIR and --seamesh BIN, with their defaults.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="$root/../shared/data/tum_fr1_rpy_150"
settings="$root/settings/tum_fr1.yaml"
frames=""
extra_args=""
seamesh="$root/build/bin/seamesh"

# Takes one shared argument ($1 with its value $2); fails for any other.
bench_common_arg() {
  case "$1" in
    --data) data="$2" ;;
    --settings) settings="$2" ;;
    --runs) runs="$2" ;;
    --frames) frames="$2" ;;
    --extra) extra_args="$2" ;;
    --work) work="$2" ;;
    --seamesh) seamesh="$2" ;;
    *) return 1 ;;
  esac
}

# Checks the inputs and sets common_args, the arguments every run gets.
bench_common_check() {
  [ -d "$data" ] || { echo "no dataset at '$data' (--data DIR)" >&2; exit 2; }
  [ -x "$seamesh" ] || { echo "no seamesh binary at '$seamesh' (build first, or --seamesh BIN)" >&2; exit 2; }
  common_args=()
  [ -n "$frames" ] && common_args+=(--frames "$frames")
  [ -n "$settings" ] && common_args+=(--settings "$settings")
  # shellcheck disable=SC2206
  [ -n "$extra_args" ] && common_args+=($extra_args)
  return 0
}
