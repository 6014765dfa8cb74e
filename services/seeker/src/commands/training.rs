//! What the CRF commands share: loading labelled recordings, feature sets, the training
//! context.

use std::path::Path;

use anyhow::Result;

use seeker_crf::{CrfModel, Likelihood, file};
use seeker_features::Layout;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FeatureSet {
    /// The paper's 1,173 features (distance thresholds on the label pair).
    Full,
    /// Every observation function on the current label only, plus transitions (what CRFsuite
    /// can express).
    StateOnly,
}

impl From<FeatureSet> for Layout {
    fn from(f: FeatureSet) -> Self {
        match f {
            FeatureSet::Full => Layout::Full,
            FeatureSet::StateOnly => Layout::StateOnly,
        }
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Optimizer {
    /// The paper's projected conjugate gradient on w = w⁺ − w⁻.
    Pcg,
    /// Orthant-wise L-BFGS (CRFsuite's and Wapiti's ℓ1 method).
    Owlqn,
}

impl From<Optimizer> for seeker_crf::L1Optimizer {
    fn from(o: Optimizer) -> Self {
        match o {
            Optimizer::Pcg => seeker_crf::L1Optimizer::Pcg,
            Optimizer::Owlqn => seeker_crf::L1Optimizer::Owlqn,
        }
    }
}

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

/// Loads a model file.
pub fn load_model(path: &Path) -> Result<CrfModel> {
    Ok(file::load(path)?)
}
