#!/usr/bin/env bash
# Installs every Debian package seamesh needs to build, test and run.
# Idempotent: apt-get skips what is already installed. Needs root (or sudo).
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

PACKAGES=(
  build-essential cmake pkg-config git
  libopencv-dev          # images, features, DNN (ONNX)
  libeigen3-dev          # geometry
  libceres-dev           # pose optimisation and bundle adjustment
  libcgal-dev            # 2D Delaunay triangulation
  libtinygltf-dev        # GLB writer
  libcli11-dev           # command line
  libspdlog-dev libfmt-dev
  nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-14 libclang-rt-14-dev   # libFuzzer harnesses of the readers (tests/sanitizers/fuzz.sh)
  libjemalloc-dev               # the allocator (a heap arena of its own for the loop closer's solves)
  time                          # peak RSS and CPU time in scripts/throughput_bench.sh
  tesseract-ocr                 # marker legibility check (tests/e2e/marker_ocr.sh, scripts/marker_bench.sh)
  # ROS 1 (Debian's Noetic-generation packages): bag input, seamesh_node and
  # its end-to-end test (rosmaster, rosbag play, rostopic, rosservice).
  librosbag-storage-dev libcv-bridge-dev libroscpp-dev libmessage-filters-dev libtf2-ros-dev
  libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev libtf2-msgs-dev libvisualization-msgs-dev
  libstd-srvs-dev
  ros-core python3-rosbag python3-rostopic python3-rosservice python3-nav-msgs python3-geometry-msgs
  python3-actionlib-msgs python3-std-msgs python3-std-srvs python3-visualization-msgs python3-tf2-msgs
)
# The browser test of the viewer (optional: skipped by ctest when absent).
if [ "${SEAMESH_NO_BROWSER:-0}" != "1" ]; then
  PACKAGES+=(chromium)
  # Node.js may already come from elsewhere (nvm, nodesource); Debian's npm conflicts with those.
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    PACKAGES+=(nodejs npm)
  fi
fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${PACKAGES[@]}"
