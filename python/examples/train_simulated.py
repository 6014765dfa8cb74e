"""Train Seeker on a simulated game from Python, plot the ℓ1 path, and export the model to the
live pipeline.

    pip install ./python            # from the repository's root
    python python/examples/train_simulated.py --out my.model
    deploy/pipeline.sh --model my.model

Two games of tag (cameras and the EKF, as `seeker dataset --source vision` makes them): one to
train on, one held out to pick λ* on the warm-started ℓ1 path. The λ* model is refitted for
the live filter and saved in the CLI's model format, which the live classifier runs.
"""

import argparse
import pathlib

import numpy as np

import seeker


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=300.0, help="length of each game (default 300)")
    parser.add_argument("--steps", type=int, default=30, help="most λ values on the path (default 30)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("python.model"))
    parser.add_argument("--plot", type=pathlib.Path, help="where to draw the path (PNG and SVG; needs matplotlib)")
    args = parser.parse_args()

    train = seeker.simulate(source="vision", seed=1, seconds=args.seconds)
    holdout = seeker.simulate(source="vision", seed=2, seconds=args.seconds)
    print(f"train {train}, hold-out {holdout}; labels: {np.bincount(train.labels)} frames per seeker")

    values, names = seeker.features(train)
    print(f"{len(names)} observation functions, e.g. {names[0]}: mean {values[:, 0].mean():.1f}")

    walked = seeker.path(train, holdout, objective="filter", max_steps=args.steps, ratio=0.8)
    print(walked)
    for k in range(len(walked)):
        marker = " ← λ*" if k == walked.best else ""
        print(f"  λ {walked.lambdas[k]:10.3f}  active {walked.active[k]:4d}  hold-out error {walked.holdout_error[k]:.4f}{marker}")

    if args.plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot")
        else:
            fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 6))
            top.semilogx(walked.lambdas, walked.coef[:, np.any(walked.coef != 0, axis=0)], lw=0.8)
            top.set_ylabel("weight")
            bottom.semilogx(walked.lambdas, 100 * walked.holdout_error, marker=".")
            bottom.axvline(walked.lambdas[walked.best], color="grey", ls="--")
            bottom.set_xlabel("λ")
            bottom.set_ylabel("hold-out error, % (filter)")
            top.invert_xaxis()
            for suffix in (".png", ".svg"):
                fig.savefig(args.plot.with_suffix(suffix), bbox_inches="tight")
            print(f"drew {args.plot.with_suffix('.png')} and .svg")

    crf = walked.model
    error = 1.0 - crf.score(holdout)
    print(f"λ* = {crf.lambda_:.3f}: {crf.n_active_} of {len(crf.coef_)} features, hold-out error {100 * error:.2f} % (filter)")
    crf.save(args.out)
    print(f"wrote {args.out}: `deploy/pipeline.sh --model {args.out}` runs it live")


if __name__ == "__main__":
    main()
