//! What the cameras see: a model of ssl-vision, calibrated on a real RoboCup log
//! ([`calibrate`]; the log's reader is `seeker-league`'s).
//!
//! ```
//! use seeker_tagworld::{World, WorldConfig};
//! use seeker_camera::{CameraModel, VisionConfig};
//! let mut world = World::new(WorldConfig::real(), 5)?;
//! let mut cameras = CameraModel::new(VisionConfig::default(), 5); // calibrated on a real log
//! let seen = cameras.observe(world.step(), 0, 0);
//! let detections: usize = seen.cameras().iter().map(|c| c.robots().len()).sum();
//! assert!(detections >= 1, "the cameras see the robots (now and then twice, or not at all)");
//! assert_eq!(seen.header.truth_label as usize, world.snapshot_ref().seeker);
//! # Ok::<(), seeker_tagworld::ConfigError>(())
//! ```

pub mod calibrate;
pub mod camera;

pub use calibrate::{Calibration, calibrate};
pub use camera::{
    BallVision, CameraLayout, CameraModel, ObservationStats, Scene, SeenBall, SeenRobot,
    VisionConfig,
};
