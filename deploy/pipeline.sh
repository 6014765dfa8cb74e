#!/usr/bin/env bash
# Seeker's main job: the live pipeline (vision-sim → ekf-tracker → feature-server →
# crf-classifier over iceoryx2 shared memory at the simulator's 60 Hz) on the committed default model, then
# its report. Builds what is missing first. Options (all optional; defaults in
# deploy/pipeline.toml):
#   --seconds N          run N seconds (0: until Ctrl-C)
#   --model FILE         a model from `seeker train` or `seeker path`
#   --source live|replay:FILE   replay an MCAP recording or a real SSL_LOG_FILE instead
#   --source ssl-vision[:GROUP:PORT][@IF] | ssl-tracker[:GROUP:PORT][#NAME][@IF]   a league's
#                        live feed on the network (README, "On a real Small Size League network")
#   --world sim|vision|soccer|soccer-vision   the live world: the tag game (ideal, or cameras
#                        and the EKF), or the robot-soccer game (--robots 12 or 22) on its
#                        activity model, as its true tracks or through the cameras, the EKF
#                        and the ball filter
#   --robots N           robots in the live game, 2 to 32 (default 3, the paper's); the field
#                        grows to keep the paper's area per robot
#   --rate source|HZ|max the source's own rate (the simulator's 60 Hz, a recording's), a
#                        rate of 1 to 1000 Hz, or as fast as the pipeline goes (lossless);
#                        each frame's deadline is one period of the run's frame rate
#   --decoder filter|lag:N
#   --report FILE        also write the JSON report there
#   --record FILE [--record-topics labels,track,...]   record to MCAP
#   --wake auto|block|predictive|spin   how the services wait for frames (default auto:
#                        predictive where SCHED_FIFO was granted, block where not)
#   --wake-lead-us N     predictive: wake N µs before the next frame is due
#   --realtime | --no-realtime   SCHED_FIFO, upstream above downstream (default: on where
#                        the system permits; the report's `realtime` says what was applied)
#   --json               print the report as JSON instead of a table
#   --view [--view-http ADDR] [--view-ws ADDR]   watch it: the page at http://127.0.0.1:8080/,
#                        the Foxglove WebSocket at ws://127.0.0.1:8765 (deploy/foxglove-layout.json)
#   --host NAME          across hosts: this host's share as placed in [hosts.NAME] of
#                        deploy/pipeline.toml, plus the bridge (README, "Across two hosts");
#                        --net-listen / --net-connect tls/ADDR:PORT replace its endpoints;
#                        certificates: deploy/make-certs.sh; --net-plain: plain TCP (tcp/)
#   --forward track | --source bridge:track   the same split by hand, with --net-* and
#                        --net-run NAME
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then
  sed -n '2,34p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
profile=${SEEKER_PROFILE:-release}
# Cargo rebuilds only what changed; on a fresh clone this is the first build (a few minutes).
cargo build --profile "$profile" -q --bins --workspace
dir=target/$profile
[ "$profile" = dev ] && dir=target/debug
exec "$dir/supervisor" --config deploy/pipeline.toml "$@"
