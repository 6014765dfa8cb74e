#!/usr/bin/env bash
# The activity model's cost per frame in the live feature server and classifier, on the
# committed model at 12 and 22 robots: instructions (callgrind, deterministic: the stage over
# 300 and 900 frames, the difference over 600) and native time (median and p99 of 3,600
# frames). The aim is features plus classifier ≤ 50 µs a frame at 22 robots.
#   benches/activity.sh
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q --example activity_cost
probe=target/release/examples/activity_cost
count() { # stage, robots, frames → instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
    --toggle-collect="activity_cost::$1" "$probe" count "$1" "$2" "$3" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for robots in 12 22; do
  for stage in features classifier; do
    a=$(count "$stage" "$robots" 300); b=$(count "$stage" "$robots" 900)
    echo "{\"robots\": $robots, \"stage\": \"$stage\", \"instructions_per_frame\": $(( (b - a) / 600 ))}"
  done
  "$probe" time "$robots" 3600
done
