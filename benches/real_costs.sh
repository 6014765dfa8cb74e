#!/usr/bin/env bash
# The per-frame work of the ball games' agent models on the real match they were trained for:
# the feature server's and the classifier's instructions per frame (callgrind, counted at two
# frame counts so setup cancels) for each model of models/real/, on the half it is tested on
# (SkillCorner, 22 players and the ball, `tests/data/real`). The catalog's models compute the
# whole hand-written catalog; a generated model's feature server computes only what it selected.
#   benches/real_costs.sh [OUT_DIR]   → OUT_DIR/real-costs.jsonl and a table on stdout
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-real-costs}
mkdir -p "$out"
command -v valgrind >/dev/null || { apt-get update -qq && apt-get install -y -qq valgrind >/dev/null; }
cargo build --release -q -p seeker
cargo build --release -q --example agent_cost
seeker=target/release/seeker
probe=target/release/examples/agent_cost
for half in p1 p2; do
  for task in team holder; do
    [ -f "$out/skillcorner-$half-$task.mcap" ] && continue
    classes=(); [ "$task" = team ] && classes=(--classes home,away)
    "$seeker" import --format tracks --units m "tests/data/real/skillcorner-$half.tracks.csv.gz" \
      --labels "tests/data/real/skillcorner-$half.$task.csv.gz" "${classes[@]}" \
      --out "$out/skillcorner-$half-$task.mcap" >/dev/null
  done
done
count() { # model, recording, stage, frames → instructions
  MODEL=$1 valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \
    --toggle-collect=agent_cost::measured "$probe" measure-on "$2" "$3" "$4" 2>&1 >/dev/null |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
: > "$out/real-costs.jsonl"
echo "| model | tested on | features Ir/frame | classifier Ir/frame |"
echo "|---|---|---:|---:|"
for model in models/real/*-skillcorner-p[12].model; do
  name=$(basename "$model" .model)
  task=${name%%-*}
  trained=${name##*-}
  tested=p2; [ "$trained" = p2 ] && tested=p1
  rec="$out/skillcorner-$tested-$task.mcap"
  ir=()
  for stage in features classifier; do
    a=$(count "$model" "$rec" $stage 200); b=$(count "$model" "$rec" $stage 1200)
    ir+=("$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.1f", (b - a) / 1000 }')")
  done
  echo "{\"model\": \"$name\", \"tested_on\": \"skillcorner-$tested\", \"features_instructions\": ${ir[0]}, \"classifier_instructions\": ${ir[1]}}" >> "$out/real-costs.jsonl"
  echo "| $name | skillcorner-$tested | ${ir[0]} | ${ir[1]} |"
done
