//! The CRF's costs, per the issues' aims: one objective-and-gradient evaluation with the full
//! feature set, for each likelihood, on one 600 s game (36,000 frames) and on six (216,000: the
//! cost must stay linear in frames); the observation functions of one frame and one filter
//! step, with the full feature set and with the paper parametrization's λ* model
//! (`models/paper.model`).
//!
//! `cargo bench --bench crf`; results in benches/RESULTS.md.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

use seeker_crf::inference::PaperFilter;
use seeker_crf::{CrfModel, Likelihood, Objective, file};
use seeker_features::{
    FeatureExtractor, FeatureSpace, Layout, ObservationPlan, ObservationTable, Standardization,
};
use seeker_frames::{FeatureFrame, TrackFrame};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

fn frames(n: u64) -> Vec<TrackFrame> {
    game(201, n)
}

fn game(seed: u64, n: u64) -> Vec<TrackFrame> {
    dataset::generate(&SourceConfig::new(SourceKind::Vision), seed, n)
        .expect("valid config")
        .0
}

/// The paper parametrization's λ* model (the default before the agent model).
fn default_model() -> CrfModel {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/paper.model");
    file::load_paper(&path, "the CRF bench").expect("models/paper.model")
}

/// A dense model over every feature, for the full-set comparisons.
fn full_model(reference: &CrfModel) -> CrfModel {
    let mut m = reference.clone();
    for (i, w) in m.weights.iter_mut().enumerate() {
        if *w == 0.0 {
            *w = 1e-3 * ((i % 7) as f64 - 3.0);
        }
    }
    m
}

fn objective(c: &mut Criterion) {
    let space = FeatureSpace::new(Layout::Full);
    let w: Vec<f64> = full_model(&default_model()).weights;
    let mut grad = vec![0.0; w.len()];
    let mut table: Option<ObservationTable> = None;
    for games in 1..=6u64 {
        let t = ObservationTable::new(&space, &game(200 + games, 36_000)).unwrap();
        match &mut table {
            None => table = Some(t),
            Some(all) => all.append(t),
        }
        if games != 1 && games != 6 {
            continue;
        }
        let table = table.as_ref().expect("one game at least");
        let std = Standardization::from_table(&space, table);
        for likelihood in Likelihood::ALL {
            let objective = Objective::new(&space, table, &std, 1000).with_likelihood(likelihood);
            c.bench_function(
                &format!(
                    "objective+gradient/{} frames/{likelihood} likelihood/full set",
                    table.frames
                ),
                |b| b.iter(|| black_box(objective.value_and_gradient(black_box(&w), &mut grad))),
            );
        }
    }
}

fn per_frame(c: &mut Criterion) {
    let data = frames(2_000);
    let selected = default_model();
    let full = full_model(&selected);
    let space = FeatureSpace::new(Layout::Full);
    for (name, model) in [("full set", &full), ("λ* set", &selected)] {
        let plan = if std::ptr::eq(model, &full) {
            ObservationPlan::full(&space)
        } else {
            model.plan()
        };
        let scorer = model.scorer(&plan).unwrap();
        let mut extractor = FeatureExtractor::new(plan.clone());
        let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
        let mut k = 0;
        c.bench_function(
            &format!(
                "observation functions/one frame/{name} ({} functions)",
                plan.len()
            ),
            |b| {
                let mut timed = FeatureExtractor::new(plan.clone());
                b.iter(|| {
                    k = (k + 1) % data.len();
                    // A lap restarts the history (time goes back), as a new recording would.
                    timed.compute(black_box(&data[k]), &mut out.values);
                })
            },
        );
        // Precomputed values: the classifier's share alone.
        let values: Vec<FeatureFrame> = data
            .iter()
            .map(|f| {
                extractor.process(f, &mut out);
                out
            })
            .collect();
        let mut filter = PaperFilter::new();
        c.bench_function(&format!("classifier/one filter step/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % values.len();
                let (u, p) = scorer.potentials(values[k].values()).unwrap();
                black_box(filter.step(&u, &p))
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = objective, per_frame
}
criterion_main!(benches);
