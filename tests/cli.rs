//! The `seeker` tool as a user runs it: datasets, info, export, calibration, and bad input.

use seeker_system::{failed, ok, real_log, seeker};

#[test]
fn every_command_has_help() {
    let dir = tempfile::tempdir().unwrap();
    let top = ok(&seeker(dir.path(), &["--help"]));
    for cmd in ["dataset", "info", "export", "calibrate-vision"] {
        assert!(top.contains(cmd), "{cmd} missing from --help");
        let help = ok(&seeker(dir.path(), &[cmd, "--help"]));
        assert!(help.contains("Usage"), "{cmd} --help:\n{help}");
    }
}

#[test]
fn a_vision_dataset_is_summarised_and_exported() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&seeker(
        dir.path(),
        &[
            "dataset",
            "--source",
            "vision",
            "--seed",
            "4",
            "--seconds",
            "60",
            "--out",
            "v.mcap",
            "--json",
        ],
    ));
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["frames"], 3600);
    assert!(summary["tracking"]["rmse_ratio"].as_f64().unwrap() < 1.0);

    let info: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", "v.mcap", "--json"]))).unwrap();
    assert_eq!(info["metadata"]["source"], "vision");
    assert_eq!(info["metadata"]["seed"], "4");
    assert_eq!(info["tracks"]["frames"], 3600);
    assert_eq!(info["tracks"]["seq_gaps"], 0);
    assert_eq!(
        info["channels"][0]["schema"]["type_name"],
        "seeker.TrackFrame.v3"
    );
    let counts: u64 = info["tracks"]["label_counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(counts, 3600);

    ok(&seeker(
        dir.path(),
        &[
            "export", "--data", "v.mcap", "--format", "csv", "--out", "v.csv",
        ],
    ));
    let csv = std::fs::read_to_string(dir.path().join("v.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,label,x0,y0,x1,y1,x2,y2"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3600);
    for row in &rows {
        let cols: Vec<&str> = row.split(',').collect();
        assert_eq!(cols.len(), 8, "{row}");
        assert!(["0", "1", "2"].contains(&cols[1]), "{row}");
        for c in &cols[2..] {
            let v: f64 = c.parse().unwrap();
            assert!(v.abs() < 2100.0, "{row}");
        }
    }
}

#[test]
fn the_same_seed_gives_a_bit_identical_recording() {
    let dir = tempfile::tempdir().unwrap();
    for (name, seed) in [("a.mcap", "9"), ("b.mcap", "9"), ("c.mcap", "10")] {
        ok(&seeker(
            dir.path(),
            &[
                "dataset",
                "--source",
                "sim",
                "--seed",
                seed,
                "--seconds",
                "30",
                "--out",
                name,
                "--with-vision",
            ],
        ));
    }
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("a.mcap"), read("b.mcap"));
    assert_ne!(read("a.mcap"), read("c.mcap"));
    let info: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", "a.mcap", "--json"]))).unwrap();
    let topics: Vec<&str> = info["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    assert_eq!(topics, ["vision", "track"]);
}

#[test]
fn a_truncated_recording_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    ok(&seeker(
        dir.path(),
        &[
            "dataset",
            "--source",
            "sim",
            "--seconds",
            "30",
            "--out",
            "a.mcap",
        ],
    ));
    let bytes = std::fs::read(dir.path().join("a.mcap")).unwrap();
    std::fs::write(dir.path().join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    let err = failed(&seeker(
        dir.path(),
        &["export", "--data", "cut.mcap", "--out", "x.csv"],
    ));
    assert!(
        err.contains("cut.mcap") && err.contains("corrupt or truncated"),
        "{err}"
    );
    // `info` reads back what the cut file still holds, as `mcap recover` does, and says so.
    let whole: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", "a.mcap", "--json"]))).unwrap();
    assert_eq!(whole["recovery"]["complete"], true);
    assert_eq!(whole["recovery"]["messages"], 1800);
    let cut: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", "cut.mcap", "--json"]))).unwrap();
    assert_eq!(cut["recovery"]["complete"], false);
    let recovered = cut["recovery"]["messages"].as_u64().unwrap();
    assert!(recovered < 1800, "{cut}");
    assert_eq!(cut["channels"][0]["messages"].as_u64(), Some(recovered));
    let text = ok(&seeker(dir.path(), &["info", "cut.mcap"]));
    assert!(
        text.contains("cut short") && text.contains(&format!("{recovered} messages recovered")),
        "{text}"
    );
    assert!(
        !dir.path().join("x.csv").exists(),
        "a failed export left a file behind"
    );
}

#[test]
fn a_file_of_the_wrong_kind_says_what_was_expected_and_found() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("notes.txt"), "hello, world").unwrap();
    let err = failed(&seeker(dir.path(), &["info", "notes.txt"]));
    assert!(
        err.contains("expected an MCAP recording") && err.contains("hello, worl"),
        "{err}"
    );
    let err = failed(&seeker(
        dir.path(),
        &["export", "--data", "notes.txt", "--out", "x.csv"],
    ));
    assert!(err.contains("not an MCAP recording"), "{err}");
    let err = failed(&seeker(dir.path(), &["info", "missing.mcap"]));
    assert!(err.contains("missing.mcap"), "{err}");
}

#[test]
fn a_recording_without_track_frames_cannot_be_exported() {
    let dir = tempfile::tempdir().unwrap();
    // A vision-only recording: write one by hand through the library's writer.
    let path = dir.path().join("vision-only.mcap");
    let mut w = seeker_record::RecordingWriter::create(&path, &Default::default()).unwrap();
    w.write(&<seeker_frames::VisionFrame as bytemuck::Zeroable>::zeroed())
        .unwrap();
    w.finish().unwrap();
    let err = failed(&seeker(
        dir.path(),
        &["export", "--data", "vision-only.mcap", "--out", "x.csv"],
    ));
    assert!(
        err.contains("no seeker.TrackFrame.v3") && err.contains("seeker.VisionFrame.v4"),
        "{err}"
    );
}

#[test]
fn bad_ssl_logs_are_errors_with_the_offset() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"SSL_LOG_FILE".to_vec();
    bytes.extend_from_slice(&2i32.to_be_bytes());
    std::fs::write(dir.path().join("v2.log"), &bytes).unwrap();
    let err = failed(&seeker(dir.path(), &["info", "v2.log"]));
    assert!(err.contains("version 2 is not supported"), "{err}");

    let mut bytes = b"SSL_LOG_FILE".to_vec();
    bytes.extend_from_slice(&1i32.to_be_bytes());
    bytes.extend_from_slice(&0i64.to_be_bytes());
    bytes.extend_from_slice(&4i32.to_be_bytes());
    bytes.extend_from_slice(&1000i32.to_be_bytes());
    bytes.extend_from_slice(&[0u8; 10]);
    std::fs::write(dir.path().join("short.log"), &bytes).unwrap();
    for cmd in ["info", "calibrate-vision"] {
        let err = failed(&seeker(dir.path(), &[cmd, "short.log"]));
        assert!(
            err.contains("record 0 at byte 16") && err.contains("runs past the end"),
            "{err}"
        );
    }
}

#[test]
fn impossible_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let err = failed(&seeker(
        dir.path(),
        &[
            "dataset",
            "--source",
            "sim",
            "--seconds=-5",
            "--out",
            "a.mcap",
        ],
    ));
    assert!(err.contains("--seconds"), "{err}");
    assert!(!dir.path().join("a.mcap").exists());
    let out = seeker(
        dir.path(),
        &["dataset", "--source", "lab", "--out", "a.mcap"],
    );
    assert_eq!(out.status.code(), Some(2), "clap's usage error");
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values: sim, vision"));
}

#[test]
fn the_real_log_is_summarised_tracked_and_calibrated() {
    let log = real_log();
    let dir = tempfile::tempdir().unwrap();
    let log = log.to_str().unwrap();
    let info: serde_json::Value =
        serde_json::from_str(&ok(&seeker(dir.path(), &["info", log, "--json"]))).unwrap();
    assert_eq!(info["log"]["camera_frames"], 732);
    assert_eq!(info["log"]["cameras"].as_array().unwrap().len(), 2);
    assert_eq!(info["robots_tracked"], 16);
    assert!(info["tracker_gate_accept_rate"].as_f64().unwrap() >= 0.99);
    let text = ok(&seeker(dir.path(), &["info", log]));
    assert!(text.contains("mean NIS"), "{text}");
    let cal: serde_json::Value = serde_json::from_str(&ok(&seeker(
        dir.path(),
        &["calibrate-vision", log, "--json"],
    )))
    .unwrap();
    let measured = cal["measured"]["noise_at_rest_mm"].as_f64().unwrap();
    let model = cal["model"]["noise_at_rest_mm"].as_f64().unwrap();
    assert!((measured - model).abs() < 0.1, "{measured} against {model}");
}

/// A lab's own detections: the real log written as the import CSV, imported, then tracked by
/// `seeker info` as the log itself is, and replayed through the live pipeline.
#[test]
fn imported_detections_are_tracked_like_the_real_log_they_came_from() {
    use std::fmt::Write;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = seeker_league::ssl_stream::read_path(&real_log()).unwrap();
    let mut csv = String::from("t_capture_s,camera,team,robot_id,x_mm,y_mm,theta_rad,confidence\n");
    for f in &log.frames {
        for r in &f.robots {
            let team = if r.team == seeker_frames::TEAM_BLUE {
                "blue"
            } else {
                "yellow"
            };
            let theta = if r.orientation.is_nan() {
                String::new()
            } else {
                r.orientation.to_string()
            };
            writeln!(
                csv,
                "{},{},{team},{},{},{},{theta},{}",
                f.t_capture, f.camera_id, r.robot_id, r.x, r.y, r.confidence
            )
            .unwrap();
        }
    }
    std::fs::write(d.join("lab.csv"), &csv).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&ok(&seeker(
        d,
        &[
            "import", "--format", "csv", "--out", "lab.mcap", "lab.csv", "--json",
        ],
    )))
    .unwrap();
    assert_eq!(summary["frames"], 732, "{summary}");
    assert_eq!(summary["cameras"], 2);
    let info: serde_json::Value =
        serde_json::from_str(&ok(&seeker(d, &["info", "lab.mcap", "--json"]))).unwrap();
    let tracked = &info["tracked"];
    assert_eq!(tracked["robots_tracked"], 16, "{info:#}");
    assert!(tracked["tracker_gate_accept_rate"].as_f64().unwrap() >= 0.99);
    let nis = tracked["tracker_mean_nis"].as_f64().unwrap();
    assert!(nis.is_finite() && nis > 0.5 && nis < 10.0, "{nis}");
    let text = ok(&seeker(d, &["info", "lab.mcap"]));
    assert!(
        text.contains("EKF on the camera frames: 16 robots tracked"),
        "{text}"
    );

    let source = format!("replay:{}", d.join("lab.mcap").display());
    let r = seeker_system::report(seeker_system::supervisor(&[
        "--source", &source, "--rate", "max", "--json",
    ]));
    assert_eq!(r["frames_classified"], 732, "{r:#}");

    // A bad row: the line, the column and the value, and no file written.
    let bad = csv.replacen("blue", "green", 1);
    std::fs::write(d.join("bad.csv"), bad).unwrap();
    let err = failed(&seeker(
        d,
        &["import", "--format", "csv", "--out", "bad.mcap", "bad.csv"],
    ));
    let line = csv.lines().position(|l| l.contains("blue")).unwrap() + 1;
    assert!(
        err.contains(&format!("line {line}, column team")) && err.contains("\"green\""),
        "{err}"
    );
    assert!(!d.join("bad.mcap").exists());
}
