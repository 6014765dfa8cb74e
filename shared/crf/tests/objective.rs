//! The objective against finite differences, and the training path's potentials against the
//! live path's.

use rand::{Rng, SeedableRng};
use seeker_crf::inference::PaperFilter;
use seeker_crf::{CrfModel, Likelihood, Objective, TrainingInfo};
use seeker_features::{FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

fn table(
    layout: Layout,
    kind: SourceKind,
    frames: u64,
) -> (
    FeatureSpace,
    ObservationTable,
    Standardization,
    Vec<seeker_frames::TrackFrame>,
) {
    let space = FeatureSpace::new(layout);
    let (f, _) = dataset::generate(&SourceConfig::new(kind), 11, frames).unwrap();
    let t = ObservationTable::new(&space, &f).unwrap();
    let s = Standardization::from_table(&space, &t);
    (space, t, s, f)
}

fn random_weights(n: usize, seed: u64, scale: f64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

#[test]
fn the_gradient_matches_central_finite_differences() {
    for (layout, likelihood) in [Layout::Full, Layout::StateOnly]
        .into_iter()
        .flat_map(|l| Likelihood::ALL.map(|k| (l, k)))
    {
        let (space, table, std, _) = table(layout, SourceKind::Vision, 900);
        let objective = Objective::new(&space, &table, &std, 300).with_likelihood(likelihood);
        let w = random_weights(space.num_features(), 3, 0.05);
        let mut grad = vec![0.0; w.len()];
        objective.value_and_gradient(&w, &mut grad);
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for i in 0..w.len() {
            if grad[i] == 0.0 {
                continue; // dead features: exactly zero, and their finite difference is too
            }
            let h = 1e-5;
            let mut plus = w.clone();
            plus[i] += h;
            let mut minus = w.clone();
            minus[i] -= h;
            let fd = (objective.value(&plus) - objective.value(&minus)) / (2.0 * h);
            let rel = (fd - grad[i]).abs() / grad[i].abs().max(1.0);
            worst = worst.max(rel);
            checked += 1;
        }
        assert!(
            checked > space.num_features() / 2,
            "{layout:?} {likelihood}: checked only {checked}"
        );
        assert!(
            worst < 1e-5,
            "{layout:?} {likelihood}: worst relative gradient error {worst:e}"
        );
    }
}

#[test]
fn the_training_potentials_equal_the_live_scorers() {
    for layout in [Layout::Full, Layout::StateOnly] {
        let (space, table, std, frames) = table(layout, SourceKind::Vision, 600);
        let objective = Objective::new(&space, &table, &std, 600);
        let mut w = random_weights(space.num_features(), 5, 0.3);
        // Sparse, as an ℓ1 model is: the live plan computes only the used functions.
        for (i, wi) in w.iter_mut().enumerate() {
            if i % 3 != 0 {
                *wi = 0.0;
            }
        }
        let model = CrfModel {
            layout,
            catalog_fingerprint: space.fingerprint(),
            standardization: std.clone(),
            weights: w.clone(),
            training: TrainingInfo::default(),
        };
        let (u_live, p_live) = model.potentials(&frames).unwrap();
        let (u_train, p_train) = objective.potentials(&w, 0..frames.len());
        for t in 0..frames.len() {
            for j in 0..3 {
                assert!(
                    (u_live[t][j] - u_train[t][j]).abs() < 1e-9 * u_live[t][j].abs().max(1.0),
                    "{layout:?} t {t}"
                );
                if t > 0 {
                    for i in 0..3 {
                        assert!(
                            (p_live[t][i][j] - p_train[t][i][j]).abs()
                                < 1e-9 * p_live[t][i][j].abs().max(1.0)
                        );
                    }
                }
            }
        }
        assert!(model.plan().len() < space.observations().len());
    }
}

#[test]
fn at_zero_weights_the_likelihood_is_uniform() {
    let (space, table, std, _) = table(Layout::Full, SourceKind::Sim, 1000);
    let objective = Objective::new(&space, &table, &std, 250);
    let w = vec![0.0; space.num_features()];
    let nll = objective.value(&w);
    assert!((nll - 1000.0 * 3f64.ln()).abs() < 1e-9, "{nll}");
}

#[test]
fn the_objective_does_not_depend_on_the_number_of_threads() {
    let (space, table, std, _) = table(Layout::Full, SourceKind::Vision, 3000);
    let objective = Objective::new(&space, &table, &std, 250);
    let w = random_weights(space.num_features(), 9, 0.1);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut g = vec![0.0; w.len()];
            let f = objective.value_and_gradient(&w, &mut g);
            (
                f.to_bits(),
                g.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            )
        })
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(1), run(3));
}

#[test]
fn the_filter_objective_is_the_live_filters_log_loss() {
    let (space, table, std, _) = table(Layout::Full, SourceKind::Vision, 1500);
    let objective = Objective::new(&space, &table, &std, 400).with_likelihood(Likelihood::Filter);
    let w = random_weights(space.num_features(), 5, 0.05);
    let mut want = 0.0;
    for r in objective.sequences() {
        let (u, p) = objective.potentials(&w, r.clone());
        let mut filter = PaperFilter::new();
        for (k, t) in r.clone().enumerate() {
            let belief = filter.step(&u[k], &p[k]);
            want -= belief[table.labels[t] as usize].ln();
        }
    }
    let got = objective.value(&w);
    assert!(
        (got - want).abs() < 1e-8 * want.abs(),
        "objective {got}, filter log loss {want}"
    );
    // And it is not the joint likelihood.
    let joint = Objective::new(&space, &table, &std, 400).value(&w);
    assert!(
        (joint - got).abs() > 1e-3 * got.abs(),
        "joint {joint} filter {got}"
    );
}

#[test]
fn two_recordings_are_two_games_no_sequence_crosses_between_them() {
    let space = FeatureSpace::new(Layout::Full);
    let cfg = SourceConfig::new(SourceKind::Vision);
    let (a, _) = dataset::generate(&cfg, 21, 700).unwrap();
    let (b, _) = dataset::generate(&cfg, 22, 500).unwrap();
    let ta = ObservationTable::new(&space, &a).unwrap();
    let tb = ObservationTable::new(&space, &b).unwrap();
    let mut both = ta.clone();
    both.append(tb.clone());
    assert_eq!(both.recordings, vec![0..700, 700..1200]);
    let std = Standardization::from_table(&space, &both);
    let w = random_weights(space.num_features(), 9, 0.05);
    for likelihood in Likelihood::ALL {
        let whole = Objective::new(&space, &both, &std, 300).with_likelihood(likelihood);
        // 700 = 300 + 300 + 100, then 500 = 300 + 200: cut at the boundary, not across it.
        let lengths: Vec<usize> = whole.sequences().iter().map(|r| r.len()).collect();
        assert_eq!(lengths, [300, 300, 100, 300, 200], "{likelihood}");
        let n = space.num_features();
        let (mut g, mut ga, mut gb) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let v = whole.value_and_gradient(&w, &mut g);
        let va = Objective::new(&space, &ta, &std, 300)
            .with_likelihood(likelihood)
            .value_and_gradient(&w, &mut ga);
        let vb = Objective::new(&space, &tb, &std, 300)
            .with_likelihood(likelihood)
            .value_and_gradient(&w, &mut gb);
        assert!(
            (v - (va + vb)).abs() < 1e-9 * v.abs(),
            "{likelihood}: {v} vs {va} + {vb}"
        );
        for i in 0..n {
            assert!(
                (g[i] - (ga[i] + gb[i])).abs() < 1e-9 * g[i].abs().max(1.0),
                "{likelihood}: feature {i}"
            );
        }
    }
}
