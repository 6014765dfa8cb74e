//! What the cameras see: a model of ssl-vision calibrated on a real RoboCup log, and a reader
//! for the league's `SSL_LOG_FILE` recordings.

pub mod calibrate;
pub mod camera;
mod protobuf;
pub mod ssl_log;

pub use calibrate::{Calibration, calibrate};
pub use camera::{CameraLayout, CameraModel, ObservationStats, VisionConfig};
pub use ssl_log::{SslLog, SslLogError};

/// Where tests and examples find the real RoboCup log: `$SEEKER_SSL_LOG`, else the
/// `shared/data/ssl/` folder beside the repository. `None` when it is not there (tests then
/// skip, saying so).
pub fn real_log_path() -> Option<std::path::PathBuf> {
    if let Some(p) = std::env::var_os("SEEKER_SSL_LOG") {
        return Some(p.into());
    }
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
    p.exists().then_some(p)
}
