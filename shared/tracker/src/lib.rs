//! The EKF tracker: turns camera detections into every robot's smoothed pose and velocity, one
//! [`Slots`] slot per robot.
//!
//! Per robot (team, id) a constant-velocity filter ([`ekf::RobotFilter`]) over (x, y, θ, vx,
//! vy, ω) with white-acceleration process noise; measurements (x, y, θ) with the angle
//! unwrapped; cameras applied one after another in capture order, the robot's primary camera
//! at full weight and any other at the weight of the cameras' calibration disagreement;
//! Mahalanobis gating of outliers; prediction only when a robot is missed; a restart after
//! 0.5 s without an accepted detection.

pub mod ekf;
mod slots;
mod tracker;

pub use slots::Slots;
pub use tracker::{RobotKey, Tracker, TrackerConfig, TrackerStats, parse_field_mm};
