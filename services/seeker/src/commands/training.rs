//! What the CRF commands share: loading labelled recordings, feature sets, the training
//! context.

use std::path::Path;

use anyhow::{Context, Result};

use seeker_crf::{CrfModel, Objective, file};
use seeker_features::{FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_frames::TrackFrame;
use seeker_record::Recording;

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

/// The TrackFrames of a recording.
pub fn load_frames(path: &Path) -> Result<Vec<TrackFrame>> {
    let frames = Recording::open(path)?.frames::<TrackFrame>()?;
    if frames.is_empty() {
        anyhow::bail!("{}: the recording holds no TrackFrames", path.display());
    }
    Ok(frames)
}

/// A labelled recording's observation table.
pub fn table(space: &FeatureSpace, frames: &[TrackFrame], path: &Path) -> Result<ObservationTable> {
    ObservationTable::new(space, frames).with_context(|| format!("{}", path.display()))
}

/// Training data ready for the objective.
pub struct TrainingData {
    pub space: FeatureSpace,
    pub table: ObservationTable,
    pub standardization: Standardization,
    pub sha256: String,
}

impl TrainingData {
    pub fn load(path: &Path, layout: Layout) -> Result<Self> {
        let space = FeatureSpace::new(layout);
        let frames = load_frames(path)?;
        let table = table(&space, &frames, path)?;
        let standardization = Standardization::from_table(&space, &table);
        let sha256 =
            file::sha256_file(path).with_context(|| format!("cannot read {}", path.display()))?;
        Ok(Self {
            space,
            table,
            standardization,
            sha256,
        })
    }

    pub fn objective(&self, sequence_length: usize) -> Objective<'_> {
        Objective::new(
            &self.space,
            &self.table,
            &self.standardization,
            sequence_length,
        )
    }

    /// Features whose observation function varies on the training data.
    pub fn live(&self) -> Vec<bool> {
        (0..self.space.num_features())
            .map(|i| {
                let (obs, _) = self.space.feature(i).expect("feature exists");
                !self.standardization.is_dead(obs)
            })
            .collect()
    }

    pub fn model(&self, weights: Vec<f64>, training: seeker_crf::TrainingInfo) -> CrfModel {
        CrfModel {
            layout: self.space.layout,
            catalog_fingerprint: self.space.fingerprint(),
            standardization: self.standardization.clone(),
            weights,
            training,
        }
    }
}

/// Loads a model file.
pub fn load_model(path: &Path) -> Result<CrfModel> {
    Ok(file::load(path)?)
}
