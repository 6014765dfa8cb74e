//! The activity model: every agent's activity at once, one linear chain per agent over the
//! classes, with one set of weights tied across agents and teams (so one model serves any
//! team size), over the generated activity space ([`seeker_features::space::activity`]).
//!
//! - **Classes.** Agent i's chain has potentials unary[t][c] = Σ_q w_c·(row q's features that
//!   fire) and pair[c′][c] = the transition weight, the same for every agent. The chains are
//!   independent given the tracks: filter, fixed lag and Viterbi are exact per chain.
//! - **Targets.** A relational class (marking, passing, receiving) names the agent it
//!   concerns, or none: P(j | i, c) ∝ exp(v_c·(the pair (i, j)'s features)), with none's score
//!   a bias of its own, over the other agents present. It is asked only of the class decided.
//! - A quantity's features fire as a prefix of its ladder, so a potential is one lookup per
//!   quantity in a prefix sum of the ladder's weights ([`Ladders`]), and a gradient one add
//!   into a histogram of the ladder's counts, summed into suffixes at the end.
//! - Trained with the ℓ1 path ([`training`]); λ* is the step with the best macro-F1 of the
//!   live filter on hold-out games.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use seeker_features::space::Field;
use seeker_features::space::activity::{ActivitySpace, ActivitySpec, ActivityTable};
use seeker_frames::{ActivityFeatureFrame, ActivityLabelFrame, TrackFrame};

use crate::agent::AgentDecoder;

mod assign;
mod data;
mod file;
pub mod live;
mod objective;
pub mod training;
pub use data::{ActivityData, ActivityDataError, Labelled, exclusive_of};
pub use live::{ActivityDecider, ActivityFeatures, LiveActivityError};
pub use objective::{ActivityObjective, TargetObjective};

/// Where each quantity's ladder sits among the weights of a group (a class, or a relational
/// class's targets) and in a prefix table of (ladder length + 1) × groups per quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladders {
    /// Per quantity: its first candidate, its ladder's length, its prefix block's offset.
    rows: Vec<(usize, usize, usize)>,
    groups: usize,
    /// Weights of one group (the stride between groups' weights).
    pub stride: usize,
    prefix_len: usize,
}

impl Ladders {
    fn new(first: &[usize], lens: &[usize], groups: usize, stride: usize) -> Self {
        let mut rows = Vec::with_capacity(first.len());
        let mut off = 0;
        for (&f, &l) in first.iter().zip(lens) {
            rows.push((f, l, off));
            off += (l + 1) * groups;
        }
        Self {
            rows,
            groups,
            stride,
            prefix_len: off,
        }
    }

    /// Every quantity.
    pub fn all(&self) -> Vec<usize> {
        (0..self.rows.len()).collect()
    }

    /// The quantities whose weights are not all zero in `w`, or that `touched` marks.
    pub fn active(&self, w: &[f64], touched: Option<&[bool]>) -> Vec<usize> {
        (0..self.rows.len())
            .filter(|&q| {
                let (f, l, _) = self.rows[q];
                (0..self.groups).any(|g| {
                    (f..f + l).any(|id| {
                        let x = g * self.stride + id;
                        w.get(x).is_some_and(|v| *v != 0.0)
                            || touched.is_some_and(|t| t.get(x).copied().unwrap_or(false))
                    })
                })
            })
            .collect()
    }

    /// The prefix table of `w` over the quantities `active`: entry (q, count, g) is the sum of
    /// group g's weights on q's first `count` features.
    pub fn prefix(&self, w: &[f64], active: &[usize], out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.prefix_len, 0.0);
        let g_n = self.groups;
        for &q in active {
            let (f, l, off) = self.rows[q];
            for g in 0..g_n {
                let mut sum = 0.0;
                for k in 0..l {
                    sum += w[g * self.stride + f + k];
                    out[off + (k + 1) * g_n + g] = sum;
                }
            }
        }
    }

    /// `out[g]` += group g's score of a row of counts.
    #[inline]
    pub fn add(&self, prefix: &[f64], counts: &[u8], active: &[usize], out: &mut [f64]) {
        // A width known when compiled: the classes' sums stay in registers, unrolled.
        macro_rules! of_width {
            ($($w:literal)+) => {
                match self.groups {
                    $($w => return self.add_of_width::<$w>(prefix, counts, active, out),)+
                    _ => {}
                }
            };
        }
        of_width!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
        let g_n = self.groups;
        for &q in active {
            let (_, _, off) = self.rows[q];
            let at = off + usize::from(counts[q]) * g_n;
            for (o, p) in out[..g_n].iter_mut().zip(&prefix[at..at + g_n]) {
                *o += p;
            }
        }
    }

    /// [`Self::add`] over G groups: the same sums in the same order.
    fn add_of_width<const G: usize>(
        &self,
        prefix: &[f64],
        counts: &[u8],
        active: &[usize],
        out: &mut [f64],
    ) {
        let mut sum = [0.0; G];
        sum.copy_from_slice(&out[..G]);
        for &q in active {
            let at = self.rows[q].2 + usize::from(counts[q]) * G;
            let p: &[f64; G] = prefix[at..at + G].try_into().expect("G weights");
            for g in 0..G {
                sum[g] += p[g];
            }
        }
        out[..G].copy_from_slice(&sum);
    }

    /// Group g's score of a row of counts.
    #[inline]
    pub fn score(&self, prefix: &[f64], counts: &[u8], active: &[usize], g: usize) -> f64 {
        active
            .iter()
            .map(|&q| prefix[self.rows[q].2 + usize::from(counts[q]) * self.groups + g])
            .sum()
    }

    /// Adds `d[g]` at each quantity's count: the histogram a gradient is summed from.
    #[inline]
    pub fn accumulate(&self, counts: &[u8], active: &[usize], d: &[f64], histogram: &mut [f64]) {
        let g_n = self.groups;
        for &q in active {
            let (_, _, off) = self.rows[q];
            let at = off + usize::from(counts[q]) * g_n;
            for (h, x) in histogram[at..at + g_n].iter_mut().zip(&d[..g_n]) {
                *h += x;
            }
        }
    }

    /// The gradient of each active quantity's weights from the histogram: feature k of q fires
    /// at every count above k.
    pub fn gradient(&self, histogram: &[f64], active: &[usize], grad: &mut [f64]) {
        let g_n = self.groups;
        for &q in active {
            let (f, l, off) = self.rows[q];
            for g in 0..g_n {
                let mut suffix = 0.0;
                for k in (0..l).rev() {
                    suffix += histogram[off + (k + 1) * g_n + g];
                    grad[g * self.stride + f + k] = suffix;
                }
            }
        }
    }

    pub fn histogram_len(&self) -> usize {
        self.prefix_len
    }
}

/// The weights' layout: the classes' row weights (class-major), then the transitions.
#[derive(Debug, Clone, PartialEq)]
pub struct ActivityLayout {
    pub classes: usize,
    pub ladders: Ladders,
    /// Per relational class (in class order), the targets' ladders; none's bias is each
    /// group's last weight.
    pub targets: Ladders,
    /// The classes that name a target.
    pub relational: Vec<bool>,
}

impl ActivityLayout {
    pub fn new(space: &ActivitySpace, relational: &[bool]) -> Self {
        let lens: Vec<usize> = space.ladders.iter().map(|l| l.len()).collect();
        let pair_lens: Vec<usize> = space.pair_ladders.iter().map(|l| l.len()).collect();
        let k = relational.len();
        let r = relational.iter().filter(|x| **x).count();
        Self {
            classes: k,
            ladders: Ladders::new(&space.first, &lens, k, space.row_candidates()),
            targets: Ladders::new(
                &space.pair_first,
                &pair_lens,
                r,
                space.pair_candidates() + 1,
            ),
            relational: relational.to_vec(),
        }
    }

    /// Weights of the class model: the rows' then the transitions.
    pub fn len(&self) -> usize {
        self.classes * self.ladders.stride + self.classes * self.classes
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The weight of the transition a → b.
    pub fn transition(&self, a: usize, b: usize) -> usize {
        self.classes * self.ladders.stride + a * self.classes + b
    }

    /// Weights of the target model.
    pub fn target_len(&self) -> usize {
        self.targets.groups * self.targets.stride
    }

    /// Class c's place among the relational classes.
    pub fn relational_index(&self, c: usize) -> Option<usize> {
        self.relational
            .get(c)
            .copied()
            .unwrap_or(false)
            .then(|| self.relational[..c].iter().filter(|x| **x).count())
    }
}

/// A trained activity model, as its file holds it: the space it was trained in (refused by
/// its fingerprint if this build's differs), the classes, and the nonzero weights by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActivityModel {
    pub format: String,
    pub spec: ActivitySpec,
    pub fingerprint: u64,
    pub classes: Vec<String>,
    pub relational: Vec<bool>,
    /// Per class: its targets are exclusive (see [`CompiledActivity::exclusive`]). Files
    /// before it say nothing: no class is.
    #[serde(default)]
    pub exclusive: Vec<bool>,
    /// (class, candidate name, weight), nonzero only.
    pub weights: Vec<(String, String, f64)>,
    /// transitions[a][b]: from class a to class b.
    pub transitions: Vec<Vec<f64>>,
    /// (relational class, pair candidate name or "none", weight), nonzero only.
    pub target_weights: Vec<(String, String, f64)>,
    pub training: serde_json::Value,
}

pub const ACTIVITY_MODEL_FORMAT: &str = "seeker.activity-model.v1";

#[derive(Debug, thiserror::Error)]
pub enum ActivityModelError {
    #[error("not an activity model: format {found:?}, expected {ACTIVITY_MODEL_FORMAT:?}")]
    Format { found: String },
    #[error(
        "the model's activity space (fingerprint {model:016x}) is not this build's ({build:016x}): retrain it"
    )]
    Fingerprint { model: u64, build: u64 },
    #[error("the model names {what} {name:?}, which its space does not have")]
    Unknown { what: &'static str, name: String },
    #[error("the model's transitions are {found}, expected {classes} × {classes}")]
    Transitions { classes: usize, found: String },
    #[error(
        "the model's exclusive flags are {found:?}: expected none or one per class ({classes}), \
         each only on a class that names a target"
    )]
    Exclusive { classes: usize, found: Vec<bool> },
    #[error(transparent)]
    Space(#[from] seeker_features::space::SpaceError),
}

/// A model ready to score: its space, layout and dense weights.
#[derive(Debug, Clone)]
pub struct CompiledActivity {
    pub space: ActivitySpace,
    pub layout: ActivityLayout,
    pub weights: Vec<f64>,
    pub target_weights: Vec<f64>,
    /// Per class: its targets are exclusive (no two agents name the same one at once, as two
    /// markers never mark one opponent), so a frame's are decided together. All false by
    /// [`CompiledActivity::new`]; training reads it off the labels ([`ActivityData`]).
    pub exclusive: Vec<bool>,
    active: Vec<usize>,
    prefix: Vec<f64>,
    target_active: Vec<usize>,
    target_prefix: Vec<f64>,
    transitions: Vec<f64>,
}

impl CompiledActivity {
    pub fn new(
        space: ActivitySpace,
        relational: &[bool],
        weights: Vec<f64>,
        target_weights: Vec<f64>,
    ) -> Self {
        let layout = ActivityLayout::new(&space, relational);
        let active = layout.ladders.active(&weights, None);
        let mut prefix = Vec::new();
        layout.ladders.prefix(&weights, &active, &mut prefix);
        let target_active = layout.targets.active(&target_weights, None);
        let mut target_prefix = Vec::new();
        layout
            .targets
            .prefix(&target_weights, &target_active, &mut target_prefix);
        let k = layout.classes;
        let transitions = (0..k * k)
            .map(|x| weights[layout.transition(x / k, x % k)])
            .collect();
        Self {
            exclusive: vec![false; k],
            space,
            layout,
            weights,
            target_weights,
            active,
            prefix,
            target_active,
            target_prefix,
            transitions,
        }
    }

    pub fn classes(&self) -> usize {
        self.layout.classes
    }

    /// Row quantities with a nonzero weight: what the model measures.
    pub fn selected_rows(&self) -> usize {
        self.active.len()
    }

    pub fn selected_pairs(&self) -> usize {
        self.target_active.len()
    }

    /// The row quantities with a nonzero weight, by name.
    pub fn selected_row_names(&self) -> Vec<String> {
        self.active
            .iter()
            .map(|&q| self.space.rows[q].name())
            .collect()
    }

    /// The pair quantities with a nonzero weight, by name.
    pub fn selected_pair_names(&self) -> Vec<String> {
        self.target_active
            .iter()
            .map(|&q| format!("pair:{}", self.space.pairs[q].spec().name))
            .collect()
    }

    /// The classes' scores of one agent-frame's row.
    pub fn unary(&self, counts: &[u8], out: &mut [f64]) {
        out[..self.layout.classes].fill(0.0);
        self.layout
            .ladders
            .add(&self.prefix, counts, &self.active, out);
    }

    /// transitions[a·K + b], every frame the same.
    pub fn transitions(&self) -> &[f64] {
        &self.transitions
    }

    /// exp of the transitions: the probability-space filter's matrix.
    pub fn exp_transitions(&self) -> Vec<f64> {
        self.transitions.iter().map(|p| p.exp()).collect()
    }

    /// An agent's causal filter over this model's chain, as the live classifier runs it.
    pub fn filter(&self) -> crate::agent::AgentFilter {
        crate::agent::AgentFilter::of_fixed_pairs(self.layout.classes, &self.transitions)
    }

    /// The score of naming a target by its pair row, for relational class index r.
    pub fn target_score(&self, r: usize, counts: &[u8]) -> f64 {
        self.layout
            .targets
            .score(&self.target_prefix, counts, &self.target_active, r)
    }

    /// None's score for relational class index r.
    pub fn none_score(&self, r: usize) -> f64 {
        let t = &self.layout.targets;
        self.target_weights[r * t.stride + t.stride - 1]
    }

    /// Each frame's class marginals of one agent's rows (a stream of the table), by `decoder`;
    /// Viterbi's are one-hot.
    pub fn marginals(
        &self,
        table: &ActivityTable,
        rows: Range<usize>,
        decoder: AgentDecoder,
    ) -> Vec<Vec<f64>> {
        let k = self.layout.classes;
        let n = rows.len();
        let mut unary = vec![0.0; n * k];
        for (t, r) in rows.enumerate() {
            self.unary(table.row(r), &mut unary[t * k..(t + 1) * k]);
        }
        if decoder == AgentDecoder::Filter {
            // The live classifier's filter ([`ActivityDecider`]), so offline is live.
            let exp = self.exp_transitions();
            let mut filter = self.filter();
            return unary
                .chunks(k)
                .map(|u| {
                    filter
                        .step(u, &exp, |log| log.copy_from_slice(&self.transitions))
                        .to_vec()
                })
                .collect();
        }
        let pair = self.transitions.repeat(n);
        crate::space::decode_potentials(k, &unary, &pair, decoder)
    }
}

/// One agent's answer at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentAnswer {
    /// The class decided (the filter's argmax), `None` while the agent is absent.
    pub class: Option<usize>,
    /// The agent it concerns, for a relational class.
    pub target: Option<usize>,
    /// P(class | the past), per class.
    pub marginals: Vec<f64>,
}

/// The recognizer offline: the feature server's half and the classifier's half
/// ([`live`]) chained in one process, one frame at a time, so offline evaluation answers as
/// the live pipeline does.
#[derive(Debug, Clone)]
pub struct ActivityRecognizer {
    features: ActivityFeatures,
    decider: ActivityDecider,
    /// Boxed: the frames are kilobytes.
    measured: Box<ActivityFeatureFrame>,
    decided: Box<ActivityLabelFrame>,
}

impl ActivityRecognizer {
    pub fn new(model: &CompiledActivity) -> Result<Self, LiveActivityError> {
        Ok(Self {
            features: ActivityFeatures::new(model)?,
            decider: ActivityDecider::new(model)?,
            measured: Box::new(bytemuck::Zeroable::zeroed()),
            decided: Box::new(bytemuck::Zeroable::zeroed()),
        })
    }

    /// Measures on `field` (see [`ActivityFeatures::on_field`]).
    pub fn on_field(mut self, field: Field) -> Self {
        self.features = self.features.on_field(field);
        self
    }

    /// Takes the next frame and returns every agent's answer, as the live classifier
    /// publishes it.
    pub fn label(&mut self, frame: &TrackFrame) -> &ActivityLabelFrame {
        self.features.measure(frame, &mut self.measured);
        self.decider
            .decide(&self.measured, &mut self.decided)
            .expect("the two halves of one model share its space");
        &self.decided
    }

    /// Takes the next frame; `out[i]` is agent i's answer. An agent absent for a frame starts
    /// its chain again when it returns; a frame earlier than the last starts a new stream.
    pub fn process(&mut self, frame: &TrackFrame, out: &mut Vec<AgentAnswer>) {
        let decided = self.label(frame);
        out.clear();
        for i in 0..decided.num_agents as usize {
            out.push(AgentAnswer {
                class: decided.activity_of(i),
                target: decided.target_of(i),
                marginals: decided.marginals_of(i).to_vec(),
            });
        }
    }
}

#[cfg(test)]
mod tests;
