#!/usr/bin/env bash
# Instructions per frame of the feature server's work, full set against the λ* set, counted by
# valgrind's callgrind (deterministic: the same binary and inputs give the same count, whatever
# else the machine does). Each set runs at two frame counts; the difference over the extra
# frames is the per-frame count, with the setup cancelled.
#   benches/feature_instructions.sh [N1] [N2]
set -euo pipefail
cd "$(dirname "$0")/.."
n1=${1:-2000}
n2=${2:-12000}
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q --example feature_cost
bin=target/release/examples/feature_cost
count() { # set, frames → instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%-9s %10s %16s %16s %14s\n' set functions "Ir at $n1" "Ir at $n2" "Ir per frame"
for set in full selected; do
  functions=$("$bin" "$set" 1 | cut -d' ' -f1)
  a=$(count "$set" "$n1"); b=$(count "$set" "$n2")
  printf '%-9s %10s %16s %16s %14.1f\n' "$set" "$functions" "$a" "$b" \
    "$(awk -v a="$a" -v b="$b" -v n=$((n2 - n1)) 'BEGIN { print (b - a) / n }')"
done
