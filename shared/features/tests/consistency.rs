//! The training table, the live plan and the standardization agree on real datasets.

use seeker_features::{
    FeatureExtractor, FeatureSpace, Layout, ObservationPlan, ObservationTable, Standardization,
};
use seeker_frames::FeatureFrame;
use seeker_stages::{SourceConfig, SourceKind, dataset};

#[test]
fn the_table_and_the_live_extractor_compute_the_same_values() {
    for layout in [Layout::Full, Layout::StateOnly] {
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
    frames[4].header.truth_seeker = seeker_frames::LABEL_UNKNOWN;
    let err = ObservationTable::new(&space, &frames).unwrap_err();
    assert!(err.to_string().contains("frame 4"), "{err}");
}
