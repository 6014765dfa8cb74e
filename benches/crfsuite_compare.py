#!/usr/bin/env python3
"""Trains python-crfsuite (CRFsuite 0.12) on a `seeker export --format crfsuite` file and
tags a test file: the peer a user would otherwise pick, on exactly the observations Seeker
trains on. Prints one JSON object: seconds, iterations, final objective, non-zero weights,
test error.

CRFsuite minimizes -sum log p(y|x) + c1*|w|_1 + c2*|w|^2 (the gradient adds 2*c2*w), summed
over sequences: Seeker's lambda*|w|^2 and lambda*|w|_1 map to c2 = lambda and c1 = lambda.
c1 > 0 makes CRFsuite's L-BFGS run OWL-QN.
"""
import argparse
import json
import sys
import tempfile
import time

import pycrfsuite


def read(path):
    """Sequences of (items, labels); an item is {attribute: value}."""
    sequences, items, labels = [], [], []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line:
                if items:
                    sequences.append((items, labels))
                items, labels = [], []
                continue
            fields = line.split("\t")
            labels.append(fields[0])
            item = {}
            for field in fields[1:]:
                name, _, value = field.rpartition(":")
                item[name.replace("\\:", ":").replace("\\\\", "\\")] = float(value)
            items.append(item)
    if items:
        sequences.append((items, labels))
    return sequences


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("train")
    p.add_argument("test")
    p.add_argument("--c1", type=float, default=0.0)
    p.add_argument("--c2", type=float, default=0.0)
    p.add_argument("--max-iterations", type=int, default=5000)
    args = p.parse_args()

    train = read(args.train)
    test = read(args.test)
    trainer = pycrfsuite.Trainer(verbose=False)
    for items, labels in train:
        trainer.append(pycrfsuite.ItemSequence(items), labels)
    # Every attribute with every label, every transition: the same feature set as Seeker's.
    # CRFsuite keeps a feature only if the sum of its attribute's values over the frames with
    # that label reaches feature.minfreq (default 0): on centred (standardized) values that
    # drops about half of them, so the floor goes to -inf.
    trainer.set_params({
        "feature.minfreq": -1e300,
        "c1": args.c1,
        "c2": args.c2,
        "max_iterations": args.max_iterations,
        "feature.possible_states": True,
        "feature.possible_transitions": True,
    })
    with tempfile.NamedTemporaryFile(suffix=".crfsuite") as model:
        start = time.perf_counter()
        trainer.train(model.name)
        seconds = time.perf_counter() - start
        last = trainer.logparser.last_iteration
        tagger = pycrfsuite.Tagger()
        tagger.open(model.name)
        wrong = total = 0
        for items, labels in test:
            predicted = tagger.tag(pycrfsuite.ItemSequence(items))
            wrong += sum(a != b for a, b in zip(predicted, labels))
            total += len(labels)
    json.dump({
        "tool": "python-crfsuite " + getattr(pycrfsuite, "__version__", "0.9"),
        "c1": args.c1,
        "c2": args.c2,
        "seconds": seconds,
        "iterations": len(trainer.logparser.iterations),
        "objective": last.get("loss") if last else None,
        "seconds_per_iteration": seconds / max(1, len(trainer.logparser.iterations)),
        # CRFsuite's own count: the model dump rounds weights to six decimals.
        "nonzero_weights": last.get("active_features") if last else None,
        "test_error_rate": wrong / max(1, total),
        "train_sequences": len(train),
    }, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
