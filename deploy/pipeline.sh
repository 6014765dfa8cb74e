#!/usr/bin/env bash
# Seeker's main job. Until the live services land, this runs the offline stages end to end:
# the tag world through the cameras and the EKF into a recording, then its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=60
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    -h|--help) echo "usage: deploy/pipeline.sh [--seconds N]"; exit 0 ;;
    *) echo "deploy/pipeline.sh: unknown option $1 (try --help)" >&2; exit 2 ;;
  esac
done
cargo build --release -q -p seeker
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
target/release/seeker dataset --source vision --seed 1 --seconds "$seconds" --out "$out/run.mcap"
target/release/seeker info "$out/run.mcap"
