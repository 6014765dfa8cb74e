#!/usr/bin/env bash
# Which of the project's files a frame's way from the camera to its label runs through: the
# in-process twin (`seeker run --in-process`, the same source and stages as the live services)
# under callgrind, counting only inside the source's `next_frame` and the stages'
# `PipelineStage::process`; every file of shared/ or services/ with an instruction there is
# listed with its instructions. The transport (shared/bus) is not in the twin: the live stages
# add `shared/bus/src/lib.rs` (`FrameSubscriber::serve`, `FramePublisher::send`) and the
# source `shared/bus/src/sending.rs`.
#   benches/frame_path.sh [SECONDS]   → a table on stdout (default 2 s of the default game)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-2}
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q -p seeker
out=$(mktemp)
trap 'rm -f "$out"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$out" --collect-atstart=no \
  --toggle-collect='*next_frame*' --toggle-collect='*PipelineStage*process*' \
  target/release/seeker run --in-process --seconds "$seconds" --rate max \
  >/dev/null 2>&1
# callgrind_annotate's lines: "Ir (share)  FILE:FUNCTION [OBJECT]"; the project's files only.
callgrind_annotate --auto=no --threshold=100 "$out" 2>/dev/null |
  awk '$3 ~ /^(shared|services)\// { split($3, f, ":"); gsub(",", "", $1); ir[f[1]] += $1 }
       END { for (k in ir) printf "%12d  %s\n", ir[k], k }' | sort -rn
