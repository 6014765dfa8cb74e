//! The agent model: inference with absent agents against brute-force enumeration, its
//! gradients against finite differences, exchangeability (relabelling the slots relabels the
//! marginals), and that it learns the tag game.

use bytemuck::Zeroable;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seeker_crf::agent::{AgentData, AgentDecoder, AgentModel, AgentObjective, WEIGHTS};
use seeker_crf::chain::{self, FilterLikelihood, ForwardBackward, log_sum_exp};
use seeker_crf::{Likelihood, Loss, TrainingInfo};
use seeker_frames::{Header, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

/// Random potentials over `l` labels with some labels absent (−∞) at some frames, never all.
fn random_potentials(n: usize, l: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut unary: Vec<f64> = (0..n * l).map(|_| rng.random_range(-3.0..3.0)).collect();
    for t in 0..n {
        let keep = rng.random_range(0..l);
        for j in 0..l {
            if j != keep && rng.random_bool(0.3) {
                unary[t * l + j] = f64::NEG_INFINITY;
            }
        }
    }
    let pair = (0..n * l * l)
        .map(|_| rng.random_range(-3.0..3.0))
        .collect();
    (unary, pair)
}

fn all_labellings(n: usize, l: usize) -> Vec<Vec<u8>> {
    (0..l.pow(n as u32))
        .map(|mut k| {
            (0..n)
                .map(|_| {
                    let y = (k % l) as u8;
                    k /= l;
                    y
                })
                .collect()
        })
        .collect()
}

#[test]
fn with_absent_agents_log_z_marginals_and_viterbi_match_enumeration() {
    for l in [2, 4, 5] {
        for n in 1..=4 {
            let (u, p) = random_potentials(n, l, (l * 10 + n) as u64);
            let mut fb = ForwardBackward::default();
            fb.run(l, &u, &p);
            let paths = all_labellings(n, l);
            let scores: Vec<f64> = paths.iter().map(|y| chain::score(l, &u, &p, y)).collect();
            let log_z = log_sum_exp(&scores);
            assert!((fb.log_z - log_z).abs() < 1e-10, "l {l} n {n}");
            let mut m = vec![0.0; l];
            for t in 0..n {
                fb.marginal(t, &mut m);
                for j in 0..l {
                    let brute: f64 = paths
                        .iter()
                        .zip(&scores)
                        .filter(|(y, _)| y[t] as usize == j)
                        .map(|(_, s)| (s - log_z).exp())
                        .sum();
                    assert!((m[j] - brute).abs() < 1e-12, "l {l} n {n} t {t} j {j}");
                    if u[t * l + j] == f64::NEG_INFINITY {
                        assert_eq!(m[j], 0.0, "an absent agent holds nothing");
                    }
                }
            }
            let (path, best) = chain::viterbi(l, &u, &p);
            let brute = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!((best - brute).abs() < 1e-12, "l {l} n {n}");
            for (t, &y) in path.iter().enumerate() {
                assert!(
                    u[t * l + y as usize].is_finite(),
                    "Viterbi chose an absent agent"
                );
            }
        }
    }
}

#[test]
fn with_absent_agents_the_filter_likelihood_matches_enumeration() {
    let l = 4;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for n in 1..=4 {
        let (u, p) = random_potentials(n, l, 100 + n as u64);
        // A label the frame can hold.
        let y: Vec<u8> = (0..n)
            .map(|t| {
                loop {
                    let j = rng.random_range(0..l);
                    if u[t * l + j].is_finite() {
                        break j as u8;
                    }
                }
            })
            .collect();
        let mut f = FilterLikelihood::default();
        f.run(l, &u, &p, &y);
        let brute: f64 = (0..n)
            .map(|t| {
                let paths = all_labellings(t + 1, l);
                let scores: Vec<f64> = paths
                    .iter()
                    .map(|z| chain::score(l, &u[..(t + 1) * l], &p[..(t + 1) * l * l], z))
                    .collect();
                let with: Vec<f64> = paths
                    .iter()
                    .zip(&scores)
                    .filter(|(z, _)| z[t] == y[t])
                    .map(|(_, s)| *s)
                    .collect();
                log_sum_exp(&scores) - log_sum_exp(&with)
            })
            .sum();
        assert!((f.nll - brute).abs() < 1e-10, "n {n}: {} vs {brute}", f.nll);
    }
}

/// Frames of `agents` slots at random places and velocities, slot `absent` missing on some.
fn random_frames(n: usize, agents: usize, seed: u64) -> Vec<TrackFrame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut label = 0u8;
    (0..n)
        .map(|t| {
            let mut f = TrackFrame::zeroed();
            f.t_frame = t as f64 / 60.0;
            f.num_agents = agents as u32;
            for a in &mut f.agents[..agents] {
                a.x = rng.random_range(-1500.0..1500.0);
                a.y = rng.random_range(-1200.0..1200.0);
                a.vx = rng.random_range(-900.0..900.0);
                a.vy = rng.random_range(-900.0..900.0);
                a.status = TRACK_UPDATED;
            }
            if rng.random_bool(0.3) {
                f.agents[agents - 1].status = TRACK_UNTRACKED;
            }
            if rng.random_bool(0.2) {
                label = rng.random_range(0..agents as u8 - 1);
            }
            f.header = Header::new(t as u64, 0, label);
            f
        })
        .collect()
}

#[test]
fn the_gradients_match_finite_differences() {
    let frames = random_frames(60, 5, 1);
    let data = AgentData::new(&[&frames], 25).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let w: Vec<f64> = (0..WEIGHTS).map(|_| rng.random_range(-0.5..0.5)).collect();
    for likelihood in Likelihood::ALL {
        let objective = AgentObjective {
            data: &data,
            likelihood,
        };
        let mut g = vec![0.0; WEIGHTS];
        objective.value_and_gradient(&w, &mut g);
        let mut probe = vec![0.0; WEIGHTS];
        let h = 1e-6;
        for k in 0..WEIGHTS {
            let mut at = w.clone();
            at[k] = w[k] + h;
            let plus = objective.value_and_gradient(&at, &mut probe);
            at[k] = w[k] - h;
            let minus = objective.value_and_gradient(&at, &mut probe);
            let fd = (plus - minus) / (2.0 * h);
            assert!(
                (fd - g[k]).abs() < 1e-5 * fd.abs().max(1.0),
                "{likelihood} weight {k} ({}): {fd} vs {}",
                seeker_crf::agent::weight_name(
                    seeker_features::agent_catalog::AgentCatalog::Tag,
                    k
                ),
                g[k]
            );
        }
    }
}

#[test]
fn relabelling_the_slots_relabels_the_marginals_exactly() {
    let frames = random_frames(80, 4, 3);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let model = AgentModel::new(
        (0..WEIGHTS).map(|_| rng.random_range(-1.0..1.0)).collect(),
        TrainingInfo::default(),
    );
    let order = [2usize, 0, 3, 1];
    let permuted: Vec<TrackFrame> = frames
        .iter()
        .map(|f| {
            let mut g = *f;
            for (new, &old) in order.iter().enumerate() {
                g.agents[new] = f.agents[old];
            }
            g
        })
        .collect();
    for decoder in [
        AgentDecoder::Filter,
        AgentDecoder::Lag(7),
        AgentDecoder::Viterbi,
    ] {
        let a = model.marginals(&frames, decoder);
        let b = model.marginals(&permuted, decoder);
        assert_eq!(a.len(), frames.len(), "{decoder:?}: one answer per frame");
        for (t, (ma, mb)) in a.iter().zip(&b).enumerate() {
            for (new, &old) in order.iter().enumerate() {
                assert!(
                    (mb[new] - ma[old]).abs() < 1e-12,
                    "{decoder:?} frame {t}: slot {new} {} vs slot {old} {}",
                    mb[new],
                    ma[old]
                );
            }
            if !frames[t].agents[3].present() {
                assert_eq!(ma[3], 0.0, "{decoder:?}: the absent agent holds nothing");
            }
        }
    }
}

#[test]
fn an_unlabelled_frame_or_an_absent_holder_is_refused_by_position() {
    let mut frames = random_frames(10, 3, 5);
    frames[4].header.truth_label = seeker_frames::LABEL_UNKNOWN;
    let err = AgentData::new(&[&frames], 100).unwrap_err().to_string();
    assert!(err.contains("frame 4") && err.contains("no label"), "{err}");
    let mut frames = random_frames(10, 3, 5);
    frames[6].header.truth_label = 2;
    frames[6].agents[2].status = TRACK_UNTRACKED;
    let err = AgentData::new(&[&frames], 100).unwrap_err().to_string();
    assert!(err.contains("frame 6") && err.contains("absent"), "{err}");
}

/// Trained on four minutes of the 3-robot game, the filter labels a test game far better than
/// the majority label; the same weights label a game of six robots as well.
#[test]
fn it_learns_the_tag_game_and_the_weights_carry_to_more_robots() {
    let frames = |robots: usize, seed: u64, seconds: f64| {
        let cfg = SourceConfig::new(SourceKind::Sim).with_robots(robots);
        dataset::generate(&cfg, seed, cfg.frames_in(seconds))
            .unwrap()
            .0
    };
    let train = frames(3, 31, 240.0);
    let data = AgentData::new(&[&train], 1000).unwrap();
    let objective = AgentObjective {
        data: &data,
        likelihood: Likelihood::Filter,
    };
    let fit = seeker_crf::fit(
        &objective,
        seeker_crf::Regularizer::L2 { lambda: 1.0 },
        seeker_crf::L1Optimizer::Owlqn,
        &vec![0.0; WEIGHTS],
        &[true; WEIGHTS],
        &seeker_crf::optim::Termination::for_frames(data.frames()),
    );
    let model = AgentModel::new(fit.weights, TrainingInfo::default());
    for (robots, worst) in [(3, 0.15), (6, 0.25)] {
        let test = frames(robots, 32, 120.0);
        let labels = model.decode(&test, AgentDecoder::Filter);
        let wrong = labels
            .iter()
            .zip(&test)
            .filter(|(y, f)| **y != f.header.truth_label)
            .count() as f64
            / test.len() as f64;
        println!("{robots} robots: filter error {:.2} %", 100.0 * wrong);
        assert!(wrong < worst, "{robots} robots: {wrong}");
    }
}

/// The objective sums its sequences in order, whatever the threads did: the same weights give
/// the same value and gradient to the last bit, so the same data train the same model.
#[test]
fn the_objective_is_the_same_to_the_bit_on_every_call() {
    let frames = random_frames(3000, 6, 9);
    let data = AgentData::new(&[&frames], 40).unwrap();
    assert!(data.sequences.len() >= 50);
    let w: Vec<f64> = (0..WEIGHTS).map(|k| 0.1 * (k as f64 - 17.0)).collect();
    for likelihood in Likelihood::ALL {
        let objective = AgentObjective {
            data: &data,
            likelihood,
        };
        let mut first = vec![0.0; WEIGHTS];
        let v = objective.value_and_gradient(&w, &mut first);
        for _ in 0..5 {
            let mut g = vec![0.0; WEIGHTS];
            assert_eq!(
                objective.value_and_gradient(&w, &mut g).to_bits(),
                v.to_bits()
            );
            assert!(
                g.iter()
                    .zip(&first)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}

/// The agent filter works in probability space over exp(potentials) looked up by bit pattern;
/// it gives the log-space filter's marginals, with absent agents, and with weights so large
/// that the products underflow (where it steps in logs instead).
#[test]
fn the_probability_space_filter_is_the_log_space_filter() {
    let frames = random_frames(300, 6, 12);
    let features: Vec<_> = {
        let mut x = seeker_features::agent::AgentExtractor::new();
        frames.iter().map(|f| x.process(f)).collect()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let base: Vec<f64> = (0..WEIGHTS).map(|_| rng.random_range(-1.0..1.0)).collect();
    for scale in [1.0, 40.0, 400.0, 4000.0] {
        let model = AgentModel::new(
            base.iter().map(|w| w * scale).collect(),
            TrainingInfo::default(),
        );
        // The first is filtered in probability space, the last (|potentials| in the
        // thousands) in logs.
        let safe = seeker_crf::agent::Transitions::new(model.block_weights()).exp_safe();
        if scale == 1.0 {
            assert!(safe);
        }
        if scale == 4000.0 {
            assert!(!safe);
        }
        let fast = model.marginals(&frames, AgentDecoder::Filter);
        let (mut unary, mut pair) = (Vec::new(), Vec::new());
        seeker_crf::agent::sequence_potentials(
            model.block_weights(),
            &features,
            6,
            &mut unary,
            &mut pair,
        );
        let mut slow = chain::Filter::new(6);
        for (t, m) in fast.iter().enumerate() {
            let want = slow.step(&unary[t * 6..(t + 1) * 6], &pair[t * 36..(t + 1) * 36]);
            for i in 0..6 {
                assert!(
                    (m[i] - want[i]).abs() < 1e-9,
                    "scale {scale} frame {t} slot {i}: {} against {}",
                    m[i],
                    want[i]
                );
            }
            assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}

/// Features made elsewhere train the same model as the frames they came from, and a label on
/// an absent slot is refused by position.
#[test]
fn features_made_elsewhere_are_the_same_data_as_the_frames() {
    use seeker_features::agent::AgentExtractor;
    let frames = random_frames(120, 3, 9);
    let from_frames = AgentData::new(&[&frames], 50).unwrap();
    let mut x = AgentExtractor::new();
    let features: Vec<_> = frames.iter().map(|f| x.process(f)).collect();
    let labels: Vec<u8> = frames.iter().map(|f| f.header.truth_label).collect();
    let made = AgentData::from_features(vec![(features.clone(), labels.clone())], 50).unwrap();
    assert_eq!(made.features, from_frames.features);
    assert_eq!(made.labels, from_frames.labels);
    assert_eq!(made.sequences, from_frames.sequences);
    let w: Vec<f64> = (0..WEIGHTS).map(|k| (k as f64 * 0.37).sin()).collect();
    let model = AgentModel::new(w, TrainingInfo::default());
    for decoder in [
        AgentDecoder::Filter,
        AgentDecoder::Lag(4),
        AgentDecoder::Viterbi,
    ] {
        assert_eq!(
            model.marginals(&frames, decoder),
            model.marginals_of(&features, decoder)
        );
    }
    let mut bad = labels;
    let absent = (0..features.len())
        .find(|&t| features[t].unary[2].is_none())
        .expect("slot 2 is absent somewhere");
    bad[absent] = 2;
    let err = AgentData::from_features(vec![(features, bad)], 50)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&format!("frame {absent}")) && err.contains("absent"),
        "{err}"
    );
}
