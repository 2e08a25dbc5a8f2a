#!/usr/bin/env bash
# libFuzzer on the readers (fuzz/README.md): builds the harnesses with
# clang-14, -fsanitize=fuzzer,address,undefined (only the stages they link),
# in BUILD_DIR, then runs each for SECONDS on a copy of its seed corpus with
# its dictionary. Any finding (crash, sanitizer report, an exception other
# than seamesh::Error, a leak, an input that takes over 10 s) fails the run
# and leaves the input in BUILD_DIR/findings/.
#
#   tests/sanitizers/fuzz.sh SOURCE_DIR BUILD_DIR [SECONDS per harness, default 20]
set -euo pipefail
src="$1"; build="$2"; seconds="${3:-20}"
cxx="$(command -v clang++-14 || true)"
[ -n "$cxx" ] || { echo "SKIP: clang++-14 is not installed (scripts/install-deps.sh installs it)"; exit 77; }
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link -g -O1"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="$flags" -DSEAMESH_WITH_JEMALLOC=OFF \
  -DSEAMESH_BUILD_FUZZERS=ON -DSEAMESH_BUILD_TESTS=OFF -DSEAMESH_BUILD_BENCHMARKS=OFF -DSEAMESH_WITH_ROS=OFF \
  -DSEAMESH_STAGES="core;io;eval;water;render;mapping" > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 --target fuzz_settings fuzz_trajectory fuzz_lists fuzz_mesh > "$build.build.log" 2>&1 \
  || { tail -50 "$build.build.log"; exit 1; }
mkdir -p "$build/findings"
export UBSAN_OPTIONS="halt_on_error=1 print_stacktrace=1"
export ASAN_OPTIONS="detect_leaks=1"
status=0
for h in settings trajectory lists mesh; do
  work="$build/corpus/$h"
  rm -rf "$work"; mkdir -p "$work"
  cp "$src/fuzz/corpus/$h/"* "$work/"
  log="$build/fuzz_$h.log"
  if "$build/fuzz/fuzz_$h" "$work" -dict="$src/fuzz/$h.dict" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
       -artifact_prefix="$build/findings/$h-" -print_final_stats=1 > "$log" 2>&1; then
    runs=$(grep -a -m1 "stat::number_of_executed_units" "$log" | awk '{print $2}')
    echo "fuzz_$h: no finding in $runs executions ($seconds s)"
  else
    echo "fuzz_$h: FINDING (see $log and $build/findings/)"
    grep -a -m5 -E "ERROR|runtime error|terminate|SUMMARY" "$log" || tail -20 "$log"
    status=1
  fi
done
exit $status
