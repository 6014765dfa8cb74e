//! The EKF tracker: turns camera detections into every robot's smoothed pose and velocity, one
//! [`Slots`] slot per robot.
//!
//! Per robot (team, id) a constant-velocity filter ([`ekf::RobotFilter`]) over (x, y, θ, vx,
//! vy, ω) with white-acceleration process noise, written as three 2-state filters
//! ([`axis::Axis`]: the axes are independent, so that is exact); measurements (x, y, θ) with the angle
//! unwrapped; cameras applied one after another in capture order, the robot's primary camera
//! at full weight and any other at the weight of the cameras' calibration disagreement;
//! Mahalanobis gating of outliers; prediction only when a robot is missed; a restart after
//! 0.5 s without an accepted detection.
//!
//! ```
//! use seeker_frames::{Detection, TEAM_BLUE, VisionFrame};
//! use seeker_tracker::{RobotKey, Tracker, TrackerConfig};
//! let mut tracker = Tracker::new(TrackerConfig::default());
//! for k in 0..60 {
//!     // One camera sees blue robot 0 move along x at 1 m/s.
//!     let t = k as f64 / 60.0;
//!     let mut frame: VisionFrame = bytemuck::Zeroable::zeroed();
//!     frame.t_frame = t;
//!     let camera = frame.push_camera().unwrap();
//!     camera.t_capture = t;
//!     let x = (1000.0 * t) as f32;
//!     camera.push(Detection { confidence: 1.0, x, y: 0.0, orientation: 0.0, robot_id: 0, team: TEAM_BLUE, _reserved: [0; 2] });
//!     tracker.process(&frame);
//! }
//! let robot = tracker.estimate(RobotKey { team: TEAM_BLUE, id: 0 });
//! assert!((robot.vx - 1000.0).abs() < 50.0, "{} mm/s", robot.vx);
//! ```

pub mod axis;
pub mod ball;
pub mod ekf;
mod slots;
mod tracker;

pub use ball::{BallStats, BallTracker, BallTrackerConfig};
pub use slots::{RobotKey, Slots};
pub use tracker::{Tracker, TrackerConfig, TrackerStats, parse_field_mm};
