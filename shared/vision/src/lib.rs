//! What the cameras see: a model of ssl-vision calibrated on a real RoboCup log, and a reader
//! for the league's `SSL_LOG_FILE` recordings.
//!
//! ```
//! use seeker_tagworld::{World, WorldConfig};
//! use seeker_vision::{CameraModel, VisionConfig};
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
pub mod feed;
pub mod import;
pub mod league;
pub mod ssl_log;
pub mod ssl_stream;
pub mod tracks;

pub use calibrate::{Calibration, calibrate};
pub use camera::{CameraLayout, CameraModel, ObservationStats, VisionConfig};
pub use ssl_log::{SslLog, SslLogError};

/// The real RoboCup log the repository carries (`tests/data/ssl/`), for the unit tests.
#[cfg(test)]
pub(crate) mod real_log {
    pub const PATH: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log"
    );

    /// Its records of message type `kind` (every record for `None`), in order.
    pub fn records(kind: Option<i32>) -> Vec<crate::ssl_log::Record> {
        let bytes = std::fs::read(PATH).expect("the real log is part of the repository");
        crate::ssl_log::Records::new(&bytes[..])
            .unwrap()
            .map(Result::unwrap)
            .filter(|r| kind.is_none_or(|k| r.message_type == k))
            .collect()
    }
}
