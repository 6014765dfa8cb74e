//! The tracker on a real RoboCup 2022 match (skipped where the log is absent).

use seeker_tracker::{Tracker, TrackerConfig};
use seeker_vision::{real_log_path, ssl_log};

#[test]
fn every_real_robot_is_tracked_and_the_gate_keeps_99_percent() {
    let Some(path) = real_log_path() else {
        eprintln!("SKIPPED: the real SSL log is not beside the repository (set SEEKER_SSL_LOG)");
        return;
    };
    let log = ssl_log::parse(&std::fs::read(path).unwrap()).unwrap();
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
