#!/usr/bin/env bash
# Training benchmarks: the ℓ1 path with each optimizer, and Seeker against python-crfsuite on
# the same exported observations (the state-only feature set CRFsuite can express).
#   benches/training.sh [OUT_DIR] [PARTS]   (needs python3; installs python-crfsuite with pip)
# PARTS is "paths peer" (the default), "paths" or "peer"; a part left out keeps the results
# already in OUT_DIR. Writes OUT_DIR/*.json and prints the tables. Each CRFsuite fit takes
# minutes (the ℓ1 one at c1 = 10 about a quarter of an hour).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/bench-training}
parts=${2:-paths peer}
mkdir -p "$out"
cargo build --profile timing -q -p seeker
S=target/timing/seeker
python3 -c "import pycrfsuite" 2>/dev/null || python3 -m pip install -q python-crfsuite

for source in sim vision; do
  seed=$([ $source = sim ] && echo 101 || echo 201)
  [ -f "$out/$source-train.mcap" ] || $S dataset --source $source --seed $seed --seconds 600 --out "$out/$source-train.mcap" >/dev/null
  [ -f "$out/$source-holdout.mcap" ] || $S dataset --source $source --seed $((seed + 1)) --seconds 600 --out "$out/$source-holdout.mcap" >/dev/null
  [ -f "$out/$source-test.mcap" ] || $S dataset --source $source --seed $((seed + 2)) --seconds 600 --out "$out/$source-test.mcap" >/dev/null
  [[ $parts == *paths* ]] || continue
  for optimizer in pcg owlqn proxqn; do
    echo "training: $source ℓ1 path by $optimizer" >&2
    $S path --train "$out/$source-train.mcap" --holdout "$out/$source-holdout.mcap" --out "$out/path-$source-$optimizer" --optimizer $optimizer --steps 100 --json > "$out/path-$source-$optimizer.json"
  done
  # The agent model's path over the generated tag space (issue 39's aim: 100 λ on 36,000
  # frames in 30 s), trained for the live filter.
  for optimizer in owlqn proxqn; do
    echo "training: $source agent ℓ1 path by $optimizer" >&2
    $S path --model agent --objective filter --train "$out/$source-train.mcap" --holdout "$out/$source-holdout.mcap" --out "$out/agent-path-$source-$optimizer" --optimizer $optimizer --steps 100 --json > "$out/agent-path-$source-$optimizer.json"
  done
done

# The peer: python-crfsuite on the vision data, state-only observations standardized alike.
if [[ $parts == *peer* ]]; then
$S export --data "$out/vision-train.mcap" --format crfsuite --out "$out/train.crfsuite" --standardize-with "$out/vision-train.mcap" 2>/dev/null
$S export --data "$out/vision-test.mcap" --format crfsuite --out "$out/test.crfsuite" --standardize-with "$out/vision-train.mcap" 2>/dev/null
for run in "l2 1" "l1 100" "l1 10"; do
  set -- $run
  reg=$1; lambda=$2
  echo "training: ours, state-only $reg λ=$lambda" >&2
  $S train --data "$out/vision-train.mcap" --feature-set state-only --reg $reg --lambda $lambda --out "$out/ours-$reg-$lambda.model" --json > "$out/ours-$reg-$lambda.json"
  $S eval --model "$out/ours-$reg-$lambda.model" --data "$out/vision-test.mcap" --json > "$out/ours-$reg-$lambda-eval.json"
  if [ $reg = l1 ]; then
    # CRFsuite's own method, for the same algorithm on both sides.
    echo "training: ours, state-only l1 λ=$lambda by OWL-QN" >&2
    $S train --data "$out/vision-train.mcap" --feature-set state-only --reg l1 --lambda $lambda --optimizer owlqn --out "$out/ours-owlqn-$lambda.model" --json > "$out/ours-owlqn-$lambda.json"
    $S eval --model "$out/ours-owlqn-$lambda.model" --data "$out/vision-test.mcap" --json > "$out/ours-owlqn-$lambda-eval.json"
  fi
  echo "training: python-crfsuite $reg c=$lambda" >&2
  if [ $reg = l2 ]; then c="--c2 $lambda"; else c="--c1 $lambda"; fi
  python3 benches/crfsuite_compare.py "$out/train.crfsuite" "$out/test.crfsuite" $c > "$out/crfsuite-$reg-$lambda.json"
done
fi

python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
rows = []
print("| source | optimizer | λ values | seconds | iterations | evaluations | λ* | active at λ* | hold-out error % |")
print("|---|---|---|---|---|---|---|---|---|")
for source in ["sim", "vision"]:
    for model, opts in [("path", ["pcg", "owlqn", "proxqn"]), ("agent-path", ["owlqn", "proxqn"])]:
        for opt in opts:
            p = json.load(open(f"{out}/{model}-{source}-{opt}.json"))
            name = opt if model == "path" else f"agent model, {opt}"
            print(f"| {source} | {name} | {p['steps']} | {p['seconds']:.1f} | {p['iterations']} | {p['evaluations']} | {p['best_lambda']:.3f} | {p['best_active']} | {100*p['best_holdout_error']:.2f} |")
print()
print("| fit (vision, state-only, 36,000 frames) | tool | seconds | iterations | s / iteration | objective | non-zero weights | test error % |")
print("|---|---|---|---|---|---|---|---|")
for reg, lam in [("l2", "1"), ("l1", "100"), ("l1", "10")]:
    o = json.load(open(f"{out}/ours-{reg}-{lam}.json")); e = json.load(open(f"{out}/ours-{reg}-{lam}-eval.json"))
    c = json.load(open(f"{out}/crfsuite-{reg}-{lam}.json"))
    print(f"| {reg} λ = {lam} | Seeker ({o['optimizer']}) | {o['seconds']:.2f} | {o['iterations']} | {o['seconds']/max(1,o['iterations']):.4f} | {o['objective']:.3f} | {o['active_features']} | {100*e['error_rate']:.2f} |")
    if reg == "l1" and os.path.exists(f"{out}/ours-owlqn-{lam}.json"):
        o = json.load(open(f"{out}/ours-owlqn-{lam}.json")); e = json.load(open(f"{out}/ours-owlqn-{lam}-eval.json"))
        print(f"| {reg} λ = {lam} | Seeker (owlqn) | {o['seconds']:.2f} | {o['iterations']} | {o['seconds']/max(1,o['iterations']):.4f} | {o['objective']:.3f} | {o['active_features']} | {100*e['error_rate']:.2f} |")
    print(f"| {reg} c = {lam} | python-crfsuite | {c['seconds']:.2f} | {c['iterations']} | {c['seconds_per_iteration']:.4f} | {c['objective']:.3f} | {c['nonzero_weights']} | {100*c['test_error_rate']:.2f} |")
PY
