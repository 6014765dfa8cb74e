#!/usr/bin/env bash
# Pipeline benchmarks. (1) Latency at the floor: the four processes at 60 Hz for 60 s, for each
# wake strategy (block, predictive) with and without --realtime, with the full-set model and the
# committed λ* model, on a quiet machine and with both cores loaded (stress-ng --cpu 2, normal
# priority); and the in-process twin with the same strategies. Each row: end to end and per hop
# p50 / p99 / p99.9 / max, deadline misses, CPU per service (% of a core) and spin time per
# frame; beside them the same chain's floor without Seeker or iceoryx2 (benches/chain_probe.c:
# four processes spinning on shared counters under SCHED_FIFO). (2) Throughput: --rate max over a 36,000-frame recording, processes and twin. (3) The
# floor under one hop (an iceoryx2 publisher and subscriber alone, and a bare pipe) at 60 Hz,
# 1 kHz and 10 kHz. (4) Split across two hosts (two network namespaces joined by veth, placed
# by deploy/pipeline.toml's [hosts]; needs root): the network hop at 60 Hz beside the same run's
# shared-memory hop on one host, TLS against plain TCP (three interleaved runs each), and the
# bridge's throughput at --rate max over both. Binaries built with
# the `timing` profile (lto, one codegen unit).
#   benches/pipeline.sh [OUT_DIR] [SECONDS] [PARTS]
# PARTS: comma-separated, of latency, max, floor, split (default: all four).
# Writes one JSON report per run into OUT_DIR and prints the tables.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-pipeline}
seconds=${2:-60}
parts=${3:-latency,max,floor,split}
want() { [[ ",$parts," == *",$1,"* ]]; }
mkdir -p "$out"
source benches/hogs.sh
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
declare -A mode=(
  [block]="--wake block --no-realtime"
  [block-rt]="--wake block --realtime"
  [predictive]="--wake predictive --no-realtime"
  [predictive-rt]="--wake predictive --realtime"
)
declare -A model=([full]="$out/full.model" [selected]=models/paper.model)
cc -O2 -o "$out/chain_probe" benches/chain_probe.c
want latency && for load in quiet loaded; do
  [ $load = loaded ] && hogs
  echo "pipeline: the chain's floor without iceoryx2 ($load)" >&2
  "$out/chain_probe" 1 300 1 > "$out/floor-$load.txt"
  for m in full selected; do
    for w in block block-rt predictive predictive-rt; do
      # shellcheck disable=SC2086
      run "live-$load-$m-$w" --seconds "$seconds" --model "${model[$m]}" ${mode[$w]}
    done
    echo "pipeline: in-process twin ($load, $m)" >&2
    $S run --in-process --seconds "$seconds" --model "${model[$m]}" --wake block --json > "$out/twin-$load-$m-block.json"
    $S run --in-process --seconds "$seconds" --model "${model[$m]}" --wake predictive --realtime --json > "$out/twin-$load-$m-predictive-rt.json"
  done
  stop_hogs
done
if want max; then
  run max-full --source "replay:$out/replay.mcap" --rate max --model "$out/full.model"
  run max-selected --source "replay:$out/replay.mcap" --rate max --model models/paper.model
  echo "pipeline: in-process twin at max rate" >&2
  $S run --in-process --source "replay:$out/replay.mcap" --rate max --model models/paper.model --json > "$out/twin-max-selected.json"
  $S run --in-process --source "replay:$out/replay.mcap" --rate max --model "$out/full.model" --json > "$out/twin-max-full.json"
fi
if want floor; then
  echo "pipeline: the floor under one hop" >&2
  : > "$out/hop-floor.jsonl"
  for period_us in 16667 1000 100; do
    frames=$(( period_us > 1000 ? 1200 : 20000 ))
    $bin/examples/wakeup --period-us $period_us --frames $frames >> "$out/hop-floor.jsonl"
    python3 benches/pipe_wakeup.py $period_us $frames >> "$out/hop-floor.jsonl"
  done
fi
if want split; then
  source benches/netns.sh
  hosts_up
  # The hosts' certificates, as the README has a user make them, and the committed config
  # naming them.
  certs="$out/certs"
  rm -rf "$certs"
  deploy/make-certs.sh "$certs" vision-pc "recognizer@$addr_b"
  sed -e "s|deploy/certs/|$certs/|" deploy/pipeline.toml > "$out/split.toml"
  # NAME, DOORS (tls: the committed TLS; tcp: plain TCP, chosen), host A's own arguments (one
  # word list), then both hosts' arguments. Host B (the recognizer) first: host A's bridge
  # waits for it.
  split_run() {
    local name=$1 doors=$2 a_args=$3; shift 3
    local plain=(); [ "$doors" = tcp ] && plain=(--net-plain)
    echo "pipeline: split across hosts, $name" >&2
    on_b $bin/supervisor --config "$out/split.toml" --json --host recognizer \
      --net-listen "$doors/$addr_b:7447" "${plain[@]}" --net-run bench "$@" > "$out/$name-B.json" &
    local b=$!
    # shellcheck disable=SC2086
    on_a $bin/supervisor --config "$out/split.toml" --json --host vision-pc \
      --net-connect "$doors/$addr_b:7447" "${plain[@]}" --net-run bench $a_args "$@" > "$out/$name-A.json"
    wait $b
  }
  for w in auto block; do
    sched=(); [ $w = block ] && sched=(--wake block --no-realtime)
    run "onehost-$w" --seconds "$seconds" "${sched[@]}"
  done
  split_run split-block tls "--seconds $seconds" --wake block --no-realtime
  # TLS against plain TCP, interleaved, so that the machine's mood falls on both alike.
  for rep in 1 2 3; do
    split_run "split-tls-$rep" tls "--seconds $seconds"
    split_run "split-tcp-$rep" tcp "--seconds $seconds"
  done
  split_run split-max tls "--source replay:$out/replay.mcap" --rate max
  split_run split-max-tcp tcp "--source replay:$out/replay.mcap" --rate max
  hosts_down
fi

python3 - "$out" "$parts" <<'PY'
import json, os, sys
out = sys.argv[1]
parts = sys.argv[2].split(",")
hops = ["source_to_tracker", "tracker", "tracker_to_features", "features", "features_to_classifier", "classifier"]
q4 = lambda d: f"{d['p50']:.1f} / {d['p99']:.1f} / {d['p999']:.1f} / {d['max']:.0f}"
def load(name):
    return json.load(open(f"{out}/{name}.json"))
def cpu(r):
    wall = max(r["wall_seconds"], 1e-9)
    return ", ".join(f"{k} {100 * v / wall:.1f}" for k, v in r["cpu_seconds"].items())
def spin(r):
    return ", ".join(f"{k} {w['spin_us_per_frame']:.0f}" for k, w in r.get("wake", {}).items()) or "-"
if "latency" in parts:
    live = []
    for load_ in ["quiet", "loaded"]:
        for m in ["full", "selected"]:
            for w in ["block", "block-rt", "predictive", "predictive-rt"]:
                live.append(f"live-{load_}-{m}-{w}")
            live += [f"twin-{load_}-{m}-block", f"twin-{load_}-{m}-predictive-rt"]
    print("| run | frames | lost | deadline misses | end to end µs p50 / p99 / p99.9 / max | feature compute ns p50 | CPU % of a core | spin µs/frame |")
    print("|---|---|---|---|---|---|---|---|")
    for name in live:
        r = load(name)
        print(f"| {name} | {r['frames_classified']}/{r['frames_published']} | {r['frames_lost']} | {r['deadline_misses']} | {q4(r['latency_us']['end_to_end'])} | {r['feature_compute_ns']['p50']:.0f} | {cpu(r)} | {spin(r)} |")
    print()
    print("| run | " + " | ".join(f"{h} µs p50 / p99 / p99.9 / max" for h in hops) + " |")
    print("|---|" + "---|" * len(hops))
    for name in live:
        r = load(name)
        print(f"| {name} | " + " | ".join(q4(r["latency_us"]["per_hop"][h]) for h in hops) + " |")
    print()
    print("Full against λ*, end to end p50 difference beside the feature-compute p50 difference (µs):")
    for load_ in ["quiet", "loaded"]:
        for w in ["block", "block-rt", "predictive", "predictive-rt"]:
            f, s_ = load(f"live-{load_}-full-{w}"), load(f"live-{load_}-selected-{w}")
            de = f["latency_us"]["end_to_end"]["p50"] - s_["latency_us"]["end_to_end"]["p50"]
            dc = (f["feature_compute_ns"]["p50"] - s_["feature_compute_ns"]["p50"]) / 1e3
            dh = f["latency_us"]["per_hop"]["features"]["p50"] - s_["latency_us"]["per_hop"]["features"]["p50"]
            print(f"- {load_} {w}: end to end {de:+.1f}, features hop {dh:+.1f}, feature compute {dc:+.2f}")
    print()
    for load_ in ["quiet", "loaded"]:
        print(f"- chain floor ({load_}): " + open(f"{out}/floor-{load_}.txt").read().strip())
    print()
if "max" in parts:
    runs = ["max-full", "max-selected", "twin-max-full", "twin-max-selected"]
    print("| run | frames | lost | frames/s | end to end µs p50 / p99 / p99.9 / max | feature compute ns p50 / p99 / max | functions |")
    print("|---|---|---|---|---|---|---|")
    for name in runs:
        r = load(name)
        f = r["feature_compute_ns"]
        print(f"| {name} | {r['frames_classified']}/{r['frames_published']} | {r['frames_lost']} | {r['frames_per_second']:.0f} | {q4(r['latency_us']['end_to_end'])} | {f['p50']:.0f} / {f['p99']:.0f} / {f['max']:.0f} | {r['observation_functions_computed']} |")
    print()
if "floor" in parts:
    print("| period | iceoryx2 hop µs p50 / p99 / p99.9 / max | bare pipe wake-up µs p50 / p99 / p99.9 / max |")
    print("|---|---|---|")
    floor = {}
    for line in open(f"{out}/hop-floor.jsonl"):
        r = json.loads(line)
        floor.setdefault(r["period_us"], {}).update(r)
    for period, r in floor.items():
        print(f"| {period} µs | {q4(r['hop_us'])} | {q4(r['pipe_wake_us'])} |")
if "split" in parts:
    q3 = lambda d: f"{d['p50']:.1f} / {d['p99']:.1f} / {d['max']:.0f}" if d else "-"
    print("| run | A published / forwarded | B classified | lost | network hop µs p50 / p99 / max | tracker → features µs p50 / p99 / max | end to end µs p50 / p99 / max | round trip µs | clock offset µs | frames/s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    names = ["onehost-auto", "onehost-block", "split-block"] + [f"split-{d}-{r}" for r in (1, 2, 3) for d in ("tls", "tcp")] + ["split-max", "split-max-tcp"]
    for name in names:
        split_ = name.startswith("split")
        b_ = load(f"{name}-B" if split_ else name)
        a_ = load(f"{name}-A") if split_ else b_
        hop = b_.get("network_hop") or {}
        fwd = a_.get("frames_forwarded", "-")
        print(f"| {name} | {a_['frames_published']} / {fwd} | {b_['frames_classified']} | {b_['frames_lost']} | {q3(hop.get('network_us'))} | {q3(b_['latency_us']['per_hop']['tracker_to_features'])} | {q3(b_['latency_us']['end_to_end'])} | {hop.get('round_trip_us') or '-'} | {hop.get('clock_offset_us') or '-'} | {b_['frames_per_second']:.0f} |")
    # The medians of the interleaved runs: what TLS costs the hop.
    med = lambda v: sorted(v)[len(v) // 2]
    by = {d: [load(f"split-{d}-{r}-B")["network_hop"]["network_us"] for r in (1, 2, 3)] for d in ("tls", "tcp")}
    for q in ("p50", "p99"):
        tls_, tcp_ = med([h[q] for h in by["tls"]]), med([h[q] for h in by["tcp"]])
        print(f"network hop {q}, median of 3 interleaved runs: TLS {tls_:.1f} µs, plain TCP {tcp_:.1f} µs, TLS/TCP {tls_ / tcp_:.2f}x")
    mx = {d: load(n + "-B")["frames_per_second"] for d, n in (("tls", "split-max"), ("tcp", "split-max-tcp"))}
    print(f"at --rate max: TLS {mx['tls']:.0f} frames/s, plain TCP {mx['tcp']:.0f} frames/s")
PY
