//! Parameters of the game and of the robots' motion, with the defaults documented.

use serde::{Deserialize, Serialize};

/// How commanded velocities become motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Dynamics {
    /// The robot's velocity is exactly the planner's command (the paper's "Simulation").
    Ideal,
    /// Command latency, a motor acceleration limit below the planner's, a per-robot gain error
    /// and white velocity noise (standing in for the paper's "Real Robots").
    Real(RealDynamics),
}

/// The imperfections of [`Dynamics::Real`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RealDynamics {
    /// Frames between a command and its effect (default 4 ≈ 67 ms: radio plus motor
    /// controller; the camera-to-command latency of real SSL setups is ~100 ms in total).
    pub command_latency_frames: u32,
    /// What the motors achieve, mm/s² (default 1500: below the planner's 2000, so the robots
    /// lag their plans, as real ones do).
    pub motor_accel_mm_s2: f64,
    /// σ of each robot's constant speed gain error (default 0.05 = 5 %).
    pub gain_sigma: f64,
    /// σ of the white noise added to each velocity component every frame, mm/s (default 15).
    pub velocity_noise_mm_s: f64,
}

impl Default for RealDynamics {
    fn default() -> Self {
        Self {
            command_latency_frames: 4,
            motor_accel_mm_s2: 1500.0,
            gain_sigma: 0.05,
            velocity_noise_mm_s: 15.0,
        }
    }
}

/// The game's rules and the robots' limits. Defaults follow the paper's §II where it gives a
/// number and are stated here where it does not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Field extent along x, mm (paper: 4 m).
    pub field_length_mm: f64,
    /// Field extent along y, mm (paper: 3.5 m).
    pub field_width_mm: f64,
    /// Robot radius, mm (paper: 20 cm diameter).
    pub robot_radius_mm: f64,
    /// Centre distance at or below which the seeker tags, mm (paper: within 4 cm of the other
    /// robot's edge, so 2 × 100 + 40).
    pub tag_distance_mm: f64,
    /// Frames the tagged robot pauses in place (paper: 5 s at 60 Hz).
    pub pause_frames: u32,
    /// Passive robots reject candidate targets closer than this to the seeker, mm (paper: 1 m).
    pub target_rejection_mm: f64,
    /// A passive robot has arrived when its centre is this close to its target, mm.
    pub arrival_tolerance_mm: f64,
    /// A passive robot that has not arrived after this many frames draws a new target (it may
    /// be pinned against the paused seeker). Default 600 = 10 s; rarely triggers.
    pub give_up_frames: u32,
    /// Top speed of every robot, mm/s (default 1000).
    pub max_speed_mm_s: f64,
    /// The planner's acceleration limit, mm/s² (default 2000).
    pub max_accel_mm_s2: f64,
    /// Top turning rate, rad/s (robots turn to face where they drive).
    pub max_turn_rate_rad_s: f64,
    /// Angular acceleration limit, rad/s².
    pub max_angular_accel_rad_s2: f64,
    /// Frame rate, Hz (paper: 60).
    pub rate_hz: f64,
    pub dynamics: Dynamics,
}

impl WorldConfig {
    /// The paper's "Simulation": ideal kinematics.
    pub fn ideal() -> Self {
        Self {
            field_length_mm: 4000.0,
            field_width_mm: 3500.0,
            robot_radius_mm: 100.0,
            tag_distance_mm: 240.0,
            pause_frames: 300,
            target_rejection_mm: 1000.0,
            arrival_tolerance_mm: 50.0,
            give_up_frames: 600,
            max_speed_mm_s: 1000.0,
            max_accel_mm_s2: 2000.0,
            max_turn_rate_rad_s: 4.0,
            max_angular_accel_rad_s2: 20.0,
            rate_hz: 60.0,
            dynamics: Dynamics::Ideal,
        }
    }

    /// The same game on robots with [`RealDynamics::default`].
    pub fn real() -> Self {
        Self {
            dynamics: Dynamics::Real(RealDynamics::default()),
            ..Self::ideal()
        }
    }

    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Largest |x| a robot centre may reach.
    pub fn x_limit(&self) -> f64 {
        self.field_length_mm / 2.0 - self.robot_radius_mm
    }

    /// Largest |y| a robot centre may reach.
    pub fn y_limit(&self) -> f64 {
        self.field_width_mm / 2.0 - self.robot_radius_mm
    }

    /// Refuses parameters under which the game cannot be played.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            ("field_length_mm", self.field_length_mm),
            ("field_width_mm", self.field_width_mm),
            ("robot_radius_mm", self.robot_radius_mm),
            ("tag_distance_mm", self.tag_distance_mm),
            ("arrival_tolerance_mm", self.arrival_tolerance_mm),
            ("max_speed_mm_s", self.max_speed_mm_s),
            ("max_accel_mm_s2", self.max_accel_mm_s2),
            ("max_turn_rate_rad_s", self.max_turn_rate_rad_s),
            ("max_angular_accel_rad_s2", self.max_angular_accel_rad_s2),
            ("rate_hz", self.rate_hz),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NotPositive { name, value });
            }
        }
        if self.tag_distance_mm < 2.0 * self.robot_radius_mm {
            return Err(ConfigError::TagInsideContact {
                tag: self.tag_distance_mm,
                contact: 2.0 * self.robot_radius_mm,
            });
        }
        if self.x_limit() <= 2.0 * self.robot_radius_mm
            || self.y_limit() <= 2.0 * self.robot_radius_mm
        {
            return Err(ConfigError::FieldTooSmall);
        }
        if let Dynamics::Real(real) = self.dynamics
            && !(real.motor_accel_mm_s2.is_finite() && real.motor_accel_mm_s2 > 0.0)
        {
            return Err(ConfigError::NotPositive {
                name: "motor_accel_mm_s2",
                value: real.motor_accel_mm_s2,
            });
        }
        Ok(())
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self::ideal()
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("world parameter {name} must be a positive finite number, found {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error(
        "tag distance {tag} mm is below the contact distance {contact} mm: no tag could happen"
    )]
    TagInsideContact { tag: f64, contact: f64 },
    #[error("the field is too small for three robots of this radius")]
    FieldTooSmall,
}
