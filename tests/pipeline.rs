//! The live pipeline as users run it: the supervisor and its services, real processes over
//! iceoryx2 shared memory.

use std::time::{Duration, Instant};

use seeker_frames::LabelFrame;
use seeker_record::Recording;
use seeker_system::{
    Run, await_labels, dataset, failed, ok, report, run_files, seeker, supervisor, vision_recording,
};

/// The TrackFrames a recording holds.
fn recorded_tracks(path: &std::path::Path) -> Vec<seeker_frames::TrackFrame> {
    Recording::open(path).unwrap().frames().unwrap()
}

fn u(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("report lacks {key}: {v}"))
}

#[test]
fn frames_flow_end_to_end_at_60_hz_and_the_report_is_well_formed() {
    let started = Instant::now();
    let r = report(supervisor(&["--seconds", "5", "--json"]));
    let took = started.elapsed();
    assert_eq!(u(&r, "frames_published"), 300);
    assert_eq!(u(&r, "frames_classified"), 300);
    assert_eq!(u(&r, "frames_lost"), 0);
    assert_eq!(u(&r, "restarts"), 0);
    assert_eq!(
        r["frame_rate_hz"].as_f64(),
        Some(60.0),
        "the simulator's rate"
    );
    let deadline = r["deadline_ms"].as_f64().unwrap();
    assert!((deadline - 16.667).abs() < 1e-3, "{deadline}");
    assert!(
        took >= Duration::from_secs(5),
        "300 frames at 60 Hz take 5 s, took {took:?}"
    );
    let e = r["online_error_rate"].as_f64().unwrap();
    assert!((0.0..0.5).contains(&e), "{e}");
    // How long frames take is the benchmarks' (benches/pipeline.sh); here, that each figure is
    // there and the quantiles are in order.
    let end_to_end: Vec<f64> = ["p50", "p99", "p999", "max"]
        .iter()
        .map(|q| r["latency_us"]["end_to_end"][q].as_f64().unwrap())
        .collect();
    assert!(
        end_to_end[0] > 0.0 && end_to_end.is_sorted() && end_to_end[3].is_finite(),
        "end to end p50, p99, p999, max: {end_to_end:?} µs"
    );
    for hop in [
        "source_to_tracker",
        "tracker",
        "tracker_to_features",
        "features",
        "features_to_classifier",
        "classifier",
    ] {
        assert!(
            r["latency_us"]["per_hop"][hop]["p50"].as_f64().unwrap() > 0.0,
            "hop {hop}"
        );
    }
    assert!(
        r["latency_us"]["to_receipt"].is_null(),
        "no recording, no receipt: {r}"
    );
    for q in ["p50", "p99", "max"] {
        assert!(r["feature_compute_ns"][q].as_f64().unwrap() > 0.0);
    }
    assert!(u(&r, "observation_functions_computed") > 0);
    // A miss is a frame classified late: how many is the benchmarks' figure.
    assert!(
        u(&r, "deadline_misses") <= u(&r, "frames_classified"),
        "{r}"
    );
    for service in [
        "vision-sim",
        "ekf-tracker",
        "feature-server",
        "crf-classifier",
    ] {
        assert!(
            r["cpu_seconds"][service].as_f64().unwrap() >= 0.0,
            "cpu of {service}"
        );
    }
}

/// The recorder stamps each label as it arrives (the recording's log time), and the report
/// gives the latency to that receipt beside the latency to publication: every label arrives
/// after it was published, and the report's figures are the recording's.
#[test]
fn the_report_gives_the_latency_to_where_the_labels_arrive() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let r = report(supervisor(&[
        "--seconds",
        "3",
        "--record",
        rec.to_str().unwrap(),
        "--json",
    ]));
    let recording = Recording::open(&rec).unwrap();
    let labels = recording.frames::<LabelFrame>().unwrap();
    let arrived = recording.log_times::<LabelFrame>();
    assert_eq!(labels.len(), 180);
    assert_eq!(arrived.len(), labels.len());
    let classifier = seeker_frames::Stage::Classifier as usize;
    let mut to_receipt_us: Vec<f64> = Vec::new();
    for (l, &at) in labels.iter().zip(arrived) {
        assert!(
            at >= l.stamps.published_ns[classifier] && l.stamps.published_ns[classifier] > 0,
            "label {} arrived at {at}, published at {}",
            l.header.seq,
            l.stamps.published_ns[classifier]
        );
        to_receipt_us.push((at - l.header.t_capture_ns) as f64 / 1e3);
    }
    let q = |name: &str, key: &str| r["latency_us"][name][key].as_f64().unwrap();
    let longest = to_receipt_us.iter().copied().fold(0.0, f64::max);
    // The histogram keeps 3 significant digits.
    assert!(
        (q("to_receipt", "max") - longest).abs() <= longest * 1e-3 + 1e-3,
        "report {} µs, recording {longest} µs",
        q("to_receipt", "max")
    );
    for key in ["p50", "p99", "max"] {
        assert!(
            q("to_receipt", key) >= q("end_to_end", key) * (1.0 - 2e-3),
            "{key}: to receipt {} µs, to publication {} µs",
            q("to_receipt", key),
            q("end_to_end", key)
        );
        assert!(q("publish_to_receipt", key) > 0.0, "{r}");
    }
    // `seeker latency` cuts the same recording into windows: every label in one, and the
    // longest to receipt is the report's.
    let out = seeker_system::seeker(
        dir.path(),
        &[
            "latency",
            rec.to_str().unwrap(),
            "--window-s",
            "1",
            "--json",
        ],
    );
    let windows: Vec<serde_json::Value> =
        serde_json::from_str(&seeker_system::ok(&out)).expect("seeker latency --json");
    assert!((3..=4).contains(&windows.len()), "{windows:?}");
    let labelled: u64 = windows.iter().map(|w| w["labels"].as_u64().unwrap()).sum();
    assert_eq!(labelled, 180);
    let longest_window = windows
        .iter()
        .map(|w| w["to_receipt"]["max"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(longest_window, q("to_receipt", "max"));
    let misses: u64 = windows
        .iter()
        .map(|w| w["deadline_misses"].as_u64().unwrap())
        .sum();
    assert_eq!(misses, u(&r, "deadline_misses"));
}

/// `--rate 30` is the run's frame rate: the world steps at it, a second holds 30 frames, and
/// every frame's deadline is its period, 33.3 ms. The misses are counted against it: the
/// labels' own times say so.
#[test]
fn a_30_hz_run_is_held_to_a_33_ms_deadline() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let r = report(supervisor(&[
        "--rate",
        "30",
        "--seconds",
        "2",
        "--record",
        rec.to_str().unwrap(),
        "--record-topics",
        "track,labels",
        "--json",
    ]));
    assert_eq!(u(&r, "frames_published"), 60, "{r}");
    assert_eq!(u(&r, "frames_classified"), 60);
    assert_eq!(r["frame_rate_hz"].as_f64(), Some(30.0));
    let deadline = r["deadline_ms"].as_f64().unwrap();
    assert!((deadline - 33.333).abs() < 1e-3, "{deadline}");
    let recording = Recording::open(&rec).unwrap();
    let labels = recording.frames::<LabelFrame>().unwrap();
    let late = labels
        .iter()
        .filter(|l| {
            let classified = l.stamps.published_ns[seeker_frames::Stage::Classifier as usize];
            classified - l.header.t_capture_ns > 33_333_333
        })
        .count() as u64;
    assert_eq!(u(&r, "deadline_misses"), late);
    // The world's clock: frame k is seen k/30 s into the game.
    let tracks = recording.frames::<seeker_frames::TrackFrame>().unwrap();
    assert_eq!(tracks.len(), 60);
    for (k, track) in tracks.iter().enumerate() {
        let expected = tracks[0].t_frame + k as f64 / 30.0;
        assert!(
            (track.t_frame - expected).abs() < 1e-9,
            "frame {k}: {}",
            track.t_frame
        );
    }
}

#[test]
fn a_replayed_recording_gives_the_same_labels_as_the_in_process_twin() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    vision_recording(d, "rec.mcap", 61, 20);
    let rec = d.join("rec.mcap").display().to_string();
    let processes = d.join("processes.mcap").display().to_string();
    let source = format!("replay:{rec}");
    let r = report(supervisor(&[
        "--source",
        &source,
        "--rate",
        "max",
        "--record",
        &processes,
        "--record-topics",
        "labels",
        "--json",
    ]));
    assert_eq!(u(&r, "frames_published"), 1200);
    assert_eq!(u(&r, "frames_lost"), 0, "lossless at max rate");
    let model = seeker_system::workspace()
        .join("models/default.model")
        .display()
        .to_string();
    ok(&seeker(
        d,
        &[
            "run",
            "--in-process",
            "--source",
            &source,
            "--rate",
            "max",
            "--model",
            &model,
            "--record",
            "twin.mcap",
        ],
    ));
    let a = Recording::open(std::path::Path::new(&processes))
        .unwrap()
        .frames::<LabelFrame>()
        .unwrap();
    let b = Recording::open(&d.join("twin.mcap"))
        .unwrap()
        .frames::<LabelFrame>()
        .unwrap();
    assert_eq!(a.len(), 1200);
    assert_eq!(b.len(), 1200);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.header.seq, y.header.seq);
        assert_eq!(x.label, y.label, "frame {}", x.header.seq);
        assert_eq!(
            x.marginals.map(f64::to_bits),
            y.marginals.map(f64::to_bits),
            "frame {}",
            x.header.seq
        );
    }
}

#[test]
fn two_pipelines_side_by_side_never_see_each_other() {
    let a = supervisor(&["--seconds", "4", "--seed", "71", "--json"]);
    let b = supervisor(&["--seconds", "4", "--seed", "72", "--world", "sim", "--json"]);
    for r in [report(a), report(b)] {
        assert_eq!(u(&r, "frames_published"), 240, "{r}");
        assert_eq!(u(&r, "frames_classified"), 240, "{r}");
        assert_eq!(u(&r, "frames_lost"), 0, "{r}");
    }
}

#[test]
fn a_corrupt_recording_ends_the_run_with_a_clear_error_and_nothing_left_behind() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&seeker(
        d,
        &[
            "dataset",
            "--source",
            "sim",
            "--seconds",
            "10",
            "--out",
            "good.mcap",
        ],
    ));
    let bytes = std::fs::read(d.join("good.mcap")).unwrap();
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    let source = format!("replay:{}", d.join("cut.mcap").display());
    let child = supervisor(&["--source", &source, "--json"]);
    let pid = child.id();
    let out = child.wait_with_output().unwrap();
    let err = failed(&out);
    // Found while the run is planned, before any service starts.
    assert!(
        err.contains("pipeline: error:")
            && err.contains("cut.mcap")
            && err.contains("corrupt or truncated"),
        "{err}"
    );
    assert!(!err.contains("ready"), "nothing was started: {err}");
    assert_eq!(run_files(pid), Vec::<std::path::PathBuf>::new());
}

#[test]
fn ctrl_c_stops_the_pipeline_cleanly_with_its_report() {
    // A run with a length, cut short once labels flow: only what the source produced counts
    // as published.
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let run = Run::start(
        &["--seconds", "60", "--record", rec.to_str().unwrap()],
        &["vision-sim"],
    );
    let labelled = await_labels(&rec, 60) as u64;
    let (r, _) = run.interrupt();
    let published = u(&r, "frames_published");
    assert!(published >= labelled && published < 3600, "{r}");
    assert_eq!(
        u(&r, "frames_classified"),
        published,
        "the rest drained after the source stopped"
    );
    assert_eq!(u(&r, "frames_lost"), 0);
}

/// The real log's 16 robots (KIKS yellow, ER-Force blue) all travel through the pipeline:
/// every one of them holds a slot of the recorded TrackFrames, and keeps it.
#[test]
fn a_real_ssl_log_replays_through_the_tracker_and_classifier_with_all_16_robots() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("real.mcap");
    let source = format!("replay:{}", seeker_system::real_log().display());
    let r = report(supervisor(&[
        "--source",
        &source,
        "--rate",
        "max",
        "--record",
        rec.to_str().unwrap(),
        "--record-topics",
        "track,labels",
        "--json",
    ]));
    assert_eq!(r["status"], "ok", "{r:#}");
    assert_eq!(u(&r, "frames_published"), 732, "one frame per camera frame");
    assert_eq!(u(&r, "frames_classified"), 732);
    assert!(r["online_error_rate"].is_null(), "a real log has no truth");
    let tracks = recorded_tracks(&rec);
    assert_eq!(tracks.len(), 732);
    let last = tracks.last().unwrap();
    assert_eq!(last.num_agents, 16, "16 robots in 16 slots");
    let mut robots: Vec<(u8, u8)> = last.agents().iter().map(|a| (a.team, a.robot_id)).collect();
    robots.sort();
    robots.dedup();
    assert_eq!(robots.len(), 16, "each robot once: {robots:?}");
    // The very robots the log's cameras detected.
    let (vision, _) = seeker_league::ssl_stream::read_path(&seeker_system::real_log())
        .unwrap()
        .vision_frames();
    let mut detected: Vec<(u8, u8)> = vision
        .iter()
        .flat_map(|f| f.cameras().iter().flat_map(|c| c.robots().iter()))
        .map(|d| (d.team, d.robot_id))
        .collect();
    detected.sort();
    detected.dedup();
    assert_eq!(robots, detected);
    assert!(
        last.agents().iter().all(|a| a.present()),
        "every robot tracked at the end of the log"
    );
    // A slot never changes hands.
    for f in &tracks {
        for (slot, a) in f.agents().iter().enumerate() {
            assert_eq!(
                (a.team, a.robot_id),
                (last.agents[slot].team, last.agents[slot].robot_id),
                "slot {slot} at seq {}",
                f.header.seq
            );
        }
    }
}

/// Eleven robots live: the simulator plays them, the EKF tracks all eleven on the larger
/// field, and the labels name slots of the eleven (the paper's model weighs the first three).
#[test]
fn a_live_game_of_eleven_robots_runs_through_the_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("eleven.mcap");
    let r = report(supervisor(&[
        "--robots",
        "11",
        "--seconds",
        "3",
        "--record",
        rec.to_str().unwrap(),
        "--record-topics",
        "track,labels",
        "--json",
    ]));
    assert_eq!(r["status"], "ok", "{r:#}");
    assert_eq!(u(&r, "frames_published"), 180);
    assert_eq!(u(&r, "frames_lost"), 0);
    let tracks = recorded_tracks(&rec);
    assert_eq!(tracks.len(), 180);
    for f in &tracks {
        assert_eq!(f.num_agents, 11);
        assert_eq!(f.truth.count, 11);
        assert!((f.header.truth_label as usize) < 11);
        for (slot, (a, t)) in f.agents().iter().zip(f.truth.poses()).enumerate() {
            assert_eq!(
                (a.team, a.robot_id as usize),
                (seeker_frames::TEAM_BLUE, slot)
            );
            if a.present() {
                let error = ((a.x - t.x).powi(2) + (a.y - t.y).powi(2)).sqrt();
                assert!(error < 50.0, "slot {slot} tracked {error} mm off");
            }
        }
    }
    // Beyond the paper's 4 m field: the larger field is covered by the cameras and the gate.
    let far = tracks
        .iter()
        .flat_map(|f| f.agents())
        .filter(|a| a.present() && a.x.abs() > 2_000.0)
        .count();
    assert!(far > 0, "no robot ever beyond the paper's field");
}

#[test]
fn an_eleven_robot_recording_replays_with_its_own_robots() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&seeker(
        d,
        &[
            "dataset",
            "--source",
            "vision",
            "--robots",
            "11",
            "--seconds",
            "5",
            "--with-vision",
            "--out",
            "eleven.mcap",
        ],
    ));
    let rec = d.join("replayed.mcap");
    let source = format!("replay:{}", d.join("eleven.mcap").display());
    let r = report(supervisor(&[
        "--source",
        &source,
        "--rate",
        "max",
        "--record",
        rec.to_str().unwrap(),
        "--record-topics",
        "track",
        "--json",
    ]));
    assert_eq!(r["status"], "ok", "{r:#}");
    let tracks = recorded_tracks(&rec);
    let recorded = recorded_tracks(&d.join("eleven.mcap"));
    assert_eq!(tracks.len(), recorded.len());
    // The same tracker on the same detections: the replay's tracks are the dataset's.
    for (a, b) in tracks.iter().zip(&recorded) {
        assert_eq!(a.num_agents, 11);
        assert_eq!(a.agents, b.agents, "seq {}", a.header.seq);
    }
}

#[test]
fn a_filter_trained_model_runs_in_the_live_classifier_and_says_what_the_filter_says() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    dataset(d, "vision", 81, 120, "train.mcap");
    ok(&seeker(
        d,
        &[
            "train",
            "--data",
            "train.mcap",
            "--objective",
            "filter",
            "--reg",
            "l1",
            "--lambda",
            "20",
            "--out",
            "filter.model",
        ],
    ));
    let rec = vision_recording(d, "rec.mcap", 82, 20);
    let source = format!("replay:{}", rec.display());
    let out = d.join("live.mcap").display().to_string();
    let model = d.join("filter.model").display().to_string();
    let r = report(supervisor(&[
        "--source",
        &source,
        "--rate",
        "max",
        "--model",
        &model,
        "--record",
        &out,
        "--record-topics",
        "track,labels",
        "--json",
    ]));
    assert_eq!(u(&r, "frames_classified"), 1200, "{r}");
    assert_eq!(u(&r, "frames_lost"), 0, "{r}");
    let recording = Recording::open(std::path::Path::new(&out)).unwrap();
    let tracks = recording.frames::<seeker_frames::TrackFrame>().unwrap();
    let labels = recording.frames::<LabelFrame>().unwrap();
    assert_eq!((tracks.len(), labels.len()), (1200, 1200));
    // The same tracks through the offline causal filter: the same label at every frame.
    let m = seeker_crf::file::load(std::path::Path::new(&model)).unwrap();
    assert_eq!(m.training().likelihood, "filter");
    let offline = seeker_crf::decode_model(&m, &tracks, seeker_crf::Decoder::Filter).unwrap();
    for (live, want) in labels.iter().zip(&offline) {
        assert_eq!(live.label, *want, "frame {}", live.header.seq);
    }
    let truth: Vec<u8> = tracks.iter().map(|t| t.header.truth_label).collect();
    let e = seeker_crf::error_rate(&offline, &truth);
    let online = r["online_error_rate"].as_f64().unwrap();
    assert!((online - e).abs() < 1e-12, "report {online}, filter {e}");
    assert!(e < 0.5, "better than chance: {e}");
}
