//! Inference in the linear-chain CRF of equations 1–4 over the paper's three labels, on
//! potentials as fixed arrays: the typed face of [`crate::chain`], which does the work for any
//! number of labels.
//!
//! A sequence's potentials are `unary[t][j]` (the state features' score of label j at frame
//! t) and `pair[t][i][j]` (the transition and label-pair features' score of i → j between
//! frames t−1 and t; `pair[0]` is unused). The score of a labelling is
//! Σₜ unary[t][yₜ] + Σₜ≥₁ pair[t][yₜ₋₁][yₜ].

use seeker_features::PAPER_LABELS as NUM_LABELS;

use crate::chain;

pub const L: usize = NUM_LABELS;
pub type Unary = [f64; L];
pub type Pair = [[f64; L]; L];

fn flat_unary(unary: &[Unary]) -> &[f64] {
    bytemuck::cast_slice(unary)
}

fn flat_pair(pair: &[Pair]) -> &[f64] {
    bytemuck::cast_slice(pair)
}

#[cfg(test)]
fn log_sum_exp(v: &[f64]) -> f64 {
    chain::log_sum_exp(v)
}

/// Reusable buffers for forward–backward on one sequence of the paper's three labels
/// ([`chain::ForwardBackward`] for any number).
#[derive(Debug, Default, Clone)]
pub struct PaperForwardBackward {
    chain: chain::ForwardBackward,
    /// log Z of the last run.
    pub log_z: f64,
}

impl PaperForwardBackward {
    /// Runs forward–backward; afterwards [`Self::marginal`] and [`Self::pair_marginal`] hold.
    pub fn run(&mut self, unary: &[Unary], pair: &[Pair]) {
        self.chain.run(L, flat_unary(unary), flat_pair(pair));
        self.log_z = self.chain.log_z;
    }

    /// P(yₜ = j | X).
    pub fn marginal(&self, t: usize) -> Unary {
        let mut m = [0.0; L];
        self.chain.marginal(t, &mut m);
        m
    }

    /// P(yₜ₋₁ = i, yₜ = j | X), for t ≥ 1.
    pub fn pair_marginal(&self, t: usize) -> Pair {
        let mut m = [0.0; L * L];
        self.chain.pair_marginal(t, &mut m);
        bytemuck::cast(m)
    }
}

/// The causal filter's conditional likelihood −Σₜ log P(yₜ | x₁..ₜ) of one labelled sequence
/// and its gradient with respect to the potentials ([`chain::FilterLikelihood`]).
#[derive(Debug, Default, Clone)]
pub struct PaperFilterLikelihood {
    chain: chain::FilterLikelihood,
    /// −Σₜ log P(yₜ | x₁..ₜ) of the last run.
    pub nll: f64,
}

impl PaperFilterLikelihood {
    /// Runs the forward pass and the reverse-mode backward pass.
    pub fn run(&mut self, unary: &[Unary], pair: &[Pair], labels: &[u8]) {
        self.chain
            .run(L, flat_unary(unary), flat_pair(pair), labels);
        self.nll = self.chain.nll;
    }

    /// ∂loss/∂unary[t].
    pub fn unary_gradient(&self) -> &[Unary] {
        bytemuck::cast_slice(&self.chain.unary_gradient)
    }

    /// ∂loss/∂pair[t] (zero at t = 0).
    pub fn pair_gradient(&self) -> &[Pair] {
        bytemuck::cast_slice(&self.chain.pair_gradient)
    }

    /// P(yₜ = j | x₁..ₜ).
    pub fn belief(&self, t: usize) -> Unary {
        let mut b = [0.0; L];
        self.chain.belief(t, &mut b);
        b
    }
}

/// The score of one labelling.
pub fn score(unary: &[Unary], pair: &[Pair], labels: &[u8]) -> f64 {
    chain::score(L, flat_unary(unary), flat_pair(pair), labels)
}

/// The most likely labelling (Viterbi), with its score.
pub fn viterbi(unary: &[Unary], pair: &[Pair]) -> (Vec<u8>, f64) {
    chain::viterbi(L, flat_unary(unary), flat_pair(pair))
}

/// The causal forward filter over the paper's three labels: P(yₜ | x₁..ₜ), one frame at a time,
/// allocation-free ([`chain::Filter`] for any number).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperFilter(chain::Filter);

impl Default for PaperFilter {
    fn default() -> Self {
        Self::new()
    }
}

impl PaperFilter {
    pub fn new() -> Self {
        Self(chain::Filter::new(L))
    }

    /// Forgets the past (the next frame is treated as the first of a sequence).
    pub fn reset(&mut self) {
        self.0.reset();
    }

    /// Takes one frame's potentials (`pair` ignored on the first frame) and returns the
    /// filtered marginal.
    pub fn step(&mut self, unary: &Unary, pair: &Pair) -> Unary {
        let b = self.0.step(unary, bytemuck::cast_slice(pair));
        [b[0], b[1], b[2]]
    }

    pub fn belief(&self) -> Unary {
        let b = self.0.belief();
        [b[0], b[1], b[2]]
    }
}

/// The fixed-lag smoother over the paper's three labels: after frame t, P(yₜ₋ₗₐ₉ | x₁..ₜ)
/// ([`chain::FixedLag`] for any number).
#[derive(Debug, Clone)]
pub struct PaperFixedLag(chain::FixedLag);

impl PaperFixedLag {
    pub fn new(lag: usize) -> Self {
        Self(chain::FixedLag::new(L, lag))
    }

    pub fn lag(&self) -> usize {
        self.0.lag()
    }

    pub fn reset(&mut self) {
        self.0.reset();
    }

    /// Takes frame t's potentials; returns the smoothed marginal of frame t − lag once that
    /// many frames have been seen (`None` before).
    pub fn step(&mut self, unary: &Unary, pair: &Pair) -> Option<Unary> {
        let mut out = [0.0; L];
        self.0
            .step(unary, bytemuck::cast_slice(pair), &mut out)
            .then_some(out)
    }

    /// After the last frame: the smoothed marginals of the frames still in the window, oldest
    /// first (so every frame gets an answer).
    pub fn flush(&self) -> Vec<Unary> {
        bytemuck::cast_slice(&self.0.flush()).to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random(n: usize, seed: u64, scale: f64) -> (Vec<Unary>, Vec<Pair>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let unary = (0..n)
            .map(|_| std::array::from_fn(|_| rng.random_range(-scale..scale)))
            .collect();
        let pair = (0..n)
            .map(|_| {
                std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-scale..scale)))
            })
            .collect();
        (unary, pair)
    }

    /// Every labelling of n frames.
    fn all_labellings(n: usize) -> Vec<Vec<u8>> {
        (0..L.pow(n as u32))
            .map(|mut k| {
                (0..n)
                    .map(|_| {
                        let y = (k % L) as u8;
                        k /= L;
                        y
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn log_z_and_marginals_match_brute_force_enumeration() {
        for n in 1..=6 {
            for seed in 0..5 {
                let (u, p) = random(n, seed * 10 + n as u64, 3.0);
                let mut fb = PaperForwardBackward::default();
                fb.run(&u, &p);
                let paths = all_labellings(n);
                let scores: Vec<f64> = paths.iter().map(|y| score(&u, &p, y)).collect();
                let log_z = log_sum_exp(&scores);
                assert!(
                    (fb.log_z - log_z).abs() < 1e-10,
                    "n {n}: {} vs {log_z}",
                    fb.log_z
                );
                for t in 0..n {
                    let m = fb.marginal(t);
                    for j in 0..L {
                        let brute: f64 = paths
                            .iter()
                            .zip(&scores)
                            .filter(|(y, _)| y[t] as usize == j)
                            .map(|(_, s)| (s - log_z).exp())
                            .sum();
                        assert!((m[j] - brute).abs() < 1e-12, "n {n} t {t} j {j}");
                    }
                    if t > 0 {
                        let pm = fb.pair_marginal(t);
                        for i in 0..L {
                            for j in 0..L {
                                let brute: f64 = paths
                                    .iter()
                                    .zip(&scores)
                                    .filter(|(y, _)| y[t - 1] as usize == i && y[t] as usize == j)
                                    .map(|(_, s)| (s - log_z).exp())
                                    .sum();
                                assert!((pm[i][j] - brute).abs() < 1e-12);
                            }
                        }
                    }
                }
            }
        }
    }

    /// −Σₜ log P(yₜ | x₁..ₜ) by enumerating every labelling of every prefix.
    fn brute_force_filter_nll(u: &[Unary], p: &[Pair], labels: &[u8]) -> f64 {
        (0..u.len())
            .map(|t| {
                let paths = all_labellings(t + 1);
                let scores: Vec<f64> = paths.iter().map(|y| score(&u[..=t], &p[..=t], y)).collect();
                let all = log_sum_exp(&scores);
                let with: Vec<f64> = paths
                    .iter()
                    .zip(&scores)
                    .filter(|(y, _)| y[t] == labels[t])
                    .map(|(_, s)| *s)
                    .collect();
                all - log_sum_exp(&with)
            })
            .sum()
    }

    #[test]
    fn the_filter_likelihood_matches_brute_force_enumeration() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for n in 1..=6 {
            for seed in 0..5 {
                let (u, p) = random(n, 200 + seed * 10 + n as u64, 3.0);
                let labels: Vec<u8> = (0..n).map(|_| rng.random_range(0..L as u8)).collect();
                let mut f = PaperFilterLikelihood::default();
                f.run(&u, &p, &labels);
                let brute = brute_force_filter_nll(&u, &p, &labels);
                assert!((f.nll - brute).abs() < 1e-10, "n {n}: {} vs {brute}", f.nll);
                // Its beliefs are the live filter's.
                let mut filter = PaperFilter::new();
                for t in 0..n {
                    let b = filter.step(&u[t], &p[t]);
                    let mine = f.belief(t);
                    for j in 0..L {
                        assert!((b[j] - mine[j]).abs() < 1e-12, "n {n} t {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_filter_likelihoods_gradient_matches_finite_differences() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for (n, seed) in [(1, 0), (2, 1), (5, 2), (40, 3)] {
            let (mut u, mut p) = random(n, 300 + seed, 2.0);
            let labels: Vec<u8> = (0..n).map(|_| rng.random_range(0..L as u8)).collect();
            let mut f = PaperFilterLikelihood::default();
            f.run(&u, &p, &labels);
            let (gu, gp) = (f.unary_gradient().to_vec(), f.pair_gradient().to_vec());
            let h = 1e-6;
            let mut probe = PaperFilterLikelihood::default();
            let mut nll_at = |u: &[Unary], p: &[Pair]| {
                probe.run(u, p, &labels);
                probe.nll
            };
            for t in 0..n {
                for j in 0..L {
                    let keep = u[t][j];
                    u[t][j] = keep + h;
                    let plus = nll_at(&u, &p);
                    u[t][j] = keep - h;
                    let minus = nll_at(&u, &p);
                    u[t][j] = keep;
                    let fd = (plus - minus) / (2.0 * h);
                    assert!((fd - gu[t][j]).abs() < 1e-6, "unary n {n} t {t} j {j}");
                }
                for i in 0..L {
                    for j in 0..L {
                        let keep = p[t][i][j];
                        p[t][i][j] = keep + h;
                        let plus = nll_at(&u, &p);
                        p[t][i][j] = keep - h;
                        let minus = nll_at(&u, &p);
                        p[t][i][j] = keep;
                        let fd = (plus - minus) / (2.0 * h);
                        // pair[0] is unused: its gradient is exactly zero.
                        assert!((fd - gp[t][i][j]).abs() < 1e-6, "pair n {n} t {t} {i}{j}");
                    }
                }
            }
        }
    }

    #[test]
    fn huge_scores_neither_overflow_nor_lose_precision() {
        let (mut u, p) = random(200, 3, 1.0);
        for (t, ut) in u.iter_mut().enumerate() {
            ut[t % L] += 1e6;
        }
        let mut fb = PaperForwardBackward::default();
        fb.run(&u, &p);
        assert!(fb.log_z.is_finite() && fb.log_z > 1e8);
        let m = fb.marginal(100);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn viterbi_finds_the_brute_force_argmax() {
        for n in 1..=6 {
            for seed in 0..10 {
                let (u, p) = random(n, 100 + seed, 2.0);
                let (labels, best) = viterbi(&u, &p);
                let brute = all_labellings(n)
                    .into_iter()
                    .map(|y| score(&u, &p, &y))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!((best - brute).abs() < 1e-12);
                assert!((score(&u, &p, &labels) - brute).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_filters_last_marginal_is_forward_backwards_last_marginal() {
        let (u, p) = random(500, 7, 2.0);
        let mut fb = PaperForwardBackward::default();
        let mut filter = PaperFilter::new();
        for t in 0..u.len() {
            let belief = filter.step(&u[t], &p[t]);
            // Forward–backward on the prefix ending at t.
            fb.run(&u[..=t], &p[..=t]);
            let last = fb.marginal(t);
            for j in 0..L {
                assert!((belief[j] - last[j]).abs() < 1e-12, "t {t}");
            }
        }
    }

    #[test]
    fn the_fixed_lag_smoother_equals_forward_backward_on_the_window() {
        let (u, p) = random(300, 9, 2.0);
        for lag in [0, 1, 5, 30] {
            let mut smoother = PaperFixedLag::new(lag);
            let mut fb = PaperForwardBackward::default();
            let mut answers = Vec::new();
            for t in 0..u.len() {
                if let Some(m) = smoother.step(&u[t], &p[t]) {
                    answers.push((t - lag, t, m));
                }
            }
            for (k, m) in smoother.flush().into_iter().enumerate() {
                answers.push((u.len() - lag.min(u.len()) + k, u.len() - 1, m));
            }
            assert_eq!(answers.len(), u.len(), "lag {lag}: one answer per frame");
            for (frame, upto, m) in answers {
                fb.run(&u[..=upto], &p[..=upto]);
                let want = fb.marginal(frame);
                for j in 0..L {
                    assert!((m[j] - want[j]).abs() < 1e-10, "lag {lag} frame {frame}");
                }
            }
        }
    }
}
