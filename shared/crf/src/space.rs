//! The agent model over a generated candidate space ([`seeker_features::space`]): the labelled
//! table it trains on, its −log-likelihood and gradient over every candidate, and decoding a
//! table with candidate weights (the path's hold-out).
//!
//! A candidate fires as a prefix of its quantity's ladder, so a slot's potential is one lookup
//! per quantity in a prefix sum of the ladder's weights, and its gradient one add into a
//! histogram over the ladder's counts, summed back into suffixes at the end: an evaluation
//! costs O(frames × slots × quantities), not × candidates. Ladders whose weights are all zero
//! and which the fit does not move (the strong rule's screened ones) are skipped entirely.
//!
//! Potentials at frame t, as the feature server's bits give them ([`crate::agent`]):
//! unary[s] for slot s, and for a change of holder j → i: leave[j] + enter[i] + pair[j][i];
//! for the holder staying: stay[j].

use std::ops::Range;

use rayon::prelude::*;

use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::table::{FrameFires, SpaceTable};
use seeker_features::space::{CandidateSpace, Family, SlotKind, Source};
use seeker_frames::{LABEL_UNKNOWN, TrackFrame};

use crate::agent::{AgentDataError, AgentDecoder};
use crate::chain::{self, FilterLikelihood, ForwardBackward};
use crate::objective::Likelihood;
use crate::path::PathLoss;
use crate::train::Loss;

mod layout;
use layout::{
    Layout, SlotPotentials, Terms, first_agent, kind_index, read, slot_counts, team_class, write,
};

/// A frame whose label training does not see.
pub const NO_SLOT: u8 = u8::MAX;

/// Labelled frames of a generated space: the table of every frame of some recordings (each
/// measured as one stream), each frame's slot, and the sequences trained on.
#[derive(Debug, Clone)]
pub struct SpaceData {
    pub space: CandidateSpace,
    pub table: SpaceTable,
    /// Per frame: the slot holding the role, or [`NO_SLOT`] where the label is unknown.
    pub slots: Vec<u8>,
    /// The recordings' frames, one range each (the streams a live filter would run over).
    pub streams: Vec<Range<usize>>,
    /// The runs of labelled frames, cut into sequences of at most the training length.
    pub sequences: Vec<Range<usize>>,
}

impl SpaceData {
    /// The table of `recordings` in `space`; trains on the runs of frames whose label the task
    /// holds, each cut into sequences of at most `length` frames. The tag task needs every
    /// frame labelled; a ball task's frames may be unlabelled (not trained on), but a label of
    /// another task is refused. A label must name a slot present in its frame.
    pub fn new(
        space: CandidateSpace,
        recordings: &[&[TrackFrame]],
        length: usize,
    ) -> Result<Self, AgentDataError> {
        let task = space.spec.task;
        let mut table = SpaceTable::new(&space);
        let mut slots = Vec::new();
        let mut streams = Vec::new();
        let mut sequences = Vec::new();
        for (recording, frames) in recordings.iter().enumerate() {
            let start = table.frames();
            table.append_stream(&space, frames);
            let mut run: Option<usize> = None;
            for (index, f) in frames.iter().enumerate() {
                let label = f.header.truth_label;
                let slot = task.slot_of_label(label);
                if slot.is_none() {
                    if task == AgentCatalog::Tag {
                        return Err(AgentDataError::Unlabelled {
                            recording,
                            index,
                            seq: f.header.seq,
                        });
                    }
                    if label != LABEL_UNKNOWN {
                        return Err(AgentDataError::NotOfTask {
                            catalog: task,
                            recording,
                            index,
                            label,
                        });
                    }
                }
                let t = start + index;
                if let Some(s) = slot {
                    let fires = table.frame(t);
                    if usize::from(s) >= fires.slots || !fires.present(usize::from(s)) {
                        return Err(AgentDataError::AbsentHolder {
                            recording,
                            index,
                            seq: f.header.seq,
                            label,
                            agents: fires.slots,
                        });
                    }
                }
                slots.push(slot.unwrap_or(NO_SLOT));
                match (slot, run) {
                    (Some(_), None) => run = Some(t),
                    (None, Some(first)) => {
                        sequences.extend(cut(first..t, length));
                        run = None;
                    }
                    _ => {}
                }
            }
            if let Some(first) = run {
                sequences.extend(cut(first..start + frames.len(), length));
            }
            streams.push(start..start + frames.len());
        }
        if sequences.is_empty() {
            return Err(AgentDataError::NoLabels { catalog: task });
        }
        Ok(Self {
            space,
            table,
            slots,
            streams,
            sequences,
        })
    }

    /// Frames trained on.
    pub fn frames(&self) -> usize {
        self.sequences.iter().map(|r| r.len()).sum()
    }

    /// The candidates a fit moves: those that tell some slots from others on this data, one
    /// per distinct set of slots ([`SpaceTable::distinct`]).
    pub fn live(&self) -> Vec<bool> {
        self.table.distinct(&self.space)
    }

    fn labels_of(&self, seq: &Range<usize>) -> usize {
        seq.clone()
            .map(|t| self.table.frame(t).slots)
            .max()
            .unwrap_or(1)
            .max(1)
    }
}

pub(crate) fn cut(run: Range<usize>, length: usize) -> Vec<Range<usize>> {
    crate::split_sequences(run.len(), length)
        .into_iter()
        .map(|r| run.start + r.start..run.start + r.end)
        .collect()
}

/// What a pass over the table reads: the active ladders, the task's slots, the weights' prefix
/// sums.
#[derive(Clone, Copy)]
struct Pass<'a> {
    terms: &'a Terms,
    task: AgentCatalog,
    prefix: &'a [f64],
}

/// One frame's potentials over `labels` slots: `unary[s]`, `pair[j·labels + i]`, as
/// [`crate::agent::frame_potentials`] gives them from the feature server's bits.
fn frame_potentials(
    pass: Pass<'_>,
    f: &FrameFires,
    labels: usize,
    unary: &mut [f64],
    pair: &mut [f64],
    slot: &mut [SlotPotentials],
) {
    let Pass {
        terms,
        task,
        prefix,
    } = pass;
    let any = f.present != 0;
    let mut buffer = [0u8; 128];
    for s in 0..labels {
        if s >= f.slots || !f.present(s) {
            unary[s] = if any { f64::NEG_INFINITY } else { 0.0 };
            continue;
        }
        let entries = &terms.slot[kind_index(f.kind(s))][team_class(f.team[s])];
        let counts = slot_counts(f, s, &mut buffer);
        for (family, e) in entries.iter().enumerate() {
            slot[s][family] = read(e, counts, prefix);
        }
        unary[s] = slot[s][0];
    }
    let a0 = first_agent(task);
    for j in 0..labels {
        let line = &mut pair[j * labels..(j + 1) * labels];
        if j >= f.slots || !f.present(j) {
            line.fill(0.0);
            continue;
        }
        for (i, p) in line.iter_mut().enumerate() {
            *p = if i >= f.slots {
                0.0
            } else if i == j {
                slot[j][1]
            } else {
                let mut v = slot[j][3] + slot[i][2];
                if !terms.pair.is_empty()
                    && f.kind(i) == SlotKind::Agent
                    && f.kind(j) == SlotKind::Agent
                    && f.present(i)
                {
                    v += read(&terms.pair, f.pair(j - a0, i - a0), prefix);
                }
                v
            };
        }
    }
}

/// Adds one frame's potential gradients (∂loss/∂unary[s] = `du[s]`, ∂loss/∂pair[j][i] =
/// `dp[j·labels + i]`) into the histograms.
fn frame_gradient(
    pass: Pass<'_>,
    f: &FrameFires,
    labels: usize,
    du: &[f64],
    dp: Option<&[f64]>,
    histogram: &mut [f64],
    sums: &mut [SlotPotentials],
) {
    let (terms, task) = (pass.terms, pass.task);
    let n = f.slots.min(labels);
    let a0 = first_agent(task);
    // Per slot: ∂/∂ its unary, stay, enter and leave potentials.
    for (s, d) in sums[..n].iter_mut().enumerate() {
        *d = [du[s], 0.0, 0.0, 0.0];
    }
    if let Some(dp) = dp {
        for j in (0..n).filter(|&j| f.present(j)) {
            for i in 0..n {
                let d = dp[j * labels + i];
                if i == j {
                    sums[j][1] += d;
                    continue;
                }
                sums[j][3] += d;
                sums[i][2] += d;
                if !terms.pair.is_empty()
                    && d != 0.0
                    && f.kind(i) == SlotKind::Agent
                    && f.kind(j) == SlotKind::Agent
                    && f.present(i)
                {
                    write(&terms.pair, f.pair(j - a0, i - a0), d, histogram);
                }
            }
        }
    }
    let mut buffer = [0u8; 128];
    for s in (0..n).filter(|&s| f.present(s)) {
        let entries = &terms.slot[kind_index(f.kind(s))][team_class(f.team[s])];
        let counts = slot_counts(f, s, &mut buffer);
        for (family, e) in entries.iter().enumerate() {
            write(e, counts, sums[s][family], histogram);
        }
    }
}

/// Flat potentials of table frames `range` over `labels` slots.
fn range_potentials(
    pass: Pass<'_>,
    table: &SpaceTable,
    range: Range<usize>,
    labels: usize,
    unary: &mut Vec<f64>,
    pair: &mut Vec<f64>,
) {
    let n = range.len();
    unary.resize(n * labels, 0.0);
    pair.resize(n * labels * labels, 0.0);
    let mut slot = vec![[0.0; 4]; labels];
    for (k, t) in range.enumerate() {
        frame_potentials(
            pass,
            &table.frame(t),
            labels,
            &mut unary[k * labels..(k + 1) * labels],
            &mut pair[k * labels * labels..(k + 1) * labels * labels],
            &mut slot,
        );
    }
}

/// −log-likelihood of the agent model over a generated space's [`SpaceData`] (joint or the
/// filter's), over every candidate: a [`Loss`] every trainer takes, and a [`PathLoss`] whose
/// fits skip the ladders they do not touch.
pub struct SpaceObjective<'a> {
    pub data: &'a SpaceData,
    pub likelihood: Likelihood,
    layout: Layout,
    /// Per block: whether any of its candidates is touched (`None`: all are).
    active: Option<Vec<bool>>,
}

#[derive(Default)]
struct Scratch {
    unary: Vec<f64>,
    pair: Vec<f64>,
    fb: ForwardBackward,
    filter: FilterLikelihood,
    marginal: Vec<f64>,
    pair_marginal: Vec<f64>,
    du: Vec<f64>,
    dp: Vec<f64>,
    sums: Vec<SlotPotentials>,
}

impl<'a> SpaceObjective<'a> {
    pub fn new(data: &'a SpaceData, likelihood: Likelihood) -> Self {
        Self {
            data,
            likelihood,
            layout: Layout::new(&data.space),
            active: None,
        }
    }

    fn active_blocks(&self) -> Vec<bool> {
        self.active
            .clone()
            .unwrap_or_else(|| vec![true; self.layout.first.len()])
    }

    fn sequence(
        &self,
        terms: &Terms,
        prefix: &[f64],
        seq: &Range<usize>,
        s: &mut Scratch,
        histogram: &mut [f64],
    ) -> f64 {
        let pass = Pass {
            terms,
            task: self.data.space.spec.task,
            prefix,
        };
        let l = self.data.labels_of(seq);
        let table = &self.data.table;
        let y = &self.data.slots[seq.clone()];
        range_potentials(pass, table, seq.clone(), l, &mut s.unary, &mut s.pair);
        let frames = seq.len();
        s.du.resize(l, 0.0);
        s.sums.resize(l, [0.0; 4]);
        match self.likelihood {
            Likelihood::Joint => {
                s.fb.run(l, &s.unary, &s.pair);
                let nll = s.fb.log_z - chain::score(l, &s.unary, &s.pair, y);
                s.marginal.resize(l, 0.0);
                s.pair_marginal.resize(l * l, 0.0);
                s.dp.resize(l * l, 0.0);
                for k in 0..frames {
                    let f = table.frame(seq.start + k);
                    s.fb.marginal(k, &mut s.marginal);
                    for i in 0..l {
                        s.du[i] = s.marginal[i] - f64::from(u8::from(usize::from(y[k]) == i));
                    }
                    let dp = if k == 0 {
                        None
                    } else {
                        s.fb.pair_marginal(k, &mut s.pair_marginal);
                        for j in 0..l {
                            for i in 0..l {
                                let observed = usize::from(y[k - 1]) == j && usize::from(y[k]) == i;
                                s.dp[j * l + i] =
                                    s.pair_marginal[j * l + i] - f64::from(u8::from(observed));
                            }
                        }
                        Some(&s.dp[..])
                    };
                    frame_gradient(pass, &f, l, &s.du, dp, histogram, &mut s.sums);
                }
                nll
            }
            Likelihood::Filter => {
                s.filter.run(l, &s.unary, &s.pair, y);
                for k in 0..frames {
                    let f = table.frame(seq.start + k);
                    s.du.copy_from_slice(&s.filter.unary_gradient[k * l..(k + 1) * l]);
                    let dp = (k > 0).then(|| &s.filter.pair_gradient[k * l * l..(k + 1) * l * l]);
                    frame_gradient(pass, &f, l, &s.du, dp, histogram, &mut s.sums);
                }
                s.filter.nll
            }
        }
    }

    /// Each frame's marginals over the stream `range` (as wide as its widest frame) with
    /// candidate weights `w`, by `decoder`; for Viterbi the one-hot path.
    pub fn marginals(
        &self,
        w: &[f64],
        range: Range<usize>,
        decoder: AgentDecoder,
    ) -> Vec<Vec<f64>> {
        let (l, unary, pair) = self.potentials(w, range);
        decode_potentials(l, &unary, &pair, decoder)
    }

    /// The flat potentials of the stream `range` with candidate weights `w`: (labels, unary,
    /// pair), as [`chain`] takes them.
    pub fn potentials(&self, w: &[f64], range: Range<usize>) -> (usize, Vec<f64>, Vec<f64>) {
        let active = self.active_blocks();
        let terms = self.layout.restrict(&active);
        let mut prefix = Vec::new();
        self.layout.prefix(w, &active, &mut prefix);
        let l = self.data.labels_of(&range);
        let (mut unary, mut pair) = (Vec::new(), Vec::new());
        let pass = Pass {
            terms: &terms,
            task: self.data.space.spec.task,
            prefix: &prefix,
        };
        range_potentials(
            pass,
            &self.data.table,
            range.clone(),
            l,
            &mut unary,
            &mut pair,
        );
        (l, unary, pair)
    }

    /// Each frame's decided slot over the stream `range`.
    pub fn decode(&self, w: &[f64], range: Range<usize>, decoder: AgentDecoder) -> Vec<u8> {
        self.marginals(w, range, decoder)
            .iter()
            .map(|m| crate::agent::argmax(m) as u8)
            .collect()
    }
}

/// Marginals of flat potentials by `decoder`.
pub(crate) fn decode_potentials(
    l: usize,
    unary: &[f64],
    pair: &[f64],
    decoder: AgentDecoder,
) -> Vec<Vec<f64>> {
    let frames = unary.len() / l.max(1);
    let frame = |t: usize| {
        (
            &unary[t * l..(t + 1) * l],
            &pair[t * l * l..(t + 1) * l * l],
        )
    };
    match decoder {
        AgentDecoder::Filter => {
            let mut filter = chain::Filter::new(l);
            (0..frames)
                .map(|t| {
                    let (u, p) = frame(t);
                    filter.step(u, p).to_vec()
                })
                .collect()
        }
        AgentDecoder::Lag(lag) => {
            let mut smoother = chain::FixedLag::new(l, lag);
            let mut out = Vec::with_capacity(frames);
            let mut m = vec![0.0; l];
            for t in 0..frames {
                let (u, p) = frame(t);
                if smoother.step(u, p, &mut m) {
                    out.push(m.clone());
                }
            }
            out.extend(smoother.flush().chunks(l).map(<[f64]>::to_vec));
            out
        }
        AgentDecoder::Viterbi => {
            let (path, _) = chain::viterbi(l, unary, pair);
            path.iter()
                .map(|&y| {
                    let mut m = vec![0.0; l];
                    m[usize::from(y)] = 1.0;
                    m
                })
                .collect()
        }
    }
}

impl Loss for SpaceObjective<'_> {
    fn num_features(&self) -> usize {
        self.data.space.len()
    }

    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        let active = self.active_blocks();
        let terms = self.layout.restrict(&active);
        let mut prefix = Vec::new();
        self.layout.prefix(w, &active, &mut prefix);
        let size = self.layout.table;
        // Each sequence on its own, then summed in order: the same sum whatever the threads
        // did, so the same data train the same model on any machine.
        let parts: Vec<(f64, Vec<f64>)> = self
            .data
            .sequences
            .par_iter()
            .map_init(Scratch::default, |s, seq| {
                let mut histogram = vec![0.0; size];
                let v = self.sequence(&terms, &prefix, seq, s, &mut histogram);
                (v, histogram)
            })
            .collect();
        let mut total = vec![0.0; size];
        let mut nll = 0.0;
        for (v, h) in &parts {
            nll += v;
            for (x, y) in total.iter_mut().zip(h) {
                *x += y;
            }
        }
        self.layout.gradient(&total, &active, grad);
        nll
    }
}

/// The least firing share the curvature's shape credits a candidate with: rarer ones are
/// treated as this rare.
const MIN_SHARE: f64 = 1e-3;

impl PathLoss for SpaceObjective<'_> {
    fn curvature_scale(&self) -> Option<Vec<f64>> {
        Some(
            self.data
                .table
                .firing_shares(&self.data.space)
                .iter()
                .map(|&s| 1.0 / s.max(MIN_SHARE))
                .collect(),
        )
    }

    fn fit_view(&self, touched: Vec<bool>) -> Box<dyn Loss + '_> {
        let active = (0..self.layout.first.len())
            .map(|b| {
                let first = self.layout.first[b];
                touched[first..first + self.layout.len[b]]
                    .iter()
                    .any(|t| *t)
            })
            .collect();
        Box::new(SpaceObjective {
            data: self.data,
            likelihood: self.likelihood,
            layout: self.layout.clone(),
            active: Some(active),
        })
    }
}
