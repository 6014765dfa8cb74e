#!/usr/bin/env bash
# Pipeline benchmarks: the four processes at 60 Hz for 60 s with the full-set model and with
# the committed λ* model; at --rate max over a 36,000-frame recording; and the in-process twin
# over the same; then the floor under one hop (an iceoryx2 publisher and subscriber alone, and a
# bare pipe) at 60 Hz, 1 kHz and 10 kHz. Binaries built with the `timing` profile (lto, one
# codegen unit).
#   benches/pipeline.sh [OUT_DIR]
# Writes one JSON report per run into OUT_DIR and prints the table.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-pipeline}
mkdir -p "$out"
cargo build --profile timing -q --bins --workspace
cargo build --profile timing -q -p seeker-bus --example wakeup
bin=target/timing
S=$bin/seeker
# A model that uses every observation function: ℓ2 keeps every weight non-zero.
[ -f "$out/train.mcap" ] || $S dataset --source vision --seed 201 --seconds 600 --out "$out/train.mcap" >/dev/null
[ -f "$out/full.model" ] || $S train --data "$out/train.mcap" --reg l2 --lambda 1 --out "$out/full.model" >/dev/null
# 36,000 frames of camera data to replay at maximum rate.
[ -f "$out/replay.mcap" ] || $S dataset --source vision --seed 203 --seconds 600 --with-vision --out "$out/replay.mcap" >/dev/null
run() { # name, supervisor arguments...
  local name=$1; shift
  echo "pipeline: $name" >&2
  $bin/supervisor --config deploy/pipeline.toml --json "$@" > "$out/$name.json"
}
run live-full --seconds 60 --model "$out/full.model"
run live-selected --seconds 60 --model models/default.model
run max-full --source "replay:$out/replay.mcap" --rate max --model "$out/full.model"
run max-selected --source "replay:$out/replay.mcap" --rate max --model models/default.model
echo "pipeline: in-process twin" >&2
$S run --in-process --seconds 60 --model models/default.model --json > "$out/twin-live-selected.json"
$S run --in-process --source "replay:$out/replay.mcap" --rate max --model models/default.model --json > "$out/twin-max-selected.json"
$S run --in-process --source "replay:$out/replay.mcap" --rate max --model "$out/full.model" --json > "$out/twin-max-full.json"
echo "pipeline: the floor under one hop" >&2
: > "$out/hop-floor.jsonl"
for period_us in 16667 1000 100; do
  frames=$(( period_us > 1000 ? 1200 : 20000 ))
  $bin/examples/wakeup --period-us $period_us --frames $frames >> "$out/hop-floor.jsonl"
  python3 benches/pipe_wakeup.py $period_us $frames >> "$out/hop-floor.jsonl"
done

python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
runs = ["live-full", "live-selected", "twin-live-selected", "max-full", "max-selected", "twin-max-full", "twin-max-selected"]
hops = ["source_to_tracker", "tracker", "tracker_to_features", "features", "features_to_classifier", "classifier"]
print("| run | frames | lost | deadline misses | frames/s | end to end µs p50 / p99 / p99.9 / max | " + " | ".join(f"{h} µs p50 / p99" for h in hops) + " | feature compute ns p50 / p99 / max | functions | CPU s |")
print("|---|---|---|---|---|---|" + "---|" * len(hops) + "---|---|---|")
for name in runs:
    r = json.load(open(f"{out}/{name}.json"))
    e = r["latency_us"]["end_to_end"]
    hop = " | ".join(f"{r['latency_us']['per_hop'][h]['p50']:.1f} / {r['latency_us']['per_hop'][h]['p99']:.1f}" for h in hops)
    f = r["feature_compute_ns"]
    cpu = ", ".join(f"{k} {v:.2f}" for k, v in r["cpu_seconds"].items())
    print(f"| {name} | {r['frames_classified']}/{r['frames_published']} | {r['frames_lost']} | {r['deadline_misses']} | {r['frames_per_second']:.0f} | {e['p50']:.1f} / {e['p99']:.1f} / {e['p999']:.1f} / {e['max']:.1f} | {hop} | {f['p50']:.0f} / {f['p99']:.0f} / {f['max']:.0f} | {r['observation_functions_computed']} | {cpu} |")
print()
print("| period | iceoryx2 hop µs p50 / p99 / p99.9 / max | bare pipe wake-up µs p50 / p99 / p99.9 / max |")
print("|---|---|---|")
fmt = lambda d: f"{d['p50']:.1f} / {d['p99']:.1f} / {d['p999']:.1f} / {d['max']:.1f}"
floor = {}
for line in open(f"{out}/hop-floor.jsonl"):
    r = json.loads(line)
    floor.setdefault(r["period_us"], {}).update(r)
for period, r in floor.items():
    print(f"| {period} µs | {fmt(r['hop_us'])} | {fmt(r['pipe_wake_us'])} |")
PY
