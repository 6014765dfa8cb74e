//! The robot-soccer world through the `seeker` tool: a dataset's per-agent activities are the
//! world's labels frame for frame, they leave and come back as CSV unchanged, bad rows are
//! refused by line, column and value, and recordings without activities read as before.

use seeker_frames::{ActivityFrame, TrackFrame};
use seeker_frontend::SoccerSource;
use seeker_record::Recording;
use seeker_soccerworld::SoccerConfig;
use seeker_system::{dataset, failed, ok, seeker};

const CLASSES: &str =
    "goalie,defending,marking,going_for_ball,dribbling,passing,shooting,receiving,getting_open";

fn soccer_dataset(
    dir: &std::path::Path,
    division: &str,
    seed: &str,
    name: &str,
) -> serde_json::Value {
    soccer_game(dir, division, seed, "40", name)
}

fn soccer_game(
    dir: &std::path::Path,
    division: &str,
    seed: &str,
    seconds: &str,
    name: &str,
) -> serde_json::Value {
    let out = ok(&seeker(
        dir,
        &[
            "dataset",
            "--world",
            "soccer",
            "--division",
            division,
            "--source",
            "sim",
            "--seed",
            seed,
            "--seconds",
            seconds,
            "--out",
            name,
            "--json",
        ],
    ));
    serde_json::from_str(&out).expect("the summary is JSON")
}

/// `seeker import` of `dir/tracks.csv` (mm) with the activities file `activities`.
fn import_activities(
    dir: &std::path::Path,
    activities: &str,
    out: &str,
    more: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "import",
        "--format",
        "tracks",
        "--units",
        "mm",
        "tracks.csv",
        "--activities",
        activities,
        "--activity-classes",
        CLASSES,
        "--out",
        out,
    ];
    args.extend_from_slice(more);
    seeker(dir, &args)
}

#[test]
fn a_soccer_dataset_holds_every_robots_activity_as_the_world_gave_it() {
    let dir = tempfile::tempdir().unwrap();
    let summary = soccer_dataset(dir.path(), "b", "6", "b.mcap");
    assert_eq!(
        (summary["frames"].as_u64(), summary["robots"].as_u64()),
        (Some(2400), Some(12))
    );
    let by_class: u64 = summary["activity_frames"]
        .as_object()
        .expect("counts by class")
        .values()
        .map(|v| v.as_u64().expect("a count"))
        .sum();
    assert_eq!(by_class, 12 * 2400, "one activity per robot and frame");
    assert!(
        summary["passes"].as_u64().expect("passes") > 0,
        "{summary:#}"
    );

    let recording = Recording::open(&dir.path().join("b.mcap")).expect("a recording");
    assert_eq!(
        recording
            .metadata
            .get("activity_classes")
            .map(String::as_str),
        Some(CLASSES)
    );
    let tracks = recording.frames::<TrackFrame>().expect("tracks");
    let activities = recording.frames::<ActivityFrame>().expect("activities");
    let mut world = SoccerSource::new(SoccerConfig::division_b(), 6).expect("valid");
    assert_eq!((tracks.len(), activities.len()), (2400, 2400));
    for (track, activity) in tracks.iter().zip(&activities) {
        let (want_track, want_activity, _) = world.next_frame(None);
        assert_eq!(*track, want_track);
        assert_eq!(*activity, want_activity);
    }
}

#[test]
fn tracks_and_activities_exported_as_csv_import_back_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    soccer_dataset(dir.path(), "a", "2", "a.mcap");
    for (format, out) in [("tracks", "tracks.csv"), ("activities", "activities.csv")] {
        ok(&seeker(
            dir.path(),
            &[
                "export", "--data", "a.mcap", "--format", format, "--out", out,
            ],
        ));
    }
    let summary = ok(&import_activities(
        dir.path(),
        "activities.csv",
        "back.mcap",
        &["--json"],
    ));
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(summary["activities"]["labelled"].as_u64(), Some(22 * 2400));
    let original = Recording::open(&dir.path().join("a.mcap")).unwrap();
    let back = Recording::open(&dir.path().join("back.mcap")).unwrap();
    assert_eq!(
        back.metadata.get("activity_classes").map(String::as_str),
        Some(CLASSES)
    );
    let (a, b) = (
        original.frames::<ActivityFrame>().unwrap(),
        back.frames::<ActivityFrame>().unwrap(),
    );
    let (ta, tb) = (
        original.frames::<TrackFrame>().unwrap(),
        back.frames::<TrackFrame>().unwrap(),
    );
    assert_eq!((a.len(), b.len(), tb.len()), (2400, 2400, 2400));
    for ((x, y), (s, t)) in a.iter().zip(&b).zip(ta.iter().zip(&tb)) {
        assert_eq!(
            (x.t_frame, x.num_agents, x.num_classes),
            (y.t_frame, y.num_agents, y.num_classes)
        );
        assert_eq!(
            (x.activity, x.target),
            (y.activity, y.target),
            "t = {}",
            x.t_frame
        );
        for (p, q) in s.agents().iter().zip(t.agents()) {
            assert_eq!(
                (p.x, p.y, p.vx, p.vy, p.team, p.robot_id),
                (q.x, q.y, q.vx, q.vy, q.team, q.robot_id)
            );
        }
        assert_eq!((s.ball.x, s.ball.y), (t.ball.x, t.ball.y));
    }
}

#[test]
fn a_bad_activity_row_is_refused_by_line_column_and_value_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tracks.csv"),
        "t_s,team,agent_id,x,y\n0,blue,0,0,0\n0,yellow,0,500,0\n",
    )
    .unwrap();
    let cases = [
        (
            "0,blue:0,marking,yellow:0\n0,blue:0,goalie,\n",
            "line 3: agent blue:0 is in the frame at t = 0 s twice (first on line 2)",
        ),
        (
            "0,blue:0,tackling,\n",
            "line 2, column activity: expected one of the classes",
        ),
        (
            "0,blue:0,marking,yellow:7\n",
            "line 2, column target: expected an agent in the tracks' frame at t = 0 s, found \"yellow:7\"",
        ),
    ];
    for (rows, expected) in cases {
        std::fs::write(
            dir.path().join("act.csv"),
            format!("t_s,agent,activity,target\n{rows}"),
        )
        .unwrap();
        let err = failed(&import_activities(dir.path(), "act.csv", "x.mcap", &[]));
        assert!(err.contains(expected), "{rows}: {err}");
        assert!(
            !dir.path().join("x.mcap").exists(),
            "a refused import writes no recording"
        );
    }
}

#[test]
fn a_recording_without_activities_reads_as_before_and_says_it_has_none() {
    let dir = tempfile::tempdir().unwrap();
    dataset(dir.path(), "sim", 1, 5, "tag.mcap");
    let info: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", "tag.mcap", "--json"]))).unwrap();
    assert!(info["activities"].is_null(), "{info:#}");
    assert_eq!(info["tracks"]["frames"].as_u64(), Some(300));
    let err = failed(&seeker(
        dir.path(),
        &[
            "export",
            "--data",
            "tag.mcap",
            "--format",
            "activities",
            "--out",
            "a.csv",
        ],
    ));
    assert!(err.contains("no activity channel"), "{err}");
    let err = failed(&seeker(
        dir.path(),
        &[
            "dataset",
            "--world",
            "soccer",
            "--source",
            "sim",
            "--with-vision",
            "--out",
            "v.mcap",
        ],
    ));
    assert!(err.contains("makes no VisionFrames"), "{err}");
}

/// The `vision` source: the cameras' frames (robots and balls), the tracker's tracks and the
/// same activities as the `sim` source's game of the seed; the metadata says which cameras
/// and tracker made them.
#[test]
fn a_soccer_dataset_seen_by_the_cameras_holds_their_frames_the_tracks_and_the_same_activities() {
    use seeker_frames::{TRACK_UNTRACKED, VisionFrame};
    let dir = tempfile::tempdir().unwrap();
    ok(&seeker(
        dir.path(),
        &[
            "dataset",
            "--world",
            "soccer",
            "--source",
            "vision",
            "--with-vision",
            "--seed",
            "8",
            "--seconds",
            "10",
            "--out",
            "v.mcap",
        ],
    ));
    let recording = Recording::open(&dir.path().join("v.mcap")).expect("a recording");
    for key in ["vision", "tracker"] {
        assert!(
            recording.metadata.contains_key(key),
            "no {key} in {:?}",
            recording.metadata
        );
    }
    assert_eq!(
        recording.metadata.get("source").map(String::as_str),
        Some("vision")
    );
    let cameras = recording
        .frames::<VisionFrame>()
        .expect("the cameras' frames");
    let tracks = recording.frames::<TrackFrame>().expect("tracks");
    let activities = recording.frames::<ActivityFrame>().expect("activities");
    assert_eq!(
        (cameras.len(), tracks.len(), activities.len()),
        (600, 600, 600)
    );
    let balls_seen = cameras
        .iter()
        .filter(|f| f.cameras().iter().any(|c| !c.balls().is_empty()))
        .count();
    assert!(
        balls_seen > 400,
        "a ball in {balls_seen} of 600 camera frames"
    );
    let mut world = SoccerSource::new(SoccerConfig::division_b(), 8).expect("valid");
    let mut far = Vec::new();
    for ((track, activity), camera) in tracks.iter().zip(&activities).zip(&cameras) {
        let (truth, want_activity, _) = world.next_frame(None);
        assert_eq!(*activity, want_activity);
        assert_eq!(camera.header, track.header);
        assert_ne!(
            track.ball.status, TRACK_UNTRACKED,
            "frame {}",
            track.header.seq
        );
        let ball_error = (truth.ball.x - track.ball.x).hypot(truth.ball.y - track.ball.y);
        if ball_error > 200.0 {
            far.push((track.header.seq, ball_error));
        }
    }
    // A restart places the ball anew at once; the tracker takes its few frames to believe it.
    assert!(far.len() <= 6, "the ball tracked far off on {far:?}");
}

#[test]
fn the_activity_model_trains_on_recordings_and_is_scored_per_class_and_by_relation() {
    let dir = tempfile::tempdir().unwrap();
    // Short games: the test is of the tool's plumbing and the model's selection, not of its
    // figures (`seeker benchmark soccer` gives those).
    for (seed, name) in [
        ("11", "train.mcap"),
        ("12", "holdout.mcap"),
        ("13", "test.mcap"),
    ] {
        soccer_game(dir.path(), "b", seed, "15", name);
    }
    let summary: serde_json::Value = serde_json::from_str(&ok(&seeker(
        dir.path(),
        &[
            "activities",
            "train",
            "--data",
            "train.mcap",
            "--holdout",
            "holdout.mcap",
            "--max-steps",
            "12",
            "--out",
            "model.json",
            "--json",
        ],
    )))
    .expect("the training summary is JSON");
    assert_eq!(summary["agent_frames"].as_u64(), Some(900 * 12));
    assert!(summary["class_steps"].as_u64().expect("a count") <= 12);
    let active = summary["active_weights"].as_u64().expect("a count");
    let total = summary["class_weights"].as_u64().expect("a count");
    assert!(
        active > 0 && active < total,
        "ℓ1 selects: {active} of {total}"
    );
    // The model names what it selected.
    let model: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("model.json")).expect("the model file"),
    )
    .expect("the model is JSON");
    assert_eq!(model["format"], "seeker.activity-model.v1");
    assert_eq!(
        model["relational"],
        serde_json::json!([false, false, true, false, false, true, false, true, false])
    );
    // Coupling is kept only on classes that name targets, and the summary says which.
    let exclusive = model["exclusive"].as_array().expect("per class");
    assert_eq!(exclusive.len(), 9);
    for (e, r) in exclusive
        .iter()
        .zip(model["relational"].as_array().unwrap())
    {
        assert!(e == false || r == true, "{exclusive:?}");
    }
    assert!(summary["coupled_classes"].is_array(), "{summary}");
    let eval = |decoder: &str| -> serde_json::Value {
        serde_json::from_str(&ok(&seeker(
            dir.path(),
            &[
                "activities",
                "eval",
                "--model",
                "model.json",
                "--data",
                "test.mcap",
                "--decoder",
                decoder,
                "--json",
            ],
        )))
        .expect("the scores are JSON")
    };
    let live = eval("filter");
    assert_eq!(live["scores"]["frames"].as_u64(), Some(900 * 12));
    let goalie = live["scores"]["classes"]
        .as_array()
        .expect("per class")
        .iter()
        .find(|c| c["class"] == "goalie")
        .expect("goalies");
    assert!(goalie["f1"].as_f64().expect("an F1") > 0.9, "{goalie}");
    let relations: Vec<&str> = live["relations"]
        .as_array()
        .expect("relations")
        .iter()
        .map(|r| r["class"].as_str().expect("a name"))
        .collect();
    assert_eq!(relations, ["marking", "passing", "receiving"]);
    let viterbi = eval("viterbi");
    assert_eq!(viterbi["scores"]["frames"], live["scores"]["frames"]);
    assert!(viterbi["relations"].as_array().expect("a list").is_empty());

    // A recording without activities, and a file that is no model, are refused by name.
    ok(&seeker(
        dir.path(),
        &[
            "dataset",
            "--source",
            "sim",
            "--seed",
            "1",
            "--seconds",
            "5",
            "--out",
            "tag.mcap",
        ],
    ));
    // `seeker activities eval --model MODEL --data DATA…`, which must fail.
    let eval_refused = |model: &str, data: &[&str]| {
        let mut args = vec!["activities", "eval", "--model", model, "--data"];
        args.extend_from_slice(data);
        failed(&seeker(dir.path(), &args))
    };
    let e = eval_refused("model.json", &["tag.mcap"]);
    assert!(
        e.contains("tag.mcap") && e.contains("no activity channel"),
        "{e}"
    );
    let e = eval_refused("train.mcap", &["test.mcap"]);
    assert!(e.contains("train.mcap"), "{e}");

    // A model reads another field's goals where they are, but one field at a time; it is
    // trained and chosen on one field.
    soccer_game(dir.path(), "a", "14", "5", "a.mcap");
    let e = eval_refused("model.json", &["test.mcap", "a.mcap"]);
    assert!(
        e.contains("a.mcap") && e.contains("12000 x 9000") && e.contains("one field"),
        "{e}"
    );
    let e = failed(&seeker(
        dir.path(),
        &[
            "activities",
            "train",
            "--data",
            "train.mcap",
            "--holdout",
            "a.mcap",
            "--out",
            "never.json",
        ],
    ));
    assert!(e.contains("a.mcap") && e.contains("one field"), "{e}");
    assert!(!dir.path().join("never.json").exists());
}
