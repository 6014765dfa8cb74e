//! The agent model over a generated space: its gradient against finite differences, a fit's
//! view against the whole objective, and the training table's potentials against the live
//! path's (the feature server's bits, the classifier's potentials and filter).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seeker_crf::agent::{AgentDecoder, AgentModel};
use seeker_crf::path::PathLoss;
use seeker_crf::space::{SpaceData, SpaceObjective};
use seeker_crf::{Likelihood, Loss, TrainingInfo};
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::plan::Selection;
use seeker_features::space::synthetic::ball_game;
use seeker_features::space::{CandidateSpace, Sizes, SpaceSpec};
use seeker_frames::{LABEL_NONE, TrackFrame};

fn sizes() -> Sizes {
    Sizes {
        field_length_mm: 12_000.0,
        field_width_mm: 9000.0,
        agent_radius_mm: 90.0,
        rate_hz: 60.0,
    }
}

/// A ball game labelled for `task`: the holder (or its team), and nobody while the ball is
/// unseen for long.
fn game(task: AgentCatalog, players: usize, frames: usize, seed: u64) -> Vec<TrackFrame> {
    let mut game = ball_game(players, frames, seed);
    for (t, f) in game.iter_mut().enumerate() {
        let holder = f.header.truth_label;
        f.header.truth_label = if (t / 40) % 5 == 3 && (t % 40) > 20 {
            LABEL_NONE
        } else {
            match task {
                AgentCatalog::Team => f.agents[usize::from(holder)].team,
                _ => holder,
            }
        };
        // The label names a present agent.
        if task == AgentCatalog::Holder && f.header.truth_label != LABEL_NONE {
            f.agents[usize::from(holder)].status = seeker_frames::TRACK_UPDATED;
        }
    }
    game
}

fn data(task: AgentCatalog, frames: &[TrackFrame], length: usize) -> SpaceData {
    let spec = SpaceSpec::of_data(task, sizes(), &[frames]).unwrap();
    SpaceData::new(CandidateSpace::new(spec).unwrap(), &[frames], length).unwrap()
}

/// Sparse random weights: a few per block, small.
fn sparse_weights(space: &CandidateSpace, share: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..space.len())
        .map(|_| {
            if rng.random_bool(share) {
                rng.random_range(-0.6..0.6)
            } else {
                0.0
            }
        })
        .collect()
}

#[test]
fn the_gradient_is_the_finite_difference_of_the_loss() {
    for task in [AgentCatalog::Holder, AgentCatalog::Team] {
        let frames = game(task, 6, 300, 3);
        let d = data(task, &frames, 60);
        let w = sparse_weights(&d.space, 0.05, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for likelihood in [Likelihood::Joint, Likelihood::Filter] {
            let objective = SpaceObjective::new(&d, likelihood);
            let mut g = vec![0.0; d.space.len()];
            objective.value_and_gradient(&w, &mut g);
            let mut probe = w.clone();
            let mut checked = 0;
            for _ in 0..40 {
                let k = rng.random_range(0..d.space.len());
                let h = 1e-5;
                let mut scratch = vec![0.0; d.space.len()];
                probe[k] = w[k] + h;
                let up = objective.value_and_gradient(&probe, &mut scratch);
                probe[k] = w[k] - h;
                let down = objective.value_and_gradient(&probe, &mut scratch);
                probe[k] = w[k];
                let fd = (up - down) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() <= 1e-5 * (1.0 + fd.abs()),
                    "{task} {likelihood:?} {}: analytic {} against {fd}",
                    d.space.name(k),
                    g[k]
                );
                checked += 1;
            }
            assert_eq!(checked, 40);
        }
    }
}

#[test]
fn a_fits_view_is_the_whole_loss_where_it_looks() {
    let frames = game(AgentCatalog::Holder, 8, 400, 7);
    let d = data(AgentCatalog::Holder, &frames, 100);
    let n = d.space.len();
    let objective = SpaceObjective::new(&d, Likelihood::Filter);
    // The fit moves a third of the candidates; the weights are zero outside them.
    let touched: Vec<bool> = (0..n).map(|k| k % 3 == 0).collect();
    let w: Vec<f64> = sparse_weights(&d.space, 0.2, 8)
        .iter()
        .zip(&touched)
        .map(|(v, t)| if *t { *v } else { 0.0 })
        .collect();
    let (mut full, mut part) = (vec![0.0; n], vec![0.0; n]);
    let v_full = objective.value_and_gradient(&w, &mut full);
    let view = objective.fit_view(touched.clone());
    let v_part = view.value_and_gradient(&w, &mut part);
    assert!(
        (v_full - v_part).abs() <= 1e-9 * v_full.abs(),
        "{v_full} {v_part}"
    );
    for k in (0..n).filter(|&k| touched[k]) {
        assert!(
            (full[k] - part[k]).abs() <= 1e-9 * (1.0 + full[k].abs()),
            "{}",
            d.space.name(k)
        );
    }
    assert!(part.iter().zip(&touched).any(|(g, t)| !t && *g == 0.0));
}

/// The model the weights select, as a model file holds it.
fn model_of(d: &SpaceData, w: &[f64]) -> AgentModel {
    let (selection, weights) = Selection::from_weights(&d.space, w).unwrap();
    let model = AgentModel::of_selection(selection, weights, TrainingInfo::default());
    model.check().unwrap();
    model
}

#[test]
fn the_training_tables_potentials_are_the_live_classifiers() {
    for task in [AgentCatalog::Tag, AgentCatalog::Holder, AgentCatalog::Team] {
        let frames = if task == AgentCatalog::Tag {
            let mut g = game(AgentCatalog::Holder, 5, 500, 11);
            for f in &mut g {
                f.ball.status = seeker_frames::TRACK_UNTRACKED;
                for a in f.agents.iter_mut() {
                    a.status = seeker_frames::TRACK_UPDATED;
                    a.team = 0;
                }
                if f.header.truth_label == LABEL_NONE {
                    f.header.truth_label = 0;
                }
            }
            g
        } else {
            game(task, 8, 500, 11)
        };
        let d = data(task, &frames, 1000);
        // A weight on a few candidates of every family, within the frame's capacity.
        let mut w = vec![0.0; d.space.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut per_family = std::collections::HashMap::new();
        for b in &d.space.blocks {
            for k in 0..b.len() {
                let taken = per_family.entry(b.family).or_insert(0usize);
                if rng.random_bool(0.08) && *taken < 30 {
                    w[b.first + k] = rng.random_range(-0.8..0.8);
                    *taken += 1;
                }
            }
        }
        let model = model_of(&d, &w);
        let objective = SpaceObjective::new(&d, Likelihood::Filter);
        // Viterbi's path: the same score (a tie between the teams' symmetric potentials may
        // break either way at the last bit of rounding).
        let (l, unary, pair) = objective.potentials(&w, d.streams[0].clone());
        let path = |m: &[Vec<f64>]| -> Vec<u8> {
            m.iter()
                .map(|m| seeker_crf::agent::argmax(m) as u8)
                .collect()
        };
        let (offline, live) = (
            path(&objective.marginals(&w, d.streams[0].clone(), AgentDecoder::Viterbi)),
            path(&model.marginals(&frames, AgentDecoder::Viterbi)),
        );
        let (a, b) = (
            seeker_crf::chain::score(l, &unary, &pair, &offline),
            seeker_crf::chain::score(l, &unary, &pair, &live),
        );
        assert!(
            (a - b).abs() <= 1e-9 * a.abs(),
            "{task} Viterbi: {a} against {b}"
        );
        for decoder in [AgentDecoder::Filter, AgentDecoder::Lag(7)] {
            let offline = objective.marginals(&w, d.streams[0].clone(), decoder);
            let live = model.marginals(&frames, decoder);
            assert_eq!(offline.len(), live.len());
            for (t, (a, b)) in offline.iter().zip(&live).enumerate() {
                assert_eq!(a.len(), b.len(), "{task} frame {t}");
                for (x, y) in a.iter().zip(b) {
                    assert!(
                        (x - y).abs() < 1e-9,
                        "{task} {decoder:?} frame {t}: table {a:?} against live {b:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_screened_path_is_the_unscreened_path() {
    use seeker_crf::optim::Termination;
    use seeker_crf::path::{PathOptions, l1_path};
    let frames = game(AgentCatalog::Holder, 5, 240, 31);
    let d = data(AgentCatalog::Holder, &frames, 80);
    let objective = SpaceObjective::new(&d, Likelihood::Joint);
    // A small problem, well posed: one threshold of each ladder (neighbouring thresholds of a
    // ladder are nearly the same feature on 240 frames, and their split is then a matter of
    // the last bits of the objective).
    let distinct = d.live();
    let mut live = vec![false; d.space.len()];
    for b in &d.space.blocks {
        let k = b.first + b.len() / 2;
        live[k] = distinct[k];
    }
    let holdout = |w: &[f64]| -> f64 {
        // The share of frames the joint model's Viterbi path gets wrong on its own data.
        let path = objective.decode(w, d.streams[0].clone(), AgentDecoder::Viterbi);
        let wrong = path
            .iter()
            .zip(&d.slots)
            .filter(|(p, y)| **y != seeker_crf::space::NO_SLOT && p != y)
            .count();
        wrong as f64 / path.len() as f64
    };
    let walk = |strong_rule: bool| {
        let mut opts = PathOptions::new(d.frames());
        opts.max_steps = 14;
        opts.ratio = 0.7;
        opts.strong_rule = strong_rule;
        opts.optimizer = seeker_crf::L1Optimizer::Pcg;
        opts.polish = true;
        opts.termination = Termination {
            max_iterations: 20_000,
            gradient_tolerance: 1e-10,
            relative_decrease: 0.0,
            window: 10,
        };
        l1_path(&objective, &holdout, &live, &opts, &mut |_| {})
    };
    let (screened, whole) = (walk(true), walk(false));
    assert_eq!(screened.steps.len(), whole.steps.len());
    assert_eq!(screened.best, whole.best, "the same λ*");
    assert!(
        screened.steps.iter().map(|s| s.screened).sum::<usize>() > 1000,
        "the strong rule screened candidates out"
    );
    let n = d.space.len();
    for (a, b) in screened.steps.iter().zip(&whole.steps) {
        assert_eq!(a.lambda, b.lambda);
        let (wa, wb) = (a.dense_weights(n), b.dense_weights(n));
        for k in 0..n {
            assert!(
                (wa[k] - wb[k]).abs() <= 1e-9,
                "step {} λ {:.3} {}: screened {} unscreened {}",
                a.step,
                a.lambda,
                d.space.name(k),
                wa[k],
                wb[k]
            );
        }
    }
    assert!(screened.steps.last().unwrap().active > 5);
}
