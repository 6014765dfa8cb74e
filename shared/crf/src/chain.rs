//! Inference in a linear-chain CRF of any number of labels, over flat potentials: the one
//! implementation behind the paper's three-label model ([`crate::inference`]) and the agent
//! model (a label per agent slot, [`crate::agent`]).
//!
//! A sequence of `t` frames over `l` labels has potentials `unary[t·l + j]` (the score of
//! label j at frame t) and `pair[t·l² + i·l + j]` (the score of i → j between frames t−1 and
//! t; frame 0's pair is unused). The score of a labelling is
//! Σₜ unary[t][yₜ] + Σₜ≥₁ pair[t][yₜ₋₁][yₜ]. A label that cannot hold at a frame (an absent
//! agent) has unary −∞: every routine gives it probability 0, and each frame needs one label
//! with a finite score.
//!
//! Forward–backward is scaled: each step's messages are normalised and the log of the scale
//! kept, and every exponent has its maximum subtracted first, so no score overflows and log Z
//! is exact to rounding.

/// The most labels a chain may have: an agent per slot, and "none".
pub const MAX_LABELS: usize = seeker_frames::MAX_AGENTS + 1;

/// log Σ exp over a small slice, safe for large and −∞ entries.
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

fn frames(labels: usize, unary: &[f64], pair: &[f64]) -> usize {
    assert!(
        (1..=MAX_LABELS).contains(&labels),
        "1 to {MAX_LABELS} labels"
    );
    let n = unary.len() / labels;
    assert_eq!(unary.len(), n * labels, "whole frames of unary potentials");
    assert_eq!(pair.len(), n * labels * labels, "one pair table per frame");
    n
}

/// Reusable buffers for forward–backward on one sequence.
#[derive(Debug, Default, Clone)]
pub struct ForwardBackward {
    labels: usize,
    /// Normalised forward messages αₜ.
    alpha: Vec<f64>,
    /// Backward messages βₜ, scaled so that αₜ ⊙ βₜ sums to 1.
    beta: Vec<f64>,
    /// exp(pair[t][i][j] + unary[t][j] − shift[t]).
    kernel: Vec<f64>,
    /// Per-step normaliser of α (after the shift).
    scale: Vec<f64>,
    /// log Z of the last run.
    pub log_z: f64,
}

impl ForwardBackward {
    /// Runs forward–backward; afterwards [`Self::marginal`] and [`Self::pair_marginal`] hold.
    pub fn run(&mut self, labels: usize, unary: &[f64], pair: &[f64]) {
        let n = frames(labels, unary, pair);
        let l = labels;
        self.labels = l;
        self.alpha.resize(n * l, 0.0);
        self.beta.resize(n * l, 0.0);
        self.kernel.resize(n * l * l, 0.0);
        self.scale.resize(n, 0.0);
        if n == 0 {
            self.log_z = 0.0;
            return;
        }
        let m0 = unary[..l].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut s = 0.0;
        for j in 0..l {
            self.alpha[j] = (unary[j] - m0).exp();
            s += self.alpha[j];
        }
        for a in &mut self.alpha[..l] {
            *a /= s;
        }
        self.scale[0] = s;
        let mut log_z = m0 + s.ln();
        let mut next = [0.0; MAX_LABELS];
        for t in 1..n {
            let (u, p) = (
                &unary[t * l..(t + 1) * l],
                &pair[t * l * l..(t + 1) * l * l],
            );
            let mut shift = f64::NEG_INFINITY;
            for i in 0..l {
                for j in 0..l {
                    shift = shift.max(p[i * l + j] + u[j]);
                }
            }
            let next = &mut next[..l];
            next.fill(0.0);
            let (done, rest) = self.alpha.split_at_mut(t * l);
            let previous = &done[(t - 1) * l..];
            let kernel = &mut self.kernel[t * l * l..(t + 1) * l * l];
            for i in 0..l {
                for j in 0..l {
                    let k = (p[i * l + j] + u[j] - shift).exp();
                    kernel[i * l + j] = k;
                    next[j] += previous[i] * k;
                }
            }
            let s: f64 = next.iter().sum();
            for (a, v) in rest[..l].iter_mut().zip(next.iter()) {
                *a = v / s;
            }
            self.scale[t] = s;
            log_z += shift + s.ln();
        }
        self.log_z = log_z;
        self.beta[(n - 1) * l..].fill(1.0);
        for t in (0..n - 1).rev() {
            let (head, tail) = self.beta.split_at_mut((t + 1) * l);
            let (b, after) = (&mut head[t * l..], &tail[..l]);
            let kernel = &self.kernel[(t + 1) * l * l..(t + 2) * l * l];
            for (i, bi) in b.iter_mut().enumerate() {
                *bi = 0.0;
                for j in 0..l {
                    *bi += kernel[i * l + j] * after[j];
                }
                *bi /= self.scale[t + 1];
            }
        }
    }

    /// P(yₜ = j | X) into `out` (one entry per label).
    pub fn marginal(&self, t: usize, out: &mut [f64]) {
        let l = self.labels;
        for j in 0..l {
            out[j] = self.alpha[t * l + j] * self.beta[t * l + j];
        }
    }

    /// P(yₜ₋₁ = i, yₜ = j | X) into `out[i·l + j]`, for t ≥ 1.
    pub fn pair_marginal(&self, t: usize, out: &mut [f64]) {
        let l = self.labels;
        let inv = 1.0 / self.scale[t];
        let a = &self.alpha[(t - 1) * l..t * l];
        let k = &self.kernel[t * l * l..(t + 1) * l * l];
        let b = &self.beta[t * l..(t + 1) * l];
        for i in 0..l {
            let ai = a[i] * inv;
            for j in 0..l {
                out[i * l + j] = ai * k[i * l + j] * b[j];
            }
        }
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
    labels: usize,
    /// log qₜ, the filtered log-marginals.
    log_belief: Vec<f64>,
    /// rₜ(i, j); frame 0's is unused.
    weights: Vec<f64>,
    /// ∂loss/∂unary[t][j], flat like the potentials.
    pub unary_gradient: Vec<f64>,
    /// ∂loss/∂pair[t][i][j] (zero at t = 0).
    pub pair_gradient: Vec<f64>,
    /// −Σₜ log P(yₜ | x₁..ₜ) of the last run.
    pub nll: f64,
}

impl FilterLikelihood {
    /// Runs the forward pass and the reverse-mode backward pass.
    pub fn run(&mut self, labels: usize, unary: &[f64], pair: &[f64], y: &[u8]) {
        let n = frames(labels, unary, pair);
        let l = labels;
        assert_eq!(y.len(), n, "one label per frame");
        self.labels = l;
        self.log_belief.resize(n * l, 0.0);
        self.weights.resize(n * l * l, 0.0);
        self.unary_gradient.resize(n * l, 0.0);
        self.pair_gradient.resize(n * l * l, 0.0);
        self.nll = 0.0;
        if n == 0 {
            return;
        }
        let mut nll = 0.0;
        let mut a = [0.0; MAX_LABELS];
        let (mut terms, mut e) = ([0.0; MAX_LABELS], [0.0; MAX_LABELS]);
        for t in 0..n {
            let a = &mut a[..l];
            a.copy_from_slice(&unary[t * l..(t + 1) * l]);
            if t > 0 {
                let p = &pair[t * l * l..(t + 1) * l * l];
                let previous = &self.log_belief[(t - 1) * l..t * l];
                let w = &mut self.weights[t * l * l..(t + 1) * l * l];
                for j in 0..l {
                    for i in 0..l {
                        terms[i] = previous[i] + p[i * l + j];
                    }
                    let terms = &terms[..l];
                    let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    for i in 0..l {
                        e[i] = (terms[i] - m).exp();
                    }
                    let s: f64 = e[..l].iter().sum();
                    for i in 0..l {
                        w[i * l + j] = e[i] / s;
                    }
                    a[j] += m + s.ln();
                }
            }
            let z = log_sum_exp(a);
            for (b, v) in self.log_belief[t * l..(t + 1) * l].iter_mut().zip(a.iter()) {
                *b = v - z;
            }
            nll -= self.log_belief[t * l + y[t] as usize];
        }
        self.nll = nll;
        // Backward: `carried` is ∂loss/∂aₜ from the frames after t.
        let mut carried = [0.0; MAX_LABELS];
        let mut next = [0.0; MAX_LABELS];
        for t in (0..n).rev() {
            let g = &mut self.unary_gradient[t * l..(t + 1) * l];
            for (gj, b) in g.iter_mut().zip(&self.log_belief[t * l..(t + 1) * l]) {
                *gj = b.exp();
            }
            g[y[t] as usize] -= 1.0;
            for i in 0..l {
                g[i] += carried[i];
            }
            let pg = &mut self.pair_gradient[t * l * l..(t + 1) * l * l];
            if t == 0 {
                pg.fill(0.0);
                break;
            }
            let r = &self.weights[t * l * l..(t + 1) * l * l];
            let next = &mut next[..l];
            next.fill(0.0);
            for i in 0..l {
                for j in 0..l {
                    pg[i * l + j] = g[j] * r[i * l + j];
                    next[i] += pg[i * l + j];
                }
            }
            carried[..l].copy_from_slice(next);
        }
    }

    /// P(yₜ = j | x₁..ₜ) into `out`.
    pub fn belief(&self, t: usize, out: &mut [f64]) {
        let l = self.labels;
        for (o, b) in out[..l]
            .iter_mut()
            .zip(&self.log_belief[t * l..(t + 1) * l])
        {
            *o = b.exp();
        }
    }
}

/// The score of one labelling.
pub fn score(labels: usize, unary: &[f64], pair: &[f64], y: &[u8]) -> f64 {
    let l = labels;
    let mut s = 0.0;
    for (t, &yt) in y.iter().enumerate() {
        s += unary[t * l + yt as usize];
        if t > 0 {
            s += pair[t * l * l + y[t - 1] as usize * l + yt as usize];
        }
    }
    s
}

/// The most likely labelling (Viterbi), with its score.
pub fn viterbi(labels: usize, unary: &[f64], pair: &[f64]) -> (Vec<u8>, f64) {
    let n = frames(labels, unary, pair);
    let l = labels;
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let mut delta = [f64::NEG_INFINITY; MAX_LABELS];
    delta[..l].copy_from_slice(&unary[..l]);
    let mut back = vec![0u8; n * l];
    for t in 1..n {
        let p = &pair[t * l * l..(t + 1) * l * l];
        let mut next = [f64::NEG_INFINITY; MAX_LABELS];
        for j in 0..l {
            for i in 0..l {
                let v = delta[i] + p[i * l + j];
                if v > next[j] {
                    next[j] = v;
                    back[t * l + j] = i as u8;
                }
            }
            next[j] += unary[t * l + j];
        }
        delta = next;
    }
    let mut best = 0;
    for j in 1..l {
        if delta[j] > delta[best] {
            best = j;
        }
    }
    let total = delta[best];
    let mut y = vec![0u8; n];
    y[n - 1] = best as u8;
    for t in (1..n).rev() {
        y[t - 1] = back[t * l + y[t] as usize];
    }
    (y, total)
}

/// The causal forward filter: P(yₜ | x₁..ₜ), one frame at a time, allocation-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filter {
    labels: usize,
    belief: [f64; MAX_LABELS],
    started: bool,
}

impl Filter {
    pub fn new(labels: usize) -> Self {
        assert!(
            (1..=MAX_LABELS).contains(&labels),
            "1 to {MAX_LABELS} labels"
        );
        let mut belief = [0.0; MAX_LABELS];
        belief[..labels].fill(1.0 / labels as f64);
        Self {
            labels,
            belief,
            started: false,
        }
    }

    pub fn labels(&self) -> usize {
        self.labels
    }

    /// A filter whose last belief is `belief` (`started`: at least one frame taken).
    pub fn resume(belief: &[f64], started: bool) -> Self {
        let mut f = Self::new(belief.len());
        if started {
            f.belief[..belief.len()].copy_from_slice(belief);
            f.started = true;
        }
        f
    }

    /// Forgets the past (the next frame is treated as the first of a sequence).
    pub fn reset(&mut self) {
        *self = Self::new(self.labels);
    }

    /// Takes one frame's potentials (`pair` ignored on the first frame) and returns the
    /// filtered marginal.
    pub fn step(&mut self, unary: &[f64], pair: &[f64]) -> &[f64] {
        let l = self.labels;
        let mut log_next = [0.0; MAX_LABELS];
        if self.started {
            let mut log_belief = [0.0; MAX_LABELS];
            for i in 0..l {
                log_belief[i] = self.belief[i].ln();
            }
            let mut terms = [0.0; MAX_LABELS];
            for j in 0..l {
                for i in 0..l {
                    terms[i] = log_belief[i] + pair[i * l + j];
                }
                log_next[j] = log_sum_exp(&terms[..l]) + unary[j];
            }
        } else {
            log_next[..l].copy_from_slice(&unary[..l]);
            self.started = true;
        }
        let z = log_sum_exp(&log_next[..l]);
        for j in 0..l {
            self.belief[j] = (log_next[j] - z).exp();
        }
        &self.belief[..l]
    }

    pub fn belief(&self) -> &[f64] {
        &self.belief[..self.labels]
    }

    /// Takes `labels` ≥ today's labels from now on (agents that join a stream): the new
    /// labels held no probability so far.
    pub fn widen(&mut self, labels: usize) {
        assert!(
            (self.labels..=MAX_LABELS).contains(&labels),
            "widen from {} to at most {MAX_LABELS} labels",
            self.labels
        );
        if !self.started {
            *self = Self::new(labels);
            return;
        }
        self.belief[self.labels..labels].fill(0.0);
        self.labels = labels;
    }
}

/// The fixed-lag smoother: after frame t, P(yₜ₋ₗₐ₉ | x₁..ₜ). Allocation-free after
/// construction (ring buffers of `lag + 1` frames).
#[derive(Debug, Clone)]
pub struct FixedLag {
    lag: usize,
    filter: Filter,
    /// Ring of the last lag + 1 frames: filtered beliefs and potentials, flat.
    beliefs: Vec<f64>,
    unaries: Vec<f64>,
    pairs: Vec<f64>,
    seen: usize,
}

impl FixedLag {
    pub fn new(labels: usize, lag: usize) -> Self {
        Self {
            lag,
            filter: Filter::new(labels),
            beliefs: vec![0.0; (lag + 1) * labels],
            unaries: vec![0.0; (lag + 1) * labels],
            pairs: vec![0.0; (lag + 1) * labels * labels],
            seen: 0,
        }
    }

    pub fn lag(&self) -> usize {
        self.lag
    }

    pub fn labels(&self) -> usize {
        self.filter.labels
    }

    pub fn reset(&mut self) {
        self.filter.reset();
        self.seen = 0;
    }

    /// Takes `labels` ≥ today's labels from now on: in the window, the new labels held no
    /// probability and could not have been taken (their potentials are −∞).
    pub fn widen(&mut self, labels: usize) {
        let old = self.labels();
        if labels == old {
            return;
        }
        self.filter.widen(labels);
        let frames = self.lag + 1;
        let mut beliefs = vec![0.0; frames * labels];
        let mut unaries = vec![f64::NEG_INFINITY; frames * labels];
        let mut pairs = vec![0.0; frames * labels * labels];
        for r in 0..frames {
            beliefs[r * labels..r * labels + old]
                .copy_from_slice(&self.beliefs[r * old..(r + 1) * old]);
            unaries[r * labels..r * labels + old]
                .copy_from_slice(&self.unaries[r * old..(r + 1) * old]);
            for i in 0..old {
                let to = r * labels * labels + i * labels;
                let from = r * old * old + i * old;
                pairs[to..to + old].copy_from_slice(&self.pairs[from..from + old]);
            }
        }
        (self.beliefs, self.unaries, self.pairs) = (beliefs, unaries, pairs);
    }

    /// Takes frame t's potentials; writes the smoothed marginal of frame t − lag to `out` and
    /// returns true once that many frames have been seen (false before).
    pub fn step(&mut self, unary: &[f64], pair: &[f64], out: &mut [f64]) -> bool {
        let l = self.labels();
        let slot = self.seen % (self.lag + 1);
        let belief = self.filter.step(unary, pair);
        self.beliefs[slot * l..(slot + 1) * l].copy_from_slice(belief);
        self.unaries[slot * l..(slot + 1) * l].copy_from_slice(&unary[..l]);
        self.pairs[slot * l * l..(slot + 1) * l * l].copy_from_slice(&pair[..l * l]);
        self.seen += 1;
        if self.seen <= self.lag {
            return false;
        }
        self.smooth_back(0, self.lag + 1, out);
        true
    }

    /// After the last frame: the smoothed marginals of the frames still in the window, oldest
    /// first (so every frame gets an answer), one after another in the returned vector.
    pub fn flush(&self) -> Vec<f64> {
        let l = self.labels();
        let n = self.seen.min(self.lag + 1);
        // The frames still owed an answer: the last min(seen, lag) ones.
        let owed = self.seen.min(self.lag);
        let mut out = vec![0.0; owed * l];
        for k in 0..owed {
            self.smooth_back(n - owed + k, n, &mut out[k * l..(k + 1) * l]);
        }
        out
    }

    /// Smoothed marginal of the frame at position `pos` (0 = oldest) among the `n` newest.
    fn smooth_back(&self, pos: usize, n: usize, out: &mut [f64]) {
        let l = self.labels();
        let ring = |k: usize| (self.seen - n + k) % (self.lag + 1);
        // Backward message from the newest frame down to `pos`, in the log domain.
        let mut log_beta = [0.0; MAX_LABELS];
        let mut next = [0.0; MAX_LABELS];
        let mut terms = [0.0; MAX_LABELS];
        for k in ((pos + 1)..n).rev() {
            let r = ring(k);
            let (u, p) = (
                &self.unaries[r * l..(r + 1) * l],
                &self.pairs[r * l * l..(r + 1) * l * l],
            );
            for i in 0..l {
                for j in 0..l {
                    terms[j] = p[i * l + j] + u[j] + log_beta[j];
                }
                next[i] = log_sum_exp(&terms[..l]);
            }
            let z = log_sum_exp(&next[..l]);
            for j in 0..l {
                log_beta[j] = next[j] - z;
            }
        }
        let r = ring(pos);
        let b = &self.beliefs[r * l..(r + 1) * l];
        let mut log_post = [0.0; MAX_LABELS];
        for j in 0..l {
            log_post[j] = b[j].ln() + log_beta[j];
        }
        let z = log_sum_exp(&log_post[..l]);
        for j in 0..l {
            out[j] = (log_post[j] - z).exp();
        }
    }
}
