//! The trainers on real datasets: ℓ1 optimality conditions, the two ℓ1 optimizers' agreement,
//! the ℓ2 stationarity, the path's shape, and model files.

use seeker_crf::Recognizer;
use seeker_crf::agent::AgentModel;
use seeker_crf::optim::Termination;
use seeker_crf::path::{PathOptions, l1_path, select_best};
use seeker_crf::{
    CrfModel, Decoder, Fit, L1Optimizer, Objective, Regularizer, TrainingInfo, decode, error_rate,
    file, fit, lambda_max,
};
use seeker_features::{FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_frames::TrackFrame;
use seeker_frontend::{SourceConfig, SourceKind, dataset};

struct Data {
    space: FeatureSpace,
    table: ObservationTable,
    std: Standardization,
    frames: Vec<TrackFrame>,
}

fn data(kind: SourceKind, seed: u64, frames: u64) -> Data {
    let space = FeatureSpace::new(Layout::Full);
    let (frames, _) = dataset::generate(&SourceConfig::new(kind), seed, frames).unwrap();
    let table = ObservationTable::new(&space, &frames).unwrap();
    let std = Standardization::from_table(&space, &table);
    Data {
        space,
        table,
        std,
        frames,
    }
}

fn live(d: &Data) -> Vec<bool> {
    d.std.live_features(&d.space)
}

/// An ℓ1 fit from zero.
fn l1_fit(
    d: &Data,
    objective: &Objective,
    lambda: f64,
    by: L1Optimizer,
    stop: &Termination,
) -> Fit {
    let zero = vec![0.0; d.space.num_features()];
    fit(
        objective,
        Regularizer::L1 { lambda },
        by,
        &zero,
        &live(d),
        stop,
    )
}

#[test]
fn the_l1_solution_satisfies_the_optimality_conditions() {
    let d = data(SourceKind::Vision, 21, 6000);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let free = live(&d);
    let lambda = 0.02 * lambda_max(&objective, &free);
    for optimizer in L1Optimizer::ALL {
        let f = l1_fit(&d, &objective, lambda, optimizer, &Termination::tight(6000));
        let mut grad = vec![0.0; f.weights.len()];
        objective.value_and_gradient(&f.weights, &mut grad);
        let (mut zeros, mut actives) = (0, 0);
        for (i, (&w, &g)) in f.weights.iter().zip(&grad).enumerate() {
            if !free[i] {
                continue;
            }
            if w == 0.0 {
                zeros += 1;
                assert!(
                    g.abs() <= lambda * (1.0 + 1e-3),
                    "{optimizer:?}: feature {i} at zero with |∂ℓ/∂w| = {} > λ = {lambda}",
                    g.abs()
                );
            } else {
                actives += 1;
                // Minimizing −ℓ + λ|w|: ∂(−ℓ)/∂w = −λ·sign(w), i.e. ∂ℓ/∂w = λ·sign(w).
                assert!(
                    (g + lambda * w.signum()).abs() <= 1e-3 * lambda,
                    "{optimizer:?}: feature {i} = {w}: ∂(−ℓ)/∂w = {g}, want {}",
                    -lambda * w.signum()
                );
            }
        }
        assert!(
            zeros > 100 && actives > 5,
            "{optimizer:?}: {actives} active, {zeros} at zero"
        );
    }
}

#[test]
fn the_l1_optimizers_reach_the_same_optimum() {
    let d = data(SourceKind::Sim, 22, 6000);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let top = lambda_max(&objective, &live(&d));
    for share in [0.1, 0.02] {
        let lambda = share * top;
        let pcg = l1_fit(
            &d,
            &objective,
            lambda,
            L1Optimizer::Pcg,
            &Termination::tight(6000),
        );
        for other in [L1Optimizer::Owlqn, L1Optimizer::ProxQn] {
            let f = l1_fit(&d, &objective, lambda, other, &Termination::tight(6000));
            let rel = (pcg.objective - f.objective).abs() / pcg.objective.abs();
            println!(
                "λ = {share} λmax: pcg {:.9} in {} iterations ({} evaluations, {:.2} s); {} {:.9} in {} iterations ({} evaluations, {:.2} s); relative difference {rel:.2e}",
                pcg.objective,
                pcg.iterations,
                pcg.evaluations,
                pcg.seconds,
                other.name(),
                f.objective,
                f.iterations,
                f.evaluations,
                f.seconds
            );
            assert!(
                rel < 1e-6,
                "λ = {lambda}: pcg {} against {} {}",
                pcg.objective,
                other.name(),
                f.objective
            );
        }
    }
}

/// At a λ as small as the paths' λ*, under the default (CRFsuite's) stopping rule: one nearly
/// orthogonal step once made pcg's next step guess tiny, the search grew it only 4× per
/// iteration, and the decrease rule ended the fit well above the optimum.
#[test]
fn pcg_at_a_small_lambda_stops_near_the_optimum_under_the_default_rules() {
    let d = data(SourceKind::Vision, 24, 6000);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let lambda = 0.002 * lambda_max(&objective, &live(&d));
    let pcg = l1_fit(
        &d,
        &objective,
        lambda,
        L1Optimizer::Pcg,
        &Termination::for_frames(6000),
    );
    let optimum = l1_fit(
        &d,
        &objective,
        lambda,
        L1Optimizer::Owlqn,
        &Termination::tight(6000),
    );
    let gap = (pcg.objective - optimum.objective) / optimum.objective;
    println!(
        "λ = {lambda:.3}: pcg {:.6} in {} iterations, optimum {:.6}; gap {gap:.2e}",
        pcg.objective, pcg.iterations, optimum.objective
    );
    assert!(
        gap < 1e-3,
        "pcg stopped at {} against the optimum {} (relative gap {gap:.2e})",
        pcg.objective,
        optimum.objective
    );
}

#[test]
fn unregularized_and_l2_fits_are_stationary() {
    let d = data(SourceKind::Vision, 23, 3000);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let free = live(&d);
    let zero = vec![0.0; d.space.num_features()];
    let start = objective.value(&zero);
    let lambda = 5.0;
    let l2 = fit(
        &objective,
        Regularizer::L2 { lambda },
        L1Optimizer::Pcg,
        &zero,
        &free,
        &Termination::tight(3000),
    );
    assert!(l2.nll < start);
    let mut grad = vec![0.0; zero.len()];
    objective.value_and_gradient(&l2.weights, &mut grad);
    let worst = grad
        .iter()
        .zip(&l2.weights)
        .zip(&free)
        .filter(|(_, f)| **f)
        .map(|((g, w), _)| (g + 2.0 * lambda * w).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "‖∇(−ℓ + λ‖w‖²)‖∞ = {worst}");
    let none = fit(
        &objective,
        Regularizer::None,
        L1Optimizer::Pcg,
        &zero,
        &free,
        &Termination::for_frames(3000),
    );
    assert!(
        none.nll < l2.nll,
        "no penalty fits the training data at least as well as ℓ2"
    );
}

#[test]
fn the_path_starts_empty_and_selects_by_hold_out_error() {
    let train = data(SourceKind::Sim, 24, 6000);
    let holdout = data(SourceKind::Sim, 25, 6000);
    let objective = Objective::new(&train.space, &train.table, &train.std, 1000);
    let h_table = ObservationTable::new(&train.space, &holdout.frames).unwrap();
    let h_objective = Objective::new(&train.space, &h_table, &train.std, 6000);
    let err = |w: &[f64]| {
        let (u, p) = h_objective.potentials(w, 0..6000);
        error_rate(
            &seeker_crf::decode_potentials(&u, &p, Decoder::Viterbi),
            &h_table.labels,
        )
    };
    let mut opts = PathOptions::new(6000);
    opts.max_steps = 40;
    let mut seen = 0;
    let path = l1_path(&objective, &err, &live(&train), &opts, &mut |_| seen += 1);
    assert_eq!(seen, path.steps.len());
    assert_eq!(path.steps[0].active, 0, "at λ₀ the model is empty");
    assert!((path.steps[1].lambda / path.steps[0].lambda - 0.9).abs() < 1e-12);
    let last = path.steps.last().unwrap();
    assert!(last.active > 20, "{} active at the end", last.active);
    let best = &path.steps[path.best];
    assert!(best.holdout_error < path.steps[0].holdout_error / 3.0);
    assert!(
        path.steps
            .iter()
            .all(|s| s.holdout_error >= best.holdout_error)
    );
    // Screening never changes the answer: every screened feature passed the optimality check.
    assert!(path.steps.iter().skip(1).any(|s| s.screened > 0));
}

#[test]
fn ties_in_hold_out_error_go_to_the_smaller_model() {
    assert_eq!(select_best(&[(0.5, 0), (0.1, 30), (0.1, 12), (0.2, 5)]), 2);
    assert_eq!(select_best(&[(0.1, 3), (0.1, 3)]), 0);
}

fn model(d: &Data, weights: Vec<f64>) -> CrfModel {
    CrfModel {
        layout: Layout::Full,
        catalog_fingerprint: d.space.fingerprint(),
        standardization: d.std.clone(),
        weights,
        training: TrainingInfo {
            regularizer: "l1".into(),
            lambda: 3.0,
            optimizer: "pcg".into(),
            ..Default::default()
        },
    }
}

#[test]
fn model_files_round_trip_and_refuse_what_they_cannot_be() {
    let d = data(SourceKind::Sim, 26, 600);
    let mut w = vec![0.0; d.space.num_features()];
    w[4] = 1.5;
    w[700] = -0.25;
    let m = model(&d, w);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.model");
    file::save(&m, &path).unwrap();
    assert_eq!(file::load(&path).unwrap(), Recognizer::Paper(m.clone()));
    assert_eq!(file::load_paper(&path, "this test").unwrap(), m);

    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[8..12], &4u32.to_le_bytes());
    let cut = file::from_bytes(&bytes[..bytes.len() - 9], "cut.model").unwrap_err();
    assert!(cut.to_string().contains("truncated or corrupt"), "{cut}");
    let mut v5 = bytes.clone();
    v5[8] = 5;
    let err = file::from_bytes(&v5, "v5.model").unwrap_err();
    assert!(
        err.to_string().contains("version 5") && err.to_string().contains("versions 1 to 4"),
        "{err}"
    );
    // Version 2 held a paper model alone (no kind): still read as one.
    let mut v2 = file::MAGIC.to_vec();
    v2.extend_from_slice(&2u32.to_le_bytes());
    v2.extend(bincode::serde::encode_to_vec(&m, bincode::config::standard()).unwrap());
    assert_eq!(
        file::from_bytes(&v2, "v2.model").unwrap(),
        Recognizer::Paper(m.clone())
    );
    // An agent model round-trips, and a tool of the paper's models names what it found.
    let agent = AgentModel::new(
        vec![0.25; seeker_crf::agent::WEIGHTS],
        TrainingInfo::default(),
    );
    let agent_path = dir.path().join("agent.model");
    file::save(&agent, &agent_path).unwrap();
    assert_eq!(
        file::load(&agent_path).unwrap(),
        Recognizer::Agent(agent.clone())
    );
    // Version 3 held the same agent model without a selection (its last field, whose `None`
    // is one byte): still read, as a hand-written catalog's.
    let mut v3 = std::fs::read(&agent_path).unwrap();
    assert_eq!(v3.pop(), Some(0), "the selection's None");
    v3[8] = 3;
    assert_eq!(
        file::from_bytes(&v3, "v3.model").unwrap(),
        Recognizer::Agent(agent.clone())
    );
    let err = file::load_paper(&agent_path, "this test").unwrap_err();
    assert!(
        err.to_string().contains("an agent model") && err.to_string().contains("this test"),
        "{err}"
    );
    let mut wrong = agent.clone();
    wrong.weights.pop();
    let err = file::from_bytes(&file::to_bytes(&wrong), "short-agent.model").unwrap_err();
    assert!(
        err.to_string().contains("35 weights") && err.to_string().contains("36"),
        "{err}"
    );
    let mut other = agent.clone();
    other.catalog_fingerprint ^= 1;
    let err = file::from_bytes(&file::to_bytes(&other), "old-agent.model").unwrap_err();
    assert!(err.to_string().contains("feature catalog"), "{err}");
    let mut nan = agent;
    nan.weights[3] = f64::NAN;
    let err = file::from_bytes(&file::to_bytes(&nan), "nan-agent.model").unwrap_err();
    assert!(err.to_string().contains("not finite"), "{err}");
    // A version 1 file (before the likelihood was recorded) reads as a joint model.
    let v1 = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/version1.model"
    ))
    .expect("the committed version 1 model");
    assert_eq!(&v1[8..12], &1u32.to_le_bytes());
    let old = file::paper_from_bytes(&v1, "version1.model", "this test").unwrap();
    assert_eq!(old.training.likelihood, "joint");
    assert!(old.active_features() > 0);
    let err = file::from_bytes(b"\x89MCAP0\r\n....", "x.mcap").unwrap_err();
    assert!(err.to_string().contains("not a Seeker model"), "{err}");
    let mut other = m.clone();
    other.catalog_fingerprint ^= 1;
    let err = file::from_bytes(&file::to_bytes(&other), "old.model").unwrap_err();
    assert!(err.to_string().contains("feature catalog"), "{err}");
    let mut short = m.clone();
    short.weights.pop();
    let err = file::from_bytes(&file::to_bytes(&short), "short.model").unwrap_err();
    assert!(
        err.to_string().contains("1172 weights") && err.to_string().contains("1173"),
        "{err}"
    );
}

#[test]
fn a_trained_model_decodes_far_better_than_chance_with_every_decoder() {
    let d = data(SourceKind::Sim, 27, 6000);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let free = live(&d);
    let lambda = 0.01 * lambda_max(&objective, &free);
    let f = fit(
        &objective,
        Regularizer::L1 { lambda },
        L1Optimizer::Pcg,
        &vec![0.0; d.space.num_features()],
        &free,
        &Termination::for_frames(6000),
    );
    let m = model(&d, f.weights);
    let truth: Vec<u8> = d.frames.iter().map(|f| f.header.truth_label).collect();
    for decoder in [Decoder::Viterbi, Decoder::Filter, Decoder::Lag(30)] {
        let labels = decode(&m, &d.frames, decoder).unwrap();
        assert_eq!(labels.len(), truth.len());
        let e = error_rate(&labels, &truth);
        assert!(e < 0.2, "{decoder:?}: training error {e}");
    }
}
