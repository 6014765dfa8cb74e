//! The paper's experiments, end to end and deterministic for fixed seeds: six datasets (sim
//! and vision × train, hold-out, test), the ℓ1 path with hold-out selection, ℓ2 over the same
//! λ grid, the unregularized fit; Tables I–III; Figures 2 and 3; and the online (causal
//! filter) and fixed-lag errors the paper did not report.
//!
//! The paper's model, ℓ1 at a tenth of λ_max on half a minute of a simulated game (what
//! `seeker train` and Python's `seeker.CRF(...).fit` call):
//!
//! ```
//! use seeker_crf::{Likelihood, Regularizer};
//! use seeker_experiments::training::{FitSettings, Recordings, TrainingSet, train_at};
//! use seeker_frontend::{SourceConfig, SourceKind, dataset};
//! let (frames, _) = dataset::generate(&SourceConfig::new(SourceKind::Sim), 11, 1800)?;
//! let game = Recordings { frames: vec![frames], names: vec!["sim 11".into()], ids: vec!["11".into()] };
//! let data = TrainingSet::new(seeker_features::Layout::Full, &game)?;
//! let lambda_max = seeker_crf::lambda_max(&data.objective(1000, Likelihood::Joint), &data.live());
//! let trained = train_at(&data, &FitSettings::new(Regularizer::L1 { lambda: 0.1 * lambda_max }), "doc".into());
//! let active = trained.model.weights.iter().filter(|w| **w != 0.0).count();
//! assert!(active > 0 && active < data.live().iter().filter(|l| **l).count(), "ℓ1 selects");
//! assert!(trained.training_error_rate < 0.2, "{}", trained.training_error_rate);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod agent_cost;
pub mod agent_path;
pub mod breakdown;
mod crfsuite_peer;
mod figures;
pub mod frontier;
pub mod learning;
mod output;
pub mod real;
pub mod reproduce;
pub mod soccer;
pub mod teams;
pub mod training;

pub use output::Progress;
pub(crate) use output::{read_json, with_ext, write_result};
pub use reproduce::{
    LAGS, Options, PAPER_TABLE_I, PAPER_TABLE_II, PAPER_TABLE_III, Results, SEEDS, reproduce,
};
