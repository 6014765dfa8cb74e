//! What the CRF commands share: loading labelled recordings, feature sets, the training
//! context.

use std::path::Path;

use anyhow::Result;

use seeker_crf::{Likelihood, Recognizer, file};
use seeker_features::Layout;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FeatureSet {
    /// The paper's 1,173 features (distance thresholds on the label pair).
    Full,
    /// Every observation function on the current label only, plus transitions (what CRFsuite
    /// can express).
    StateOnly,
}

/// What the path penalizes (clap's face of [`Penalty`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PenaltyArg {
    L1,
    GroupL1,
    CostGroupL1,
    /// ℓ1 with each candidate weighed by its quantity's measured cost (the agent model's).
    CostL1,
    /// ℓ2 over the ℓ1 path's λ (the agent model's: it selects nothing).
    L2,
}

impl From<PenaltyArg> for Penalty {
    fn from(p: PenaltyArg) -> Self {
        match p {
            PenaltyArg::L1 => Penalty::L1,
            PenaltyArg::GroupL1 => Penalty::GroupL1,
            PenaltyArg::CostGroupL1 => Penalty::CostGroupL1,
            // The paper's path takes ℓ2 as `--l2`, beside its ℓ1 path, and has no cost-ℓ1;
            // `run` refuses both.
            PenaltyArg::L2 | PenaltyArg::CostL1 => Penalty::L1,
        }
    }
}

impl From<PenaltyArg> for seeker_experiments::agent_path::AgentPenalty {
    fn from(p: PenaltyArg) -> Self {
        use seeker_experiments::agent_path::AgentPenalty;
        match p {
            PenaltyArg::L1 => AgentPenalty::L1,
            PenaltyArg::GroupL1 => AgentPenalty::GroupL1,
            PenaltyArg::CostGroupL1 => AgentPenalty::CostGroupL1,
            PenaltyArg::CostL1 => AgentPenalty::CostL1,
            PenaltyArg::L2 => AgentPenalty::L2,
        }
    }
}

/// What picks λ* on the hold-out: a decoder's error (`viterbi`, `filter`, `lag:N`), or the
/// macro-F1 of the decoder the objective trains for (`macro-f1`) or of one named
/// (`macro-f1:filter`); `error:DECODER` is the plain decoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelectBy {
    pub criterion: seeker_crf::metrics::Criterion,
    pub decoder: Option<seeker_crf::Decoder>,
}

impl std::str::FromStr for SelectBy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use seeker_crf::metrics::Criterion;
        let (criterion, decoder) = match s.split_once(':') {
            Some(("macro-f1", d)) => (Criterion::MacroF1, Some(d)),
            Some(("error", d)) => (Criterion::Error, Some(d)),
            _ if s == "macro-f1" => (Criterion::MacroF1, None),
            _ if s == "error" => (Criterion::Error, None),
            _ => (Criterion::Error, Some(s)),
        };
        let decoder = decoder
            .map(|d| d.parse::<seeker_crf::Decoder>())
            .transpose()
            .map_err(|e| {
                format!("{e}; or macro-f1, macro-f1:DECODER, error:DECODER (found {s:?})")
            })?;
        Ok(Self { criterion, decoder })
    }
}

/// Which observation functions there are to select from.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum CatalogArg {
    /// The paper's seven families (185 functions).
    Paper,
    /// The paper's, then causal functions of the track history: the EKF's velocity, window
    /// means and displacements, thresholds on smoothed speeds, close approaches, stillness.
    Extended,
}

/// The feature space of a feature set and a catalog.
pub fn layout(feature_set: FeatureSet, catalog: CatalogArg) -> Result<Layout> {
    match (feature_set, catalog) {
        (FeatureSet::Full, CatalogArg::Paper) => Ok(Layout::Full),
        (FeatureSet::StateOnly, CatalogArg::Paper) => Ok(Layout::StateOnly),
        (FeatureSet::Full, CatalogArg::Extended) => Ok(Layout::Extended),
        (FeatureSet::StateOnly, CatalogArg::Extended) => Err(anyhow::anyhow!(
            "--catalog extended has the full feature set only, not --feature-set state-only"
        )),
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Optimizer {
    /// The paper's projected conjugate gradient on w = w⁺ − w⁻.
    Pcg,
    /// Orthant-wise L-BFGS (CRFsuite's and Wapiti's ℓ1 method).
    Owlqn,
    /// Proximal quasi-Newton: the L-BFGS model and the ℓ1 term minimized together by
    /// coordinate descent.
    Proxqn,
}

impl From<Optimizer> for seeker_crf::L1Optimizer {
    fn from(o: Optimizer) -> Self {
        match o {
            Optimizer::Pcg => seeker_crf::L1Optimizer::Pcg,
            Optimizer::Owlqn => seeker_crf::L1Optimizer::Owlqn,
            Optimizer::Proxqn => seeker_crf::L1Optimizer::ProxQn,
        }
    }
}

use seeker_experiments::training::Penalty;
pub use seeker_experiments::training::load_frames;

/// What training maximizes (clap's face of [`Likelihood`]).
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// The CRF's joint likelihood Σ log P(Y | X) (the paper's): right for Viterbi.
    Joint,
    /// The causal filter's Σₜ log P(yₜ | x₁..ₜ): right for the live classifier.
    Filter,
}

impl From<ObjectiveArg> for Likelihood {
    fn from(o: ObjectiveArg) -> Self {
        match o {
            ObjectiveArg::Joint => Likelihood::Joint,
            ObjectiveArg::Filter => Likelihood::Filter,
        }
    }
}

/// Loads a model file of either kind.
pub fn load_model(path: &Path) -> Result<Recognizer> {
    Ok(file::load(path)?)
}
