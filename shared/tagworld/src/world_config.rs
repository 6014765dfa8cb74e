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

/// Robots a game can have: every slot of a frame (`seeker_frames::MAX_AGENTS`).
pub const MAX_ROBOTS: usize = 32;
/// The paper's game.
pub const PAPER_ROBOTS: usize = 3;

/// The game's rules and the robots' limits. Defaults follow the paper's §II where it gives a
/// number and are stated here where it does not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Robots in the game, one of them seeker (paper: 3; 2 to [`MAX_ROBOTS`]).
    #[serde(default = "paper_robots")]
    pub robots: usize,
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

fn paper_robots() -> usize {
    PAPER_ROBOTS
}

impl WorldConfig {
    /// The paper's "Simulation": ideal kinematics.
    pub fn ideal() -> Self {
        Self {
            robots: PAPER_ROBOTS,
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
            rate_hz: seeker_frames::FrameRate::SIMULATOR.hz(),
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

    /// The same game with `robots` robots on a field scaled to keep the paper's area per robot
    /// (4.7 m²; a division A field gives 22 robots 4.9 m² each): the tag rules, speeds and
    /// pause are the paper's, and the density the robots meet is too. Three robots keep the
    /// paper's field exactly.
    pub fn with_robots(self, robots: usize) -> Self {
        let scale = (robots as f64 / PAPER_ROBOTS as f64).sqrt();
        let paper = Self::ideal();
        Self {
            robots,
            field_length_mm: paper.field_length_mm * scale,
            field_width_mm: paper.field_width_mm * scale,
            ..self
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

    /// Expected conflicts of one uniform placement: passive robots inside the seeker's
    /// rejection disc, and pairs closer than three radii. The first placement that has none
    /// starts the game, so this bounds how long the start takes: e^crowding draws.
    pub fn crowding(&self) -> f64 {
        let area = 4.0 * self.x_limit() * self.y_limit();
        let disc = |r: f64| std::f64::consts::PI * r * r;
        let n = self.robots as f64;
        ((n - 1.0) * disc(self.target_rejection_mm)
            + (n - 1.0) * (n - 2.0) / 2.0 * disc(3.0 * self.robot_radius_mm))
            / area
    }

    /// Refuses parameters under which the game cannot be played.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(2..=MAX_ROBOTS).contains(&self.robots) {
            return Err(ConfigError::Robots {
                found: self.robots,
                max: MAX_ROBOTS,
            });
        }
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
            return Err(ConfigError::FieldTooSmall {
                robots: self.robots,
            });
        }
        if self.crowding() > MAX_CROWDING {
            return Err(ConfigError::Crowded {
                robots: self.robots,
                length: self.field_length_mm,
                width: self.field_width_mm,
                crowding: self.crowding(),
            });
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

/// Above this, starting a game would take more than e⁸ ≈ 3,000 placements.
const MAX_CROWDING: f64 = 8.0;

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
    #[error("the field is too small for {robots} robots of this radius")]
    FieldTooSmall { robots: usize },
    #[error("a game has 2 to {max} robots, found {found}")]
    Robots { found: usize, max: usize },
    #[error(
        "{robots} robots do not fit a {length:.0} × {width:.0} mm field: a placement would meet {crowding:.1} conflicts on average (at most {MAX_CROWDING}); use a larger field (the default field grows with the robots)"
    )]
    Crowded {
        robots: usize,
        length: f64,
        width: f64,
        crowding: f64,
    },
}
