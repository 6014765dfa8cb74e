//! The pipeline's first stages as per-frame functions, and their in-process composition.
//!
//! [`VisionSource`] turns the tag world into one [`VisionFrame`](seeker_frames::VisionFrame) per
//! tick; [`TrackerStage`] turns each into a [`TrackFrame`](seeker_frames::TrackFrame). The live
//! services (`vision-sim`, `ekf-tracker`) call exactly these; [`dataset::generate`] chains them
//! in one process to write training data.

pub mod dataset;
mod source;
mod track;

pub use source::{SourceConfig, SourceKind, VisionSource};
pub use track::{DEFAULT_SLOTS, TrackerStage};
