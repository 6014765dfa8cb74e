#!/usr/bin/env bash
# The cost of watching: the live pipeline at 60 Hz for SECONDS without the viewer, with the
# viewer and nobody watching, with a Foxglove protocol client subscribed to every channel (the
# viewer's own cost of sending, no rendering), and with its page open in headless Chromium on
# the same machine (a user watching: the browser's rendering competes for the cores), ROUNDS
# times in turn, under both schedulings (the default: SCHED_FIFO where
# granted, predictive waits; and the normal scheduler with blocking waits). Prints end-to-end
# p50 / p99 and the viewer's CPU (its CPU seconds over the run's wall time), each the median of
# the rounds, and the p99 ratio against the run without the viewer.
#   benches/viewer.sh [OUT_DIR] [SECONDS] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-viewer}
seconds=${2:-30}
rounds=${3:-3}
mkdir -p "$out"
[ -d tests/browser/node_modules ] || npm ci --prefix tests/browser --no-audit --no-fund
cargo build --release -q --bins --workspace
sup=target/release/supervisor
run() { # name, scheduling flags... → $out/<name>.json
  local name=$1; shift
  "$sup" --config deploy/pipeline.toml --json --seconds "$seconds" "$@" > "$out/$name.json"
}
for r in $(seq 1 "$rounds"); do
  for sched in default normal; do
    flags=()
    [ "$sched" = normal ] && flags=(--wake block --no-realtime)
    run "$sched-none-$r" "${flags[@]}"
    run "$sched-viewer-$r" "${flags[@]}" --view --view-http 127.0.0.1:18080 --view-ws 127.0.0.1:18765
    run "$sched-client-$r" "${flags[@]}" --view --view-http 127.0.0.1:18080 --view-ws 127.0.0.1:18765 &
    pid=$!
    until (exec 3<>/dev/tcp/127.0.0.1/18765) 2>/dev/null; do sleep 0.1; done
    (cd tests/browser && node protocol.mjs ws://127.0.0.1:18765 seconds $((seconds - 4))) > "$out/$sched-client-$r.client.json"
    wait "$pid"
    run "$sched-watched-$r" "${flags[@]}" --view --view-http 127.0.0.1:18080 --view-ws 127.0.0.1:18765 &
    pid=$!
    until (exec 3<>/dev/tcp/127.0.0.1/18080) 2>/dev/null; do sleep 0.1; done
    (cd tests/browser && node page.mjs watch http://127.0.0.1:18080/ "../../$out" $((seconds - 4))) \
      > "$out/$sched-watched-$r.page.json"
    wait "$pid"
  done
done
python3 - "$out" "$rounds" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
med = statistics.median
print(f'{"scheduling":<10} {"viewer":<26} {"e2e p50 µs":>11} {"e2e p99 µs":>11} {"p99 ×":>7} {"misses":>7} {"viewer CPU":>11} {"lost":>5} {"page fps":>9} {"Chromium CPU":>13}')
for sched in ["default", "normal"]:
    base = None
    for case, label in [("none", "none"), ("viewer", "running, nobody watching"),
                        ("client", "a protocol client"), ("watched", "the page in Chromium")]:
        rs = [json.load(open(f"{out}/{sched}-{case}-{r}.json")) for r in range(1, rounds + 1)]
        p50 = med(r["latency_us"]["end_to_end"]["p50"] for r in rs)
        p99 = med(r["latency_us"]["end_to_end"]["p99"] for r in rs)
        lost = sum(r["frames_lost"] for r in rs)
        misses = sum(r["deadline_misses"] for r in rs)
        cpu = med(r["cpu_seconds"].get("viewer", 0.0) / r["wall_seconds"] for r in rs)
        base = base or p99
        fps, chromium = "", ""
        if case == "watched":
            pages = [json.load(open(f"{out}/{sched}-{case}-{r}.page.json")) for r in range(1, rounds + 1)]
            fps = f'{med(float(p["last"]["fps"]) for p in pages):.0f}'
            chromium = f'{100 * med(p["chromium_cpu_s"] / q["wall_seconds"] for p, q in zip(pages, rs)):.0f} %'
        cpu_text = f"{100 * cpu:.2f} %" if case != "none" else "–"
        print(f"{sched:<10} {label:<26} {p50:>11.1f} {p99:>11.1f} {p99 / base:>7.3f} {misses:>7} {cpu_text:>11} {lost:>5} {fps:>9} {chromium:>13}")
PY
