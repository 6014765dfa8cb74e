//! The CRF commands as a user runs them: features, train, path, eval, model show, exports.

use seeker_system::{dataset, failed, ok, seeker};

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).unwrap_or_else(|e| panic!("not JSON ({e}):\n{out}"))
}

/// Two short labelled recordings in a fresh directory.
fn datasets() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (name, seed) in [("train.mcap", "31"), ("holdout.mcap", "32")] {
        ok(&seeker(
            dir.path(),
            &[
                "dataset",
                "--source",
                "sim",
                "--seed",
                seed,
                "--seconds",
                "90",
                "--out",
                name,
            ],
        ));
    }
    dir
}

#[test]
fn the_feature_catalog_lists_1173_features_by_family() {
    let dir = tempfile::tempdir().unwrap();
    let cat = json(&ok(&seeker(dir.path(), &["features", "--json"])));
    assert_eq!(cat["total"], 1173);
    assert_eq!(cat["features"].as_array().unwrap().len(), 1173);
    let families: Vec<(String, u64)> = cat["families"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| (f[0].as_str().unwrap().to_string(), f[1].as_u64().unwrap()))
        .collect();
    assert_eq!(families[0], ("intercept".to_string(), 3));
    assert_eq!(families[7], ("distance_threshold".to_string(), 918));
    assert_eq!(cat["features"][5]["name"], "x0[y=2]");
    let state_only = json(&ok(&seeker(
        dir.path(),
        &["features", "--feature-set", "state-only", "--json"],
    )));
    assert_eq!(state_only["total"], 561);
    let text = ok(&seeker(dir.path(), &["features"]));
    assert!(
        text.contains("1173 features from 185 observation functions"),
        "{text}"
    );
    let extended = json(&ok(&seeker(
        dir.path(),
        &["features", "--catalog", "extended", "--json"],
    )));
    assert_eq!(extended["total"], 1173 + 162 * 3);
    assert_eq!(extended["observation_functions"], 347);
    assert_eq!(extended["features"][1173]["name"], "ekf_speed0[y=0]");
    assert_eq!(extended["features"][1173]["family"], "ekf_velocity");
}

#[test]
fn train_eval_and_show_a_model_with_each_regularizer() {
    let dir = datasets();
    let d = dir.path();
    for (reg, extra) in [
        ("l1", vec!["--lambda", "30", "--optimizer", "owlqn"]),
        ("l1", vec!["--lambda", "30"]),
        ("l2", vec!["--lambda", "1"]),
        ("none", vec![]),
    ] {
        let mut args = vec![
            "train",
            "--data",
            "train.mcap",
            "--reg",
            reg,
            "--out",
            "m.model",
            "--json",
        ];
        args.extend(extra.iter().copied());
        let report = json(&ok(&seeker(d, &args)));
        assert_eq!(report["regularizer"], reg);
        assert!(report["iterations"].as_u64().unwrap() > 0);
        assert!(report["lambda_max"].as_f64().unwrap() > 30.0);
        let eval = json(&ok(&seeker(
            d,
            &[
                "eval",
                "--model",
                "m.model",
                "--data",
                "holdout.mcap",
                "--json",
            ],
        )));
        for key in [
            "error_rate",
            "frames",
            "active_features",
            "total_features",
            "decoder",
        ] {
            assert!(eval.get(key).is_some(), "eval --json lacks {key}: {eval}");
        }
        assert_eq!(eval["frames"], 5400);
        assert_eq!(eval["total_features"], 1173);
        assert!(eval["error_rate"].as_f64().unwrap() < 0.5, "{reg}: {eval}");
        if reg == "l1" {
            assert!(eval["active_features"].as_u64().unwrap() < 1173);
            assert!(eval["observation_functions"].as_u64().unwrap() < 185);
        }
    }
    for decoder in ["filter", "lag:20"] {
        let eval = json(&ok(&seeker(
            d,
            &[
                "eval",
                "--model",
                "m.model",
                "--data",
                "holdout.mcap",
                "--decoder",
                decoder,
                "--json",
            ],
        )));
        assert_eq!(eval["decoder"], decoder);
    }
    let shown = json(&ok(&seeker(d, &["model", "show", "m.model", "--json"])));
    assert_eq!(shown["training"]["regularizer"], "none");
    assert_eq!(
        shown["training"]["data_sha256"].as_array().unwrap().len(),
        1
    );
    assert!(shown["weights"][0]["name"].as_str().unwrap().contains("[y"));
}

#[test]
fn the_path_writes_every_step_and_the_best_model() {
    let dir = datasets();
    let d = dir.path();
    let summary = json(&ok(&seeker(
        d,
        &[
            "path",
            "--train",
            "train.mcap",
            "--holdout",
            "holdout.mcap",
            "--out",
            "p",
            "--steps",
            "30",
            "--l2",
            "--json",
        ],
    )));
    assert_eq!(summary["steps"], 30);
    let file = json(&std::fs::read_to_string(d.join("p/path.json")).unwrap());
    let steps = file["path"]["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 30);
    assert_eq!(steps[0]["active"], 0);
    for key in [
        "lambda",
        "active",
        "l1_norm",
        "objective",
        "holdout_error",
        "iterations",
        "seconds",
    ] {
        assert!(steps[5].get(key).is_some(), "a step lacks {key}");
    }
    assert_eq!(file["grid"].as_array().unwrap().len(), 30);
    assert_eq!(file["l2"]["steps"].as_array().unwrap().len(), 30);
    let best = file["path"]["best"].as_u64().unwrap() as usize;
    let eval = json(&ok(&seeker(
        d,
        &[
            "eval",
            "--model",
            "p/best.model",
            "--data",
            "holdout.mcap",
            "--json",
        ],
    )));
    // The model file is λ*'s: its hold-out error is the path's best.
    let on_path = steps[best]["holdout_error"].as_f64().unwrap();
    assert!(
        (eval["error_rate"].as_f64().unwrap() - on_path).abs() < 1e-12,
        "{eval} against {on_path}"
    );
    assert_eq!(eval["active_features"], steps[best]["active"]);
    assert!(d.join("p/best-l2.model").exists());
}

#[test]
fn crfsuite_export_has_one_item_per_frame_and_blank_lines_between_sequences() {
    let dir = datasets();
    let d = dir.path();
    ok(&seeker(
        d,
        &[
            "export",
            "--data",
            "holdout.mcap",
            "--format",
            "crfsuite",
            "--standardize-with",
            "train.mcap",
            "--sequence-length",
            "1000",
            "--out",
            "h.crfsuite",
        ],
    ));
    let text = std::fs::read_to_string(d.join("h.crfsuite")).unwrap();
    let items: Vec<&str> = text.lines().filter(|l| !l.is_empty()).collect();
    assert_eq!(items.len(), 5400);
    assert_eq!(
        text.lines().filter(|l| l.is_empty()).count(),
        6,
        "5,400 frames in sequences of 1,000"
    );
    for item in items.iter().take(50) {
        let mut fields = item.split('\t');
        assert!(["0", "1", "2"].contains(&fields.next().unwrap()));
        assert_eq!(fields.next(), Some("bias:1"));
        for f in fields {
            let (name, value) = f.rsplit_once(':').unwrap();
            assert!(!name.is_empty());
            value.parse::<f64>().unwrap();
        }
    }
    ok(&seeker(
        d,
        &[
            "export",
            "--data",
            "holdout.mcap",
            "--format",
            "csv",
            "--features",
            "--out",
            "h.csv",
        ],
    ));
    let csv = std::fs::read_to_string(d.join("h.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(
        header.len(),
        2 + 183,
        "t, label and the 183 non-constant observation functions"
    );
    assert_eq!(csv.lines().count(), 5401);
}

#[test]
fn bad_models_and_arguments_are_clear_errors() {
    let dir = datasets();
    let d = dir.path();
    let err = failed(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "--reg",
            "l1",
            "--out",
            "m.model",
        ],
    ));
    assert!(err.contains("need --lambda"), "{err}");
    let err = failed(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "--reg",
            "l2",
            "--lambda=-1",
            "--out",
            "m.model",
        ],
    ));
    assert!(err.contains("--lambda must be"), "{err}");
    ok(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "--reg",
            "l1",
            "--lambda",
            "50",
            "--out",
            "m.model",
        ],
    ));
    let bytes = std::fs::read(d.join("m.model")).unwrap();
    std::fs::write(d.join("cut.model"), &bytes[..bytes.len() / 2]).unwrap();
    let err = failed(&seeker(
        d,
        &["eval", "--model", "cut.model", "--data", "holdout.mcap"],
    ));
    assert!(
        err.contains("cut.model") && err.contains("truncated or corrupt"),
        "{err}"
    );
    let err = failed(&seeker(d, &["model", "show", "train.mcap"]));
    assert!(err.contains("not a Seeker model"), "{err}");
    let out = seeker(
        d,
        &[
            "eval",
            "--model",
            "m.model",
            "--data",
            "holdout.mcap",
            "--decoder",
            "lag:x",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("lag:N"));
    let err = failed(&seeker(
        d,
        &[
            "path",
            "--train",
            "train.mcap",
            "--holdout",
            "missing.mcap",
            "--out",
            "p",
        ],
    ));
    assert!(err.contains("missing.mcap"), "{err}");
}

/// `eval --breakdown`: for viterbi, filter and the asked decoder, the phases and true labels
/// partition the frames and the errors, the asked decoder's total is eval's own, and every tag
/// of the game is timed.
#[test]
fn eval_breaks_the_errors_down_by_phase_label_and_detection_delay() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&seeker(
        d,
        &[
            "dataset",
            "--source",
            "vision",
            "--seed",
            "41",
            "--seconds",
            "120",
            "--out",
            "test.mcap",
        ],
    ));
    let model = seeker_system::workspace().join("models/default.model");
    let model = model.display().to_string();
    let args = [
        "eval",
        "--model",
        &model,
        "--data",
        "test.mcap",
        "--decoder",
        "lag:30",
        "--breakdown",
    ];
    let eval = json(&ok(&seeker(d, &[&args[..], &["--json"]].concat())));
    let breakdowns = eval["breakdown"].as_array().expect("breakdown");
    let names: Vec<&str> = breakdowns
        .iter()
        .map(|b| b["decoder"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["viterbi", "filter", "lag:30"]);
    for b in breakdowns {
        let sum = |list: &str, key: &str| -> u64 {
            b[list]
                .as_array()
                .unwrap()
                .iter()
                .map(|row| row[key].as_u64().unwrap())
                .sum()
        };
        assert_eq!(b["frames"], 7200, "{b}");
        assert_eq!(sum("phases", "frames"), 7200, "{b}");
        assert_eq!(sum("by_true_label", "frames"), 7200, "{b}");
        let wrong = b["wrong"].as_u64().unwrap();
        assert_eq!(sum("phases", "wrong"), wrong, "{b}");
        assert_eq!(sum("by_true_label", "wrong"), wrong, "{b}");
        let delay = &b["detection_delay"];
        assert!(
            delay["tags"].as_u64().unwrap() > 0,
            "a 2-minute game has tags: {b}"
        );
        assert!(delay["detected"].as_u64() <= delay["tags"].as_u64());
        assert!(
            delay["p50_frames"].as_u64() <= delay["p90_frames"].as_u64(),
            "{b}"
        );
    }
    let asked = &breakdowns[2];
    assert_eq!(asked["error_rate"], eval["error_rate"]);
    let text = ok(&seeker(d, &args));
    assert!(text.contains("the first 2 s after the pause"), "{text}");
    assert!(text.contains("new seeker named"), "{text}");
}

#[test]
fn the_filter_objective_trains_on_several_recordings_and_is_recorded_in_the_model() {
    let dir = datasets();
    let d = dir.path();
    dataset(d, "sim", 33, 60, "more.mcap");
    let mut trained = Vec::new();
    for objective in ["joint", "filter"] {
        let out = format!("{objective}.model");
        let report = json(&ok(&seeker(
            d,
            &[
                "train",
                "--train",
                "train.mcap",
                "more.mcap",
                "--objective",
                objective,
                "--reg",
                "l2",
                "--lambda",
                "1",
                "--out",
                &out,
                "--json",
            ],
        )));
        assert_eq!(report["objective_kind"], objective);
        assert_eq!(report["recordings"], 2);
        assert_eq!(report["frames"], 5400 + 3600);
        let shown = json(&ok(&seeker(d, &["model", "show", &out, "--json"])));
        assert_eq!(shown["training"]["likelihood"], objective);
        assert_eq!(shown["training"]["frames"], 9000);
        assert_eq!(
            shown["training"]["data_sha256"].as_array().unwrap().len(),
            2
        );
        trained.push(report["nll"].as_f64().unwrap());
    }
    // Different objectives: different optima, not the same fit under two names.
    assert!((trained[0] - trained[1]).abs() > 1.0, "{trained:?}");

    // The path picks λ* by the filter's hold-out error unless told otherwise.
    let summary = json(&ok(&seeker(
        d,
        &[
            "path",
            "--train",
            "train.mcap",
            "more.mcap",
            "--holdout",
            "holdout.mcap",
            "--objective",
            "filter",
            "--steps",
            "40",
            "--patience",
            "3",
            "--out",
            "pf",
            "--json",
        ],
    )));
    assert_eq!(summary["objective"], "filter");
    assert_eq!(summary["select_by"], "filter");
    let steps = summary["steps"].as_u64().unwrap();
    let best = summary["best_step"].as_u64().unwrap();
    assert!(
        steps < 40 && steps == best + 4,
        "patience 3 stops 3 steps after the best: {summary}"
    );
    let eval = json(&ok(&seeker(
        d,
        &[
            "eval",
            "--model",
            "pf/best.model",
            "--data",
            "holdout.mcap",
            "--decoder",
            "filter",
            "--json",
        ],
    )));
    let on_path = summary["best_holdout_error"].as_f64().unwrap();
    assert!(
        (eval["error_rate"].as_f64().unwrap() - on_path).abs() < 1e-12,
        "{eval} against {on_path}"
    );
    let shown = json(&ok(&seeker(
        d,
        &["model", "show", "pf/best.model", "--json"],
    )));
    assert_eq!(shown["training"]["likelihood"], "filter");
    assert_eq!(
        shown["training"]["data_sha256"].as_array().unwrap().len(),
        3,
        "two training recordings and one hold-out"
    );

    // Usage errors: clap's exit code 2, naming what was expected.
    let usage = |args: &[&str]| {
        let out = seeker(d, args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = usage(&[
        "train",
        "--data",
        "train.mcap",
        "--objective",
        "viterbi",
        "--reg",
        "none",
        "--out",
        "x.model",
    ]);
    assert!(err.contains("joint") && err.contains("filter"), "{err}");
    let err = usage(&[
        "path",
        "--train",
        "train.mcap",
        "--holdout",
        "holdout.mcap",
        "--select-by",
        "lag:x",
        "--out",
        "q",
    ]);
    assert!(err.contains("lag:N"), "{err}");
    let err = failed(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "missing.mcap",
            "--reg",
            "none",
            "--out",
            "x.model",
        ],
    ));
    assert!(err.contains("missing.mcap"), "{err}");
}

#[test]
fn the_learning_curve_smoke_test_writes_its_table_figure_and_models() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let table = ok(&seeker(d, &["learning-curve", "--quick", "--out", "lc"]));
    let curve = json(&std::fs::read_to_string(d.join("lc/learning-curve.json")).unwrap());
    let points = curve["points"].as_array().unwrap();
    // 2 models × 2 sources × 2 likelihoods × 2 sizes.
    assert_eq!(points.len(), 16, "{curve}");
    for p in points {
        for key in ["live", "lagged", "offline"] {
            let e = p[key].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&e), "{key} {e}");
        }
        assert_eq!(
            p["frames"].as_u64().unwrap(),
            3600 * p["games"].as_u64().unwrap()
        );
        let (model, ext) = match p["model"].as_str().unwrap() {
            "paper" => ("", "model"),
            "agent" => ("-agent", "json"),
            other => panic!("model {other}"),
        };
        let name = format!(
            "lc/learning-curve-models/{}-{}min-{}{model}.{ext}",
            p["source"].as_str().unwrap(),
            p["minutes"].as_f64().unwrap(),
            p["likelihood"].as_str().unwrap()
        );
        assert!(d.join(&name).exists(), "{name}");
    }
    for ext in ["md", "png", "svg"] {
        assert!(d.join(format!("lc/learning-curve.{ext}")).exists());
    }
    assert!(table.contains("| paper | vision | filter | 2 |"), "{table}");
    assert!(table.contains("| agent | vision | filter | 2 |"), "{table}");
    // One model only, by name; a name it does not know is refused.
    ok(&seeker(
        d,
        &[
            "learning-curve",
            "--quick",
            "--models",
            "agent",
            "--out",
            "a",
        ],
    ));
    let agent = json(&std::fs::read_to_string(d.join("a/learning-curve.json")).unwrap());
    assert!(
        agent["points"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["model"] == "agent")
    );
    // A bad value is a usage error (clap's exit code 2), naming what it takes.
    let out = seeker(
        d,
        &[
            "learning-curve",
            "--quick",
            "--models",
            "agents",
            "--out",
            "b",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("expected paper or agent") && err.contains("agents"),
        "{err}"
    );
}

#[test]
fn the_teams_smoke_test_tests_every_model_on_every_size() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let table = ok(&seeker(d, &["teams", "--quick", "--out", "t"]));
    let teams = json(&std::fs::read_to_string(d.join("t/teams.json")).unwrap());
    let rows = teams["rows"].as_array().unwrap();
    // Trained on 3, on 6 and on both: each tested on 3 and on 6.
    assert_eq!(rows.len(), 3, "{teams}");
    for r in rows {
        let live = r["live"].as_array().unwrap();
        assert_eq!(live.len(), 2);
        for e in live {
            assert!((0.0..=1.0).contains(&e.as_f64().unwrap()), "{r}");
        }
        assert_eq!(r["frames"], 7200);
    }
    assert!(table.contains("| mixed sizes | 2 |"), "{table}");
}

#[test]
fn the_frontier_smoke_test_covers_every_method_and_costs_every_point() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let table = ok(&seeker(d, &["frontier", "--quick", "--out", "f"]));
    let front = json(&std::fs::read_to_string(d.join("f/front.json")).unwrap());
    let runs = front["runs"].as_array().unwrap();
    // 1 source × 2 catalogs × 2 likelihoods × 3 penalties.
    assert_eq!(runs.len(), 12, "{front}");
    let full = front["paper_full"]["instructions"].as_f64().unwrap();
    assert_eq!(front["paper_full"]["functions"], 185);
    let mut penalties = std::collections::HashSet::new();
    for r in runs {
        penalties.insert(r["penalty"].as_str().unwrap().to_string());
        let points = r["points"].as_array().unwrap();
        assert!(!points.is_empty());
        // The first step is the smallest model; costs never run below the empty plan.
        let empty = points[0]["instructions"].as_f64().unwrap();
        for p in points {
            let cost = p["instructions"].as_f64().unwrap();
            assert!(cost >= empty && cost > 0.0, "{p}");
            if r["catalog"] == "paper" {
                assert!(
                    cost <= full + 1e-6,
                    "a paper model costs at most the full set: {p}"
                );
            }
            for key in ["live", "lagged", "offline", "holdout_error"] {
                assert!(
                    (0.0..=1.0).contains(&p[key].as_f64().unwrap()),
                    "{key}: {p}"
                );
            }
        }
        let name = format!(
            "f/front-models/{}-{}-{}-{}.model",
            r["source"].as_str().unwrap(),
            r["catalog"].as_str().unwrap(),
            r["likelihood"].as_str().unwrap(),
            r["penalty"].as_str().unwrap()
        );
        assert!(d.join(&name).exists(), "{name}");
    }
    assert_eq!(penalties.len(), 3);
    for ext in ["md", "png", "svg"] {
        assert!(d.join(format!("f/front.{ext}")).exists());
    }
    assert!(
        table.contains("| vision | extended | filter | cost_group_l1 |"),
        "{table}"
    );
    // Redrawn from the JSON alone, the table is the same.
    let again = ok(&seeker(d, &["frontier", "--redraw", "--out", "f"]));
    assert_eq!(
        again.lines().skip(3).collect::<Vec<_>>(),
        table.lines().skip(3).collect::<Vec<_>>()
    );
    // One penalty run again: the others are kept as they were, in their places.
    ok(&seeker(
        d,
        &["frontier", "--quick", "--out", "f", "--replace", "group-l1"],
    ));
    let replaced = json(&std::fs::read_to_string(d.join("f/front.json")).unwrap());
    let names = |f: &serde_json::Value| -> Vec<String> {
        f["runs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                format!(
                    "{} {} {} {}",
                    r["source"], r["catalog"], r["likelihood"], r["penalty"]
                )
            })
            .collect()
    };
    assert_eq!(names(&replaced), names(&front));
    for (a, b) in replaced["runs"].as_array().unwrap().iter().zip(runs) {
        if a["penalty"] != "group_l1" {
            assert_eq!(a, b, "a kept run is unchanged");
        }
    }
    let err = failed(&seeker(d, &["frontier", "--out", "f", "--replace", "l1"]));
    assert!(err.contains("other settings"), "{err}");
}

#[test]
fn a_cost_weighted_group_path_on_the_extended_catalog_makes_a_model_the_classifier_runs() {
    let dir = datasets();
    let d = dir.path();
    let summary = json(&ok(&seeker(
        d,
        &[
            "path",
            "--train",
            "train.mcap",
            "--holdout",
            "holdout.mcap",
            "--catalog",
            "extended",
            "--penalty",
            "cost-group-l1",
            "--objective",
            "filter",
            "--steps",
            "12",
            "--ratio",
            "0.6",
            "--out",
            "cg",
            "--json",
        ],
    )));
    let shown = json(&ok(&seeker(
        d,
        &["model", "show", "cg/best.model", "--json"],
    )));
    assert_eq!(shown["training"]["regularizer"], "cost_group_l1");
    assert_eq!(shown["feature_set"], "extended");
    let eval = json(&ok(&seeker(
        d,
        &[
            "eval",
            "--model",
            "cg/best.model",
            "--data",
            "holdout.mcap",
            "--decoder",
            "filter",
            "--json",
        ],
    )));
    let on_path = summary["best_holdout_error"].as_f64().unwrap();
    assert!(
        (eval["error_rate"].as_f64().unwrap() - on_path).abs() < 1e-12,
        "the classifier says what the path measured: {eval} against {on_path}"
    );
    let err = failed(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "--catalog",
            "extended",
            "--feature-set",
            "state-only",
            "--reg",
            "none",
            "--out",
            "x.model",
        ],
    ));
    assert!(err.contains("--catalog extended"), "{err}");
}

/// The agent model as a user trains and uses it on a team of five: `seeker path --model agent`
/// writes a model file of the agent kind, `model show` names its weights, `eval` counts a
/// 5 × 5 confusion and a breakdown row per robot; a paper model refuses labels beyond three.
#[test]
fn an_agent_model_is_trained_shown_and_evaluated_on_five_robots() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, seed) in [("train.mcap", "51"), ("holdout.mcap", "52")] {
        ok(&seeker(
            d,
            &[
                "dataset",
                "--source",
                "sim",
                "--robots",
                "5",
                "--seed",
                seed,
                "--seconds",
                "90",
                "--out",
                name,
            ],
        ));
    }
    // A short, coarse path: λ* comes early on this game, and CI's time is shared. No
    // --objective: the agent model's default is the filter's likelihood.
    let agent_path = |penalty: &str, out: &str| {
        json(&ok(&seeker(
            d,
            &[
                "path",
                "--model",
                "agent",
                "--penalty",
                penalty,
                "--train",
                "train.mcap",
                "--holdout",
                "holdout.mcap",
                "--steps",
                "15",
                "--ratio",
                "0.7",
                "--out",
                out,
                "--json",
            ],
        )))
    };
    let path = agent_path("l1", "agent");
    assert_eq!(path["model"], "agent", "{path}");
    assert_eq!(path["space"], "generated", "{path}");
    assert_eq!(path["penalty"], "l1", "{path}");
    // Without --objective the agent model trains for what the live classifier runs.
    assert_eq!(path["likelihood"], "filter", "{path}");
    assert_eq!(path["select_by"], "filter", "{path}");
    let selected = path["best_active"].as_u64().unwrap();
    assert!(
        selected > 0 && selected < path["live_candidates"].as_u64().unwrap(),
        "{path}"
    );
    let holdout_error = path["best_holdout_error"].as_f64().unwrap();
    let show = json(&ok(&seeker(
        d,
        &["model", "show", "agent/best.model", "--json"],
    )));
    assert_eq!(show["kind"], "agent", "{show}");
    // The model keeps only what λ* selected, each by its generated name.
    assert_eq!(show["active_features"], selected, "{show}");
    assert_eq!(show["total_features"], selected, "{show}");
    let names = show["observation_functions"].as_array().unwrap();
    assert_eq!(names.len() as u64, selected);
    assert!(
        names
            .iter()
            .all(|n| n.as_str().unwrap().contains(':') && !n.as_str().unwrap().contains("unused")),
        "{show}"
    );
    let eval = json(&ok(&seeker(
        d,
        &[
            "eval",
            "--model",
            "agent/best.model",
            "--data",
            "holdout.mcap",
            "--decoder",
            "filter",
            "--breakdown",
            "--json",
        ],
    )));
    assert_eq!(eval["model_kind"], "agent");
    // The hold-out error that picked λ* is this error: the same decoder on the same game.
    assert!(
        (eval["error_rate"].as_f64().unwrap() - holdout_error).abs() < 1e-12,
        "{eval}"
    );
    let confusion = eval["confusion"].as_array().unwrap();
    assert_eq!(confusion.len(), 5);
    assert!(
        confusion
            .iter()
            .all(|row| row.as_array().unwrap().len() == 5)
    );
    let total: u64 = confusion
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|c| c.as_u64().unwrap()))
        .sum();
    assert_eq!(total, eval["frames"].as_u64().unwrap());
    let filter = &eval["breakdown"][1];
    assert_eq!(filter["decoder"], "filter");
    assert_eq!(
        filter["by_true_label"].as_array().unwrap().len(),
        5,
        "{filter}"
    );
    // Cost-weighted ℓ1 on the same game: a model the classifier runs, named by its penalty;
    // the paper's model has no such penalty and says which it has.
    let costly = agent_path("cost-l1", "costly");
    assert_eq!(costly["penalty"], "cost-l1", "{costly}");
    let show = json(&ok(&seeker(
        d,
        &["model", "show", "costly/best.model", "--json"],
    )));
    assert_eq!(show["training"]["regularizer"], "cost-l1", "{show}");
    let eval = json(&ok(&seeker(
        d,
        &[
            "eval",
            "--model",
            "costly/best.model",
            "--data",
            "holdout.mcap",
            "--decoder",
            "filter",
            "--json",
        ],
    )));
    assert!(
        (eval["error_rate"].as_f64().unwrap() - costly["best_holdout_error"].as_f64().unwrap())
            .abs()
            < 1e-12,
        "{eval}"
    );
    let refused = failed(&seeker(
        d,
        &[
            "path",
            "--penalty",
            "cost-l1",
            "--train",
            "train.mcap",
            "--holdout",
            "holdout.mcap",
            "--out",
            "paper",
        ],
    ));
    assert!(
        refused.contains("--penalty cost-l1") && refused.contains("cost-group-l1"),
        "{refused}"
    );
    // The hand-written catalog is fitted by ℓ2: a selecting penalty is refused, not ignored.
    let refused = failed(&seeker(
        d,
        &[
            "path",
            "--model",
            "agent",
            "--space",
            "catalog",
            "--penalty",
            "group-l1",
            "--train",
            "train.mcap",
            "--holdout",
            "holdout.mcap",
            "--out",
            "catalog",
        ],
    ));
    assert!(
        refused.contains("--penalty group-l1 is the generated space's"),
        "{refused}"
    );
    // A paper model's eval refuses the five-robot game's labels beyond its three.
    let paper = seeker_system::workspace().join("models/paper.model");
    let refused = failed(&seeker(
        d,
        &[
            "eval",
            "--model",
            paper.to_str().unwrap(),
            "--data",
            "holdout.mcap",
        ],
    ));
    assert!(refused.contains("weighs 3 slots"), "{refused}");
}
