//! Tracks with labels from another system (`seeker import --format tracks`): a hand-made file
//! round-tripped, bad rows named, absent agents, and the real football match in
//! `tests/data/real` read whole.

use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN, TrackFrame};
use seeker_record::Recording;
use seeker_system::{failed, ok, real_data, seeker};

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).unwrap()
}

/// `seeker import --format tracks --units UNITS TRACKS [--labels LABELS] --out OUT EXTRA…`
/// in `dir`, which must succeed; its stdout.
fn import_tracks(
    dir: &std::path::Path,
    units: &str,
    tracks: &str,
    labels: Option<&str>,
    out: &str,
    extra: &[&str],
) -> String {
    let mut args = vec!["import", "--format", "tracks", "--units", units, tracks];
    if let Some(labels) = labels {
        args.extend(["--labels", labels]);
    }
    args.extend(["--out", out]);
    args.extend(extra);
    ok(&seeker(dir, &args))
}

/// Home 7 and away 9 run; home 7 leaves the broadcast at 0.2 s and comes back; the ball is
/// seen at 0 and 0.3 s.
const TRACKS: &str = "t_s,team,agent_id,x,y\n\
    0.0,home,7,1.0,2.0\n\
    0.0,away,9,-1.0,0.5\n\
    0.0,ball,,1.1,2.0\n\
    0.1,home,7,1.5,2.0\n\
    0.1,away,9,-1.2,0.5\n\
    0.2,away,9,-1.4,0.5\n\
    0.3,home,7,2.0,2.0\n\
    0.3,away,9,-1.6,0.5\n\
    0.3,ball,,2.0,2.1\n";

#[test]
fn a_hand_made_file_round_trips_through_import_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("tracks.csv"), TRACKS).unwrap();
    std::fs::write(
        d.join("labels.csv"),
        "t_s,label\n0.0,home:7\n0.1,away:9\n0.2,none\n0.3,\n",
    )
    .unwrap();
    let summary = json(&import_tracks(
        d,
        "m",
        "tracks.csv",
        Some("labels.csv"),
        "lab.mcap",
        &["--json"],
    ));
    assert_eq!(summary["frames"], 4, "{summary}");
    assert_eq!(summary["agents"], 2);
    assert_eq!(summary["ball_frames"], 2);
    assert_eq!(summary["rate_hz"].as_f64().unwrap().round(), 10.0);
    assert_eq!(summary["labels"]["kind"], "agents");
    assert_eq!(
        (
            &summary["labels"]["labelled"],
            &summary["labels"]["none"],
            &summary["labels"]["unknown"]
        ),
        (&2.into(), &1.into(), &1.into())
    );
    ok(&seeker(
        d,
        &[
            "export",
            "--data",
            "lab.mcap",
            "--format",
            "csv",
            "--out",
            "lab-out.csv",
        ],
    ));
    let exported = std::fs::read_to_string(d.join("lab-out.csv")).unwrap();
    // Millimetres, the slot of the labelled agent, none, unknown; home 7 absent at 0.2 s.
    assert_eq!(
        exported,
        "t,label,x0,y0,x1,y1\n\
         0.000000,0,1000,2000,-1000,500\n\
         0.100000,1,1500,2000,-1200,500\n\
         0.200000,none,,,-1400,500\n\
         0.300000,,2000,2000,-1600,500\n"
    );
    let frames = Recording::open(&d.join("lab.mcap"))
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap();
    assert_eq!(frames[3].ball.x, 2000.0);
    assert!(
        (frames[1].agents[1].vx + 2000.0).abs() < 0.1,
        "from the frame before"
    );
    let info = json(&ok(&seeker(d, &["info", "lab.mcap", "--json"])));
    assert_eq!(info["metadata"]["teams"], "home,away", "{info:#}");
    assert_eq!(info["metadata"]["labels"], "agents");
    assert_eq!(info["tracks"]["label_counts"], serde_json::json!([1, 1]));
    assert_eq!(
        (&info["tracks"]["none"], &info["tracks"]["unlabelled"]),
        (&1.into(), &1.into())
    );

    // Gzipped input reads the same.
    let gz = d.join("tracks.csv.gz");
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(&gz).unwrap(),
        flate2::Compression::fast(),
    );
    std::io::Write::write_all(&mut enc, TRACKS.as_bytes()).unwrap();
    enc.finish().unwrap();
    import_tracks(d, "mm", "tracks.csv.gz", None, "mm.mcap", &[]);
    let mm = Recording::open(&d.join("mm.mcap"))
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap();
    assert_eq!(
        (mm[0].agents[0].x, mm[0].header.truth_label),
        (1.0, LABEL_UNKNOWN)
    );
}

#[test]
fn bad_tracks_and_labels_name_the_line_column_and_value_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("tracks.csv"), TRACKS).unwrap();
    let import = |tracks: &str, labels: Option<&str>, extra: &[&str]| {
        std::fs::write(d.join("t.csv"), tracks).unwrap();
        let mut args = vec!["import", "--format", "tracks", "t.csv", "--out", "bad.mcap"];
        if let Some(l) = labels {
            std::fs::write(d.join("l.csv"), l).unwrap();
            args.extend(["--labels", "l.csv"]);
        }
        args.extend(extra);
        let err = failed(&seeker(d, &args));
        assert!(!d.join("bad.mcap").exists(), "{err}");
        err
    };
    let m = ["--units", "m"];
    let err = import(&TRACKS.replacen("1.5", "1.5m", 1), None, &m);
    assert!(
        err.contains("t.csv")
            && err.contains("tracks line 5, column x: expected a finite position, found \"1.5m\""),
        "{err}"
    );
    let err = import(&TRACKS.replacen("away", "away:b", 1), None, &m);
    assert!(err.contains("tracks line 3, column team"), "{err}");
    let err = import(TRACKS, None, &[]);
    assert!(err.contains("--units m or --units mm"), "{err}");
    let err = import(TRACKS, Some("t_s,label\n0.2,home:7\n"), &m);
    assert!(
        err.contains("l.csv")
            && err.contains(
                "labels line 2, column label: \"home:7\" is not in the frame at t = 0.2 s"
            ),
        "{err}"
    );
    let err = import(TRACKS, Some("t_s,label\n0.25,none\n"), &m);
    assert!(
        err.contains("labels line 2, column t_s: expected the time of a frame"),
        "{err}"
    );
    let err = import(
        TRACKS,
        Some("t_s,label\n0.0,home\n"),
        &["--units", "m", "--classes", "away"],
    );
    assert!(
        err.contains("expected one of the classes [\"away\"]"),
        "{err}"
    );
    let err = import(TRACKS, None, &["--units", "m", "--classes", "away"]);
    assert!(
        err.contains("--classes names the classes of --labels"),
        "{err}"
    );

    // A model without a none state refuses a none label by name, not as unlabelled.
    std::fs::write(
        d.join("l.csv"),
        "t_s,label\n0.0,home:7\n0.1,away:9\n0.2,none\n0.3,home:7\n",
    )
    .unwrap();
    import_tracks(d, "m", "tracks.csv", Some("l.csv"), "none.mcap", &[]);
    let model = seeker_system::workspace().join("models/default.model");
    let err = failed(&seeker(
        d,
        &[
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--data",
            "none.mcap",
        ],
    ));
    assert!(err.contains("frame 2 is labelled none"), "{err}");
}

/// SkillCorner's whole match, both halves, read with both tasks' labels: every frame is
/// there, every agent label names an agent present in its frame, and the counts are the
/// converter's (tests/data/real/README.md).
#[test]
fn the_real_match_is_imported_whole_with_both_tasks_labels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut frames_total = 0;
    for (half, frames, holders) in [("p1", 17_881, 6_441), ("p2", 16_898, 6_211)] {
        let tracks = real_data(&format!("skillcorner-{half}.tracks.csv.gz"));
        let tracks = tracks.to_str().unwrap();
        for task in ["holder", "team"] {
            let labels = real_data(&format!("skillcorner-{half}.{task}.csv.gz"));
            let out = format!("{half}-{task}.mcap");
            let mut extra = vec!["--json"];
            if task == "team" {
                extra.extend(["--classes", "home,away"]);
            }
            let s = json(&import_tracks(
                d,
                "m",
                tracks,
                labels.to_str(),
                &out,
                &extra,
            ));
            assert_eq!(s["frames"], frames, "{s}");
            assert_eq!(s["rate_hz"].as_f64().unwrap().round(), 10.0);
            let mut teams: Vec<&str> = s["teams"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t.as_str().unwrap())
                .collect();
            teams.sort();
            assert_eq!(teams, ["away", "home"]);
            let recorded = Recording::open(&d.join(&out))
                .unwrap()
                .frames::<TrackFrame>()
                .unwrap();
            assert_eq!(recorded.len(), frames);
            for f in &recorded {
                let present = f.agents().iter().filter(|a| a.present()).count();
                assert!(present <= 23, "frame {} holds {present}", f.header.seq);
                let l = f.header.truth_label;
                if task == "holder" && l != LABEL_NONE && l != LABEL_UNKNOWN {
                    assert!(
                        f.agents()[usize::from(l)].present(),
                        "frame {}",
                        f.header.seq
                    );
                }
                if task == "team" {
                    assert!(l <= 1 || l == LABEL_NONE || l == LABEL_UNKNOWN, "{l}");
                }
            }
            if task == "holder" {
                assert_eq!(s["labels"]["labelled"], holders, "{s}");
            } else {
                assert_eq!(s["labels"]["classes"], serde_json::json!(["home", "away"]));
            }
        }
        frames_total += frames;
    }
    assert_eq!(frames_total, 34_779);
}

/// `seeker benchmark real`: every heuristic on both tasks and every split, the files it
/// promises, and the carry-forward rule's figure as it was measured independently of Seeker
/// (on SkillCorner's raw JSON, before this import existed: 69.5 % of the 33,043 frames labelled
/// home or away).
#[test]
fn the_real_benchmark_scores_every_method_on_the_same_frames() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = real_data("SHA256SUMS");
    let data = data.parent().unwrap().to_str().unwrap();
    for quick in [true, false] {
        let mut args = vec![
            "benchmark",
            "real",
            "--data",
            data,
            "--out",
            "out",
            "--json",
        ];
        // The quick form runs both spaces' agent models; the whole match the hand-written
        // catalogs' (the generated holder's path takes minutes a half: benches/ and results/).
        if quick {
            args.push("--quick");
        } else {
            args.extend(["--space", "catalog"]);
        }
        let report = json(&ok(&seeker(d, &args)));
        let rows = report["rows"].as_array().unwrap();
        // 4 heuristics × (2 tasks × 2 SkillCorner splits + Hawk-Eye's 2 windows), and
        // Seeker's three decoders for each of its models: the holder on each half; the team on
        // each half and on Hawk-Eye's two windows.
        let models = if quick { 2 } else { 1 };
        assert_eq!(rows.len(), 24 + models * (3 * 2 + 3 * 4), "{report:#}");
        for r in rows {
            let s = &r["test_scores"];
            let f1 = s["macro_f1"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&f1), "{r}");
            assert!(!s["classes"].as_array().unwrap().is_empty(), "{r}");
        }
        // python-crfsuite's rows are tests/python's (they need its virtual environment);
        // without --crfsuite the report says they are missing.
        assert_eq!(report["peer"], false);
        let md = std::fs::read_to_string(d.join("out/real-data.md")).unwrap();
        assert!(md.contains("python-crfsuite was not run"), "{md}");
        for r in rows {
            let all = &r["test"]["all"];
            let (agree, frames) = (
                all["agree"].as_u64().unwrap(),
                all["frames"].as_u64().unwrap(),
            );
            assert!(frames > 0 && agree <= frames, "{r}");
        }
        for ext in ["json", "md", "png", "svg"] {
            let p = d.join("out").join(format!("real-data.{ext}"));
            assert!(p.metadata().unwrap().len() > 0, "{}", p.display());
        }
        if quick {
            continue;
        }
        let pooled = |task: &str, method: &str, kind: &str| {
            let (mut agree, mut frames) = (0, 0);
            for r in rows.iter().filter(|r| {
                r["task"] == task
                    && r["method"] == method
                    && r["tested_on"].as_str().unwrap().starts_with("skillcorner")
            }) {
                agree += r["test"][kind]["agree"].as_u64().unwrap();
                frames += r["test"][kind]["frames"].as_u64().unwrap();
            }
            (100.0 * agree as f64 / frames as f64, frames)
        };
        let held = |method: &str| pooled("team", method, "held");
        let (heuristic, frames) = held("nearest + carry-forward, any distance");
        assert!(
            (69.0..70.0).contains(&heuristic),
            "{heuristic} % of {frames}"
        );
        assert!((33_000..=33_043).contains(&frames), "{frames}");
        // The model is scored on the very same frames, and a model that learned nothing
        // would not pass the rule a user tries first.
        let (live, same) = held("Seeker agent CRF, live (filter)");
        assert_eq!(same, frames);
        assert!(live > heuristic, "live {live} % against {heuristic} %");
        let (rule, frames) = pooled("holder", "nearest + carry-forward", "all");
        let (live, same) = pooled("holder", "Seeker agent CRF, live (filter)", "all");
        assert_eq!(same, frames);
        assert!(live > rule, "holder: live {live} % against {rule} %");
    }
}

/// `seeker path --model agent --agent-catalog team` trains a ball game's model from imports:
/// its file names the task, `seeker model show` its bits, `seeker eval` scores it; another
/// task's labels are refused by name.
#[test]
fn a_ball_games_model_is_trained_from_imports_and_names_its_task() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for half in ["p1", "p2"] {
        for (task, extra) in [
            ("team", &["--classes", "home,away"][..]),
            ("holder", &[][..]),
        ] {
            let tracks = real_data(&format!("skillcorner-{half}.tracks.csv.gz"));
            let labels = real_data(&format!("skillcorner-{half}.{task}.csv.gz"));
            import_tracks(
                d,
                "m",
                tracks.to_str().unwrap(),
                labels.to_str(),
                &format!("{half}-{task}.mcap"),
                extra,
            );
        }
    }
    let path = |catalog: &str, train: &str, holdout: &str, out: &str, extra: &[&str]| {
        let mut args = vec![
            "path",
            "--model",
            "agent",
            "--agent-catalog",
            catalog,
            "--objective",
            "filter",
            "--train",
            train,
            "--holdout",
            holdout,
            "--out",
            out,
            "--json",
        ];
        args.extend(extra);
        seeker(d, &args)
    };
    let eval = |model: &str| {
        json(&ok(&seeker(
            d,
            &[
                "eval",
                "--model",
                model,
                "--data",
                "p2-team.mcap",
                "--decoder",
                "filter",
                "--json",
            ],
        )))
    };
    // The hand-written catalog, fitted with ℓ2 over its grid.
    let summary = json(&ok(&path(
        "team",
        "p1-team.mcap",
        "p2-team.mcap",
        "catalog",
        &["--space", "catalog"],
    )));
    assert_eq!(summary["catalog"], "team", "{summary:#}");
    let shown = json(&ok(&seeker(
        d,
        &["model", "show", "catalog/best.model", "--json"],
    )));
    let names = shown["observation_functions"].to_string();
    assert!(
        names.contains("switch:to_nobody") && names.contains("agent:has_the_nearest"),
        "{names}"
    );
    let scored = eval("catalog/best.model");
    // λ* by the filter's error on the hold-out: that error is eval's on the same half.
    let (error, selected) = (
        scored["error_rate"].as_f64().unwrap(),
        summary["best_holdout_error"].as_f64().unwrap(),
    );
    assert!(
        (error - selected).abs() < 1e-12,
        "eval {error}, path {selected}"
    );
    assert!(error < 0.3, "{error}");
    assert_eq!(
        scored["confusion"].as_array().unwrap().len(),
        3,
        "home, away, nobody"
    );
    // The generated space, by default: the ℓ1 path's first steps (λ* comes early on the
    // match; the whole path is the benchmark's), λ* by the team task's macro-F1.
    let summary = json(&ok(&path(
        "team",
        "p1-team.mcap",
        "p2-team.mcap",
        "generated",
        &["--steps", "5", "--ratio", "0.6"],
    )));
    assert_eq!(summary["space"], "generated", "{summary:#}");
    assert_eq!(summary["select_by"], "macro-f1:filter", "{summary:#}");
    let shown = json(&ok(&seeker(
        d,
        &["model", "show", "generated/best.model", "--json"],
    )));
    let names = shown["observation_functions"].as_array().unwrap();
    assert_eq!(names.len() as u64, summary["best_active"].as_u64().unwrap());
    assert!(
        names.iter().any(|n| n.as_str().unwrap().contains("ball")),
        "a team in possession is told by the ball: {shown:#}"
    );
    let scored = eval("generated/best.model");
    let (f1, selected) = (
        scored["scores"]["macro_f1"].as_f64().unwrap(),
        summary["best_macro_f1"].as_f64().unwrap(),
    );
    assert!((f1 - selected).abs() < 1e-12, "eval {f1}, path {selected}");
    assert!(scored["error_rate"].as_f64().unwrap() < 0.3, "{scored:#}");
    // Holder labels (agents) are not the team task's.
    let err = failed(&path("team", "p1-holder.mcap", "p2-team.mcap", "x", &[]));
    assert!(err.contains("is none of the team task's"), "{err}");
    // Nor is the paper's model a ball game's.
    let err = failed(&seeker(
        d,
        &[
            "path",
            "--agent-catalog",
            "holder",
            "--train",
            "p1-holder.mcap",
            "--holdout",
            "p2-holder.mcap",
            "--out",
            "x",
        ],
    ));
    assert!(err.contains("is the agent model's"), "{err}");
}

/// A peer that cannot run is named before any work, with what to install.
#[test]
fn a_missing_crfsuite_peer_is_named_before_the_benchmark_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = real_data("SHA256SUMS");
    let data = data.parent().unwrap().to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "benchmark",
            "real",
            "--quick",
            "--data",
            data,
            "--out",
            "out",
        ];
        args.extend(extra);
        failed(&seeker(d, &args))
    };
    // A "Python" that runs and imports nothing.
    let err = run(&["--crfsuite", "/bin/false"]);
    assert!(
        err.contains("/bin/false cannot import pycrfsuite")
            && err.contains("tools/real-data/requirements.txt"),
        "{err}"
    );
    let err = run(&["--crfsuite", "no-such-python-here"]);
    assert!(err.contains("cannot run no-such-python-here"), "{err}");
    // So is an earlier report that is missing or is not one.
    let err = run(&["--keep-rows-from", "no-such-report.json"]);
    assert!(
        err.contains("cannot read the report no-such-report.json"),
        "{err}"
    );
    std::fs::write(d.join("not-a-report.json"), "{\"rows\": 3}").unwrap();
    let err = run(&["--keep-rows-from", "not-a-report.json"]);
    assert!(
        err.contains("not-a-report.json is not a report of `seeker benchmark real`"),
        "{err}"
    );
    assert!(!d.join("out").exists(), "a failed run wrote its results");
}

/// The live pipeline on the real match: its own 10 Hz, so a 100 ms deadline; every frame of
/// the half through the feature server and the classifier (with 32 slots handed between the
/// broadcast's players), labelled by the committed models trained on the other half, and the
/// report's online error against the real labels is the very error `seeker eval` gives
/// offline through the same functions.
#[test]
fn the_live_pipeline_labels_a_real_half_with_a_model_of_the_other() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tracks = real_data("skillcorner-p2.tracks.csv.gz");
    for (task, extra) in [
        ("team", &["--classes", "home,away"][..]),
        ("holder", &[][..]),
    ] {
        let labels = real_data(&format!("skillcorner-p2.{task}.csv.gz"));
        let recording = format!("p2-{task}.mcap");
        import_tracks(
            d,
            "m",
            tracks.to_str().unwrap(),
            labels.to_str(),
            &recording,
            extra,
        );
        let model = seeker_system::workspace()
            .join(format!("models/real/{task}-skillcorner-p1.model"))
            .display()
            .to_string();
        let source = format!("replay:{}", d.join(&recording).display());
        let r = seeker_system::report(seeker_system::supervisor(&[
            "--source", &source, "--model", &model, "--rate", "max", "--json",
        ]));
        assert_eq!(r["frames_published"], 16_898, "{task}: {r:#}");
        assert_eq!(r["frames_classified"], 16_898);
        assert_eq!(r["frames_lost"], 0);
        assert!(
            (r["frame_rate_hz"].as_f64().unwrap() - 10.0).abs() < 1e-6,
            "{r:#}"
        );
        assert!((r["deadline_ms"].as_f64().unwrap() - 100.0).abs() < 1e-6);
        let eval = json(&ok(&seeker(
            d,
            &[
                "eval",
                "--model",
                &model,
                "--data",
                &recording,
                "--decoder",
                "filter",
                "--json",
            ],
        )));
        assert_eq!(eval["catalog"], task);
        let (live, offline) = (
            r["online_error_rate"].as_f64().unwrap(),
            eval["error_rate"].as_f64().unwrap(),
        );
        assert!(
            (live - offline).abs() < 1e-12,
            "{task}: live {live}, eval {offline}"
        );
        // Every frame of the half has a label (none included), and the model learned something:
        // the tag game's model was wrong on 98 % of them.
        assert_eq!(eval["frames"], 16_898);
        assert!(live < 0.35, "{task}: {live}");
        let err = failed(&seeker(
            d,
            &[
                "eval",
                "--model",
                &model,
                "--data",
                &recording,
                "--breakdown",
            ],
        ));
        assert!(err.contains("--breakdown is the tag game's"), "{err}");
    }
}
