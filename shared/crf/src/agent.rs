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

mod training;

pub use training::{AgentData, AgentDataError, AgentObjective, labelled_runs, sequence_potentials};

mod potentials;
use potentials::add_bits;
pub use potentials::{
    BlockWeights, EXP_SAFE_POTENTIAL, Transitions, frame_pairs, frame_potentials, frame_unary,
};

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

/// The agent and activity models' causal filter, in probability space over exponentiated
/// potentials ([`Transitions`], or the activity model's fixed matrix): P(yₜ = i | x₁..ₜ) ∝
/// e^{unary[i]} Σⱼ P(yₜ₋₁ = j | x₁..ₜ₋₁) e^{pair[j][i]}: l exponentials a frame, where the
/// log-space step takes l² + 2l. The live classifier and [`AgentModel::marginals`] both run it.
/// Where the products would underflow it takes [`chain::Filter`]'s log-space step instead.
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

    /// A filter of a chain whose pair potentials `log_pairs` (l × l) are the same every frame.
    pub fn of_fixed_pairs(labels: usize, log_pairs: &[f64]) -> Self {
        assert!((1..=chain::MAX_LABELS).contains(&labels));
        let mut f = Self {
            labels,
            belief: [0.0; chain::MAX_LABELS],
            started: false,
            in_logs: !log_pairs.iter().all(|p| p.abs() <= EXP_SAFE_POTENTIAL),
        };
        f.reset();
        f
    }

    /// Forgets the past (the next frame is treated as the first of a sequence).
    pub fn reset(&mut self) {
        self.belief = [0.0; chain::MAX_LABELS];
        self.belief[..self.labels].fill(1.0 / self.labels as f64);
        self.started = false;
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
