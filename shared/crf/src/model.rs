//! A trained CRF: feature space, standardization, weights, and how it was made; and the
//! per-frame scorer that turns a plan's observation values into potentials.

use serde::{Deserialize, Serialize};

use seeker_features::{
    Conditioning, FeatureExtractor, FeatureSpace, Layout, ObsKind, ObservationPlan, Standardization,
};
use seeker_frames::{FeatureFrame, TrackFrame};

use crate::inference::{L, Pair, Unary};

/// How a model was trained.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// "none", "l2" or "l1".
    pub regularizer: String,
    pub lambda: f64,
    /// "lbfgs", "pcg", "owlqn" or "proxqn".
    pub optimizer: String,
    pub iterations: usize,
    pub evaluations: usize,
    pub objective: f64,
    pub seconds: f64,
    /// SHA-256 of each training data file, hex.
    pub data_sha256: Vec<String>,
    pub frames: usize,
    pub sequence_length: usize,
    /// Free-form: the command or path step that made it.
    pub note: String,
    /// The likelihood maximized: "joint" (the CRF's) or "filter" (the causal filter's).
    pub likelihood: String,
}

/// A linear-chain CRF over the three seeker labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrfModel {
    pub layout: Layout,
    /// [`FeatureSpace::fingerprint`] of the catalog the weights refer to.
    pub catalog_fingerprint: u64,
    pub standardization: Standardization,
    /// One weight per feature id of the space; a weight applies to the standardized function.
    pub weights: Vec<f64>,
    pub training: TrainingInfo,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error(
        "the model's feature catalog (fingerprint {model:016x}, layout {layout}) is not this build's ({ours:016x}): it was trained with other feature definitions"
    )]
    CatalogMismatch {
        model: u64,
        ours: u64,
        layout: &'static str,
    },
    #[error("the model's selection from a generated space does not resolve: {detail}")]
    Selection { detail: String },
    #[error("the model has {found} weights, its feature space {layout} has {expected}")]
    WeightCount {
        found: usize,
        expected: usize,
        layout: &'static str,
    },
    #[error("the model has {found} standardization entries, expected {expected}")]
    StandardizationCount { found: usize, expected: usize },
    #[error("feature frame from plan {found:016x}, the model's plan is {expected:016x}")]
    PlanMismatch { expected: u64, found: u64 },
    #[error("feature frame carries {found} values, the model's plan has {expected}")]
    ValueCount { expected: usize, found: usize },
    #[error("the model's weight {name} is not finite")]
    NonFiniteWeight { name: String },
    #[error(
        "feature frame without the agent model's features (plan {found:016x}, {values} values): the feature server runs another model"
    )]
    NotAgentFeatures { found: u64, values: usize },
    #[error(
        "feature frame of the agent model's {found} catalog, but the model is of the {model} catalog: the feature server runs another model"
    )]
    OtherAgentCatalog {
        found: seeker_features::agent_catalog::AgentCatalog,
        model: seeker_features::agent_catalog::AgentCatalog,
    },
    #[error("the plan lacks observation {obs} ({name}), which the model uses")]
    PlanLacks { obs: usize, name: String },
}

impl CrfModel {
    pub fn space(&self) -> FeatureSpace {
        FeatureSpace::new(self.layout)
    }

    /// Checks the model against this build's catalog.
    pub fn check(&self) -> Result<(), ModelError> {
        let space = self.space();
        if space.fingerprint() != self.catalog_fingerprint {
            return Err(ModelError::CatalogMismatch {
                model: self.catalog_fingerprint,
                ours: space.fingerprint(),
                layout: self.layout.name(),
            });
        }
        if self.weights.len() != space.num_features() {
            return Err(ModelError::WeightCount {
                found: self.weights.len(),
                expected: space.num_features(),
                layout: self.layout.name(),
            });
        }
        let n = space.observations().len();
        if self.standardization.mean.len() != n || self.standardization.sigma.len() != n {
            return Err(ModelError::StandardizationCount {
                found: self
                    .standardization
                    .mean
                    .len()
                    .min(self.standardization.sigma.len()),
                expected: n,
            });
        }
        Ok(())
    }

    /// Features with a non-zero weight.
    pub fn active_features(&self) -> usize {
        self.weights.iter().filter(|w| **w != 0.0).count()
    }

    /// ‖w‖₁.
    pub fn l1_norm(&self) -> f64 {
        self.weights.iter().map(|w| w.abs()).sum()
    }

    /// Observation functions some non-zero weight uses, excluding the constants (which cost
    /// nothing to compute and go into the scorer's offsets).
    pub fn used_observations(&self) -> Vec<usize> {
        let space = self.space();
        space
            .observations()
            .iter()
            .enumerate()
            .filter(|(_, o)| o.kind != ObsKind::Constant)
            .filter(|(_, o)| {
                let n = o.conditioning.features();
                self.weights[o.first_feature..o.first_feature + n]
                    .iter()
                    .any(|w| *w != 0.0)
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// The plan that computes exactly what this model uses.
    pub fn plan(&self) -> ObservationPlan {
        ObservationPlan::new(&self.space(), self.used_observations())
            .expect("a model's observations fit a plan")
    }

    /// The scorer for values computed by `plan` (which must include every used observation).
    pub fn scorer(&self, plan: &ObservationPlan) -> Result<Scorer, ModelError> {
        self.check()?;
        let space = self.space();
        let std = &self.standardization;
        let mut scorer = Scorer {
            entries: Vec::new(),
            unary_offset: [0.0; L],
            pair_offset: [[0.0; L]; L],
            plan_id: plan.id(),
            values: plan.len(),
        };
        for (obs, o) in space.observations().iter().enumerate() {
            let n = o.conditioning.features();
            let w = &self.weights[o.first_feature..o.first_feature + n];
            if w.iter().all(|v| *v == 0.0) {
                continue;
            }
            // A weight on the standardized function: w·(g − μ)/σ = (w/σ)·g − w·μ/σ.
            let (mean, sigma) = (std.mean[obs], std.sigma[obs]);
            if sigma == 0.0 {
                continue; // dead on the training data: contributes nothing
            }
            let mut effective = [0.0; L * L];
            for k in 0..n {
                effective[k] = w[k] / sigma;
                let offset = -w[k] * mean / sigma;
                match o.conditioning {
                    Conditioning::State => scorer.unary_offset[k] += offset,
                    Conditioning::Pair => scorer.pair_offset[k / L][k % L] += offset,
                }
            }
            if o.kind == ObsKind::Constant {
                for k in 0..n {
                    match o.conditioning {
                        Conditioning::State => scorer.unary_offset[k] += effective[k],
                        Conditioning::Pair => scorer.pair_offset[k / L][k % L] += effective[k],
                    }
                }
                continue;
            }
            let Some(position) = plan.position(obs) else {
                return Err(ModelError::PlanLacks {
                    obs,
                    name: o.kind.name(o.conditioning),
                });
            };
            scorer.entries.push(ScorerEntry {
                position,
                pair: o.conditioning == Conditioning::Pair,
                effective,
            });
        }
        Ok(scorer)
    }

    /// Potentials of a whole recording through the live path (plan → values → scorer).
    pub fn potentials(&self, frames: &[TrackFrame]) -> Result<(Vec<Unary>, Vec<Pair>), ModelError> {
        let plan = self.plan();
        let scorer = self.scorer(&plan)?;
        let mut extractor = FeatureExtractor::new(plan);
        let mut values: FeatureFrame = bytemuck::Zeroable::zeroed();
        let mut unary = Vec::with_capacity(frames.len());
        let mut pair = Vec::with_capacity(frames.len());
        for f in frames {
            extractor.process(f, &mut values);
            let (u, p) = scorer.potentials(values.values())?;
            unary.push(u);
            pair.push(p);
        }
        Ok((unary, pair))
    }
}

#[derive(Debug, Clone, PartialEq)]
struct ScorerEntry {
    /// Position of the observation's value in the plan.
    position: usize,
    pair: bool,
    /// Raw-value weights: per label (state) or label pair 3i + j (pair).
    effective: [f64; L * L],
}

/// Turns one frame's plan values into potentials: the classifier's per-frame function, and the
/// offline decoders' too.
#[derive(Debug, Clone, PartialEq)]
pub struct Scorer {
    entries: Vec<ScorerEntry>,
    unary_offset: Unary,
    pair_offset: Pair,
    plan_id: u64,
    values: usize,
}

impl Scorer {
    pub fn plan_id(&self) -> u64 {
        self.plan_id
    }

    /// Checks that a feature frame was made by this scorer's plan.
    pub fn check_frame(&self, frame: &FeatureFrame) -> Result<(), ModelError> {
        if frame.plan_id != self.plan_id {
            return Err(ModelError::PlanMismatch {
                expected: self.plan_id,
                found: frame.plan_id,
            });
        }
        if frame.num_values as usize != self.values {
            return Err(ModelError::ValueCount {
                expected: self.values,
                found: frame.num_values as usize,
            });
        }
        Ok(())
    }

    /// Potentials from the plan's values for one frame.
    pub fn potentials(&self, values: &[f64]) -> Result<(Unary, Pair), ModelError> {
        if values.len() != self.values {
            return Err(ModelError::ValueCount {
                expected: self.values,
                found: values.len(),
            });
        }
        let mut unary = self.unary_offset;
        let mut pair = self.pair_offset;
        for e in &self.entries {
            let v = values[e.position];
            if e.pair {
                for i in 0..L {
                    for j in 0..L {
                        pair[i][j] += e.effective[i * L + j] * v;
                    }
                }
            } else {
                for (j, u) in unary.iter_mut().enumerate() {
                    *u += e.effective[j] * v;
                }
            }
        }
        Ok((unary, pair))
    }
}

const _: () = assert!(seeker_features::PAPER_LABELS == L);
