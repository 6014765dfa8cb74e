//! The training objective: the negative conditional log-likelihood −Σ log P(Y | X; w) (the
//! negation of equation 3, summed over sequences) and its gradient (equation 4), evaluated in
//! batch over an [`ObservationTable`]; or, with [`Likelihood::Filter`], the causal filter's
//! −Σₜ log P(yₜ | x₁..ₜ; w) (see [`crate::inference::PaperFilterLikelihood`]). Either way the
//! likelihood yields a gradient per potential, and the rest below is shared.
//!
//! Per evaluation the weights become raw-value tables (w/σ per column, and for each threshold
//! family the sum of the weights that fire in each bucket), so one frame's potentials cost a
//! small dense product plus one lookup per family; the gradient of a threshold family is a
//! histogram of those per-potential gradients (residuals) by bucket, summed over the buckets where each
//! threshold fires. Sequences are evaluated in parallel.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use seeker_features::{
    Conditioning, FeatureSpace, ObservationTable, Standardization, ThresholdGroup,
};

use crate::inference::{L, Pair, PaperFilterLikelihood, PaperForwardBackward, Unary, score};

/// Cuts `frames` into consecutive sequences of `length` (the last may be shorter).
pub fn split_sequences(frames: usize, length: usize) -> Vec<Range<usize>> {
    let length = length.max(1);
    (0..frames.div_ceil(length))
        .map(|k| k * length..((k + 1) * length).min(frames))
        .collect()
}

/// A column or family's place in the weight vector.
#[derive(Debug, Clone)]
struct DenseColumn {
    first_feature: usize,
    mean: f64,
    /// 1/σ, or 0 for a dead function.
    inv_sigma: f64,
}

#[derive(Debug, Clone)]
struct Threshold {
    first_feature: usize,
    mean: f64,
    inv_sigma: f64,
    above: bool,
    index: usize,
}

#[derive(Debug, Clone)]
struct Group {
    pair: bool,
    buckets: usize,
    thresholds: Vec<Threshold>,
}

/// The objective over a training set.
pub struct Objective<'a> {
    table: &'a ObservationTable,
    /// The table's real-valued columns, column-major (one contiguous run per column), so the
    /// per-sequence products vectorize.
    columns: Vec<Vec<f64>>,
    /// Bucket of every group at every frame, frame-major.
    buckets: Vec<u8>,
    sequences: Vec<Range<usize>>,
    features: usize,
    dense: Vec<DenseColumn>,
    groups: Vec<Group>,
    intercept: Option<usize>,
    transition: Option<usize>,
    negated_pairs: Vec<(usize, usize)>,
    likelihood: Likelihood,
}

/// Which likelihood training maximizes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Likelihood {
    /// The CRF's joint conditional likelihood Σ log P(Y | X) (the paper's eq. 3): right for
    /// Viterbi and forward–backward, which see the whole sequence.
    #[default]
    Joint,
    /// The causal filter's Σₜ log P(yₜ | x₁..ₜ): right for the live classifier, which labels
    /// each frame from the past alone.
    Filter,
}

impl Likelihood {
    pub const ALL: [Likelihood; 2] = [Likelihood::Joint, Likelihood::Filter];

    pub fn name(self) -> &'static str {
        match self {
            Likelihood::Joint => "joint",
            Likelihood::Filter => "filter",
        }
    }
}

impl std::fmt::Display for Likelihood {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Likelihood {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Likelihood::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| format!("expected joint or filter, found {s:?}"))
    }
}

/// What one evaluation's weights become (see the module doc).
struct Effective {
    dense: Vec<Unary>,
    unary_offset: Unary,
    pair_offset: [f64; L * L],
    /// Per group, per bucket: the score added (3 values for state, 9 for pair groups).
    groups: Vec<Vec<[f64; L * L]>>,
}

/// Per-thread sums of one evaluation.
#[derive(Clone)]
struct Sums {
    nll: f64,
    dense: Vec<Unary>,
    residual: Unary,
    pair_residual: [f64; L * L],
    groups: Vec<Vec<[f64; L * L]>>,
}

impl Sums {
    fn new(o: &Objective) -> Self {
        Self {
            nll: 0.0,
            dense: vec![[0.0; L]; o.dense.len()],
            residual: [0.0; L],
            pair_residual: [0.0; L * L],
            groups: o
                .groups
                .iter()
                .map(|g| vec![[0.0; L * L]; g.buckets])
                .collect(),
        }
    }

    fn add(mut self, other: Sums) -> Sums {
        self.nll += other.nll;
        for (a, b) in self.dense.iter_mut().zip(&other.dense) {
            for j in 0..L {
                a[j] += b[j];
            }
        }
        for j in 0..L {
            self.residual[j] += other.residual[j];
        }
        for k in 0..L * L {
            self.pair_residual[k] += other.pair_residual[k];
        }
        for (ga, gb) in self.groups.iter_mut().zip(&other.groups) {
            for (a, b) in ga.iter_mut().zip(gb) {
                for k in 0..L * L {
                    a[k] += b[k];
                }
            }
        }
        self
    }
}

#[derive(Default)]
struct Scratch {
    unary: Vec<Unary>,
    pair: Vec<Pair>,
    fb: PaperForwardBackward,
    filter: PaperFilterLikelihood,
    /// ∂/∂pair per frame, row-major.
    pair_residual: Vec<[f64; L * L]>,
    /// One label's values along the sequence (unary scores, then residuals).
    lanes: [Vec<f64>; L],
}

impl<'a> Objective<'a> {
    /// The objective of `table`'s recordings, each cut into sequences of `sequence_length`,
    /// with weights on functions standardized by `std`.
    pub fn new(
        space: &FeatureSpace,
        table: &'a ObservationTable,
        std: &Standardization,
        sequence_length: usize,
    ) -> Self {
        let obs = space.observations();
        let inv = |o: usize| {
            if std.sigma[o] == 0.0 {
                0.0
            } else {
                1.0 / std.sigma[o]
            }
        };
        let dense = table
            .dense_obs
            .iter()
            .map(|&o| DenseColumn {
                first_feature: obs[o].first_feature,
                mean: std.mean[o],
                inv_sigma: inv(o),
            })
            .collect();
        let groups = table
            .groups
            .iter()
            .map(|g: &ThresholdGroup| {
                let mut thresholds = Vec::new();
                for (above, list) in [(false, &g.at_most), (true, &g.above)] {
                    for (index, &o) in list.iter().enumerate() {
                        thresholds.push(Threshold {
                            first_feature: obs[o].first_feature,
                            mean: std.mean[o],
                            inv_sigma: inv(o),
                            above,
                            index,
                        });
                    }
                }
                Group {
                    pair: g.conditioning == Conditioning::Pair,
                    buckets: g.thresholds + 1,
                    thresholds,
                }
            })
            .collect();
        let cols = table.dense_obs.len();
        let columns = (0..cols)
            .map(|c| table.dense.iter().skip(c).step_by(cols).copied().collect())
            .collect();
        let mut buckets = Vec::with_capacity(table.frames * table.groups.len());
        for t in 0..table.frames {
            buckets.extend(table.groups.iter().map(|g| g.buckets[t]));
        }
        Self {
            table,
            columns,
            buckets,
            sequences: table
                .recordings
                .iter()
                .flat_map(|r| {
                    split_sequences(r.len(), sequence_length)
                        .into_iter()
                        .map(move |s| s.start + r.start..s.end + r.start)
                })
                .collect(),
            features: space.num_features(),
            dense,
            groups,
            intercept: table.intercept.map(|o| obs[o].first_feature),
            transition: table.transition.map(|o| obs[o].first_feature),
            negated_pairs: space.negated_pairs(),
            likelihood: Likelihood::Joint,
        }
    }

    /// The same data under another likelihood.
    pub fn with_likelihood(mut self, likelihood: Likelihood) -> Self {
        self.likelihood = likelihood;
        self
    }

    pub fn likelihood(&self) -> Likelihood {
        self.likelihood
    }

    /// Moves weights off the (d > k) features onto their exact negatives (d ≤ k): see
    /// [`merge_negated_twins`]. The likelihood and its gradient are unchanged.
    pub fn merge_negated_twins(&self, w: &mut [f64]) {
        merge_negated_twins(&self.negated_pairs, w);
    }

    /// The (d > k, d ≤ k) feature pairs that are exact negatives once standardized.
    pub fn negated_pairs(&self) -> &[(usize, usize)] {
        &self.negated_pairs
    }

    pub fn num_features(&self) -> usize {
        self.features
    }

    pub fn frames(&self) -> usize {
        self.table.frames
    }

    pub fn sequences(&self) -> &[Range<usize>] {
        &self.sequences
    }

    fn effective(&self, w: &[f64]) -> Effective {
        let mut unary_offset = [0.0; L];
        let mut pair_offset = [0.0; L * L];
        if let Some(f) = self.intercept {
            unary_offset.copy_from_slice(&w[f..f + L]);
        }
        if let Some(f) = self.transition {
            pair_offset.copy_from_slice(&w[f..f + L * L]);
        }
        let dense = self
            .dense
            .iter()
            .map(|c| {
                let mut e = [0.0; L];
                for j in 0..L {
                    let wj = w[c.first_feature + j];
                    e[j] = wj * c.inv_sigma;
                    unary_offset[j] -= wj * c.mean * c.inv_sigma;
                }
                e
            })
            .collect();
        let groups = self
            .groups
            .iter()
            .map(|g| {
                let n = if g.pair { L * L } else { L };
                let mut table = vec![[0.0; L * L]; g.buckets];
                for th in &g.thresholds {
                    for k in 0..n {
                        let wk = w[th.first_feature + k];
                        if wk == 0.0 {
                            continue;
                        }
                        let raw = wk * th.inv_sigma;
                        let offset = -raw * th.mean;
                        if g.pair {
                            pair_offset[k] += offset;
                        } else {
                            unary_offset[k] += offset;
                        }
                        for (b, row) in table.iter_mut().enumerate() {
                            if ThresholdGroup::fires(th.above, th.index, b) {
                                row[k] += raw;
                            }
                        }
                    }
                }
                table
            })
            .collect();
        Effective {
            dense,
            unary_offset,
            pair_offset,
            groups,
        }
    }

    /// Fills the potentials of frames `range` (a sequence: no pair potentials at its start).
    fn fill_potentials(&self, e: &Effective, range: Range<usize>, scratch: &mut Scratch) {
        let n = range.len();
        for (j, lane) in scratch.lanes.iter_mut().enumerate() {
            lane.clear();
            lane.resize(n, e.unary_offset[j]);
        }
        // Column by column: u_j += w_cj · v_c over the sequence.
        for (column, w) in self.columns.iter().zip(&e.dense) {
            let values = &column[range.clone()];
            for (j, lane) in scratch.lanes.iter_mut().enumerate() {
                let wj = w[j];
                if wj == 0.0 {
                    continue;
                }
                for (u, v) in lane.iter_mut().zip(values) {
                    *u += wj * v;
                }
            }
        }
        let groups = self.groups.len();
        scratch.unary.clear();
        scratch.pair.clear();
        for (k, t) in range.clone().enumerate() {
            let mut u = [
                scratch.lanes[0][k],
                scratch.lanes[1][k],
                scratch.lanes[2][k],
            ];
            let mut p = e.pair_offset;
            let buckets = &self.buckets[t * groups..(t + 1) * groups];
            for ((group, table), &b) in self.groups.iter().zip(&e.groups).zip(buckets) {
                let add = &table[b as usize];
                if group.pair {
                    for q in 0..L * L {
                        p[q] += add[q];
                    }
                } else {
                    for j in 0..L {
                        u[j] += add[j];
                    }
                }
            }
            scratch.unary.push(u);
            scratch.pair.push(if k == 0 {
                [[0.0; L]; L]
            } else {
                [[p[0], p[1], p[2]], [p[3], p[4], p[5]], [p[6], p[7], p[8]]]
            });
        }
    }

    /// Potentials of one sequence under weights `w` (for tests and table-based decoding).
    pub fn potentials(&self, w: &[f64], range: Range<usize>) -> (Vec<Unary>, Vec<Pair>) {
        let e = self.effective(w);
        let mut scratch = Scratch::default();
        self.fill_potentials(&e, range, &mut scratch);
        (scratch.unary, scratch.pair)
    }

    fn sequence_sums(
        &self,
        e: &Effective,
        range: Range<usize>,
        scratch: &mut Scratch,
        sums: &mut Sums,
    ) {
        self.fill_potentials(e, range.clone(), scratch);
        let labels = &self.table.labels[range.clone()];
        // The gradient with respect to the potentials: unary into the lanes, pair per frame
        // (none at a sequence's first frame).
        scratch.pair_residual.clear();
        match self.likelihood {
            Likelihood::Joint => {
                scratch.fb.run(&scratch.unary, &scratch.pair);
                sums.nll += scratch.fb.log_z - score(&scratch.unary, &scratch.pair, labels);
                // Expected minus observed.
                for k in 0..range.len() {
                    let mut d = scratch.fb.marginal(k);
                    d[labels[k] as usize] -= 1.0;
                    for j in 0..L {
                        scratch.lanes[j][k] = d[j];
                    }
                    let mut r = [0.0; L * L];
                    if k > 0 {
                        let m = scratch.fb.pair_marginal(k);
                        for q in 0..L * L {
                            r[q] = m[q / L][q % L];
                        }
                        r[labels[k - 1] as usize * L + labels[k] as usize] -= 1.0;
                    }
                    scratch.pair_residual.push(r);
                }
            }
            Likelihood::Filter => {
                scratch.filter.run(&scratch.unary, &scratch.pair, labels);
                sums.nll += scratch.filter.nll;
                for k in 0..range.len() {
                    let d = scratch.filter.unary_gradient()[k];
                    for j in 0..L {
                        scratch.lanes[j][k] = d[j];
                    }
                    let m = &scratch.filter.pair_gradient()[k];
                    scratch
                        .pair_residual
                        .push(std::array::from_fn(|q| m[q / L][q % L]));
                }
            }
        }
        // The threshold families' histograms of the residuals by bucket.
        let groups = self.groups.len();
        for (k, t) in range.clone().enumerate() {
            let d: Unary = std::array::from_fn(|j| scratch.lanes[j][k]);
            for j in 0..L {
                sums.residual[j] += d[j];
            }
            let r = &scratch.pair_residual[k];
            if k > 0 {
                for q in 0..L * L {
                    sums.pair_residual[q] += r[q];
                }
            }
            let buckets = &self.buckets[t * groups..(t + 1) * groups];
            for ((group, h), &b) in self.groups.iter().zip(sums.groups.iter_mut()).zip(buckets) {
                let h = &mut h[b as usize];
                if group.pair {
                    if k > 0 {
                        for q in 0..L * L {
                            h[q] += r[q];
                        }
                    }
                } else {
                    for j in 0..L {
                        h[j] += d[j];
                    }
                }
            }
        }
        // Σₜ vₜ·dₜ per column and label.
        for (column, acc) in self.columns.iter().zip(sums.dense.iter_mut()) {
            let values = &column[range.clone()];
            for j in 0..L {
                acc[j] += values
                    .iter()
                    .zip(&scratch.lanes[j])
                    .map(|(v, d)| v * d)
                    .sum::<f64>();
            }
        }
    }

    /// The negative log-likelihood at `w`, its gradient written to `grad`.
    pub fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        assert_eq!(w.len(), self.features, "weight vector of the wrong length");
        assert_eq!(
            grad.len(),
            self.features,
            "gradient vector of the wrong length"
        );
        let e = self.effective(w);
        // Chunks of sequences, so each thread reuses its buffers.
        // One sum per sequence, added in sequence order: the result does not depend on how
        // many threads ran it, so a seed gives the same model on any machine.
        let per_sequence: Vec<Sums> = self
            .sequences
            .par_iter()
            .map_init(Scratch::default, |scratch, r| {
                let mut sums = Sums::new(self);
                self.sequence_sums(&e, r.clone(), scratch, &mut sums);
                sums
            })
            .collect();
        let sums = per_sequence.into_iter().fold(Sums::new(self), Sums::add);

        grad.fill(0.0);
        if let Some(f) = self.intercept {
            grad[f..f + L].copy_from_slice(&sums.residual);
        }
        if let Some(f) = self.transition {
            grad[f..f + L * L].copy_from_slice(&sums.pair_residual);
        }
        for (c, col) in self.dense.iter().enumerate() {
            for j in 0..L {
                grad[col.first_feature + j] =
                    (sums.dense[c][j] - col.mean * sums.residual[j]) * col.inv_sigma;
            }
        }
        for (g, group) in self.groups.iter().enumerate() {
            let n = if group.pair { L * L } else { L };
            let total: &[f64] = if group.pair {
                &sums.pair_residual
            } else {
                &sums.residual
            };
            for th in &group.thresholds {
                for k in 0..n {
                    let raw: f64 = sums.groups[g]
                        .iter()
                        .enumerate()
                        .filter(|&(b, _)| ThresholdGroup::fires(th.above, th.index, b))
                        .map(|(_, h)| h[k])
                        .sum();
                    grad[th.first_feature + k] = (raw - th.mean * total[k]) * th.inv_sigma;
                }
            }
        }
        sums.nll
    }

    /// The negative log-likelihood alone.
    pub fn value(&self, w: &[f64]) -> f64 {
        let mut g = vec![0.0; self.features];
        self.value_and_gradient(w, &mut g)
    }
}

/// Moves every weight of a (d > k) feature onto its (d ≤ k) twin, negated (see
/// [`FeatureSpace::negated_pairs`](seeker_features::FeatureSpace::negated_pairs)): the same
/// predictions and an ℓ1 penalty no larger, with half the distance functions to compute. An ℓ1
/// fit splits the weight between the two, as the pair is exactly collinear.
pub fn merge_negated_twins(pairs: &[(usize, usize)], w: &mut [f64]) {
    for &(above, at_most) in pairs {
        if w[above] != 0.0 {
            w[at_most] -= w[above];
            w[above] = 0.0;
        }
    }
}
