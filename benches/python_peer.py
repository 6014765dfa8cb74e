#!/usr/bin/env python3
"""Seeker's Python package against sklearn-crfsuite 0.5 (python-crfsuite 0.9, CRFsuite 0.12),
the CRF a Python user would otherwise pick, on the same frames and the same attribute features.

    pip install ./python sklearn-crfsuite==0.5.0      # once
    cargo build --release -p seeker                  # the CLI writes the games and the export
    python benches/python_peer.py --minutes 10 60 --out target/python-peer

For each length of training game (`vision`, seed 1; the hold-out is seed 2, the test seed 3,
10 minutes each), every side runs in its own process, so its peak memory (ru_maxrss) is its own:

- fit: one ℓ1 fit at λ (CRFsuite's c1 is Seeker's λ: both minimize −Σ log p + λ‖w‖₁ over
  the same standardized attributes, `seeker export --format crfsuite`), both stopped when the
  objective falls by less than 1e-5 over 10 iterations (CRFsuite's delta and period);
  Seeker's catalog is `state_only`, the features CRFsuite can express.
- path: Seeker's warm-started path of `--steps` λ values from λ_max against CRFsuite fitted
  cold at each of the same λs; each picks λ* by the hold-out's accuracy (Viterbi) and is
  scored on the test game. Both are timed over their fits and hold-out decodings (Seeker's
  path decodes the hold-out at every step); CRFsuite's fits alone are in the JSON.

Accuracy is on the test game: Viterbi for both, and Seeker's causal filter (CRFsuite has no
filter). Prints a markdown table and writes it with the raw JSON under --out.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
HOLDOUT_SEED, TEST_SEED = 2, 3


def cli(binary, *args):
    subprocess.run([binary, *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def prepare(binary, minutes, out):
    """The three games as recordings and as CRFsuite attribute files (standardized with the
    training game's mean and σ, as Seeker trains)."""
    games = {"train": (1, minutes * 60), "holdout": (HOLDOUT_SEED, 600), "test": (TEST_SEED, 600)}
    files = {}
    for name, (seed, seconds) in games.items():
        mcap = out / f"{name}-{minutes}min.mcap"
        if not mcap.exists():
            cli(binary, "dataset", "--source", "vision", "--seed", seed, "--seconds", seconds, "--out", mcap)
        files[name] = str(mcap)
    for name in games:
        txt = out / f"{name}-{minutes}min.crfsuite"
        if not txt.exists():
            cli(binary, "export", "--data", files[name], "--format", "crfsuite",
                "--standardize-with", files["train"], "--out", txt)
        files[name + "_crfsuite"] = str(txt)
    return files


# -- the sides, each run as its own process -----------------------------------------------------


def crfsuite_data(path):
    sys.path.insert(0, str(HERE))
    from crfsuite_compare import read  # the reader of `seeker export --format crfsuite`

    sequences = read(path)
    return [items for items, _ in sequences], [labels for _, labels in sequences]


def sklearn_crf(lam, max_iterations=5000):
    import sklearn_crfsuite

    return sklearn_crfsuite.CRF(
        algorithm="lbfgs", c1=lam, c2=0.0, delta=1e-5, period=10,
        max_iterations=max_iterations, all_possible_transitions=True,
    )


def accuracy(predicted, truth):
    right = sum(p == t for ps, ts in zip(predicted, truth) for p, t in zip(ps, ts))
    return right / sum(len(t) for t in truth)


def side_seeker_fit(files, lam, optimizer):
    import numpy as np
    import seeker

    train, test = seeker.read(files["train"]), seeker.read(files["test"])
    start = time.perf_counter()
    crf = seeker.CRF(penalty="l1", C=1.0 / lam, catalog="state_only", optimizer=optimizer).fit(train)
    fit_s = time.perf_counter() - start
    return {
        "fit_s": fit_s,
        "active": crf.n_active_,
        "iterations": crf.fit_report_["iterations"],
        "viterbi": float(np.mean(crf.decode(test, "viterbi") == test.labels)),
        "filter": float(np.mean(crf.decode(test, "filter") == test.labels)),
    }


def side_crfsuite_fit(files, lam):
    X, y = crfsuite_data(files["train_crfsuite"])
    Xt, yt = crfsuite_data(files["test_crfsuite"])
    crf = sklearn_crf(lam)
    start = time.perf_counter()
    crf.fit(X, y)
    fit_s = time.perf_counter() - start
    active = sum(1 for w in crf.state_features_.values() if w != 0) + sum(
        1 for w in crf.transition_features_.values() if w != 0
    )
    return {
        "fit_s": fit_s,
        "active": active,
        "iterations": len(crf.training_log_.iterations),
        "viterbi": accuracy(crf.predict(Xt), yt),
    }


def side_seeker_path(files, steps, ratio):
    import numpy as np
    import seeker

    train, holdout, test = (seeker.read(files[k]) for k in ("train", "holdout", "test"))
    start = time.perf_counter()
    walked = seeker.path(train, holdout, catalog="state_only", select_by="viterbi",
                         max_steps=steps, ratio=ratio, target_active=1.0, optimizer="owlqn")
    path_s = time.perf_counter() - start
    best = walked.model
    return {
        "path_s": path_s,
        "steps": len(walked),
        "lambdas": walked.lambdas.tolist(),
        "best_lambda": float(walked.lambdas[walked.best]),
        "viterbi": float(np.mean(best.decode(test, "viterbi") == test.labels)),
        "filter": float(np.mean(best.decode(test, "filter") == test.labels)),
    }


def side_crfsuite_path(files, lambdas):
    X, y = crfsuite_data(files["train_crfsuite"])
    Xh, yh = crfsuite_data(files["holdout_crfsuite"])
    Xt, yt = crfsuite_data(files["test_crfsuite"])
    # Timed as Seeker's path is: each λ's fit and its hold-out decoding (Seeker picks λ* by the
    # hold-out's Viterbi error inside its path, step by step).
    path_s, fit_s, best = 0.0, 0.0, None
    for lam in lambdas:
        crf = sklearn_crf(lam)
        start = time.perf_counter()
        crf.fit(X, y)
        fitted = time.perf_counter()
        held = accuracy(crf.predict(Xh), yh)
        path_s += time.perf_counter() - start
        fit_s += fitted - start
        if best is None or held > best[0]:
            best = (held, lam, crf)
    return {
        "path_s": path_s,
        "fits_only_s": fit_s,
        "steps": len(lambdas),
        "best_lambda": best[1],
        "viterbi": accuracy(best[2].predict(Xt), yt),
    }


SIDES = {
    "seeker-fit": lambda a: side_seeker_fit(a["files"], a["lam"], "owlqn"),
    "seeker-fit-pcg": lambda a: side_seeker_fit(a["files"], a["lam"], "pcg"),
    "crfsuite-fit": lambda a: side_crfsuite_fit(a["files"], a["lam"]),
    "seeker-path": lambda a: side_seeker_path(a["files"], a["steps"], a["ratio"]),
    "crfsuite-path": lambda a: side_crfsuite_path(a["files"], a["lambdas"]),
}


def run_side(name, args):
    """Runs one side in a child process; returns its result and peak resident memory (MiB)."""
    child = subprocess.Popen(
        [sys.executable, __file__, "--side", name, "--side-args", json.dumps(args)],
        stdout=subprocess.PIPE,
    )
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"{name} failed (exit {child.returncode})")
    result = json.loads(out)
    result["peak_mib"] = usage.ru_maxrss / 1024
    print(f"{name}: {json.dumps(result)}", file=sys.stderr, flush=True)
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=int, nargs="+", default=[10, 60])
    parser.add_argument("--lam", type=float, default=10.0, help="λ = c1 of the single fit (default 10)")
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--ratio", type=float, default=0.85)
    parser.add_argument("--path-minutes", type=int, nargs="*", default=[10],
                        help="game lengths to walk the path on (CRFsuite's cold path is long)")
    parser.add_argument("--seeker", default=str(ROOT / "target" / "release" / "seeker"))
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "target" / "python-peer")
    parser.add_argument("--side", choices=sorted(SIDES), help=argparse.SUPPRESS)
    parser.add_argument("--side-args", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.side:
        print(json.dumps(SIDES[args.side](json.loads(args.side_args))))
        return

    from importlib.metadata import version

    args.out.mkdir(parents=True, exist_ok=True)
    results = {
        "seeker": version("seeker"),
        "sklearn_crfsuite": version("sklearn-crfsuite"),
        "python_crfsuite": version("python-crfsuite"),
        "runs": [],
    }
    rows = []
    for minutes in args.minutes:
        files = prepare(args.seeker, minutes, args.out)
        common = {"files": files, "lam": args.lam}
        fit_s, fit_c = run_side("seeker-fit", common), run_side("crfsuite-fit", common)
        fit_p = run_side("seeker-fit-pcg", common)
        run = {"minutes": minutes, "lambda": args.lam, "seeker_fit": fit_s, "crfsuite_fit": fit_c,
               "seeker_fit_pcg": fit_p}
        results["runs"].append(run)
        for what, seeker_side in (("OWL-QN both", fit_s), ("Seeker's default, projected CG", fit_p)):
            rows.append(
                f"| {minutes} min | fit, λ = c1 = {args.lam:g}, {what} | {fit_c['fit_s']:.2f} | "
                f"{seeker_side['fit_s']:.2f} | **{fit_c['fit_s'] / seeker_side['fit_s']:.1f}×** | "
                f"{100 * fit_c['viterbi']:.2f} | {100 * seeker_side['viterbi']:.2f} / "
                f"{100 * seeker_side['filter']:.2f} | {fit_c['peak_mib']:.0f} | {seeker_side['peak_mib']:.0f} |"
            )
            # Each row as it is measured: a long run stopped early keeps what it measured.
            print(rows[-1], flush=True)
        save(args.out, results, rows)
        if minutes in args.path_minutes:
            path_s = run_side("seeker-path", {**common, "steps": args.steps, "ratio": args.ratio})
            path_c = run_side("crfsuite-path", {**common, "lambdas": path_s["lambdas"]})
            run.update(seeker_path=path_s, crfsuite_path=path_c)
            rows.append(
                f"| {minutes} min | {path_s['steps']}-λ path, warm / cold | {path_c['path_s']:.1f} | "
                f"{path_s['path_s']:.1f} | **{path_c['path_s'] / path_s['path_s']:.1f}×** | "
                f"{100 * path_c['viterbi']:.2f} | {100 * path_s['viterbi']:.2f} / {100 * path_s['filter']:.2f} | "
                f"{path_c['peak_mib']:.0f} | {path_s['peak_mib']:.0f} |"
            )
            print(rows[-1], flush=True)
            save(args.out, results, rows)
    print(save(args.out, results, rows))


def save(out, results, rows):
    table = "\n".join(
        [
            "| training game | what | sklearn-crfsuite s | Seeker s | ratio | sklearn-crfsuite accuracy % (Viterbi) | Seeker accuracy % (Viterbi / filter) | sklearn-crfsuite peak MiB | Seeker peak MiB |",
            "|---|---|---|---|---|---|---|---|---|",
            *rows,
        ]
    )
    (out / "python-peer.md").write_text(table + "\n")
    (out / "python-peer.json").write_text(json.dumps(results, indent=1) + "\n")
    return table


if __name__ == "__main__":
    main()
