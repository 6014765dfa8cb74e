#!/usr/bin/env bash
# What the front's models cost where it matters: for the paper's full set (an ℓ2 model: every
# weight non-zero), the committed default model and the models given, (1) instructions per frame
# of the feature server's work, counted by callgrind at two frame counts (setup cancels), beside
# the cost table's prediction, and (2) the live pipeline at 60 Hz for SECONDS: feature compute
# and end-to-end latency p50 / p99 from the supervisor's report.
#   benches/front.sh [OUT_DIR] [SECONDS] [MODEL...]   (default MODEL: results/front-models' cheapest)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-front}
seconds=${2:-60}
shift $(( $# > 2 ? 2 : $# ))
mkdir -p "$out"
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --profile timing -q --bins --workspace
cargo build --release -q --example feature_cost
S=target/timing/seeker
probe=target/release/examples/feature_cost
[ -f "$out/train.mcap" ] || $S dataset --source vision --seed 201 --seconds 600 --out "$out/train.mcap" >/dev/null
[ -f "$out/full.model" ] || $S train --data "$out/train.mcap" --reg l2 --lambda 1 --out "$out/full.model" >/dev/null
models=("$out/full.model" models/paper.model "$@")
if [ $# -eq 0 ] && [ -f results/front-cheap.model ]; then models+=(results/front-cheap.model); fi
count() { # model, frames → instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
    --toggle-collect=feature_cost::measured "$probe" model "$1" "$2" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%-40s %9s %12s %12s %14s %14s\n' model functions "Ir/frame" "compute p50" "e2e p50 µs" "e2e p99 µs"
for m in "${models[@]}"; do
  a=$(count "$m" 200); b=$(count "$m" 1200)
  ir=$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.0f", (b - a) / 1000 }')
  name=$(basename "$m" .model)
  target/timing/supervisor --config deploy/pipeline.toml --json --seconds "$seconds" --model "$m" \
    --wake block --no-realtime > "$out/$name.json"
  python3 - "$out/$name.json" "$m" "$ir" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
f, e = r["feature_compute_ns"], r["latency_us"]["end_to_end"]
print(f'{sys.argv[2]:<40} {r["observation_functions_computed"]:>9} {sys.argv[3]:>12} {f["p50"]:>9.0f} ns {e["p50"]:>14.1f} {e["p99"]:>14.1f}')
PY
done
