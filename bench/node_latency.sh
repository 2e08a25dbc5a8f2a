#!/usr/bin/env bash
# seamesh_node latency: image arrival (the synchronised callback) to pose
# published, median and p90 over the frames, and the frames dropped, with the
# default real-time queues, the TUM test bag played at real rate into the node
# under a ROS master of its own on 127.0.0.1. Prints one table row per run.
#   bench/node_latency.sh [FRAMES] [RUNS] [ENHANCE] [SEQUENCE]     (default 150 3 none tum_fr1_rpy_150)
# SEQUENCE: a TUM-layout folder to bag instead, e.g. a degraded copy
# (`seamesh degrade`), where the physical enhancement does its work.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${SEAMESH_BIN:-$root/build/bin}
data=${SEAMESH_DATA_DIR:-$root/../shared/data}
n=${1:-150}
runs=${2:-3}
enhance=${3:-none}
seq=${4:-$data/tum_fr1_rpy_150}
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2> /dev/null || true; done
  sleep 1
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
wait_until() {
  local limit=$1; shift
  for _ in $(seq 1 $((limit * 5))); do "$@" > /dev/null 2>&1 && return 0; sleep 0.2; done
  return 1
}
"$bin/seamesh_test_bag" "$seq" "$root/settings/tum_fr1.yaml" "$tmp/tum.bag" "$n"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_IP=127.0.0.1 ROS_HOME="$tmp/ros_home" ROS_LOG_DIR="$tmp/ros_log"
rosmaster --core -p "$port" > "$tmp/master.log" 2>&1 &
pids+=($!)
wait_until 30 timeout 5 rostopic list
echo "sequence=$seq frames=$n enhance=$enhance queues=default; latency = image arrival to pose published (ms)"
printf '%-4s %8s %8s %8s %10s %8s\n' run median p90 poses dropped frames
for r in $(seq 1 "$runs"); do
  "$bin/seamesh_node" __name:=seamesh _settings:="$root/settings/tum_fr1.yaml" _out:="$tmp/out$r" _enhance:="$enhance" \
    _latency_csv:="$tmp/lat$r.csv" rgb/image:=/camera/rgb/image_color depth/image:=/camera/depth/image > "$tmp/node$r.log" 2>&1 &
  node=$!
  wait_until 60 grep -q "waiting for frames" "$tmp/node$r.log"
  timeout 300 rosbag play -q -d 1 "$tmp/tum.bag" --topics /camera/rgb/image_color /camera/depth/image > /dev/null 2>&1
  sleep 2
  kill -INT $node
  for _ in $(seq 1 300); do kill -0 $node 2> /dev/null || break; sleep 0.1; done
  python3 - "$tmp/lat$r.csv" "$tmp/out$r/summary.json" "$r" <<'PY'
import json, statistics, sys
lat = sorted(float(l) for l in open(sys.argv[1]).read().split()[1:])
s = json.load(open(sys.argv[2]))
p90 = lat[int(0.9 * (len(lat) - 1))] if lat else float("nan")
print(f"{sys.argv[3]:<4} {statistics.median(lat):8.1f} {p90:8.1f} {len(lat):8d} {s['dropped']:10d} {s['frames']:8d}")
PY
done
