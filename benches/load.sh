#!/usr/bin/env bash
# The pipeline under load: 60 s at 60 Hz on the default model, (1) blocking under the normal
# scheduler on a quiet machine, (2) the same with both cores saturated by CPU hogs (stress-ng
# --cpu 2), (3) the same load with the services under SCHED_FIFO (--realtime; the hogs stay in
# the normal class), and (4) the default mode (predictive where SCHED_FIFO is granted) under the
# same load. Prints, per case, deadline misses (count and ratio), frames lost, and end-to-end
# p50 / p99 / max. benches/pipeline.sh has the full matrix of strategies.
#   benches/load.sh [OUT_DIR] [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-load}
seconds=${2:-60}
mkdir -p "$out"
source benches/hogs.sh
cargo build --profile timing -q --bins --workspace
sup=target/timing/supervisor
run() { # name, supervisor flags...
  local name=$1; shift
  echo "load: $name" >&2
  "$sup" --config deploy/pipeline.toml --seconds "$seconds" --json "$@" > "$out/$name.json"
}
run quiet --wake block --no-realtime
hogs
run loaded --wake block --no-realtime
stop_hogs
hogs
run loaded-fifo --wake block --realtime
stop_hogs
hogs
run loaded-default
stop_hogs
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
print(f"{'case':<12} {'published':>9} {'lost':>5} {'misses':>6} {'miss %':>7} {'e2e p50 µs':>10} {'p99 µs':>8} {'max µs':>9}")
for name in ["quiet", "loaded", "loaded-fifo", "loaded-default"]:
    r = json.load(open(f"{out}/{name}.json"))
    e = r["latency_us"]["end_to_end"]
    ratio = 100 * r["deadline_misses"] / max(r["frames_classified"], 1)
    print(f"{name:<12} {r['frames_published']:>9} {r['frames_lost']:>5} {r['deadline_misses']:>6} {ratio:>7.3f}"
          f" {e['p50']:>10.1f} {e['p99']:>8.1f} {e['max']:>9.1f}")
PY
