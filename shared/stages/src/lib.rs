//! The pipeline's stages as per-frame functions, and their in-process compositions.
//!
//! [`VisionSource`] turns the tag world into one [`VisionFrame`](seeker_frames::VisionFrame) per
//! tick; [`TrackerStage`] turns each into a [`TrackFrame`](seeker_frames::TrackFrame);
//! [`FeatureStage`] computes a model's observation functions into a
//! [`FeatureFrame`](seeker_frames::FeatureFrame); [`ClassifierStage`] decides the
//! [`LabelFrame`](seeker_frames::LabelFrame). The live services call exactly these;
//! [`dataset::generate`] chains the first two to write training data.

mod classify;
pub mod dataset;
mod source;
mod track;
pub mod twin;

pub use classify::{ClassifierStage, FeatureStage, label_tracks};
pub use source::{SourceConfig, SourceKind, VisionSource};
pub use track::{DEFAULT_SLOTS, TrackerStage};
