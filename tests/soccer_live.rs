//! The robot-soccer game live: `vision-sim --world soccer` publishes its tracks, the feature
//! server measures the committed activity model's quantities of every robot and pair, and the
//! classifier publishes every robot's marginals, class and target. What it says live is what
//! the same model says offline on the recorded tracks, frame for frame; bad requests are
//! refused before anything starts.

use std::path::Path;

use seeker_frames::{ActivityLabelFrame, TrackFrame};
use seeker_frontend::SoccerSource;
use seeker_record::Recording;
use seeker_soccerworld::SoccerConfig;
use seeker_system::{bin, failed, report, supervisor, workspace};

const MODEL: &str = "models/soccer.activity.json";

fn u(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} missing: {v}"))
}

/// A live soccer run of `seconds` with `robots`, recorded; its report, tracks and answers.
fn live_run(
    dir: &Path,
    robots: &str,
    seconds: &str,
) -> (serde_json::Value, Vec<TrackFrame>, Vec<ActivityLabelFrame>) {
    let (r, recording) = live_recording(dir, "soccer", robots, seconds, "track,activities");
    let tracks = recording.frames::<TrackFrame>().expect("tracks recorded");
    let answers = recording
        .frames::<ActivityLabelFrame>()
        .expect("answers recorded");
    (r, tracks, answers)
}

/// A live soccer run of `world`, recording `topics`; its report and recording.
fn live_recording(
    dir: &Path,
    world: &str,
    robots: &str,
    seconds: &str,
    topics: &str,
) -> (serde_json::Value, Recording) {
    let out = dir.join("live.mcap").display().to_string();
    let r = report(supervisor(&[
        "--world",
        world,
        "--robots",
        robots,
        "--seconds",
        seconds,
        "--seed",
        "5",
        "--record",
        &out,
        "--record-topics",
        topics,
        "--json",
    ]));
    let recording = Recording::open(Path::new(&out)).expect("the run's recording opens");
    (r, recording)
}

#[test]
fn every_robots_live_activity_and_target_are_the_offline_models_frame_for_frame() {
    let dir = tempfile::tempdir().unwrap();
    let (r, tracks, answers) = live_run(dir.path(), "12", "10");
    assert_eq!(u(&r, "frames_classified"), 600, "{r}");
    assert_eq!(u(&r, "frames_lost"), 0, "{r}");
    assert_eq!((tracks.len(), answers.len()), (600, 600));

    // The source is the soccer world itself, seed for seed.
    let mut world = SoccerSource::new(SoccerConfig::division_b(), 5).unwrap();
    for track in &tracks {
        let (want, _, _) = world.next_frame(None);
        assert_eq!(track.agents(), want.agents(), "frame {}", track.header.seq);
        assert_eq!(track.ball, want.ball, "frame {}", track.header.seq);
    }

    // Offline, the same model through the same two halves, on the recorded tracks.
    let (_, model) = seeker_crf::file::load_activity(&workspace().join(MODEL)).unwrap();
    let b = SoccerConfig::division_b().field;
    let field = seeker_stages::Field::new(b.length_mm, b.width_mm).unwrap();
    let offline = seeker_stages::label_activities(&model, field, &tracks).unwrap();
    let (mut classes, mut targets) = (std::collections::BTreeSet::new(), 0);
    for (live, want) in answers.iter().zip(&offline) {
        let seq = live.header.seq;
        assert_eq!(live.header.seq, want.header.seq);
        assert_eq!(live.num_agents, 12, "frame {seq}");
        for i in 0..12 {
            assert_eq!(
                live.activity_of(i),
                want.activity_of(i),
                "frame {seq} robot {i}"
            );
            assert_eq!(
                live.target_of(i),
                want.target_of(i),
                "frame {seq} robot {i}"
            );
            assert_eq!(
                live.marginals_of(i),
                want.marginals_of(i),
                "frame {seq} robot {i}"
            );
            let total: f64 = live.marginals_of(i).iter().sum();
            assert!((total - 1.0).abs() < 1e-9, "frame {seq} robot {i}: {total}");
            classes.insert(live.activity_of(i).expect("every robot is on the field"));
            targets += usize::from(live.target_of(i).is_some());
        }
    }
    // Not a constant answer: the run names several activities and someone's target.
    assert!(classes.len() >= 4, "classes decided: {classes:?}");
    assert!(targets > 0, "no target named in 600 frames");
}

/// `--world soccer-vision`: the cameras' frames go through the tracker process (the EKF and
/// the ball filter) before the model. Its tracks are the offline `vision` source's, frame for
/// frame, and the answers the offline model's on them; the truth recorded beside them is the
/// game's, every frame of it.
#[test]
fn the_soccer_game_through_the_cameras_and_the_tracker_is_the_offline_vision_source_live() {
    let dir = tempfile::tempdir().unwrap();
    let topics = "vision,track,activities,activity";
    let (r, recording) = live_recording(dir.path(), "soccer-vision", "12", "10", topics);
    let tracks = recording.frames::<TrackFrame>().expect("tracks recorded");
    let answers = recording
        .frames::<ActivityLabelFrame>()
        .expect("answers recorded");
    let truth = recording
        .frames::<seeker_frames::ActivityFrame>()
        .expect("the truth recorded");
    let cameras = recording
        .frames::<seeker_frames::VisionFrame>()
        .expect("the cameras' frames recorded");
    assert_eq!(u(&r, "frames_classified"), 600, "{r}");
    assert_eq!(u(&r, "frames_lost"), 0, "{r}");
    assert_eq!(
        (tracks.len(), answers.len(), truth.len(), cameras.len()),
        (600, 600, 600, 600)
    );
    let mut source = SoccerSource::of_kind(
        SoccerConfig::division_b(),
        seeker_frontend::SourceKind::Vision,
        5,
    )
    .unwrap();
    let mut world = SoccerSource::new(SoccerConfig::division_b(), 5).unwrap();
    for ((track, activity), camera) in tracks.iter().zip(&truth).zip(&cameras) {
        let want = source.next_frames(None);
        let (true_track, true_activity, _) = world.next_frame(None);
        let seq = track.header.seq;
        assert_eq!(
            camera.cameras(),
            want.vision.unwrap().cameras(),
            "frame {seq}"
        );
        assert_eq!(track.agents(), want.track.agents(), "frame {seq}");
        assert_eq!(track.ball, want.track.ball, "frame {seq}");
        assert_eq!(activity.activity, true_activity.activity, "frame {seq}");
        assert_eq!(activity.target, true_activity.target, "frame {seq}");
        // Tracked, not true: the ball is near where it is, not exactly there.
        assert_ne!(track.ball, true_track.ball, "frame {seq}");
    }
    let (_, model) = seeker_crf::file::load_activity(&workspace().join(MODEL)).unwrap();
    let b = SoccerConfig::division_b().field;
    let field = seeker_stages::Field::new(b.length_mm, b.width_mm).unwrap();
    let offline = seeker_stages::label_activities(&model, field, &tracks).unwrap();
    for (live, want) in answers.iter().zip(&offline) {
        let seq = live.header.seq;
        assert_eq!(live.activity, want.activity, "frame {seq}");
        assert_eq!(live.target, want.target, "frame {seq}");
    }
}

#[test]
fn eleven_against_eleven_runs_live_with_every_robot_answered() {
    let dir = tempfile::tempdir().unwrap();
    let (r, tracks, answers) = live_run(dir.path(), "22", "4");
    assert_eq!(u(&r, "frames_classified"), 240, "{r}");
    assert_eq!(u(&r, "frames_lost"), 0, "{r}");
    assert_eq!((tracks.len(), answers.len()), (240, 240));
    for a in &answers {
        assert_eq!(a.num_agents, 22);
        assert!(
            (0..22).all(|i| a.activity_of(i).is_some()),
            "frame {}",
            a.header.seq
        );
    }
    // The division B model, measured live on division A's field: the offline recognizer on
    // that field answers the same, and on B's own field it would not.
    let (_, model) = seeker_crf::file::load_activity(&workspace().join(MODEL)).unwrap();
    let a = SoccerConfig::division_a().field;
    let field = seeker_stages::Field::new(a.length_mm, a.width_mm).unwrap();
    let offline = seeker_stages::label_activities(&model, field, &tracks).unwrap();
    for (live, want) in answers.iter().zip(&offline) {
        let seq = live.header.seq;
        assert_eq!(live.activity, want.activity, "frame {seq}");
        assert_eq!(live.target, want.target, "frame {seq}");
    }
    let b = SoccerConfig::division_b().field;
    let own = seeker_stages::Field::new(b.length_mm, b.width_mm).unwrap();
    let on_b = seeker_stages::label_activities(&model, own, &tracks).unwrap();
    assert!(
        answers
            .iter()
            .zip(&on_b)
            .any(|(l, w)| l.activity != w.activity),
        "the field changed no answer in 240 frames"
    );
}

#[test]
fn a_soccer_run_that_cannot_be_is_refused_before_anything_starts() {
    let refused = |args: &[&str]| {
        let out = supervisor(args)
            .wait_with_output()
            .expect("supervisor ends");
        failed(&out)
    };
    let e = refused(&["--world", "soccer", "--robots", "7", "--seconds", "1"]);
    assert!(
        e.contains("12") && e.contains("22") && e.contains('7'),
        "{e}"
    );
    let e = refused(&[
        "--world",
        "soccer",
        "--seconds",
        "1",
        "--record",
        "never.mcap",
        "--record-topics",
        "labels",
    ]);
    assert!(
        e.contains("\"activities\"") && e.contains("\"labels\""),
        "{e}"
    );
    let e = refused(&["--world", "soccer", "--seconds", "1", "--decoder", "lag:5"]);
    assert!(e.contains("filter"), "{e}");
    // The truth is the live soccer world's: the tag game has none to record.
    let e = refused(&[
        "--world",
        "vision",
        "--seconds",
        "1",
        "--record",
        "never.mcap",
        "--record-topics",
        "track,activity",
    ]);
    assert!(
        e.contains("\"activity\"") && e.contains("live soccer world's truth"),
        "{e}"
    );
    // A field is an activity model's; the feature server refuses it for a one-role model.
    let out = std::process::Command::new(bin("feature-server"))
        .arg("--model")
        .arg(workspace().join("models/default.model"))
        .args(["--field-mm", "9000x6000"])
        .output()
        .expect("feature-server runs");
    let e = failed(&out);
    assert!(
        e.contains("--field-mm") && e.contains("activity models only"),
        "{e}"
    );
}
