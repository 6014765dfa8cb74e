//! The training table, the live plan and the standardization agree on real datasets.

use seeker_features::{
    FeatureExtractor, FeatureSpace, Layout, ObservationPlan, ObservationTable, Standardization,
};
use seeker_frames::FeatureFrame;
use seeker_frontend::{SourceConfig, SourceKind, dataset};

#[test]
fn the_table_and_the_live_extractor_compute_the_same_values() {
    for layout in [Layout::Full, Layout::StateOnly, Layout::Extended] {
        let space = FeatureSpace::new(layout);
        let (frames, _) =
            dataset::generate(&SourceConfig::new(SourceKind::Vision), 5, 3000).unwrap();
        let table = ObservationTable::new(&space, &frames).unwrap();
        let mut extractor = FeatureExtractor::new(ObservationPlan::full(&space));
        let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
        for (t, f) in frames.iter().enumerate() {
            extractor.process(f, &mut out);
            assert_eq!(out.num_values as usize, space.observations().len());
            assert_eq!(out.header.seq, f.header.seq);
            for obs in 0..space.observations().len() {
                let live = out.values[obs];
                let offline = table.value(&space, obs, t);
                assert_eq!(
                    live.to_bits(),
                    offline.to_bits(),
                    "{layout:?} frame {t} {}",
                    space.observations()[obs]
                        .kind
                        .name(space.observations()[obs].conditioning)
                );
            }
        }
    }
}

#[test]
fn a_partial_plan_gives_the_full_plans_values_for_its_functions() {
    let space = FeatureSpace::new(Layout::Full);
    let (frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Sim), 6, 500).unwrap();
    let subset = vec![4, 20, 23, 60, 120, 150];
    let mut full = FeatureExtractor::new(ObservationPlan::full(&space));
    let mut part = FeatureExtractor::new(ObservationPlan::new(&space, subset.clone()).unwrap());
    let mut a: FeatureFrame = bytemuck::Zeroable::zeroed();
    let mut b = a;
    for f in &frames {
        full.process(f, &mut a);
        part.process(f, &mut b);
        for (k, &obs) in subset.iter().enumerate() {
            assert_eq!(a.values[obs], b.values[k]);
        }
    }
}

/// A plan of a few history functions keeps only their parts of the history, and must still
/// give what the full extended plan gives.
#[test]
fn a_partial_extended_plan_keeps_the_history_it_needs() {
    let space = FeatureSpace::new(Layout::Extended);
    let (frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Vision), 8, 900).unwrap();
    let wanted = [
        "mean_speed1_w15",
        "mean_speed2_w30<=40",
        "displacement0_w60",
        "since_close02",
        "moved_away12",
        "still1",
        "ekf_chase2",
    ];
    let subset: Vec<usize> = wanted.iter().map(|n| obs_named(&space, n)).collect();
    let mut full = FeatureExtractor::new(ObservationPlan::full(&space));
    let plan = ObservationPlan::new(&space, subset.clone()).unwrap();
    assert!(plan.needs() != seeker_features::Needs::ALL);
    let mut part = FeatureExtractor::new(plan);
    let mut a: FeatureFrame = bytemuck::Zeroable::zeroed();
    let mut b = a;
    let mut sorted = subset.clone();
    sorted.sort_unstable();
    for f in &frames {
        full.process(f, &mut a);
        part.process(f, &mut b);
        for (k, &obs) in sorted.iter().enumerate() {
            assert_eq!(a.values[obs].to_bits(), b.values[k].to_bits(), "obs {obs}");
        }
    }
}

fn obs_named(space: &FeatureSpace, name: &str) -> usize {
    space
        .observations()
        .iter()
        .position(|o| o.kind.name(o.conditioning) == name)
        .unwrap_or_else(|| panic!("no observation function {name}"))
}

/// Across a gap longer than HISTORY_GAP_S the history restarts: every history function
/// after the gap is what a fresh feature stage gives, except that the differenced speed (the
/// paper's) still spans the gap. A lost frame or two is bridged: the windows run on.
#[test]
fn the_history_restarts_after_a_long_gap_and_runs_on_across_a_short_one() {
    let space = FeatureSpace::new(Layout::Extended);
    let (frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Vision), 9, 600).unwrap();
    let history_fns: Vec<usize> = space
        .observations()
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            matches!(
                o.kind,
                seeker_features::ObsKind::Displacement { .. }
                    | seeker_features::ObsKind::FramesSinceClose { .. }
                    | seeker_features::ObsKind::MovedAway { .. }
                    | seeker_features::ObsKind::FramesStill { .. }
            )
        })
        .map(|(i, _)| i)
        .collect();
    let plan = ObservationPlan::full(&space);
    let run = |frames: &[seeker_frames::TrackFrame]| -> Vec<FeatureFrame> {
        let mut extractor = FeatureExtractor::new(plan.clone());
        let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
        frames
            .iter()
            .map(|f| {
                extractor.process(f, &mut out);
                out
            })
            .collect()
    };
    // A 1 s gap: frames 300..360 never arrive.
    let mut gapped: Vec<_> = frames[..300].to_vec();
    gapped.extend_from_slice(&frames[360..]);
    let with_gap = run(&gapped);
    let fresh = run(&frames[360..]);
    for (k, (a, b)) in with_gap[300..].iter().zip(&fresh).enumerate() {
        for &obs in &history_fns {
            assert_eq!(
                a.values[obs], b.values[obs],
                "frame {k} after the gap, obs {obs}"
            );
        }
    }
    // The window mean restarts too: right after the gap it is that frame's own speed.
    let speed0 = obs_named(&space, "speed0");
    let mean0 = obs_named(&space, "mean_speed0_w60");
    assert_eq!(with_gap[300].values[mean0], with_gap[300].values[speed0]);
    let five: f64 = with_gap[300..305].iter().map(|f| f.values[speed0]).sum();
    assert!((with_gap[304].values[mean0] - five / 5.0).abs() < 1e-9);

    // One lost frame is bridged: the 60-frame displacement still reaches back before it.
    let mut one_lost: Vec<_> = frames[..300].to_vec();
    one_lost.extend_from_slice(&frames[301..]);
    let bridged = run(&one_lost);
    let disp = obs_named(&space, "displacement0_w60");
    let p = |f: &seeker_frames::TrackFrame| [f.agents[0].x as f64, f.agents[0].y as f64];
    // Frame 310 of the bridged run is recording frame 311; 60 received frames back is 250.
    let (now, then) = (p(&one_lost[310]), p(&one_lost[250]));
    let want = (now[0] - then[0]).hypot(now[1] - then[1]);
    assert!((bridged[310].values[disp] - want).abs() < 1e-9);
    assert!(want > 0.0, "the robot moved in those frames");
}

#[test]
fn standardized_columns_have_zero_mean_and_unit_sigma() {
    let space = FeatureSpace::new(Layout::Full);
    let (frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Vision), 7, 6000).unwrap();
    let table = ObservationTable::new(&space, &frames).unwrap();
    let std = Standardization::from_table(&space, &table);
    let mut dead = 0;
    for obs in 0..space.observations().len() {
        if std.is_dead(obs) {
            dead += 1;
            continue;
        }
        let values: Vec<f64> = (0..table.frames)
            .map(|t| std.apply(obs, table.value(&space, obs, t)))
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
        let constant = std.sigma[obs] == 1.0 && std.mean[obs] == 0.0;
        if constant {
            continue;
        }
        assert!(mean.abs() < 1e-9, "obs {obs} mean {mean}");
        assert!((var - 1.0).abs() < 1e-9, "obs {obs} var {var}");
    }
    // Robots rarely come within 200 mm (contact): some close-distance thresholds may be dead.
    assert!(dead < 10, "{dead} dead observation functions");
}

#[test]
fn unlabelled_frames_cannot_be_trained_on() {
    let space = FeatureSpace::new(Layout::Full);
    let (mut frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Sim), 6, 10).unwrap();
    frames[4].header.truth_label = seeker_frames::LABEL_UNKNOWN;
    let err = ObservationTable::new(&space, &frames).unwrap_err();
    assert!(err.to_string().contains("frame 4"), "{err}");
}
