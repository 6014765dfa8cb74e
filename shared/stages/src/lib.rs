//! The pipeline's learning stages as per-frame functions, and the whole chain in one process.
//!
//! [`FeatureStage`] computes a model's observation functions into a
//! [`FeatureFrame`](seeker_frames::FeatureFrame); [`ClassifierStage`] decides the
//! [`LabelFrame`](seeker_frames::LabelFrame). The live `feature-server` and `crf-classifier`
//! call exactly these. [`twin`] runs the front end (`seeker-frontend`) and these stages on
//! threads, the in-process baseline of the live pipeline.

mod classify;
pub mod twin;

pub use classify::{ClassifierStage, FeatureStage, label_tracks};
