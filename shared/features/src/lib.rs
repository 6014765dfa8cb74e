//! The observation functions g(x) of the paper's §IV-A, and the features f = I(labels)·g(x)
//! a CRF weighs.
//!
//! - [`catalog`]: the seven families, their choices where the paper is open, stable names.
//! - [`compute`]: the one implementation of every function, from a frame's geometry.
//! - [`cost`]: measured costs per function and shared part, and what a set costs.
//! - [`plan`]: the functions a model needs, computed alone (the feature server's job).
//! - [`table`]: a whole recording's observations for training, and their standardization.
//!
//! ```
//! use seeker_features::{AllObservations, FeatureSpace, Layout};
//! use seeker_frames::{Header, TrackFrame};
//! let space = FeatureSpace::new(Layout::Full); // the paper's candidates for three robots
//! let mut all = AllObservations::new(Layout::Full)?;
//! let mut track: TrackFrame = bytemuck::Zeroable::zeroed();
//! track.header = Header::new(0, 0, 0);
//! track.num_agents = 3;
//! for (i, robot) in track.agents[..3].iter_mut().enumerate() {
//!     (robot.x, robot.status) = (1000.0 * i as f32, seeker_frames::TRACK_UPDATED);
//! }
//! let values = all.values(&track).to_vec();
//! assert_eq!(values.len(), all.names().len());
//! assert!(values.len() < space.observations().len(), "the constants are not observed");
//! # Ok::<(), seeker_features::PlanError>(())
//! ```

pub mod catalog;
pub mod compute;
pub mod cost;
pub mod plan;
pub mod table;

pub mod agent;
pub mod agent_catalog;
pub mod ball;
pub mod metrics;
pub use catalog::{
    Conditioning, Family, FeatureSpace, Layout, ObsKind, Observation, PAPER_LABELS, PAPER_ROBOTS,
};
pub use compute::{Geometry, History, Needs, Part, Previous};
pub use cost::{Cost, CostTable, SetCost};
pub use plan::{AllObservations, FeatureExtractor, ObservationPlan, PlanError};
pub use table::{ObservationTable, Standardization, TableError, ThresholdGroup};
pub mod space;
