//! The pipeline's learning stages as per-frame functions, and the whole chain in one process.
//!
//! [`FeatureStage`] computes a model's observation functions into a
//! [`FeatureFrame`](seeker_frames::FeatureFrame); [`ClassifierStage`] decides the
//! [`LabelFrame`](seeker_frames::LabelFrame). The live `feature-server` and `crf-classifier`
//! call exactly these; for an activity model (every agent's activity and target) they run
//! [`ActivityFeatureStage`] and [`ActivityClassifierStage`] instead. [`twin`] runs the front end (`seeker-frontend`) and these stages on
//! threads, the in-process baseline of the live pipeline.
//!
//! Two seconds of a simulated game, camera to label, through the functions the services call:
//!
//! ```
//! use seeker_frontend::{SourceConfig, SourceKind, TrackerStage, VisionSource};
//! let source = SourceConfig::new(SourceKind::Vision);
//! let (mut camera, mut tracker) = (VisionSource::new(&source, 7)?, TrackerStage::for_source(&source));
//! let tracks: Vec<_> = (0..120).map(|_| tracker.track(&camera.next_frame(None).0)).collect();
//! let model = seeker_crf::file::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default.model").as_ref())?;
//! let labels = seeker_stages::label_tracks(&model, 0, &tracks)?;
//! assert_eq!(labels.len(), 120);
//! assert!(labels.iter().all(|l| usize::from(l.label) < 3), "a robot of the three is \"it\"");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod activity;
mod classifier;
mod features;
pub mod twin;

pub use activity::{ActivityClassifierStage, ActivityFeatureStage, label_activities};
pub use classifier::{ClassifierError, ClassifierStage, label_tracks};
pub use features::FeatureStage;
/// The field an activity model measures on (the feature server's `--field-mm`).
pub use seeker_features::space::Field;
/// The one shape of the three stages (re-exported: what a user of the stages calls).
pub use seeker_process::stage::{PipelineStage, StageRun};
