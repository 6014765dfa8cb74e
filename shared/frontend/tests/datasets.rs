//! The source and tracker stages chained: the EKF's figures on `vision` data, the `sim`
//! source's exactness, and determinism.

use seeker_frames::{TRACK_UPDATED, TrackFrame};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

const FRAMES: u64 = 36_000;

#[test]
fn on_vision_data_the_ekf_beats_the_raw_detections_and_is_consistent() {
    let cfg = SourceConfig::new(SourceKind::Vision);
    let (frames, summary) = dataset::generate(&cfg, 1, FRAMES).unwrap();
    let t = summary.tracking.expect("the vision source runs the EKF");
    println!("{}", serde_json::to_string_pretty(&t).unwrap());
    assert_eq!(frames.len() as u64, FRAMES);
    assert!(
        t.rmse_ratio < 1.0,
        "tracked {:.3} mm against raw {:.3} mm",
        t.position_rmse_mm,
        t.raw_rmse_mm
    );
    assert!(
        t.velocity_rmse_mm_s <= 100.0,
        "velocity RMSE {:.1} mm/s",
        t.velocity_rmse_mm_s
    );
    assert!(
        (1.5..=6.0).contains(&t.mean_nis),
        "mean NIS {:.2}",
        t.mean_nis
    );
    assert!(
        t.gate_accept_rate >= 0.99,
        "gate accepted {:.4}",
        t.gate_accept_rate
    );
    assert_eq!(t.untracked_robot_frames, 0);
}

#[test]
fn the_ekf_is_not_fooled_by_outliers() {
    let mut cfg = SourceConfig::new(SourceKind::Vision);
    cfg.vision.outlier_rate = 0.02;
    let (_, summary) = dataset::generate(&cfg, 2, 12_000).unwrap();
    let t = summary.tracking.unwrap();
    // 2 % of detections displaced 100–500 mm: they inflate the raw error tenfold, not the track's.
    assert!(t.raw_rmse_with_outliers_mm > 10.0 * t.raw_rmse_mm, "{t:?}");
    assert!(t.position_rmse_mm < t.raw_rmse_mm, "{t:?}");
    assert!(t.gated as f64 >= 0.015 * t.detections as f64, "{t:?}");
}

#[test]
fn the_sim_source_reports_the_true_positions() {
    let cfg = SourceConfig::new(SourceKind::Sim);
    let (frames, summary) = dataset::generate(&cfg, 3, 6_000).unwrap();
    assert!(summary.tracking.is_none());
    for f in &frames {
        assert!(f.truth.is_valid());
        assert_eq!((f.agents().len(), f.truth.poses().len()), (3, 3));
        for (r, t) in f.agents().iter().zip(f.truth.poses()) {
            assert_eq!(r.status, TRACK_UPDATED);
            assert_eq!((r.x, r.y), (t.x, t.y));
        }
    }
    // Labels follow the game: some tags, every robot seeker at some point.
    assert!(summary.tags > 5);
    assert!(summary.label_counts.iter().all(|&n| n > 0));
    assert_eq!(summary.label_counts.iter().sum::<u64>(), 6_000);
}

#[test]
fn a_seed_gives_bit_identical_frames() {
    for kind in [SourceKind::Sim, SourceKind::Vision] {
        let cfg = SourceConfig::new(kind);
        let bytes = |seed| {
            let (frames, _) = dataset::generate(&cfg, seed, 3_000).unwrap();
            frames
                .iter()
                .flat_map(|f: &TrackFrame| bytemuck::bytes_of(f).to_vec())
                .collect::<Vec<u8>>()
        };
        assert_eq!(bytes(7), bytes(7), "{kind:?}");
        assert_ne!(bytes(7), bytes(8), "{kind:?}");
    }
}

#[test]
fn the_ekf_tracks_every_robot_of_a_larger_game_on_its_larger_field() {
    for robots in [11, 22] {
        let cfg = SourceConfig::new(SourceKind::Vision).with_robots(robots);
        let (frames, summary) = dataset::generate(&cfg, 4, 6_000).unwrap();
        let t = summary.tracking.unwrap();
        assert_eq!(t.untracked_robot_frames, 0, "{robots} robots: {t:?}");
        assert_eq!(
            t.invalid, 0,
            "{robots} robots: a detection outside the field"
        );
        assert!(t.rmse_ratio < 1.0, "{robots} robots: {t:?}");
        assert!(t.gate_accept_rate >= 0.99, "{robots} robots: {t:?}");
        assert_eq!(summary.label_counts.len(), robots);
        assert_eq!(summary.label_counts.iter().sum::<u64>(), 6_000);
        for f in &frames {
            assert_eq!(
                (f.num_agents as usize, f.truth.count as usize),
                (robots, robots)
            );
            assert!((f.header.truth_label as usize) < robots);
        }
    }
}
