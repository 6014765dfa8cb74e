//! The pipeline's front end as per-frame functions: what makes and tracks the frames, below
//! everything that learns from them.
//!
//! [`VisionSource`] turns the tag world into one [`VisionFrame`](seeker_frames::VisionFrame) per
//! tick; [`TrackerStage`] turns each into a [`TrackFrame`](seeker_frames::TrackFrame). The live
//! `vision-sim` and `ekf-tracker` call exactly these; [`dataset::generate`] chains them to
//! write training data; [`SoccerSource`] makes them of the robot-soccer world, with every
//! robot's activity; [`live_feed`] makes them of a league feed off the network instead. The
//! features and the CRF (`seeker-stages`) sit above.
//!
//! ```
//! use seeker_frontend::{SourceConfig, SourceKind, TrackerStage, VisionSource};
//! let source = SourceConfig::new(SourceKind::Vision).with_robots(5);
//! let mut camera = VisionSource::new(&source, 42)?;
//! let mut tracker = TrackerStage::for_source(&source);
//! let (seen, _truth) = camera.next_frame(None);
//! let track = tracker.track(&seen);
//! assert_eq!(track.agents().len(), 5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod dataset;
pub mod live_feed;
mod simulated;
pub mod soccer_source;
mod track;
pub mod tracked;

pub use simulated::{SourceConfig, SourceKind, VisionSource};
pub use soccer_source::{SoccerFrames, SoccerSource};
pub use track::TrackerStage;
pub use tracked::TrackedFeedStage;
