#!/usr/bin/env bash
# Cost against the number of agents, on the agent model (models/default.model), in one run:
# for N = 3, 6, 11, 16, 22, 32 robots (ROBOTS to choose),
#   (1) instructions per frame of the tracker, the feature server and the classifier, counted
#       by callgrind at two frame counts (setup cancels), and each stage's median ns natively;
#   (2) the live pipeline at 60 Hz for SECONDS: end-to-end p50 / p99, deadline misses, frames
#       lost (the supervisor's report);
#   (3) the live pipeline on a replay of an N-robot game's TrackFrames at full rate (the
#       feature server and the classifier): frames per second.
# Then each stage's growth exponent, the table and the figure: results/agent-model/
# cost-against-agents.{json,md,png,svg} (OUT_STEM to write elsewhere).
# With OLD=DIR (the timing binaries of an older build, e.g. f616180's three-slot frames), also
# that build's 3-robot run, per hop beside this build's: what the larger frames cost a hop.
#   benches/agents.sh [OUT_DIR] [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-agents}
seconds=${2:-60}
robots=${ROBOTS:-3 6 11 16 22 32}
stem=${OUT_STEM:-results/agent-model/cost-against-agents}
mkdir -p "$out"
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --profile timing -q --bins --workspace
cargo build --release -q --example agent_cost
bin=target/timing
probe=target/release/examples/agent_cost
count() { # stage, robots, frames → instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
    --toggle-collect=agent_cost::measured "$probe" measure "$1" "$2" "$3" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
: > "$out/rows.jsonl"
for n in $robots; do
  echo "agents: $n robots" >&2
  ir=()
  for stage in tracker features classifier; do
    a=$(count $stage "$n" 200); b=$(count $stage "$n" 1200)
    ir+=("$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.1f", (b - a) / 1000 }')")
  done
  "$probe" time "$n" 1200 > "$out/time-$n.json"
  $bin/supervisor --config deploy/pipeline.toml --json --seconds "$seconds" --robots "$n" > "$out/live-$n.json"
  [ -f "$out/replay-$n.mcap" ] || $bin/seeker dataset --source vision --robots "$n" --seed 401 --seconds 60 --out "$out/replay-$n.mcap" >/dev/null
  $bin/supervisor --config deploy/pipeline.toml --json --source "replay:$out/replay-$n.mcap" --rate max > "$out/max-$n.json"
  python3 - "$out" "$n" "${ir[@]}" >> "$out/rows.jsonl" <<'PY'
import json, sys
out, n, ir = sys.argv[1], int(sys.argv[2]), [float(x) for x in sys.argv[3:6]]
t = json.load(open(f"{out}/time-{n}.json"))
live = json.load(open(f"{out}/live-{n}.json"))
top = json.load(open(f"{out}/max-{n}.json"))
e = live["latency_us"]["end_to_end"]
print(json.dumps({
    "robots": n,
    "tracker_instructions": ir[0], "features_instructions": ir[1], "classifier_instructions": ir[2],
    "tracker_ns": t["tracker_ns"], "features_ns": t["features_ns"], "classifier_ns": t["classifier_ns"],
    "end_to_end_p50_us": e["p50"], "end_to_end_p99_us": e["p99"],
    "deadline_misses": live["deadline_misses"], "frames_lost": live["frames_lost"],
    "max_rate_fps": top["frames_per_second"],
}))
PY
done
note="benches/agents.sh $out $seconds on $(nproc) cores, $(date -u +%Y-%m-%d): the agent model (models/default.model), vision source; Ir = instructions per frame (callgrind), ns = native medians; the live pipeline's report at 60 Hz for $seconds s, and on a 60 s replay of the game's TrackFrames at full rate (no tracker)."
"$probe" report "$out/rows.jsonl" "$note" "$stem"
if [ -n "${OLD:-}" ]; then
  echo "agents: per hop, the old build against this one (3 robots)" >&2
  "$OLD/supervisor" --config deploy/pipeline.toml --json --seconds "$seconds" --model models/paper.model > "$out/old-3.json"
  $bin/supervisor --config deploy/pipeline.toml --json --seconds "$seconds" --robots 3 --model models/paper.model > "$out/new-3.json"
  python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
old, new = (json.load(open(f"{out}/{k}-3.json")) for k in ("old", "new"))
print("\n| hop (paper model, 3 robots, 60 Hz) | old build p50 / p99 µs | this build p50 / p99 µs |")
print("|---|---|---|")
for hop in list(new["latency_us"]["per_hop"]) + ["end_to_end"]:
    q = lambda r: r["latency_us"]["per_hop"].get(hop) if hop != "end_to_end" else r["latency_us"]["end_to_end"]
    a, b = q(old), q(new)
    if a and b:
        print(f"| {hop} | {a['p50']:.1f} / {a['p99']:.1f} | {b['p50']:.1f} / {b['p99']:.1f} |")
PY
fi
