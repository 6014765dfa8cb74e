#!/usr/bin/env bash
# Makes models/default.model, the model the live pipeline runs when given none: the learning
# curve's best live point (results/agent-model/learning-curve.md). The `vision` source (cameras
# and EKF), trained for the causal filter the live classifier runs (--objective filter) on 180
# minutes of game (18 games of 600 s), λ* by the filter's error on a hold-out game. The seeds
# and settings are the learning curve's, so this is that point's model.
#   models/make-default.sh [OUT]    (default OUT: models/default.model)
# MODEL chooses the parametrization: agent (the default: weights tied across agents, ℓ2 over
# the curve's grid; about 5 minutes on two cores) or paper (one weight vector per label; the ℓ1
# path; about 30 minutes; models/paper.model is MODEL=paper's model).
# For MODEL=agent, SPACE chooses what it selects from: catalog (the default: the hand-written
# tag catalog, ℓ2 over the grid; the committed model) or generated (the ℓ1 path over the
# generated candidate space, λ* by SELECT_BY, default the task's: the filter's error for tag;
# about 40 minutes). The generated space's model did not beat the catalog's on the learning
# curve's games (models/README.md), so the default stays the catalog's.
# For MODEL=paper, CATALOG (paper | extended) and PENALTY (l1 | group-l1 | cost-group-l1)
# choose the catalog and the penalty (default: paper, l1).
# A quick model of the same recipe, to check that a change moved nothing (a minute or two):
#   GAMES=2 GAME_SECONDS=60 STEPS=6 models/make-default.sh /tmp/quick.model
# SEEKER=PATH runs that `seeker` binary instead of building one (an older build, to compare).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(realpath -m "${1:-models/default.model}")
model=${MODEL:-agent}
catalog=${CATALOG:-paper}
penalty=${PENALTY:-l1}
space=${SPACE:-catalog}
select_by=()
[ -n "${SELECT_BY:-}" ] && select_by=(--select-by "$SELECT_BY")
games=${GAMES:-18}
game_seconds=${GAME_SECONDS:-600}
steps=${STEPS:-40}
if [ -n "${SEEKER:-}" ]; then
  seeker=$SEEKER
else
  cargo build --release -q -p seeker
  seeker=target/release/seeker
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
train=()
for seed in $(seq 210000 $((210000 + games - 1))); do
  $seeker dataset --source vision --seed "$seed" --seconds "$game_seconds" --out "$work/train-$seed.mcap" >/dev/null
  train+=("$work/train-$seed.mcap")
done
$seeker dataset --source vision --seed 220000 --seconds "$game_seconds" --out "$work/holdout.mcap" >/dev/null
case $model in
  agent)
    case $space in
      catalog)
        $seeker path --model agent --space catalog --train "${train[@]}" \
          --holdout "$work/holdout.mcap" --objective filter --relative-decrease 1e-4 \
          --out "$work/path" ;;
      generated)
        $seeker path --model agent --space generated --train "${train[@]}" \
          --holdout "$work/holdout.mcap" --objective filter "${select_by[@]}" \
          --patience 15 --out "$work/path" ;;
      *) echo "SPACE must be catalog or generated, found $space" >&2; exit 2 ;;
    esac ;;
  paper)
    $seeker path --train "${train[@]}" --holdout "$work/holdout.mcap" --objective filter \
      --catalog "$catalog" --penalty "$penalty" \
      --ratio 0.7 --steps "$steps" --patience 4 --relative-decrease 1e-4 --out "$work/path" ;;
  *) echo "MODEL must be agent or paper, found $model" >&2; exit 2 ;;
esac
cp "$work/path/best.model" "$out"
$seeker model show "$out" | head -2
