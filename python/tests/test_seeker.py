"""The Python package against the CLI it wraps: the same arrays as `seeker export`, the same
models as `seeker train` and `seeker path`, the same figures as `seeker eval`; its errors; and
sklearn's conventions."""

import csv
import json
import os
import pathlib
import pickle
import subprocess
import sys

import numpy as np
import pytest

import seeker

ROOT = pathlib.Path(__file__).resolve().parents[2]


def seeker_binary():
    """The CLI `cargo build` made (.ci/run builds it before the Python tests), or $SEEKER_BIN."""
    path = pathlib.Path(os.environ.get("SEEKER_BIN", ROOT / "target" / "debug" / "seeker"))
    assert path.is_file(), f"{path} is missing: build the workspace first (cargo build)"
    return str(path)


def cli(*args):
    done = subprocess.run([seeker_binary(), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, f"seeker {' '.join(map(str, args))} failed:\n{done.stderr}"
    return done.stdout


@pytest.fixture(scope="module")
def games(tmp_path_factory):
    """Two short simulated games (cameras and the EKF), written by the CLI."""
    out = tmp_path_factory.mktemp("games")
    paths = []
    for seed in (3, 4):
        path = out / f"game{seed}.mcap"
        cli("dataset", "--source", "vision", "--seed", seed, "--seconds", 40, "--out", path)
        paths.append(path)
    return paths


# -- data in and out --------------------------------------------------------------------------


def test_read_gives_what_the_csv_export_writes(games, tmp_path):
    tracks = seeker.read(games[0])
    out = tmp_path / "game.csv"
    cli("export", "--data", games[0], "--format", "csv", "--out", out)
    with open(out) as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert len(rows) == len(tracks) == 2400
    assert header[:2] == ["t", "label"] and len(header) == 2 + 2 * tracks.agents
    present = tracks.present
    for k, row in enumerate(rows):
        assert row[0] == f"{tracks.times[k]:.6f}"
        assert int(row[1]) == tracks.labels[k]
        for i in range(tracks.agents):
            x, y = row[2 + 2 * i], row[3 + 2 * i]
            if present[k, i]:
                assert np.float32(x) == tracks.tracks[k, i, 0]
                assert np.float32(y) == tracks.tracks[k, i, 1]
            else:
                assert (x, y) == ("", "")
    assert tracks.metadata["seed"] == "3" and tracks.metadata["kind"] == "dataset"


def test_a_league_log_reads_as_the_pipeline_tracks_it(tmp_path):
    log = ROOT / "tests" / "data" / "ssl" / "robocup2022-kiks-vs-erforce-5s.log"
    assert log.is_file(), f"{log} is missing"
    tracks = seeker.read(log)
    assert tracks.metadata["kind"] == "ssl_log" and tracks.agents == 16
    assert np.all(tracks.labels == seeker.LABEL_UNKNOWN)
    # The live pipeline's replay of the same log, its tracker's frames recorded.
    recorded = tmp_path / "tracks.mcap"
    supervisor = pathlib.Path(seeker_binary()).with_name("supervisor")
    done = subprocess.run(
        [str(supervisor), "--source", f"replay:{log}", "--rate", "max", "--record", str(recorded),
         "--record-topics", "track", "--json"],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    live = seeker.read(recorded)
    assert len(live) == len(tracks)
    assert np.array_equal(live.times, tracks.times)
    assert np.array_equal(live.present, tracks.present)
    assert np.array_equal(live.tracks[live.present], tracks.tracks[tracks.present])
    assert np.array_equal(live.team, tracks.team) and np.array_equal(live.robot_id, tracks.robot_id)


def test_the_arrays_are_views_of_the_frames_not_copies(games):
    tracks = seeker.read(games[0])
    for array in (tracks.tracks, tracks.times, tracks.labels, tracks.team, tracks.ball):
        assert not array.flags.owndata and not array.flags.writeable
    assert tracks.tracks.shape == (len(tracks), 3, len(seeker.TRACK_FIELDS))
    assert tracks.tracks.dtype == np.float32


def test_simulate_makes_the_game_seeker_dataset_makes(games):
    made = seeker.simulate(source="vision", seed=3, seconds=40)
    assert made.raw == seeker.read(games[0]).raw


def test_features_are_the_columns_seeker_export_features_writes(games, tmp_path):
    tracks = seeker.read(games[0])
    values, names = seeker.features(tracks)
    out = tmp_path / "features.csv"
    cli("export", "--data", games[0], "--format", "csv", "--features", "--out", out)
    with open(out) as f:
        rows = list(csv.reader(f))
    assert rows[0][2:] == names
    expected = np.array([[float(v) for v in row[2:]] for row in rows[1:]])
    assert values.shape == expected.shape == (len(tracks), len(names))
    assert np.array_equal(values, expected)


def test_to_pandas_has_a_row_per_present_agent(games):
    import pandas as pd
    tracks = seeker.read(games[0])[:100]
    frame = tracks.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert len(frame) == int(tracks.present.sum())
    first = frame.iloc[0]
    assert first["x"] == tracks.tracks[int(first["frame"]), int(first["agent"]), 0]


# -- the CRF against the CLI ------------------------------------------------------------------


def a_lab_table():
    """Two teams of three and a ball for 16 s at 25 Hz, in metres, as a lab's tracker writes
    them: away:2 leaves for 2 s, the ball's agent_id is missing (so pandas makes the column
    float), labels name agents, none, or nothing."""
    import pandas as pd
    rng = np.random.default_rng(7)
    rows = []
    times = np.round(np.arange(400) / 25, 2)
    agents = [(team, i) for team in ("home", "away") for i in (1, 2, 3)]
    position = {a: rng.uniform(-4, 4, 2) for a in agents + [("ball", None)]}
    for k, t in enumerate(times):
        for a in agents + [("ball", None)]:
            position[a] = position[a] + rng.normal(0, 0.05, 2)
            if a == ("away", 2) and 100 <= k < 150:
                continue
            rows.append({"t_s": t, "team": a[0], "agent_id": a[1], "x": position[a][0], "y": position[a][1]})
    tracks = pd.DataFrame(rows)
    labels = ["home:1"] * 150 + ["away:2"] * 150 + ["none"] * 50 + [None] * 50
    return tracks, pd.DataFrame({"t_s": times, "label": labels})


def test_import_tracks_makes_the_frames_seeker_import_makes(tmp_path):
    tracks, labels = a_lab_table()
    assert tracks["agent_id"].dtype.kind == "f"
    tracks_csv, labels_csv = tmp_path / "tracks.csv", tmp_path / "labels.csv"
    tracks.to_csv(tracks_csv, index=False, float_format="%.17g")
    labels.to_csv(labels_csv, index=False)
    # The files as a lab writes them: ids as integers, the ball's empty.
    text = tracks_csv.read_text().replace(".0,", ",")
    tracks_csv.write_text(text)
    out = tmp_path / "imported.mcap"
    cli("import", "--format", "tracks", "--units", "m", "--labels", labels_csv, "--out", out, tracks_csv)
    from_cli = seeker.read(out)
    from_table = seeker.import_tracks(tracks, units="m", labels=labels)
    from_files = seeker.import_tracks(tracks_csv, units="m", labels=labels_csv)
    assert from_table.raw == from_cli.raw == from_files.raw
    assert len(from_table) == 400 and from_table.agents == 6
    # Metres became millimetres; an absent agent is absent, not at zero.
    first = tracks[(tracks.t_s == 0) & (tracks.team == "home") & (tracks.agent_id == 1)]
    assert from_table.tracks[0, 0, 0] == np.float32(first.x.iloc[0] * 1000)
    assert from_table.present[120].sum() == 5 and from_table.present[99].sum() == 6
    y = from_table.labels
    assert y[0] == 0 and np.all(y[350:] == seeker.LABEL_UNKNOWN) and np.all(y[300:350] == seeker.LABEL_NONE)
    meta = {k: v for k, v in from_table.metadata.items() if k != "source"}
    assert meta == {k: v for k, v in from_cli.metadata.items() if k != "source"}
    assert meta["labels"] == "agents" and meta["teams"] == "home,away"
    assert abs(float(meta["rate_hz"]) - 25) < 1e-9
    assert from_table.metadata["source"] == "tracks:python"


def test_import_tracks_refuses_what_seeker_import_refuses(tmp_path):
    tracks, labels = a_lab_table()
    bad = tracks.copy()
    bad.loc[7, "x"] = np.inf
    csv_path = tmp_path / "bad.csv"
    bad.to_csv(csv_path, index=False)
    done = subprocess.run(
        [seeker_binary(), "import", "--format", "tracks", "--units", "m", "--out", tmp_path / "x.mcap", csv_path],
        capture_output=True, text=True,
    )
    assert done.returncode != 0
    cli_message = done.stderr.strip().removeprefix("error: ")
    assert 'line 9, column x: expected a finite position, found "inf"' in cli_message
    with pytest.raises(ValueError) as refused:
        seeker.import_tracks(bad, units="m")
    assert str(refused.value) == cli_message.replace(str(csv_path), "the tracks table")
    with pytest.raises(ValueError, match=r"labels line 102, column label: \"away:2\" is not in the frame at t = 4 s"):
        seeker.import_tracks(tracks, units="m", labels=labels.assign(label=["away:2"] * 400))
    with pytest.raises(ValueError, match='expected "m" \\(metres\\) or "mm"'):
        seeker.import_tracks(tracks, units="feet")
    with pytest.raises(ValueError, match="expected the columns t_s, team, agent_id, x, y"):
        seeker.import_tracks(tracks.rename(columns={"x": "X"}), units="m")
    with pytest.raises(TypeError, match="found list"):
        seeker.import_tracks([1, 2], units="m")
    with pytest.raises(OSError, match="cannot open"):
        seeker.import_tracks(tmp_path / "missing.csv", units="m")


def test_fit_gives_the_model_seeker_train_gives(games, tmp_path):
    cli_model = tmp_path / "cli.model"
    cli(
        "train", "--data", games[0], "--reg", "l1", "--lambda", 4, "--objective", "filter",
        "--out", cli_model, "--json",
    )
    crf = seeker.CRF(penalty="l1", C=0.25, objective="filter").fit(seeker.read(games[0]))
    trained_by_cli = seeker.load(cli_model)
    assert np.array_equal(crf.coef_, trained_by_cli.coef_)
    assert crf.lambda_ == 4.0 and 0 < crf.n_active_ < len(crf.coef_)


def test_a_model_saved_from_python_gives_the_cli_eval_figures(games, tmp_path):
    crf = seeker.CRF(penalty="l1", C=0.25).fit(seeker.read(games[0]))
    saved = tmp_path / "python.model"
    crf.save(saved)
    test = seeker.read(games[1])
    for decoder in ("viterbi", "filter", "lag:30"):
        report = json.loads(
            cli("eval", "--model", saved, "--data", games[1], "--decoder", decoder, "--json")
        )
        predicted = crf.decode(test, decoder)
        confusion = np.zeros((3, 3), dtype=np.int64)
        np.add.at(confusion, (test.labels, predicted), 1)
        assert report["confusion"] == confusion.tolist(), decoder
        assert report["error_rate"] == np.count_nonzero(predicted != test.labels) / len(test)


def test_the_path_is_the_one_seeker_path_walks(games, tmp_path):
    out = tmp_path / "path"
    cli(
        "path", "--train", games[0], "--holdout", games[1], "--steps", 6, "--ratio", 0.7,
        "--out", out,
    )
    with open(out / "path.json") as f:
        expected = json.load(f)["path"]
    walked = seeker.path(
        seeker.read(games[0]), seeker.read(games[1]), max_steps=6, ratio=0.7
    )
    assert len(walked) == len(expected["steps"]) == 6
    assert walked.lambdas.tolist() == [s["lambda"] for s in expected["steps"]]
    assert walked.active.tolist() == [s["active"] for s in expected["steps"]]
    assert walked.holdout_error.tolist() == [s["holdout_error"] for s in expected["steps"]]
    assert walked.best == expected["best"]
    # glmnet's shape: λ falls from λ_max, where nothing is active, and the weights fill in.
    assert walked.lambdas[0] == walked.lambda_max and walked.active[0] == 0
    assert np.all(np.diff(walked.lambdas) < 0)
    assert walked.coef.shape == (6, len(walked.model.coef_))
    assert np.array_equal(np.count_nonzero(walked.coef, axis=1), walked.active)
    assert np.array_equal(walked.coef[walked.best], walked.model.coef_)
    best = seeker.load(out / "best.model")
    assert np.array_equal(best.coef_, walked.model.coef_)


@pytest.mark.parametrize("penalty", ["l1", "cost-l1"])
def test_the_agent_path_is_the_one_seeker_path_walks(games, tmp_path, penalty):
    out = tmp_path / "agent-path"
    cli(
        "path", "--model", "agent", "--penalty", penalty, "--train", games[0],
        "--holdout", games[1], "--steps", 8, "--ratio", 0.6, "--out", out,
    )
    with open(out / "path.json") as f:
        expected = json.load(f)
    assert expected["penalty"] == penalty
    # Neither names the objective: both default to the filter's, what the live classifier runs.
    assert expected["objective"] == "filter"
    walked = seeker.path(
        seeker.read(games[0]), seeker.read(games[1]), model="agent", catalog="tag",
        max_steps=8, ratio=0.6, penalty=penalty,
    )
    assert walked.model.objective == "filter"
    steps = expected["path"]["steps"]
    assert len(walked) == len(steps) == 8
    assert walked.lambdas.tolist() == [s["lambda"] for s in steps]
    assert walked.active.tolist() == [s["active"] for s in steps]
    assert walked.best == expected["best_step"]
    assert len(walked.names) == expected["candidates"] == walked.coef.shape[1]
    assert walked.macro_f1.shape == (8,) and np.all((0 <= walked.macro_f1) & (walked.macro_f1 <= 1))
    # The model keeps what λ* selected, by name, with the path's weights.
    best = seeker.load(out / "best.model")
    assert np.array_equal(best.coef_, walked.model.coef_)
    selected = {walked.names[j]: w for j, w in enumerate(walked.coef[walked.best]) if w != 0}
    info = json.loads(seeker._seeker.describe(walked.model.model_))
    assert info["space"] == "generated"
    assert dict(zip(info["names"], info["weights"])) == selected


def test_an_l1_agent_fit_selects_from_the_generated_space(games, tmp_path):
    train = seeker.read(games[0])
    crf = seeker.CRF(model="agent", penalty="l1", C=1 / 300, objective="filter").fit(train)
    assert crf.fit_report_["candidates"] > 500
    assert 0 < len(crf.coef_) < crf.fit_report_["candidates"] and np.all(crf.coef_ != 0)
    saved = tmp_path / "l1.model"
    crf.save(saved)
    report = json.loads(cli("eval", "--model", saved, "--data", games[1], "--decoder", "filter", "--json"))
    predicted = crf.predict(seeker.read(games[1]))
    truth = seeker.read(games[1]).labels
    assert report["error_rate"] == pytest.approx(np.mean(predicted != truth))
    assert {c["class"] for c in report["scores"]["classes"]} == {"agent 0", "agent 1", "agent 2"}
    with pytest.raises(ValueError, match="selected from by ℓ1"):
        seeker.CRF(model="agent", penalty="l2", space="generated").fit(train)
    with pytest.raises(ValueError, match="names no field"):
        bare = seeker.Tracks(train.raw, {})
        seeker.CRF(model="agent", penalty="l1").fit(bare)


def test_marginals_are_the_decoders_probabilities(games):
    crf = seeker.CRF(penalty="l1", C=0.25, objective="filter").fit(seeker.read(games[0]))
    test = seeker.read(games[1])
    for decoder in ("viterbi", "filter", "lag:10"):
        p = crf.predict_marginals(test, decoder=decoder)
        assert p.shape == (len(test), 3)
        assert np.allclose(p.sum(axis=1), 1.0) and np.all(p >= 0)
        if decoder != "viterbi":  # the filter and the lag label by the marginals' argmax
            assert np.array_equal(p.argmax(axis=1), crf.decode(test, decoder))
    # Forward–backward sees the future, the filter only the past: they differ somewhere.
    assert not np.allclose(crf.predict_marginals(test, "viterbi"), crf.predict_marginals(test, "filter"))


def test_sequences_are_decoded_each_on_its_own(games):
    tracks = seeker.read(games[1])
    crf = seeker.CRF(C=0.25).fit(seeker.read(games[0]))
    halves = tracks.split([1200, 1200])
    as_list = crf.predict(halves)
    assert isinstance(as_list, list) and [len(p) for p in as_list] == [1200, 1200]
    assert np.array_equal(np.concatenate(as_list), crf.predict(tracks, lengths=[1200, 1200]))
    assert np.array_equal(as_list[0], crf.predict(tracks[:1200]))


def test_y_replaces_the_tracks_labels(games):
    tracks = seeker.read(games[0])
    relabelled = tracks.with_labels(np.full(len(tracks), 1))
    assert np.all(relabelled.labels == 1) and not np.all(tracks.labels == 1)
    a = seeker.CRF(C=0.25).fit(tracks, y=np.full(len(tracks), 1))
    b = seeker.CRF(C=0.25).fit(relabelled)
    assert np.array_equal(a.coef_, b.coef_)


def test_the_agent_model_labels_any_team_size_as_the_cli_scores_it(games, tmp_path):
    test_file = tmp_path / "five.mcap"
    cli("dataset", "--source", "vision", "--seed", 9, "--seconds", 40, "--robots", 5, "--out", test_file)
    five = seeker.simulate(source="vision", seed=8, seconds=40, robots=5)
    crf = seeker.CRF(model="agent", penalty="l2", C=1.0, objective="filter").fit(five)
    assert crf.training_["regularizer"] == "l2" and crf.lambda_ == 1.0
    saved = tmp_path / "agent.model"
    crf.save(saved)
    test = seeker.read(test_file)
    report = json.loads(cli("eval", "--model", saved, "--data", test_file, "--decoder", "filter", "--json"))
    predicted = crf.predict(test)
    confusion = np.zeros((5, 5), dtype=np.int64)
    np.add.at(confusion, (test.labels, predicted), 1)
    assert report["model_kind"] == "agent" and report["confusion"] == confusion.tolist()
    p = crf.predict_marginals(test)
    assert p.shape == (len(test), 5) and np.allclose(p.sum(axis=1), 1.0)
    assert np.array_equal(p.argmax(axis=1), predicted)
    loaded = seeker.load(saved)
    assert (loaded.model, loaded.catalog, loaded.objective) == ("agent", "tag", "filter")
    assert np.array_equal(loaded.coef_, crf.coef_)
    # Weights tied across agents: the same model labels the 3-robot game.
    three = seeker.read(games[0])
    assert set(np.unique(crf.predict(three))) <= {0, 1, 2}
    with pytest.raises(ValueError, match="group-ℓ1 is the paper model's"):
        seeker.CRF(model="agent", penalty="group-l1").fit(five)
    with pytest.raises(ValueError, match="expected tag, team or holder"):
        seeker.CRF(model="agent", catalog="full").fit(five)


# -- errors, one per kind -----------------------------------------------------------------------


def test_bad_input_is_a_python_exception_with_the_clis_words(games, tmp_path):
    tracks = seeker.read(games[0])[:300]
    with pytest.raises(TypeError, match="seeker.Tracks"):
        seeker.CRF().fit(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="expected 300 labels"):
        seeker.CRF().fit(tracks, y=np.zeros(10, dtype=int))
    with pytest.raises(ValueError, match="unknown feature catalog \"paper\": expected"):
        seeker.CRF(catalog="paper").fit(tracks)
    with pytest.raises(ValueError, match="unknown penalty"):
        seeker.CRF(penalty="l3").fit(tracks)
    with pytest.raises(ValueError, match="C must be a positive"):
        seeker.CRF(C=0).fit(tracks)
    with pytest.raises(ValueError, match="unknown decoder"):
        seeker.CRF(C=0.25, decoder="beam").fit(tracks).predict(tracks)
    # NaN: a frame whose time is not a number.
    raw = bytearray(tracks.raw)
    times = np.ndarray((len(tracks),), np.float64, raw, seeker._tracks._LAYOUT["t_frame"], (seeker.FRAME_BYTES,))
    times[5] = np.nan
    with pytest.raises(ValueError, match="frame 5's time is NaN"):
        seeker.CRF().fit(seeker.Tracks(bytes(raw)))
    # Unlabelled frames: the CLI's training refuses them, and so does fit.
    with pytest.raises(ValueError, match="label"):
        seeker.CRF().fit(tracks.with_labels(np.full(len(tracks), seeker.LABEL_UNKNOWN)))
    with pytest.raises(ValueError, match="not a whole number"):
        seeker.Tracks(b"\0" * (seeker.FRAME_BYTES + 1))
    with pytest.raises(seeker.NotFittedError, match="not fitted"):
        seeker.CRF().predict(tracks)
    with pytest.raises(OSError, match="no-such.model"):
        seeker.load(tmp_path / "no-such.model")
    garbage = tmp_path / "garbage.model"
    garbage.write_bytes(b"not a model at all")
    with pytest.raises(ValueError, match="garbage.model"):
        seeker.load(garbage)
    with pytest.raises(OSError, match="no-such.mcap"):
        seeker.read(tmp_path / "no-such.mcap")
    with pytest.raises(ValueError, match="robots"):
        seeker.simulate(robots=1, seconds=1)
    with pytest.raises(ValueError, match="cost-l1' is the agent model's"):
        seeker.path(tracks, tracks, penalty="cost-l1")
    with pytest.raises(ValueError, match="unknown path penalty 'l3'"):
        seeker.path(tracks, tracks, model="agent", penalty="l3")


# -- sklearn's conventions ------------------------------------------------------------------------


def test_sklearn_conventions_hold(games):
    import sklearn
    from sklearn.base import clone

    tracks = seeker.read(games[0])[:1200]
    crf = seeker.CRF(penalty="l2", C=2.0, objective="filter")
    assert crf.get_params()["C"] == 2.0
    assert crf.set_params(C=4.0) is crf and crf.C == 4.0
    with pytest.raises(ValueError):
        crf.set_params(c1=0.1)
    twin = clone(crf)
    assert twin.get_params() == crf.get_params() and not hasattr(twin, "model_")
    assert crf.fit(tracks) is crf
    first = crf.coef_.copy()
    assert np.array_equal(crf.fit(tracks).coef_, first), "fit is idempotent"
    assert crf.get_params()["C"] == 4.0, "fit leaves the parameters alone"
    again = pickle.loads(pickle.dumps(crf))
    assert np.array_equal(again.predict(tracks), crf.predict(tracks))
    assert 0.0 <= crf.score(tracks) <= 1.0
    assert "CRF(" in repr(crf) and sklearn.__version__


def test_the_estimator_checks_that_apply_pass():
    from sklearn.utils import estimator_checks as checks

    # The checks of an estimator's parameters and construction. The rest feed X as a 2-D
    # numeric array of independent rows; a CRF's X is a sequence of multi-agent tracks, so
    # those do not apply (the tests above cover fit's, predict's and pickling's contracts on
    # real sequences).
    applicable = [
        "check_no_attributes_set_in_init",
        "check_parameters_default_constructible",
        "check_get_params_invariance",
        "check_set_params",
        "check_estimator_repr",
        "check_estimator_cloneable",
        "check_do_not_raise_errors_in_init_or_set_params",
    ]
    ran = 0
    for name in applicable:
        check = getattr(checks, name, None)
        if check is None:
            continue
        check("CRF", seeker.CRF())
        ran += 1
    assert ran >= 4, "this sklearn has too few of the parameter checks"


# -- the example, and its model in the live pipeline ------------------------------------------------


def test_the_example_trains_a_model_the_live_pipeline_runs(games, tmp_path):
    model = tmp_path / "example.model"
    done = subprocess.run(
        [
            sys.executable, str(ROOT / "python" / "examples" / "train_simulated.py"),
            "--seconds", "40", "--steps", "5", "--out", str(model), "--plot", str(tmp_path / "path"),
        ],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "λ*" in done.stdout and model.is_file()
    crf = seeker.load(model)
    assert crf.objective == "filter" and crf.n_active_ > 0
    # The pipeline's live classifier on a recorded game labels every frame as the filter does
    # offline here: the report's online error is Python's.
    supervisor = pathlib.Path(seeker_binary()).with_name("supervisor")
    done = subprocess.run(
        [
            str(supervisor), "--source", f"replay:{games[1]}", "--rate", "max",
            "--model", str(model), "--json",
        ],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    test = seeker.read(games[1])
    assert report["frames_classified"] == len(test) and report["frames_lost"] == 0, report
    offline = np.count_nonzero(crf.decode(test, "filter") != test.labels) / len(test)
    assert abs(report["online_error_rate"] - offline) < 1e-12


def test_a_soccer_game_carries_every_robots_activity_and_target():
    game = seeker.simulate(world="soccer", division="b", seed=4, seconds=30)
    assert len(game) == 1800 and game.agents == 12 and game.has_activities
    assert game.activity_classes == [
        "goalie", "defending", "marking", "going_for_ball", "dribbling",
        "passing", "shooting", "receiving", "getting_open",
    ]
    activities, targets = game.activities, game.targets
    assert activities.shape == targets.shape == (1800, 12)
    goalie = game.activity_classes.index("goalie")
    # Each team's first robot keeps the goal, and only it.
    assert (activities[:, [0, 6]] == goalie).all() and (activities[:, [1, 2, 3, 4, 5, 7]] != goalie).all()
    marking = game.activity_classes.index("marking")
    frame, agent = np.nonzero(activities == marking)
    assert len(frame) > 0
    marked = targets[frame, agent]
    assert ((marked // 6) != (agent // 6)).all(), "a marker marks an opponent"
    # Targets only where the class has one; slicing keeps the activities with their frames.
    assert (targets[activities == goalie] == -1).all()
    part = game[100:200]
    assert (part.activities == activities[100:200]).all() and (part.targets == targets[100:200]).all()
    # The same seed, the same game, as the CLI's dataset.
    again = seeker.simulate(world="soccer", division="b", seed=4, seconds=30)
    assert again.raw == game.raw and (again.activities == activities).all()


def test_a_soccer_game_seen_by_the_cameras_is_the_same_game_tracked():
    truth = seeker.simulate(world="soccer", division="b", seed=4, seconds=20)
    seen = seeker.simulate(world="soccer", division="b", source="vision", seed=4, seconds=20)
    assert seen.metadata["source"] == "vision" and truth.metadata["source"] == "sim"
    assert (seen.activities == truth.activities).all() and (seen.labels == truth.labels).all()
    # The tracker's robots and ball: near the truth, never equal to it.
    assert seen.raw != truth.raw
    robot_error = np.hypot(*(seen.tracks[..., :2] - truth.tracks[..., :2]).transpose(2, 0, 1))
    assert np.median(robot_error[seen.present]) < 5.0
    assert seen.ball_present.mean() > 0.99
    both = seen.ball_present & truth.ball_present
    ball_error = np.hypot(*(seen.ball[both, :2] - truth.ball[both, :2]).T)
    assert np.median(ball_error) < 10.0


def test_a_soccer_game_refuses_what_it_cannot_make():
    with pytest.raises(ValueError, match="unknown source"):
        seeker.simulate(world="soccer", source="lidar", seconds=1)
    with pytest.raises(ValueError, match="division"):
        seeker.simulate(world="soccer", division="c", seconds=1)
    with pytest.raises(ValueError, match="tag game's"):
        seeker.simulate(world="soccer", robots=5, seconds=1)
    with pytest.raises(ValueError, match="carry no per-agent activities"):
        seeker.simulate(source="sim", seconds=1).activities
