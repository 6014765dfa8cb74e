//! The agent model: a linear-chain CRF whose labels are a frame's agent slots ("slot i holds
//! the role"), scored by one weight vector applied to features relative to each agent
//! ([`seeker_features::agent`]). The weights are tied across agents, so the model's size does
//! not depend on how many there are, one model labels games of any size up to
//! [`MAX_AGENTS`](seeker_frames::MAX_AGENTS), and relabelling the slots relabels the
//! marginals.
//!
//! Potentials at frame t: unary[i] = w_u · φ_u(i) for a present agent and −∞ for an absent one
//! (it cannot hold the role); pair[j][i] = w_p · φ_p(j → i) for a change of holder and
//! w_s · φ_s(j) for the holder staying. Inference is [`crate::chain`]'s, O(T·N²).

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use seeker_features::agent::{
    AgentExtractor, AgentFeatures, AgentView, PAIR_NAMES, STAY_NAMES, UNARY_NAMES,
};
use seeker_features::agent_catalog::{AgentCatalog, CatalogExtractor};
use seeker_features::space::plan::{PlanExtractor, Selection};
use seeker_frames::{LABEL_UNKNOWN, MAX_AGENTS, TrackFrame};

use crate::ModelError;
use crate::chain::{self, FilterLikelihood, ForwardBackward};
use crate::objective::Likelihood;
use crate::train::Loss;

pub const UNARY: usize = UNARY_NAMES.len();
pub const PAIR: usize = PAIR_NAMES.len();
pub const STAY: usize = STAY_NAMES.len();
/// Weights of a hand-written catalog's model: unary, then transition, then staying.
pub const WEIGHTS: usize = UNARY + PAIR + STAY;

/// The name of weight k of a hand-written `catalog`'s model (a ball catalog names fewer switch
/// and staying bits than the layout holds: the rest are `unused`).
pub fn weight_name(catalog: AgentCatalog, k: usize) -> String {
    let (unary, pair, stay) = catalog.names();
    let name =
        |names: &[&str], k: usize| names.get(k).map_or(format!("unused{k}"), |n| n.to_string());
    if k < UNARY {
        format!("agent:{}", name(unary, k))
    } else if k < UNARY + PAIR {
        format!("switch:{}", name(pair, k - UNARY))
    } else {
        format!("stay:{}", name(stay, k - UNARY - PAIR))
    }
}

#[inline]
fn sum_bits(bits: u64, w: &[f64]) -> f64 {
    let mut s = 0.0;
    let mut b = bits;
    while b != 0 {
        let k = b.trailing_zeros() as usize;
        s += w[k];
        b &= b - 1;
    }
    s
}

/// Adds `v` to `grad[k]` for every bit k of `bits`.
fn add_bits(bits: u64, v: f64, grad: &mut [f64]) {
    let mut b = bits;
    while b != 0 {
        let k = b.trailing_zeros() as usize;
        grad[k] += v;
        b &= b - 1;
    }
}

/// A model's weights by family, in the order a model file lays them out: unary, pair, stay,
/// then (a generated space's only) enter and leave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockWeights<'a> {
    pub unary: &'a [f64],
    pub pair: &'a [f64],
    pub stay: &'a [f64],
    pub enter: &'a [f64],
    pub leave: &'a [f64],
}

impl<'a> BlockWeights<'a> {
    /// A hand-written catalog's 22 unary, 9 switch and 5 staying weights.
    pub fn catalog(w: &'a [f64]) -> Self {
        Self::of_sizes(w, [UNARY, PAIR, STAY, 0, 0])
    }

    /// `w` cut into families of these sizes (unary, pair, stay, enter, leave).
    pub fn of_sizes(w: &'a [f64], sizes: [usize; 5]) -> Self {
        let mut rest = w;
        let mut take = |n: usize| {
            let (head, tail) = rest.split_at(n);
            rest = tail;
            head
        };
        Self {
            unary: take(sizes[0]),
            pair: take(sizes[1]),
            stay: take(sizes[2]),
            enter: take(sizes[3]),
            leave: take(sizes[4]),
        }
    }
}

/// One frame's potentials over `labels` slots (≥ the frame's agents; the rest are absent):
/// `unary[i]`, `pair[j·labels + i]`. A frame with no agent present says nothing: its unary
/// potentials are all 0.
pub fn frame_potentials(
    w: BlockWeights<'_>,
    f: &impl AgentView,
    labels: usize,
    unary: &mut [f64],
    pair: &mut [f64],
) {
    frame_unary(w, f, labels, unary);
    frame_pairs(w, f, labels, pair);
}

/// One frame's pair potentials over `labels` slots, `pair[j·labels + i]` (what
/// [`frame_potentials`] writes into `pair`): a change j → i scores what j says alone (leave),
/// what i says alone (enter) and what the two say together (pair); staying scores stay.
pub fn frame_pairs(w: BlockWeights<'_>, f: &impl AgentView, labels: usize, pair: &mut [f64]) {
    let n = f.agents().min(labels);
    let mut enter = [0.0; chain::MAX_LABELS];
    if !w.enter.is_empty() {
        for (i, e) in enter[..n].iter_mut().enumerate() {
            *e = sum_bits(f.enter(i), w.enter);
        }
    }
    fill_pairs(
        f,
        labels,
        pair,
        0.0,
        |j| sum_bits(f.stay(j), w.stay),
        |j| {
            if w.leave.is_empty() {
                0.0
            } else {
                sum_bits(f.leave(j), w.leave)
            }
        },
        |leave, j, row| {
            for ((p, &bits), e) in row.iter_mut().zip(f.pair_row(j)).zip(&enter) {
                *p = leave + e + sum_bits(u64::from(bits), w.pair);
            }
        },
    );
}

/// Fills `out[j·labels + i]` over a frame's slots: `switch(row(j), j, line)` writes the
/// changes from j into the frame's slots of j's line, `stay(j)` then takes the diagonal, and
/// `none` is written where holder j is absent or beyond the frame (the row is never taken: its
/// belief is 0) and for i beyond the frame.
fn fill_pairs(
    f: &impl AgentView,
    labels: usize,
    out: &mut [f64],
    none: f64,
    stay: impl Fn(usize) -> f64,
    row: impl Fn(usize) -> f64,
    switch: impl Fn(f64, usize, &mut [f64]),
) {
    let n = f.agents().min(labels);
    for j in 0..labels {
        let line = &mut out[j * labels..(j + 1) * labels];
        if j >= n || f.unary(j).is_none() {
            line.fill(none);
            continue;
        }
        let r = row(j);
        // The frame's slots, then the diagonal over its switch, then the slots beyond: no
        // branch per pair (the classifier's inner loop at 22 agents).
        let (frame, beyond) = line.split_at_mut(n);
        switch(r, j, frame);
        frame[j] = stay(j);
        beyond.fill(none);
    }
}

/// exp(w · bits) of one family: a table of every pattern where the family has at most
/// [`WHOLE_TABLE_BITS`] bits (one lookup), else one table of 256 products per byte of its bits
/// (a product of a few lookups); no exp is taken per slot or per pair at run time.
#[derive(Debug, Clone, PartialEq)]
struct ExpTable {
    whole: Vec<f64>,
    bytes: Vec<[f64; 256]>,
}

/// The most bits a family's exponentials are tabled for whole (8 KB).
const WHOLE_TABLE_BITS: usize = 10;

impl ExpTable {
    fn new(w: &[f64]) -> Self {
        if w.len() <= WHOLE_TABLE_BITS {
            return Self {
                whole: (0..1u64 << w.len()).map(|b| sum_bits(b, w).exp()).collect(),
                bytes: Vec::new(),
            };
        }
        let bytes = w
            .chunks(8)
            .map(|chunk| {
                std::array::from_fn(|pattern| {
                    let mut s = 0.0;
                    for (k, v) in chunk.iter().enumerate() {
                        if pattern >> k & 1 == 1 {
                            s += v;
                        }
                    }
                    f64::exp(s)
                })
            })
            .collect();
        Self {
            whole: Vec::new(),
            bytes,
        }
    }

    fn is_empty(&self) -> bool {
        self.bytes.is_empty() && self.whole.len() <= 1
    }

    /// `out[i] = scale · factor[i] · exp(w · bits[i])` along a row, the table's kind chosen
    /// once for the row.
    #[inline]
    fn exp_row(&self, scale: f64, factor: &[f64], bits: &[u32], out: &mut [f64]) {
        let cells = out.iter_mut().zip(factor).zip(bits);
        if self.whole.is_empty() {
            for ((p, e), &b) in cells {
                *p = scale * e * self.exp(u64::from(b));
            }
        } else {
            let whole = &self.whole[..];
            for ((p, e), &b) in cells {
                *p = scale * e * whole[b as usize];
            }
        }
    }

    #[inline]
    fn exp(&self, bits: u64) -> f64 {
        if !self.whole.is_empty() {
            return self.whole[bits as usize];
        }
        let mut e = 1.0;
        let mut b = bits;
        let mut k = 0;
        while b != 0 {
            let byte = (b & 0xff) as usize;
            if byte != 0 {
                e *= self.bytes[k][byte];
            }
            b >>= 8;
            k += 1;
        }
        e
    }
}

/// exp of the transition potentials, by their families' bits: the causal filter's transition
/// matrix at no exp per pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Transitions {
    pair: ExpTable,
    stay: ExpTable,
    enter: ExpTable,
    leave: ExpTable,
    /// The largest |pair potential| any bits can give.
    bound: f64,
}

/// The largest |pair potential| the probability-space filter takes: e^±230 keeps every
/// product it forms far from underflow and overflow, so it is the log-space filter's answer
/// to rounding. A model beyond it (no trained one comes near: they stay within ±60) is
/// filtered in logs.
pub const EXP_SAFE_POTENTIAL: f64 = 230.0;

impl Transitions {
    pub fn new(w: BlockWeights<'_>) -> Self {
        // The most any bits can add up to, either way.
        let reach = |w: &[f64]| {
            let up: f64 = w.iter().filter(|v| **v > 0.0).sum();
            let down: f64 = w.iter().filter(|v| **v < 0.0).sum();
            up.max(-down)
        };
        Self {
            pair: ExpTable::new(w.pair),
            stay: ExpTable::new(w.stay),
            enter: ExpTable::new(w.enter),
            leave: ExpTable::new(w.leave),
            bound: reach(w.stay).max(reach(w.pair) + reach(w.enter) + reach(w.leave)),
        }
    }

    /// Whether every transition potential is within ±[`EXP_SAFE_POTENTIAL`].
    pub fn exp_safe(&self) -> bool {
        self.bound <= EXP_SAFE_POTENTIAL
    }

    /// One frame's exp(pair potentials) over `labels` slots, `out[j·labels + i]`: what
    /// [`frame_potentials`] writes into `pair`, exponentiated.
    pub fn frame(&self, f: &impl AgentView, labels: usize, out: &mut [f64]) {
        let n = f.agents().min(labels);
        let mut enter = [1.0; chain::MAX_LABELS];
        if !self.enter.is_empty() {
            for (i, e) in enter[..n].iter_mut().enumerate() {
                *e = self.enter.exp(f.enter(i));
            }
        }
        fill_pairs(
            f,
            labels,
            out,
            1.0,
            |j| self.stay.exp(f.stay(j)),
            |j| {
                if self.leave.is_empty() {
                    1.0
                } else {
                    self.leave.exp(f.leave(j))
                }
            },
            |leave, j, row| self.pair.exp_row(leave, &enter, f.pair_row(j), row),
        );
    }
}

/// One frame's unary potentials over `labels` slots (what [`frame_potentials`] writes into
/// `unary`).
pub fn frame_unary(w: BlockWeights<'_>, f: &impl AgentView, labels: usize, unary: &mut [f64]) {
    let wu = w.unary;
    let n = f.agents();
    let any = f.any_present();
    for (i, u) in unary[..labels].iter_mut().enumerate() {
        *u = match (i < n).then(|| f.unary(i)).flatten() {
            Some(bits) => sum_bits(bits, wu),
            None if any => f64::NEG_INFINITY,
            None => 0.0,
        };
    }
}

/// The agent model's causal filter, in probability space over exponentiated potentials
/// ([`Transitions`]): P(yₜ = i | x₁..ₜ) ∝ e^{unary[i]} Σⱼ P(yₜ₋₁ = j | x₁..ₜ₋₁) e^{pair[j][i]}.
/// The live classifier and [`AgentModel::marginals`] both run it. Where the products would
/// underflow it takes [`chain::Filter`]'s log-space step instead.
#[derive(Debug, Clone)]
pub struct AgentFilter {
    labels: usize,
    belief: [f64; chain::MAX_LABELS],
    started: bool,
    /// The model's transitions are not [`Transitions::exp_safe`]: every step in logs.
    in_logs: bool,
}

impl AgentFilter {
    pub fn new(labels: usize, transitions: &Transitions) -> Self {
        assert!((1..=chain::MAX_LABELS).contains(&labels));
        let mut belief = [0.0; chain::MAX_LABELS];
        belief[..labels].fill(1.0 / labels as f64);
        Self {
            labels,
            belief,
            started: false,
            in_logs: !transitions.exp_safe(),
        }
    }

    pub fn labels(&self) -> usize {
        self.labels
    }

    /// As [`chain::Filter::widen`]: the new labels held no probability so far.
    pub fn widen(&mut self, labels: usize) {
        assert!((self.labels..=chain::MAX_LABELS).contains(&labels));
        if !self.started {
            self.belief[..labels].fill(1.0 / labels as f64);
        } else {
            self.belief[self.labels..labels].fill(0.0);
        }
        self.labels = labels;
    }

    /// One frame: its unary potentials (log) and exp(pair potentials) (`transitions`, ignored
    /// on the first frame); returns the filtered marginal. `log_pairs` writes the pair
    /// potentials themselves, asked for only where the exponentials underflow.
    pub fn step(
        &mut self,
        unary: &[f64],
        transitions: &[f64],
        log_pairs: impl FnOnce(&mut [f64]),
    ) -> &[f64] {
        if self.in_logs {
            return self.step_in_logs(unary, log_pairs);
        }
        let l = self.labels;
        let top = unary[..l].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut next = [0.0; chain::MAX_LABELS];
        let mut z = 0.0;
        for i in 0..l {
            let mut inflow = 1.0;
            if self.started {
                inflow = 0.0;
                for j in 0..l {
                    inflow += self.belief[j] * transitions[j * l + i];
                }
            }
            next[i] = (unary[i] - top).exp() * inflow;
            z += next[i];
        }
        if !(z > 0.0 && z.is_finite()) {
            return self.step_in_logs(unary, log_pairs);
        }
        for i in 0..l {
            self.belief[i] = next[i] / z;
        }
        self.started = true;
        &self.belief[..l]
    }

    fn step_in_logs(&mut self, unary: &[f64], log_pairs: impl FnOnce(&mut [f64])) -> &[f64] {
        let l = self.labels;
        let mut log_pair = [0.0; chain::MAX_LABELS * chain::MAX_LABELS];
        log_pairs(&mut log_pair[..l * l]);
        let mut filter = chain::Filter::resume(&self.belief[..l], self.started);
        let belief = filter.step(&unary[..l], &log_pair[..l * l]);
        self.belief[..l].copy_from_slice(belief);
        self.started = true;
        &self.belief[..l]
    }
}

/// Labelled frames as the agent model trains on them: each frame's features, the label, and
/// the sequences (consecutive frames of one recording, each as wide as its widest frame).
#[derive(Debug, Clone, Default)]
pub struct AgentData {
    pub features: Vec<AgentFeatures>,
    pub labels: Vec<u8>,
    pub sequences: Vec<Range<usize>>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentDataError {
    #[error(
        "recording {recording}, frame {index} (seq {seq}): no label; training needs labelled frames"
    )]
    Unlabelled {
        recording: usize,
        index: usize,
        seq: u64,
    },
    #[error(
        "recording {recording}, frame {index} (seq {seq}): the label is slot {label}, which is absent (or beyond the frame's {agents} slots)"
    )]
    AbsentHolder {
        recording: usize,
        index: usize,
        seq: u64,
        label: u8,
        agents: usize,
    },
    #[error("no frame has a label the {catalog} task holds: nothing to train on")]
    NoLabels { catalog: AgentCatalog },
    #[error(
        "recording {recording}, frame {index}: label {label} is none of the {catalog} task's (team: home 0, away 1 or none; holder: an agent or none)"
    )]
    NotOfTask {
        catalog: AgentCatalog,
        recording: usize,
        index: usize,
        label: u8,
    },
}

/// The runs of consecutive frames whose label `catalog` holds, as (features, slots): what a
/// ball game's training reads (its labels come and go).
pub fn labelled_runs(
    catalog: AgentCatalog,
    features: &[AgentFeatures],
    frames: &[TrackFrame],
) -> Vec<(Vec<AgentFeatures>, Vec<u8>)> {
    let mut runs = Vec::new();
    let (mut run, mut labels) = (Vec::new(), Vec::new());
    for (f, frame) in features.iter().zip(frames) {
        match catalog.slot_of_label(frame.header.truth_label) {
            Some(slot) => {
                run.push(f.clone());
                labels.push(slot);
            }
            None if !run.is_empty() => {
                runs.push((std::mem::take(&mut run), std::mem::take(&mut labels)));
            }
            None => {}
        }
    }
    if !run.is_empty() {
        runs.push((run, labels));
    }
    runs
}

impl AgentData {
    /// The features of every frame of `recordings` (each its own stream), cut into sequences
    /// of at most `length` frames.
    pub fn new(recordings: &[&[TrackFrame]], length: usize) -> Result<Self, AgentDataError> {
        let mut data = AgentData::default();
        for (recording, frames) in recordings.iter().enumerate() {
            let mut extractor = AgentExtractor::new();
            let start = data.features.len();
            for (index, f) in frames.iter().enumerate() {
                let label = f.header.truth_label;
                let seq = f.header.seq;
                if label == LABEL_UNKNOWN {
                    return Err(AgentDataError::Unlabelled {
                        recording,
                        index,
                        seq,
                    });
                }
                let features = extractor.process(f);
                if !features
                    .unary
                    .get(label as usize)
                    .is_some_and(Option::is_some)
                {
                    return Err(AgentDataError::AbsentHolder {
                        recording,
                        index,
                        seq,
                        label,
                        agents: features.agents,
                    });
                }
                data.features.push(features);
                data.labels.push(label);
            }
            data.sequences.extend(
                crate::split_sequences(frames.len(), length)
                    .into_iter()
                    .map(|r| start + r.start..start + r.end),
            );
        }
        Ok(data)
    }

    /// The features of `catalog` of every frame of `recordings` (each its own stream, the
    /// features made over all of it), trained on the runs of frames whose label is known and
    /// one the task holds, each cut into sequences of at most `length` frames. The tag
    /// catalog is [`AgentData::new`]: every frame must be labelled.
    pub fn for_catalog(
        catalog: AgentCatalog,
        recordings: &[&[TrackFrame]],
        length: usize,
    ) -> Result<Self, AgentDataError> {
        if catalog == AgentCatalog::Tag {
            return Self::new(recordings, length);
        }
        let mut runs = Vec::new();
        for (recording, frames) in recordings.iter().enumerate() {
            // A known label the task cannot hold is another task's data, not a gap.
            if let Some((index, f)) = frames.iter().enumerate().find(|(_, f)| {
                f.header.truth_label != LABEL_UNKNOWN
                    && catalog.slot_of_label(f.header.truth_label).is_none()
            }) {
                return Err(AgentDataError::NotOfTask {
                    catalog,
                    recording,
                    index,
                    label: f.header.truth_label,
                });
            }
            let mut extractor = catalog.extractor();
            let features: Vec<AgentFeatures> =
                frames.iter().map(|f| extractor.process(f)).collect();
            runs.extend(labelled_runs(catalog, &features, frames));
        }
        if runs.is_empty() {
            return Err(AgentDataError::NoLabels { catalog });
        }
        Self::from_features(runs, length)
    }

    /// Labelled features made elsewhere (another extractor of the same bit layout), one
    /// stream per entry, each cut into sequences of at most `length` frames. Every label must
    /// name a present slot.
    pub fn from_features(
        streams: Vec<(Vec<AgentFeatures>, Vec<u8>)>,
        length: usize,
    ) -> Result<Self, AgentDataError> {
        let mut data = AgentData::default();
        for (recording, (features, labels)) in streams.into_iter().enumerate() {
            let start = data.features.len();
            for (index, (f, &label)) in features.iter().zip(&labels).enumerate() {
                if !f.unary.get(label as usize).is_some_and(Option::is_some) {
                    return Err(AgentDataError::AbsentHolder {
                        recording,
                        index,
                        seq: index as u64,
                        label,
                        agents: f.agents,
                    });
                }
            }
            let frames = features.len().min(labels.len());
            data.features.extend(features.into_iter().take(frames));
            data.labels.extend(labels.into_iter().take(frames));
            data.sequences.extend(
                crate::split_sequences(frames, length)
                    .into_iter()
                    .map(|r| start + r.start..start + r.end),
            );
        }
        Ok(data)
    }

    pub fn frames(&self) -> usize {
        self.labels.len()
    }

    fn labels_of(&self, seq: &Range<usize>) -> usize {
        self.features[seq.clone()]
            .iter()
            .map(|f| f.agents)
            .max()
            .unwrap_or(1)
            .max(1)
    }
}

/// Flat potentials of a sequence of frames over `labels` slots.
pub fn sequence_potentials(
    w: BlockWeights<'_>,
    frames: &[AgentFeatures],
    labels: usize,
    unary: &mut Vec<f64>,
    pair: &mut Vec<f64>,
) {
    unary.resize(frames.len() * labels, 0.0);
    pair.resize(frames.len() * labels * labels, 0.0);
    for (t, f) in frames.iter().enumerate() {
        frame_potentials(
            w,
            f,
            labels,
            &mut unary[t * labels..(t + 1) * labels],
            &mut pair[t * labels * labels..(t + 1) * labels * labels],
        );
    }
}

/// −log-likelihood of the agent model over [`AgentData`] (joint or the filter's), and its
/// gradient: the [`Loss`] every trainer takes.
pub struct AgentObjective<'a> {
    pub data: &'a AgentData,
    pub likelihood: Likelihood,
}

#[derive(Default)]
struct Scratch {
    unary: Vec<f64>,
    pair: Vec<f64>,
    fb: ForwardBackward,
    filter: FilterLikelihood,
    marginal: Vec<f64>,
    pair_marginal: Vec<f64>,
}

impl AgentObjective<'_> {
    /// Adds the gradient of one potential, ∂loss/∂unary[t][i] = `d`, to the weights' gradient.
    fn unary_gradient(f: &AgentFeatures, i: usize, d: f64, grad: &mut [f64]) {
        if let Some(Some(bits)) = f.unary.get(i) {
            add_bits(*bits, d, &mut grad[..UNARY]);
        }
    }

    fn pair_gradient(f: &AgentFeatures, j: usize, i: usize, d: f64, grad: &mut [f64]) {
        let n = f.agents;
        if i >= n || j >= n {
            return;
        }
        if i == j {
            add_bits(f.stay[j], d, &mut grad[UNARY + PAIR..]);
        } else {
            add_bits(
                u64::from(f.pair[j * n + i]),
                d,
                &mut grad[UNARY..UNARY + PAIR],
            );
        }
    }

    fn sequence(&self, w: &[f64], seq: &Range<usize>, s: &mut Scratch, grad: &mut [f64]) -> f64 {
        let l = self.data.labels_of(seq);
        let frames = &self.data.features[seq.clone()];
        let y = &self.data.labels[seq.clone()];
        sequence_potentials(
            BlockWeights::catalog(w),
            frames,
            l,
            &mut s.unary,
            &mut s.pair,
        );
        match self.likelihood {
            Likelihood::Joint => {
                s.fb.run(l, &s.unary, &s.pair);
                let nll = s.fb.log_z - chain::score(l, &s.unary, &s.pair, y);
                s.marginal.resize(l, 0.0);
                s.pair_marginal.resize(l * l, 0.0);
                for (t, f) in frames.iter().enumerate() {
                    s.fb.marginal(t, &mut s.marginal);
                    for i in 0..l {
                        let d = s.marginal[i] - f64::from(u8::from(y[t] as usize == i));
                        Self::unary_gradient(f, i, d, grad);
                    }
                    if t == 0 {
                        continue;
                    }
                    s.fb.pair_marginal(t, &mut s.pair_marginal);
                    for j in 0..l {
                        for i in 0..l {
                            let observed = y[t - 1] as usize == j && y[t] as usize == i;
                            let d = s.pair_marginal[j * l + i] - f64::from(u8::from(observed));
                            Self::pair_gradient(f, j, i, d, grad);
                        }
                    }
                }
                nll
            }
            Likelihood::Filter => {
                s.filter.run(l, &s.unary, &s.pair, y);
                for (t, f) in frames.iter().enumerate() {
                    for i in 0..l {
                        Self::unary_gradient(f, i, s.filter.unary_gradient[t * l + i], grad);
                    }
                    if t == 0 {
                        continue;
                    }
                    for j in 0..l {
                        for i in 0..l {
                            let d = s.filter.pair_gradient[t * l * l + j * l + i];
                            Self::pair_gradient(f, j, i, d, grad);
                        }
                    }
                }
                s.filter.nll
            }
        }
    }
}

impl Loss for AgentObjective<'_> {
    fn num_features(&self) -> usize {
        WEIGHTS
    }

    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        // Each sequence on its own, then summed in order: the same sum whatever the threads
        // did, so the same data train the same model on any machine.
        let parts: Vec<(f64, [f64; WEIGHTS])> = self
            .data
            .sequences
            .par_iter()
            .map_init(Scratch::default, |s, seq| {
                let mut g = [0.0; WEIGHTS];
                let v = self.sequence(w, seq, s, &mut g);
                (v, g)
            })
            .collect();
        grad.fill(0.0);
        let mut nll = 0.0;
        for (v, g) in &parts {
            nll += v;
            for (x, y) in grad.iter_mut().zip(g) {
                *x += y;
            }
        }
        nll
    }
}

/// A trained agent model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentModel {
    /// The identity of the features the weights refer to, which names the task too
    /// ([`AgentModel::catalog`]): a hand-written catalog's [`AgentCatalog::fingerprint`], or
    /// the selection's [`Selection::fingerprint`]. Every feature frame carries it.
    pub catalog_fingerprint: u64,
    pub weights: Vec<f64>,
    pub training: crate::TrainingInfo,
    /// The candidates selected from a generated space, in weight order; `None` for a
    /// hand-written catalog's model (22 unary, 9 switch, 5 staying weights).
    pub selection: Option<Selection>,
}

/// How to label a recording: the causal filter, a fixed lag, or Viterbi.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgentDecoder {
    Filter,
    Lag(usize),
    Viterbi,
}

impl AgentModel {
    /// A model of this build's tag catalog.
    pub fn new(weights: Vec<f64>, training: crate::TrainingInfo) -> Self {
        Self::of_catalog(AgentCatalog::Tag, weights, training)
    }

    /// A model of this build's hand-written `catalog`.
    pub fn of_catalog(
        catalog: AgentCatalog,
        weights: Vec<f64>,
        training: crate::TrainingInfo,
    ) -> Self {
        Self {
            catalog_fingerprint: catalog.fingerprint(),
            weights,
            training,
            selection: None,
        }
    }

    /// A model of the candidates `selection` names, `weights` in its order.
    pub fn of_selection(
        selection: Selection,
        weights: Vec<f64>,
        training: crate::TrainingInfo,
    ) -> Self {
        Self {
            catalog_fingerprint: selection.fingerprint(),
            weights,
            training,
            selection: Some(selection),
        }
    }

    /// The task its slots stand for: the selection's, or the catalog its fingerprint names
    /// (tag where it names none of this build's, which [`AgentModel::check`] refuses).
    pub fn catalog(&self) -> AgentCatalog {
        match &self.selection {
            Some(s) => s.spec.task,
            None => AgentCatalog::of_fingerprint(self.catalog_fingerprint).unwrap_or_default(),
        }
    }

    /// The sizes of its weight families (unary, pair, stay, enter, leave).
    pub fn sizes(&self) -> [usize; 5] {
        match &self.selection {
            Some(s) => s.sizes(),
            None => [UNARY, PAIR, STAY, 0, 0],
        }
    }

    /// Its weights by family.
    pub fn block_weights(&self) -> BlockWeights<'_> {
        BlockWeights::of_sizes(&self.weights, self.sizes())
    }

    /// The name of weight k.
    pub fn weight_name(&self, k: usize) -> String {
        match &self.selection {
            Some(s) => s
                .names()
                .get(k)
                .cloned()
                .unwrap_or_else(|| format!("unused{k}")),
            None => weight_name(self.catalog(), k),
        }
    }

    /// A fresh extractor of the model's features (one per stream). The model is checked
    /// ([`AgentModel::check`]: every model read from a file is).
    pub fn extractor(&self) -> CatalogExtractor {
        match &self.selection {
            Some(s) => CatalogExtractor::Selected(Box::new(
                PlanExtractor::new(s).expect("a checked model's selection resolves"),
            )),
            None => self.catalog().extractor(),
        }
    }

    /// Observation functions its features evaluate on a frame of `agents` agents.
    pub fn functions(&self, agents: usize) -> usize {
        match &self.selection {
            Some(s) => PlanExtractor::new(s).map_or(0, |p| p.functions(agents)),
            None => self.catalog().functions(self.catalog().slots(agents)),
        }
    }

    /// Checks the model against this build's catalogs and spaces.
    pub fn check(&self) -> Result<(), ModelError> {
        let expected = match &self.selection {
            Some(s) => {
                s.resolve().map_err(|e| ModelError::Selection {
                    detail: e.to_string(),
                })?;
                let ours = s.fingerprint();
                if self.catalog_fingerprint != ours {
                    return Err(ModelError::CatalogMismatch {
                        model: self.catalog_fingerprint,
                        ours,
                        layout: "agent",
                    });
                }
                s.len()
            }
            None => {
                let ours = self.catalog().fingerprint();
                if self.catalog_fingerprint != ours {
                    return Err(ModelError::CatalogMismatch {
                        model: self.catalog_fingerprint,
                        ours,
                        layout: "agent",
                    });
                }
                WEIGHTS
            }
        };
        if self.weights.len() != expected {
            return Err(ModelError::WeightCount {
                found: self.weights.len(),
                expected,
                layout: "agent",
            });
        }
        if let Some(k) = self.weights.iter().position(|w| !w.is_finite()) {
            return Err(ModelError::NonFiniteWeight {
                name: self.weight_name(k),
            });
        }
        Ok(())
    }

    /// Weights that are not zero.
    pub fn active_features(&self) -> usize {
        self.weights.iter().filter(|w| **w != 0.0).count()
    }

    /// Each frame's marginals over the recording's slots (as wide as its widest frame; slots
    /// a frame lacks are absent), by `decoder`; for Viterbi, the one-hot path.
    pub fn marginals(&self, frames: &[TrackFrame], decoder: AgentDecoder) -> Vec<Vec<f64>> {
        let mut extractor = self.extractor();
        let features: Vec<AgentFeatures> = frames.iter().map(|f| extractor.process(f)).collect();
        self.marginals_of(&features, decoder)
    }

    /// As [`AgentModel::marginals`], of features already made (one stream, in order).
    pub fn marginals_of(&self, features: &[AgentFeatures], decoder: AgentDecoder) -> Vec<Vec<f64>> {
        let l = features
            .iter()
            .map(|f| f.agents)
            .max()
            .unwrap_or(1)
            .clamp(1, MAX_AGENTS);
        let (mut unary, mut pair) = (Vec::new(), Vec::new());
        sequence_potentials(self.block_weights(), features, l, &mut unary, &mut pair);
        let frame = |t: usize| {
            (
                &unary[t * l..(t + 1) * l],
                &pair[t * l * l..(t + 1) * l * l],
            )
        };
        match decoder {
            AgentDecoder::Filter => {
                let transitions = Transitions::new(self.block_weights());
                let mut filter = AgentFilter::new(l, &transitions);
                let mut e = vec![0.0; l * l];
                (0..features.len())
                    .map(|t| {
                        transitions.frame(&features[t], l, &mut e);
                        let (u, p) = frame(t);
                        filter.step(u, &e, |out| out.copy_from_slice(p)).to_vec()
                    })
                    .collect()
            }
            AgentDecoder::Lag(lag) => {
                let mut smoother = chain::FixedLag::new(l, lag);
                let mut out = Vec::with_capacity(features.len());
                let mut m = vec![0.0; l];
                for t in 0..features.len() {
                    let (u, p) = frame(t);
                    if smoother.step(u, p, &mut m) {
                        out.push(m.clone());
                    }
                }
                out.extend(smoother.flush().chunks(l).map(<[f64]>::to_vec));
                out
            }
            AgentDecoder::Viterbi => {
                let (path, _) = chain::viterbi(l, &unary, &pair);
                path.iter()
                    .map(|&y| {
                        let mut m = vec![0.0; l];
                        m[y as usize] = 1.0;
                        m
                    })
                    .collect()
            }
        }
    }

    /// The decided label of every frame: an agent, a class or none, as the
    /// catalog says of the most probable slot.
    pub fn decode(&self, frames: &[TrackFrame], decoder: AgentDecoder) -> Vec<u8> {
        self.marginals(frames, decoder)
            .iter()
            .map(|m| self.catalog().label_of_slot(argmax(m)))
            .collect()
    }
}

/// The first index of the largest value.
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}
