//! The objective against finite differences, and the training path's potentials against the
//! live path's.

use rand::{Rng, SeedableRng};
use seeker_crf::{CrfModel, Objective, TrainingInfo};
use seeker_features::{FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_stages::{SourceConfig, SourceKind, dataset};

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
    for layout in [Layout::Full, Layout::StateOnly] {
        let (space, table, std, _) = table(layout, SourceKind::Vision, 900);
        let objective = Objective::new(&space, &table, &std, 300);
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
            "{layout:?}: checked only {checked}"
        );
        assert!(
            worst < 1e-5,
            "{layout:?}: worst relative gradient error {worst:e}"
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
