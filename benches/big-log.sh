#!/usr/bin/env bash
# Memory on a real-size match log: builds a ≥ 1 GiB SSL log by repeating the shipped 5 s log
# (shifted in time and frame numbers: shared/camera/examples/repeat_log.rs) and its gzipped
# copy, then measures the peak resident set of `seeker info`, `seeker calibrate-vision` and a
# replay through the whole pipeline at maximum rate (each service's peak, from the report).
# Nothing this large is committed; it lives in OUT_DIR.
#   benches/big-log.sh [OUT_DIR] [MEGABYTES]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-big-log}
mb=${2:-1024}
mkdir -p "$out"
[ -x /usr/bin/time ] || { apt-get update -qq && apt-get install -y -qq time >/dev/null; }
cargo build --release -q --bins --workspace
cargo build --release -q -p seeker-league --example repeat_log
log=$out/match.log
[ -f "$log" ] || target/release/examples/repeat_log tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log "$log" "$mb"
[ -f "$log.gz" ] || gzip -1 -k "$log"
ls -l "$log" "$log.gz"
peak() { # label, command...
  local label=$1; shift
  /usr/bin/time -f "%M %e" -o "$out/time.txt" "$@" > "$out/$label.out" 2> "$out/$label.err" || {
    echo "$label: failed (see $out/$label.err)"; return; }
  read -r kib secs < "$out/time.txt"
  awk -v l="$label" -v k="$kib" -v s="$secs" 'BEGIN { printf "%-40s peak RSS %7.1f MiB  %6.1f s\n", l, k / 1024, s }'
}
for f in "$log" "$log.gz"; do
  name=$(basename "$f")
  peak "seeker info $name" target/release/seeker info "$f" --json
  peak "seeker calibrate-vision $name" target/release/seeker calibrate-vision "$f" --json
  peak "pipeline replay of $name" target/release/supervisor --config deploy/pipeline.toml \
    --source "replay:$f" --rate max --json
  python3 -c "
import json; r = json.load(open('$out/pipeline replay of $name.out'))
print('   status', r['status'], '· frames', r['frames_classified'], 'of', r['frames_published'],
      '· peak RSS MiB per service:', {k: round(v, 1) for k, v in r['peak_rss_mib'].items()})"
done
