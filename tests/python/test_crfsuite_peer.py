"""python-crfsuite as `seeker benchmark real --crfsuite PYTHON` runs it: the script's contract
on a case small enough to know the answer, then the quick benchmark with the peer's rows."""

import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benches" / "crfsuite_real.py"


def seeker_binary():
    """The binary `cargo test` built (.ci/run runs it first), or $SEEKER_BIN."""
    path = pathlib.Path(os.environ.get("SEEKER_BIN", ROOT / "target" / "debug" / "seeker"))
    assert path.is_file(), f"{path} is missing: build it first (cargo build -p seeker)"
    return path


def write(path, sequences):
    """Sequences of (label, [attribute]) items in CRFsuite's data format."""
    with open(path, "w") as f:
        for sequence in sequences:
            for label, attributes in sequence:
                f.write("\t".join([label] + [f"{a}:1" for a in attributes]) + "\n")
            f.write("\n")


def test_the_script_fits_both_ways_and_tags_every_item(tmp_path):
    # The label is "1" exactly when attribute a is set: both fits must find it, and the
    # escaped ':' in a name must reach CRFsuite as one attribute.
    def sequence(pattern):
        return [("1" if bit else "0", ["a"] if bit else ["nobody\\:b"]) for bit in pattern]

    write(tmp_path / "fit", [sequence([0, 1, 1, 0, 1, 0, 0, 1] * 8) for _ in range(4)])
    holdout = sequence([1, 0, 0, 1, 1, 0])
    holdout[2] = ("?", holdout[2][1])
    write(tmp_path / "holdout", [holdout])
    tagged = [0, 0, 1, 1, 0, 1, 0]
    write(tmp_path / "tag", [[("?", item[1]) for item in sequence(tagged)]])
    out = subprocess.run(
        [sys.executable, SCRIPT, "--fit", tmp_path / "fit", "--holdout", tmp_path / "holdout",
         "--tag", f"stream={tmp_path / 'tag'}"],
        check=True, capture_output=True, text=True,
    )
    report = json.loads(out.stdout)
    assert [f["method"] for f in report["fits"]] == ["defaults", "ℓ1 tuned"]
    for fit in report["fits"]:
        assert fit["predictions"]["stream"] == [str(b) for b in tagged], fit
        assert fit["fit_s"] > 0
    assert "c1" in report["fits"][1]["fitted"]


def test_the_script_names_a_bad_tag_argument(tmp_path):
    write(tmp_path / "fit", [[("0", ["a"]), ("1", ["b"])]])
    out = subprocess.run(
        [sys.executable, SCRIPT, "--fit", tmp_path / "fit", "--holdout", tmp_path / "fit",
         "--tag", "no-equals-sign"],
        capture_output=True, text=True,
    )
    assert out.returncode != 0
    assert "expected NAME=FILE, found 'no-equals-sign'" in out.stderr
    for grid, words in [("1,x", "expected numbers separated by commas, found '1,x'"),
                        ("1,-3", "expected positive numbers, found '1,-3'")]:
        out = subprocess.run(
            [sys.executable, SCRIPT, "--fit", tmp_path / "fit", "--holdout", tmp_path / "fit",
             "--c1", grid],
            capture_output=True, text=True,
        )
        assert out.returncode != 0 and words in out.stderr, out.stderr


def test_the_quick_benchmark_scores_crfsuite_on_seekers_frames(tmp_path):
    out = subprocess.run(
        # The peer's rows sit beside the hand-written catalog's; the generated space's quick
        # rows are tests/real_data.rs's.
        [seeker_binary(), "benchmark", "real", "--quick", "--space", "catalog", "--json",
         "--data", ROOT / "tests" / "data" / "real", "--out", tmp_path / "out",
         "--crfsuite", sys.executable],
        check=True, capture_output=True, text=True,
    )
    report = json.loads(out.stdout)
    assert report["peer"] is True
    rows = report["rows"]
    peer = [r for r in rows if r["method"].startswith("python-crfsuite")]
    # Two fits × (the holder on each half; the team on each half and Hawk-Eye's 2 windows).
    assert len(peer) == 2 * (2 + 4), [r["method"] for r in peer]
    for r in peer:
        seeker = next(s for s in rows if s["method"] == "Seeker agent CRF, live (filter)"
                      and s["task"] == r["task"] and s["trained_on"] == r["trained_on"]
                      and s["tested_on"] == r["tested_on"])
        # The same frames are scored, kind by kind.
        for kind, rate in r["test"].items():
            assert rate["frames"] == seeker["test"][kind]["frames"], (r["method"], kind)
            assert 0 <= rate["agree"] <= rate["frames"]
        assert r["test"]["all"]["frames"] > 0
        assert r["fit_s"] > 0
    # A quick run tunes c1 over two of the grid's six.
    tuned = [r for r in peer if r["method"] == "python-crfsuite, ℓ1 tuned (Viterbi)"]
    assert tuned and all(" of 2 on the hold-out (1: " in r["fitted"] for r in tuned), tuned[0]["fitted"]
    md = (tmp_path / "out" / "real-data.md").read_text()
    assert "not run" not in md
    assert "python-crfsuite, ℓ1 tuned (Viterbi)" in md
