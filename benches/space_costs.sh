#!/usr/bin/env bash
# The generated space's quantity costs (shared/features/space-costs.json), which cost-group-ℓ1
# reads: for each quantity, callgrind counts the feature server's plan of one candidate of it
# over a synthetic ball game of 22 players at two frame counts (setup cancels), less the
# empty plan's. Deterministic: rerun after changing a quantity or the plan's code.
#   benches/space_costs.sh [OUT]    (default OUT: shared/features/space-costs.json)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-shared/features/space-costs.json}
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q --example space_cost
probe=target/release/examples/space_cost
count() { # quantity, frames → instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
    --toggle-collect=space_cost::measured "$probe" measure "$1" "$2" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
for q in none $("$probe" list); do
  a=$(count "$q" 100); b=$(count "$q" 600)
  echo "$q $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.1f", (b - a) / 500 }')" | tee -a "$rows" >&2
done
"$probe" report "$rows" "$out"
