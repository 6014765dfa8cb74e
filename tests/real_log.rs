//! The SSL log reader, the camera model's calibration and the tracker on the real RoboCup 2022
//! log in `tests/data/ssl/` (a missing log fails these tests).

use seeker_camera::{VisionConfig, calibrate};
use seeker_frames::TEAM_BLUE;
use seeker_league::ssl_log;
use seeker_league::ssl_stream;
use seeker_tracker::{Tracker, TrackerConfig};

fn parsed_real_log() -> ssl_stream::SslLog {
    let bytes = std::fs::read(seeker_system::real_log()).expect("real log readable");
    ssl_stream::parse(&bytes).expect("real log parses")
}

#[test]
fn the_real_log_decodes_as_its_notes_describe() {
    let log = parsed_real_log();
    assert_eq!(log.records_by_type[&ssl_log::TYPE_VISION_2010], 734);
    assert_eq!(log.records_by_type[&ssl_log::TYPE_VISION_2014], 734);
    assert_eq!(log.records_by_type[&ssl_log::TYPE_REFEREE_2013], 396);
    assert_eq!(log.records_by_type[&ssl_log::TYPE_TRACKER_2020], 400);
    for cam in [0, 1] {
        let frames: Vec<_> = log.frames.iter().filter(|f| f.camera_id == cam).collect();
        assert_eq!(frames.len(), 366, "camera {cam}");
    }
    let frame = log
        .frames
        .iter()
        .find(|f| f.camera_id == 1 && f.frame_number == 1_045_697)
        .expect("the sample frame");
    let r = frame
        .robots
        .iter()
        .find(|r| r.team == TEAM_BLUE && r.robot_id == 7)
        .expect("blue 7");
    assert!((r.x - 3580.82).abs() < 0.01 && (r.y - 1034.09).abs() < 0.01);
    assert!((r.orientation - 0.01845).abs() < 1e-5 && (r.confidence - 0.9524).abs() < 1e-4);
    let (frames, stats) = log.vision_frames();
    assert_eq!(frames.len(), 732);
    assert_eq!(stats.detections_dropped, 0);
    assert!(frames.windows(2).all(|w| w[0].t_frame <= w[1].t_frame));
}

/// The camera model's defaults are the real log's figures: change one and this says by how
/// much it left the measurement.
#[test]
fn the_camera_model_defaults_are_the_real_logs_figures() {
    let log = parsed_real_log();
    let c = calibrate(&log).expect("detections");
    let d = VisionConfig::default();
    let close = |name: &str, model: f64, measured: f64, rel: f64| {
        assert!(
            (model - measured).abs() <= rel * measured.abs(),
            "{name}: model {model} against measured {measured} (tolerance {:.0} %)",
            rel * 100.0
        );
    };
    close("noise at rest", d.noise_at_rest_mm, c.noise_at_rest_mm, 0.2);
    close("noise per m/s", d.noise_per_m_s_mm, c.noise_per_m_s_mm, 0.3);
    let stationary = c.position_sigma_mm.expect("stationary windows").median;
    close("stationary σ", d.noise_at_rest_mm, stationary, 0.25);
    close(
        "orientation σ",
        d.orientation_sigma_rad,
        c.orientation_sigma_rad.unwrap().median,
        0.2,
    );
    close("confidence", d.confidence_mean, c.confidence_mean, 0.01);
    close("latency", d.latency_mean_s, c.latency_mean_s, 0.05);
    close("latency σ", d.latency_sigma_s, c.latency_sigma_s, 0.1);
    close(
        "capture jitter",
        d.capture_jitter_s,
        c.capture_jitter_s,
        0.2,
    );
    // None seen: the default is the rule-of-three bound on what n detections could hide.
    assert_eq!(c.dropout_rate, 0.0);
    let bound = 3.0 / c.detections as f64;
    assert!(
        d.dropout_rate > 0.0 && d.dropout_rate <= bound,
        "dropout {} against bound {bound}",
        d.dropout_rate
    );
    // The model's cameras disagree in the direction the real ones do, by less.
    let measured = c.camera_offset_mm.expect("a robot seen by both cameras");
    let model = [0, 1].map(|a| d.cameras[0].offset_mm[a] - d.cameras[1].offset_mm[a]);
    let norm = |v: [f64; 2]| v[0].hypot(v[1]);
    let cosine = (model[0] * measured[0] + model[1] * measured[1]) / (norm(model) * norm(measured));
    assert!(
        cosine > 0.99,
        "camera offset direction: model {model:?}, measured {measured:?}"
    );
    assert!(
        norm(model) < norm(measured),
        "the model's offset is the small one"
    );
}

#[test]
fn every_real_robot_is_tracked_and_the_gate_keeps_99_percent() {
    let log = parsed_real_log();
    let (length, width) = log
        .field_size_mm
        .expect("the log carries its field geometry");
    assert_eq!((length, width), (12_040.0, 9_020.0));
    let (frames, _) = log.vision_frames();
    let mut tracker = Tracker::new(TrackerConfig::for_ssl_log(length, width));
    for f in &frames {
        tracker.process(f);
    }
    let stats = tracker.stats();
    println!(
        "real log: {} detections, {} accepted, {} gated, {} manoeuvres, {} restarts after gating, mean NIS {:.2}",
        stats.detections,
        stats.accepted,
        stats.gated,
        stats.manoeuvres,
        stats.restarts_after_gating,
        stats.mean_nis()
    );
    assert_eq!(stats.invalid, 0);
    assert!(
        stats.gate_accept_rate() >= 0.99,
        "gate accepted {:.4}",
        stats.gate_accept_rate()
    );
    // 9 blue and 7 yellow ids (an independent decode agrees), each followed for nearly all of
    // its detections.
    let robots = tracker.robot_stats();
    assert_eq!(robots.len(), 16);
    for (key, s) in robots {
        assert!(
            s.accepted as f64 >= 0.98 * s.detections as f64,
            "{key:?}: {s:?}"
        );
        let estimate = tracker.estimate(*key);
        assert!(
            estimate.x.is_finite() && estimate.sigma_xy < 50.0,
            "{key:?}: {estimate:?}"
        );
    }
    assert!(stats.mean_nis().is_finite());
}

/// The streaming reader (bounded memory, what `replay` and `seeker info` use) gives the frames
/// in capture-time order, as a sort of the whole log gives them, and the same summary, from the
/// plain and the gzipped log.
#[test]
fn the_stream_gives_the_whole_logs_frames_plain_or_gzipped() {
    use seeker_league::ssl_stream::{SummaryBuilder, VisionFrames};
    use std::io::Write;
    let log = parsed_real_log();
    let (whole, _) = log.vision_frames();
    let dir = tempfile::tempdir().unwrap();
    let gz = dir.path().join("real.log.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(&std::fs::read(seeker_system::real_log()).unwrap())
        .unwrap();
    std::fs::write(&gz, enc.finish().unwrap()).unwrap();
    for path in [seeker_system::real_log(), gz] {
        let mut stream = VisionFrames::new(ssl_log::open(&path).unwrap()).unwrap();
        let streamed: Vec<_> = stream.by_ref().map(Result::unwrap).collect();
        assert_eq!(streamed.len(), whole.len(), "{}", path.display());
        assert!(streamed == whole, "{}: frames differ", path.display());
        assert_eq!(stream.frames.counts.duplicates, log.duplicates);
        let mut frames =
            seeker_league::ssl_stream::CameraFrames::new(ssl_log::open(&path).unwrap()).unwrap();
        let mut builder = SummaryBuilder::new();
        for f in frames.by_ref() {
            builder.add(&f.unwrap());
        }
        assert_eq!(builder.finish(&frames.counts), log.summary());
    }
}
