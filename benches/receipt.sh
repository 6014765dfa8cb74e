#!/usr/bin/env bash
# Latency where the labels arrive, beside the floor. ROUNDS interleaved rounds on this machine,
# each: the bare chain probe (benches/chain_probe.c: four processes on shared counters under
# SCHED_FIFO, lead 300 µs, no Seeker, no iceoryx2), then the live pipeline for SECONDS at 60 Hz
# on the default config and model, recording its labels (the recorder stamps each label's
# arrival). Interleaved, so a host stall in one round does not fall on one side only; the
# medians over rounds are printed, with every round's figures. With a fourth argument
# `rehearsal`, each round also runs the pipeline with `[latency] rehearse = false`, the
# stages' rehearsal left out: what it buys, end to end and hop by hop.
#   benches/receipt.sh [OUT_DIR] [ROUNDS] [SECONDS] [rehearsal]
# Binaries built with the `timing` profile (lto, one codegen unit).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-receipt}
rounds=${2:-5}
seconds=${3:-30}
ab=${4:-}
mkdir -p "$out"
arms=(pipeline)
if [ "$ab" = rehearsal ]; then
  arms+=(norehearsal)
  sed -e 's/^rehearse = true$/rehearse = false/' deploy/pipeline.toml > "$out/norehearsal.toml"
  grep -q '^rehearse = false$' "$out/norehearsal.toml"
elif [ -n "$ab" ]; then
  echo "receipt: the fourth argument is 'rehearsal' or nothing, found '$ab'" >&2
  exit 2
fi
cargo build --profile timing -q --bins --workspace
bin=target/timing
cc -O2 -o "$out/chain_probe" benches/chain_probe.c
for k in $(seq 1 "$rounds"); do
  echo "receipt: round $k of $rounds: the chain probe" >&2
  "$out/chain_probe" 1 300 1 > "$out/probe-$k.txt"
  for arm in "${arms[@]}"; do
    config=deploy/pipeline.toml; [ "$arm" = norehearsal ] && config="$out/norehearsal.toml"
    echo "receipt: round $k of $rounds: $arm, $seconds s" >&2
    rm -f "$out/labels-$arm-$k.mcap"
    $bin/supervisor --config "$config" --json --seconds "$seconds" \
      --record "$out/labels-$arm-$k.mcap" --record-topics labels > "$out/$arm-$k.json"
  done
done
for arm in "${arms[@]}"; do
python3 - "$out" "$rounds" "$arm" <<'EOF'
import json, re, statistics, sys
out, rounds, arm = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows = []
print(f"{arm}:")
for k in range(1, rounds + 1):
    probe = open(f"{out}/probe-{k}.txt").read()
    p50, p99 = (float(re.search(rf"{q}=([0-9.]+)", probe).group(1)) for q in ("p50", "p99"))
    r = json.load(open(f"{out}/{arm}-{k}.json"))
    lat = r["latency_us"]
    rows.append({
        "probe": (p50, p99),
        "publish": (lat["end_to_end"]["p50"], lat["end_to_end"]["p99"]),
        "receipt": (lat["to_receipt"]["p50"], lat["to_receipt"]["p99"]),
        "hop": (lat["publish_to_receipt"]["p50"], lat["publish_to_receipt"]["p99"]),
        "lost": r["frames_lost"], "misses": r["deadline_misses"],
        "per_hop": {h: v["p50"] for h, v in lat["per_hop"].items()},
    })
def med(key, i):
    return statistics.median(row[key][i] for row in rows)
print("| round | chain probe p50 / p99 µs | pipeline to publish p50 / p99 µs | to receipt p50 / p99 µs | classifier → recorder p50 / p99 µs | lost | misses |")
print("|---|---|---|---|---|---|---|")
for k, row in enumerate(rows, 1):
    cells = " | ".join(f"{row[key][0]:.1f} / {row[key][1]:.1f}" for key in ("probe", "publish", "receipt", "hop"))
    print(f"| {k} | {cells} | {row['lost']} | {row['misses']} |")
cells = " | ".join(f"{med(key, 0):.1f} / {med(key, 1):.1f}" for key in ("probe", "publish", "receipt", "hop"))
print(f"| **median** | {cells} | | |")
print(f"ratios of medians to the probe: to publish p50 {med('publish', 0) / med('probe', 0):.2f}x, "
      f"p99 {med('publish', 1) / med('probe', 1):.2f}x; to receipt p50 {med('receipt', 0) / med('probe', 0):.2f}x, "
      f"p99 {med('receipt', 1) / med('probe', 1):.2f}x")
hops = list(rows[0]["per_hop"])
print("per hop, median p50 µs: " + ", ".join(f"{h} {statistics.median(row['per_hop'][h] for row in rows):.1f}" for h in hops))
EOF
done
