#!/usr/bin/env bash
# Which of the project's files a frame's way from the camera to its label runs through: the
# in-process twin (`seeker run --in-process`, the same source and stages as the live services)
# under callgrind, at 60 and 180 frames; every file of shared/ or services/ whose instructions
# grow with the frames is listed with its instructions a frame (setup and the end's report
# cancel). The transport (shared/bus) is not in the twin: the live stages add
# `shared/bus/src/subscriber.rs` (`FrameSubscriber::serve`), `shared/bus/src/publisher.rs`
# (`FramePublisher::send`) and the source `shared/bus/src/sending.rs`.
#   benches/frame_path.sh [SEEKER]   → a table on stdout (default: this tree's release build)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
seeker=${1:-}
if [ -z "$seeker" ]; then
  cargo build --release -q -p seeker
  seeker=target/release/seeker
fi
# The project's instructions per file in a run of SECONDS s (60 frames a second, at max rate).
per_file() {
  local out
  out=$(mktemp)
  valgrind --tool=callgrind --callgrind-out-file="$out" "$seeker" run --in-process \
    --seconds "$1" --rate max >/dev/null 2>&1
  # callgrind_annotate's lines: "Ir (share)  FILE:FUNCTION [OBJECT]".
  callgrind_annotate --auto=no --threshold=100 "$out" 2>/dev/null |
    awk '{ for (i = 2; i <= NF; i++) if ($i ~ /^(shared|services)\//) {
             split($i, f, ":"); gsub(",", "", $1); ir[f[1]] += $1 } }
         END { for (k in ir) print k, ir[k] }' | sort
  rm -f "$out"
}
join -a2 -e 0 -o 0,1.2,2.2 <(per_file 1) <(per_file 3) |
  awk '{ d = $3 - $2; if (d > 0) printf "%10d  %s\n", d / 120, $1 }' | sort -rn
