//! Inference in the linear-chain CRF of equations 1–4, over potentials.
//!
//! A sequence's potentials are `unary[t][j]` (the state features' score of label j at frame
//! t) and `pair[t][i][j]` (the transition and label-pair features' score of i → j between
//! frames t−1 and t; `pair[0]` is unused). The score of a labelling is
//! Σₜ unary[t][yₜ] + Σₜ≥₁ pair[t][yₜ₋₁][yₜ].
//!
//! Forward–backward is scaled: each step's messages are normalised and the log of the scale
//! kept, and every exponent has its maximum subtracted first, so no score overflows and log Z
//! is exact to rounding.

use seeker_features::PAPER_LABELS as NUM_LABELS;

pub const L: usize = NUM_LABELS;
pub type Unary = [f64; L];
pub type Pair = [[f64; L]; L];

/// log Σ exp over a small slice, safe for large and −∞ entries.
fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Reusable buffers for forward–backward on one sequence.
#[derive(Debug, Default, Clone)]
pub struct ForwardBackward {
    /// Normalised forward messages αₜ.
    pub alpha: Vec<Unary>,
    /// Backward messages βₜ, scaled so that αₜ ⊙ βₜ sums to 1.
    pub beta: Vec<Unary>,
    /// exp(pair[t][i][j] + unary[t][j] − shift[t]).
    kernel: Vec<Pair>,
    /// Per-step normaliser of α (after the shift).
    scale: Vec<f64>,
    /// log Z of the last run.
    pub log_z: f64,
}

impl ForwardBackward {
    /// Runs forward–backward; afterwards [`Self::marginal`] and [`Self::pair_marginal`] hold.
    pub fn run(&mut self, unary: &[Unary], pair: &[Pair]) {
        let n = unary.len();
        self.alpha.resize(n, [0.0; L]);
        self.beta.resize(n, [0.0; L]);
        self.kernel.resize(n, [[0.0; L]; L]);
        self.scale.resize(n, 0.0);
        if n == 0 {
            self.log_z = 0.0;
            return;
        }
        let m0 = unary[0].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut s = 0.0;
        for j in 0..L {
            self.alpha[0][j] = (unary[0][j] - m0).exp();
            s += self.alpha[0][j];
        }
        for a in &mut self.alpha[0] {
            *a /= s;
        }
        self.scale[0] = s;
        let mut log_z = m0 + s.ln();
        for t in 1..n {
            let mut shift = f64::NEG_INFINITY;
            for i in 0..L {
                for j in 0..L {
                    shift = shift.max(pair[t][i][j] + unary[t][j]);
                }
            }
            let mut next = [0.0; L];
            for i in 0..L {
                for j in 0..L {
                    let k = (pair[t][i][j] + unary[t][j] - shift).exp();
                    self.kernel[t][i][j] = k;
                    next[j] += self.alpha[t - 1][i] * k;
                }
            }
            let s: f64 = next.iter().sum();
            for (a, v) in self.alpha[t].iter_mut().zip(next) {
                *a = v / s;
            }
            self.scale[t] = s;
            log_z += shift + s.ln();
        }
        self.log_z = log_z;
        self.beta[n - 1] = [1.0; L];
        for t in (0..n - 1).rev() {
            let mut b = [0.0; L];
            for (i, bi) in b.iter_mut().enumerate() {
                for j in 0..L {
                    *bi += self.kernel[t + 1][i][j] * self.beta[t + 1][j];
                }
                *bi /= self.scale[t + 1];
            }
            self.beta[t] = b;
        }
    }

    /// P(yₜ = j | X).
    pub fn marginal(&self, t: usize) -> Unary {
        let mut m = [0.0; L];
        for j in 0..L {
            m[j] = self.alpha[t][j] * self.beta[t][j];
        }
        m
    }

    /// P(yₜ₋₁ = i, yₜ = j | X), for t ≥ 1.
    pub fn pair_marginal(&self, t: usize) -> Pair {
        let mut m = [[0.0; L]; L];
        let inv = 1.0 / self.scale[t];
        let (a, k, b) = (&self.alpha[t - 1], &self.kernel[t], &self.beta[t]);
        for i in 0..L {
            let ai = a[i] * inv;
            for j in 0..L {
                m[i][j] = ai * k[i][j] * b[j];
            }
        }
        m
    }
}

/// The causal filter's conditional likelihood −Σₜ log P(yₜ | x₁..ₜ) of one labelled sequence,
/// and its gradient with respect to the potentials: the objective that trains for the
/// decoder the live classifier runs.
///
/// Forward, aₜ(j) = unary[t][j] + log Σᵢ exp(aₜ₋₁(i) + pair[t][i][j]) (kept normalised, which
/// changes no conditional), and the loss is Σₜ log Σⱼ exp aₜ(j) − aₜ(yₜ). Backward, with
/// rₜ(i, j) = ∂aₜ(j)/∂aₜ₋₁(i) (a softmax over i) and qₜ = softmax aₜ:
/// gₜ = qₜ − e(yₜ) + Σⱼ gₜ₊₁(j) rₜ₊₁(·, j), ∂/∂unary[t] = gₜ and ∂/∂pair[t][i][j] =
/// gₜ(j) rₜ(i, j). Unlike the joint likelihood, the pair gradient has no observed term of
/// its own: a transition is scored only through the filtered beliefs it produces.
#[derive(Debug, Default, Clone)]
pub struct FilterLikelihood {
    /// log qₜ, the filtered log-marginals.
    log_belief: Vec<Unary>,
    /// rₜ(i, j); `weights[0]` is unused.
    weights: Vec<Pair>,
    /// ∂loss/∂unary[t].
    pub unary_gradient: Vec<Unary>,
    /// ∂loss/∂pair[t] (zero at t = 0).
    pub pair_gradient: Vec<Pair>,
    /// −Σₜ log P(yₜ | x₁..ₜ) of the last run.
    pub nll: f64,
}

impl FilterLikelihood {
    /// Runs the forward pass and the reverse-mode backward pass.
    pub fn run(&mut self, unary: &[Unary], pair: &[Pair], labels: &[u8]) {
        let n = unary.len();
        assert_eq!(labels.len(), n, "one label per frame");
        self.log_belief.resize(n, [0.0; L]);
        self.weights.resize(n, [[0.0; L]; L]);
        self.unary_gradient.resize(n, [0.0; L]);
        self.pair_gradient.resize(n, [[0.0; L]; L]);
        self.nll = 0.0;
        if n == 0 {
            return;
        }
        let mut nll = 0.0;
        for t in 0..n {
            let mut a = unary[t];
            if t > 0 {
                let previous = self.log_belief[t - 1];
                for j in 0..L {
                    let terms: [f64; L] = std::array::from_fn(|i| previous[i] + pair[t][i][j]);
                    let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let e = terms.map(|v| (v - m).exp());
                    let s: f64 = e.iter().sum();
                    for i in 0..L {
                        self.weights[t][i][j] = e[i] / s;
                    }
                    a[j] += m + s.ln();
                }
            }
            let z = log_sum_exp(&a);
            self.log_belief[t] = a.map(|v| v - z);
            nll -= self.log_belief[t][labels[t] as usize];
        }
        self.nll = nll;
        // Backward: g carries ∂loss/∂aₜ from the frames after t.
        let mut carried = [0.0; L];
        for t in (0..n).rev() {
            let mut g = self.log_belief[t].map(f64::exp);
            g[labels[t] as usize] -= 1.0;
            for i in 0..L {
                g[i] += carried[i];
            }
            self.unary_gradient[t] = g;
            if t == 0 {
                self.pair_gradient[0] = [[0.0; L]; L];
                break;
            }
            let r = &self.weights[t];
            let mut pg = [[0.0; L]; L];
            let mut next = [0.0; L];
            for i in 0..L {
                for j in 0..L {
                    pg[i][j] = g[j] * r[i][j];
                    next[i] += pg[i][j];
                }
            }
            self.pair_gradient[t] = pg;
            carried = next;
        }
    }

    /// P(yₜ = j | x₁..ₜ).
    pub fn belief(&self, t: usize) -> Unary {
        self.log_belief[t].map(f64::exp)
    }
}

/// The score of one labelling.
pub fn score(unary: &[Unary], pair: &[Pair], labels: &[u8]) -> f64 {
    let mut s = 0.0;
    for (t, &y) in labels.iter().enumerate() {
        s += unary[t][y as usize];
        if t > 0 {
            s += pair[t][labels[t - 1] as usize][y as usize];
        }
    }
    s
}

/// The most likely labelling (Viterbi), with its score.
pub fn viterbi(unary: &[Unary], pair: &[Pair]) -> (Vec<u8>, f64) {
    let n = unary.len();
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let mut delta = unary[0];
    let mut back = vec![[0u8; L]; n];
    for t in 1..n {
        let mut next = [f64::NEG_INFINITY; L];
        for j in 0..L {
            for i in 0..L {
                let v = delta[i] + pair[t][i][j];
                if v > next[j] {
                    next[j] = v;
                    back[t][j] = i as u8;
                }
            }
            next[j] += unary[t][j];
        }
        delta = next;
    }
    let mut best = 0;
    for j in 1..L {
        if delta[j] > delta[best] {
            best = j;
        }
    }
    let total = delta[best];
    let mut labels = vec![0u8; n];
    labels[n - 1] = best as u8;
    for t in (1..n).rev() {
        labels[t - 1] = back[t][labels[t] as usize];
    }
    (labels, total)
}

/// The causal forward filter: P(yₜ | x₁..ₜ), one frame at a time, allocation-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filter {
    belief: Unary,
    started: bool,
}

impl Default for Filter {
    fn default() -> Self {
        Self::new()
    }
}

impl Filter {
    pub fn new() -> Self {
        Self {
            belief: [1.0 / L as f64; L],
            started: false,
        }
    }

    /// Forgets the past (the next frame is treated as the first of a sequence).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Takes one frame's potentials (`pair` ignored on the first frame) and returns the
    /// filtered marginal.
    pub fn step(&mut self, unary: &Unary, pair: &Pair) -> Unary {
        let mut log_next = [0.0; L];
        if self.started {
            for j in 0..L {
                let terms: [f64; L] = std::array::from_fn(|i| self.belief[i].ln() + pair[i][j]);
                log_next[j] = log_sum_exp(&terms) + unary[j];
            }
        } else {
            log_next = *unary;
            self.started = true;
        }
        let z = log_sum_exp(&log_next);
        for j in 0..L {
            self.belief[j] = (log_next[j] - z).exp();
        }
        self.belief
    }

    pub fn belief(&self) -> Unary {
        self.belief
    }
}

/// The fixed-lag smoother: after frame t, P(yₜ₋ₗₐ₉ | x₁..ₜ). Allocation-free after
/// construction (ring buffers of `lag + 1` frames).
#[derive(Debug, Clone)]
pub struct FixedLag {
    lag: usize,
    filter: Filter,
    /// Ring of the last lag + 1 frames: filtered beliefs and potentials.
    beliefs: Vec<Unary>,
    unaries: Vec<Unary>,
    pairs: Vec<Pair>,
    seen: usize,
}

impl FixedLag {
    pub fn new(lag: usize) -> Self {
        Self {
            lag,
            filter: Filter::new(),
            beliefs: vec![[0.0; L]; lag + 1],
            unaries: vec![[0.0; L]; lag + 1],
            pairs: vec![[[0.0; L]; L]; lag + 1],
            seen: 0,
        }
    }

    pub fn lag(&self) -> usize {
        self.lag
    }

    pub fn reset(&mut self) {
        self.filter.reset();
        self.seen = 0;
    }

    /// Takes frame t's potentials; returns the smoothed marginal of frame t − lag once that
    /// many frames have been seen (`None` before).
    pub fn step(&mut self, unary: &Unary, pair: &Pair) -> Option<Unary> {
        let slot = self.seen % (self.lag + 1);
        self.beliefs[slot] = self.filter.step(unary, pair);
        self.unaries[slot] = *unary;
        self.pairs[slot] = *pair;
        self.seen += 1;
        if self.seen <= self.lag {
            return None;
        }
        Some(self.smooth_oldest())
    }

    /// After the last frame: the smoothed marginals of the frames still in the window, oldest
    /// first (so every frame gets an answer).
    pub fn flush(&self) -> Vec<Unary> {
        let n = self.seen.min(self.lag + 1);
        // The frames still owed an answer: the last min(seen, lag) ones.
        let owed = self.seen.min(self.lag);
        (0..owed)
            .map(|k| self.smooth_back(n - owed + k, n))
            .collect()
    }

    fn smooth_oldest(&self) -> Unary {
        self.smooth_back(0, self.lag + 1)
    }

    /// Smoothed marginal of the frame at position `pos` (0 = oldest) among the `n` newest.
    fn smooth_back(&self, pos: usize, n: usize) -> Unary {
        let ring = |k: usize| (self.seen - n + k) % (self.lag + 1);
        // Backward message from the newest frame down to `pos`, in the log domain.
        let mut log_beta = [0.0; L];
        for k in ((pos + 1)..n).rev() {
            let (u, p) = (&self.unaries[ring(k)], &self.pairs[ring(k)]);
            let mut next = [0.0; L];
            for (i, ni) in next.iter_mut().enumerate() {
                let terms: [f64; L] = std::array::from_fn(|j| p[i][j] + u[j] + log_beta[j]);
                *ni = log_sum_exp(&terms);
            }
            let z = log_sum_exp(&next);
            log_beta = next.map(|v| v - z);
        }
        let b = &self.beliefs[ring(pos)];
        let log_post: [f64; L] = std::array::from_fn(|j| b[j].ln() + log_beta[j]);
        let z = log_sum_exp(&log_post);
        log_post.map(|v| (v - z).exp())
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
                let mut fb = ForwardBackward::default();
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
                let mut f = FilterLikelihood::default();
                f.run(&u, &p, &labels);
                let brute = brute_force_filter_nll(&u, &p, &labels);
                assert!((f.nll - brute).abs() < 1e-10, "n {n}: {} vs {brute}", f.nll);
                // Its beliefs are the live filter's.
                let mut filter = Filter::new();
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
            let mut f = FilterLikelihood::default();
            f.run(&u, &p, &labels);
            let (gu, gp) = (f.unary_gradient.clone(), f.pair_gradient.clone());
            let h = 1e-6;
            let mut probe = FilterLikelihood::default();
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
        let mut fb = ForwardBackward::default();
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
        let mut fb = ForwardBackward::default();
        let mut filter = Filter::new();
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
            let mut smoother = FixedLag::new(lag);
            let mut fb = ForwardBackward::default();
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
