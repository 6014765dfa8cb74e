#!/usr/bin/env python3
"""python-crfsuite's rows of `seeker benchmark real --crfsuite PYTHON`, which runs this script
on files it writes in CRFsuite's data format (one task, one split):

  --fit      labelled sequences to fit on (the first 80 % of the training half);
  --holdout  the rest of the training half, `?` for an unknown label, to choose c1 on;
  --tag NAME=FILE  streams to tag whole (their labels are all `?`);
  --c1 A,B,…  the tuned fit's grid of c1 (default the six below; a quick benchmark passes two).

Two fits, as a CRFsuite user would run them:
  defaults  pycrfsuite.Trainer's own parameters (L-BFGS, c1 = 0, c2 = 1);
  l1 tuned  OWL-QN (c2 = 0) over a grid of c1, the one that agrees most with the hold-out,
            each fit stopped as Seeker's are in this benchmark: when the objective falls by
            less than 1e-4 (relative) over 10 iterations (CRFsuite's delta; with its default
            1e-5 the holder's grid on one half had not finished after 20 minutes).
fit_s is the time CRFsuite spends in train(): every fit of the grid for the tuned one.

Prints one JSON object: {"version", "fits": [{"method", "fit_s", "fitted", "predictions":
{NAME: [label per item]}}]}. Seeker scores the labels itself, as it scores every method.
"""
import argparse
import json
import os
import sys
import tempfile
import time

import pycrfsuite

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from crfsuite_compare import read  # noqa: E402  (the reader of the same data format)

# c1 for the tuned fit: CRFsuite's objective is -sum log p + c1 |w|_1, so c1 is Seeker's λ.
C1_GRID = [0.03, 0.1, 0.3, 1.0, 3.0, 10.0]
# Seeker's stopping rule in `seeker benchmark real` (select_agent_on's relative decrease).
DELTA = 1e-4


def fit(sequences, params):
    """Trains a model file with `params`; returns (path, seconds, iterations, active)."""
    trainer = pycrfsuite.Trainer(verbose=False)
    for items, labels in sequences:
        trainer.append(pycrfsuite.ItemSequence(items), labels)
    trainer.set_params(params)
    handle, path = tempfile.mkstemp(suffix=".crfsuite")
    os.close(handle)
    start = time.perf_counter()
    trainer.train(path)
    seconds = time.perf_counter() - start
    last = trainer.logparser.last_iteration or {}
    return path, seconds, len(trainer.logparser.iterations), last.get("active_features")


def tag(path, sequences):
    tagger = pycrfsuite.Tagger()
    tagger.open(path)
    labels = []
    for items, _ in sequences:
        labels.extend(tagger.tag(pycrfsuite.ItemSequence(items)))
    tagger.close()
    return labels


def agreement(path, holdout):
    """Agreement with the hold-out's known labels."""
    predicted = tag(path, holdout)
    truth = [label for _, labels in holdout for label in labels]
    known = [(p, t) for p, t in zip(predicted, truth) if t != "?"]
    return sum(p == t for p, t in known) / max(1, len(known))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fit", required=True)
    p.add_argument("--holdout", required=True)
    p.add_argument("--tag", action="append", default=[], metavar="NAME=FILE")
    p.add_argument("--c1", default=",".join(f"{c:g}" for c in C1_GRID),
                   help="the tuned fit's c1 grid, comma-separated (default: %(default)s)")
    args = p.parse_args()
    try:
        grid = [float(c) for c in args.c1.split(",")]
    except ValueError:
        sys.exit(f"--c1: expected numbers separated by commas, found {args.c1!r}")
    if not grid or any(not c > 0 for c in grid):
        sys.exit(f"--c1: expected positive numbers, found {args.c1!r}")

    train = read(args.fit)
    if not train:
        sys.exit(f"{args.fit}: no labelled sequence to fit on")
    holdout = read(args.holdout)
    streams = {}
    for spec in args.tag:
        name, sep, path = spec.partition("=")
        if not sep:
            sys.exit(f"--tag: expected NAME=FILE, found {spec!r}")
        streams[name] = read(path)

    fits = []
    path, seconds, iterations, active = fit(train, {})
    fits.append({
        "method": "defaults",
        "fit_s": seconds,
        "fitted": f"L-BFGS c2 1, {iterations} iterations, {active} features active",
        "predictions": {name: tag(path, s) for name, s in streams.items()},
    })
    os.unlink(path)

    tried, total = [], 0.0
    best = None
    for c1 in grid:
        path, seconds, iterations, active = fit(train, {"c1": c1, "c2": 0.0, "delta": DELTA})
        total += seconds
        rate = agreement(path, holdout)
        tried.append(f"{c1:g}: {100 * rate:.1f} %")
        if best is None or rate > best[0]:
            if best:
                os.unlink(best[1])
            best = (rate, path, c1, iterations, active)
        else:
            os.unlink(path)
    rate, path, c1, iterations, active = best
    fits.append({
        "method": "ℓ1 tuned",
        "fit_s": total,
        "fitted": f"OWL-QN c1 {c1:g} of {len(grid)} on the hold-out ({', '.join(tried)}), "
                  f"delta {DELTA:g}, {iterations} iterations, {active} features active",
        "predictions": {name: tag(path, s) for name, s in streams.items()},
    })
    os.unlink(path)

    json.dump({"version": getattr(pycrfsuite, "__version__", "0.9"), "fits": fits}, sys.stdout)
    print()


if __name__ == "__main__":
    main()
