#!/usr/bin/env bash
# Measures what every observation function and every shared part of the extended catalog (the
# paper's included) costs per frame, and writes the cost table the cost-aware selection reads:
# shared/features/costs.json. Instructions are counted by valgrind's callgrind (deterministic);
# each measurement runs at N1 and N2 frames inside one call of `measured`, with a dump after each
# call, and the difference is N2 − N1 frames' work. Nanoseconds are native medians.
#   benches/feature_costs.sh [N1] [N2]
set -euo pipefail
cd "$(dirname "$0")/.."
n1=${1:-200}
n2=${2:-1200}
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q --example feature_cost
bin=target/release/examples/feature_cost
dumps=$(mktemp -d)
trap 'rm -rf "$dumps"' EXIT
valgrind --tool=callgrind --collect-atstart=no --toggle-collect=feature_cost::measured \
  --dump-after=feature_cost::measured --callgrind-out-file="$dumps/out" \
  "$bin" probe "$n1" "$n2" 2>"$dumps/log" >/dev/null || { cat "$dumps/log"; exit 1; }
# One dump per call (out.1, out.2, …), in call order.
for f in $(cd "$dumps" && ls out.* | sort -t. -k2 -n); do
  sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$dumps/$f"
done >"$dumps/counts"
"$bin" table "$dumps/counts" $((n2 - n1)) shared/features/costs.json
