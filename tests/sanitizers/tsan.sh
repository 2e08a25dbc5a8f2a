#!/usr/bin/env bash
# ThreadSanitizer on the real-time stages: the tracker with local mapping in
# its own thread (and a concurrent reader, as the mesh stage is), and the
# pipeline's player / enhancement / tracking / meshing threads, the keyframe
# database shared by the tracker and loop closing, and, given a seamesh
# binary to render its sequence with (SEAMESH: the Release build's), a loop
# closed and a map merged in real time beside tracking (realtime_loop.sh).
# Builds only the test programs that run them, with -fsanitize=thread, in
# BUILD_DIR.
#
#   tests/sanitizers/tsan.sh SOURCE_DIR BUILD_DIR DATA_DIR [SEAMESH]
set -euo pipefail
src="$1"; build="$2"; data="$3"; seamesh="${4:-}"
[ -d "$data/tum_fr1_rpy_150" ] || { echo "SKIP: no $data/tum_fr1_rpy_150 (the tests run on it)"; exit 77; }
flags="-fsanitize=thread -g -O1"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" -DSEAMESH_WITH_JEMALLOC=OFF \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" -DSEAMESH_BUILD_BENCHMARKS=OFF -DSEAMESH_WITH_ROS=OFF \
  -DSEAMESH_SHARED_DATA_DIR="$data" > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 --target tracking_test place_recognition_test pipeline_test > "$build.build.log" 2>&1 || { tail -50 "$build.build.log"; exit 1; }
# OpenCV's own thread pool is not instrumented: one thread, so every report
# is about seamesh's threads. Any report fails the run.
export OPENCV_FOR_THREADS_NUM=1
export TSAN_OPTIONS="halt_on_error=1 abort_on_error=0 exitcode=66 second_deadlock_stack=1 suppressions=$src/tests/sanitizers/tsan.supp"
"$build/src/seamesh/tracking/tracking_test" --gtest_filter='Tracker.Realtime*'
"$build/src/seamesh/tracking/place_recognition_test" --gtest_filter='KeyFrameDatabase.Concurrent*'
"$build/src/seamesh/pipeline/pipeline_test" --gtest_filter='*Realtime*:BoundedQueue.*:Pipeline.Overlapped*'
if [ -n "$seamesh" ]; then
  bash "$src/tests/sanitizers/realtime_loop.sh" "$seamesh" "$build/src/seamesh/tracking/tracking_test" "$build" \
    'Tracker.RealtimeLoopClosureBesideTracking:Tracker.RealtimeMapMergeBesideTracking'
else
  echo "tsan: no seamesh binary given: the real-time loop closure is not run"
fi
echo "tsan: no data race reported"
