//! The field, the robots, the ball and the rules' constants, for the league's two divisions.
//! Each number is stated here with where it comes from: the SSL rules where they give one, and
//! the tag game's motion limits for the robots.

use seeker_tagworld::{Dynamics, MotionLimits, RealDynamics, WorldConfig};
use serde::{Deserialize, Serialize};

/// The league's two divisions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Division {
    /// 6 against 6 on 9 × 6 m.
    B,
    /// 11 against 11 on 12 × 9 m.
    A,
}

impl Division {
    pub fn name(self) -> &'static str {
        match self {
            Division::A => "a",
            Division::B => "b",
        }
    }
}

/// The field's markings, mm, origin at the centre spot, x along the field's length. Blue
/// defends the goal at −x, yellow the goal at +x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldGeometry {
    /// Between the goal lines.
    pub length_mm: f64,
    /// Between the touch lines.
    pub width_mm: f64,
    /// Between the goal posts.
    pub goal_width_mm: f64,
    /// The defense area's depth from the goal line.
    pub defense_depth_mm: f64,
    /// The defense area's width along the goal line.
    pub defense_width_mm: f64,
    /// The run-off beyond the lines, where robots may drive but the ball is out.
    pub boundary_mm: f64,
    /// The centre circle, which the team not kicking off stays out of at a kick-off.
    pub centre_circle_radius_mm: f64,
}

impl FieldGeometry {
    /// SSL rules 2024, division B: 9 × 6 m, a 1 m goal, a 1 × 2 m defense area.
    pub fn division_b() -> Self {
        Self {
            length_mm: 9000.0,
            width_mm: 6000.0,
            goal_width_mm: 1000.0,
            defense_depth_mm: 1000.0,
            defense_width_mm: 2000.0,
            boundary_mm: 300.0,
            centre_circle_radius_mm: 500.0,
        }
    }

    /// SSL rules 2024, division A: 12 × 9 m, a 1.8 m goal, a 1.8 × 3.6 m defense area.
    pub fn division_a() -> Self {
        Self {
            length_mm: 12000.0,
            width_mm: 9000.0,
            goal_width_mm: 1800.0,
            defense_depth_mm: 1800.0,
            defense_width_mm: 3600.0,
            boundary_mm: 300.0,
            centre_circle_radius_mm: 500.0,
        }
    }

    pub fn half_length(&self) -> f64 {
        self.length_mm / 2.0
    }

    pub fn half_width(&self) -> f64 {
        self.width_mm / 2.0
    }
}

/// Everything that determines a game, besides the seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SoccerConfig {
    pub division: Division,
    pub field: FieldGeometry,
    /// Robots a team fields, its goalie among them (division B: 6, A: 11).
    pub robots_per_team: usize,
    /// SSL's largest robot: 180 mm across.
    pub robot_radius_mm: f64,
    /// The league's golf ball: 43 mm across.
    pub ball_radius_mm: f64,
    /// A rolling ball's deceleration on the carpet, mm/s² (stated: 400, within the 0.3 to
    /// 0.5 m/s² the league's simulators use for rolling).
    pub ball_deceleration_mm_s2: f64,
    /// The rules' top kick speed, mm/s (6.5 m/s).
    pub max_kick_speed_mm_s: f64,
    /// A pass is kicked so that it reaches its receiver at this speed, mm/s (stated: 1500).
    pub pass_arrival_speed_mm_s: f64,
    /// The ball is caught when its centre is within this of the dribbler's point (the robot's
    /// front at the ball's contact distance), mm.
    pub dribbler_reach_mm: f64,
    /// …and its speed relative to the robot is at most this, mm/s; a faster ball bounces.
    pub dribbler_catch_speed_mm_s: f64,
    /// …and it lies within this angle of the robot's heading, rad.
    pub dribbler_half_angle_rad: f64,
    /// A robot holding the ball drives at most this fast, mm/s.
    pub dribble_speed_mm_s: f64,
    /// The rules' limit on dribbling: a robot may carry the ball at most this far, mm (1 m).
    pub max_dribble_mm: f64,
    /// A ball that hits a robot anywhere but its dribbler keeps this share of its normal
    /// speed (stated: 0.5).
    pub ball_restitution: f64,
    /// σ of a kick's direction error, rad (stated: 1°).
    pub kick_direction_sigma_rad: f64,
    /// σ of a kick's relative speed error (stated: 3 %).
    pub kick_speed_sigma: f64,
    /// The stop before a restart: robots clear the ball, the ball is placed, s.
    pub stop_s: f64,
    /// Robots keep this far from the ball during a stop and from a free kick's ball, mm (the
    /// rules' 0.5 m).
    pub stop_distance_mm: f64,
    /// A restart after the ball left over a touch line puts it this far inside, mm (0.2 m).
    pub touch_line_inset_mm: f64,
    /// The robots' motion limits: the tag game's.
    pub motion: MotionLimits,
    /// Frame rate, Hz.
    pub rate_hz: f64,
}

impl SoccerConfig {
    /// Division B on ideal robots (the paper's "Simulation").
    pub fn division_b() -> Self {
        Self::new(Division::B, FieldGeometry::division_b(), 6, Dynamics::Ideal)
    }

    /// Division A on ideal robots.
    pub fn division_a() -> Self {
        Self::new(
            Division::A,
            FieldGeometry::division_a(),
            11,
            Dynamics::Ideal,
        )
    }

    /// The division that fields `robots` robots in all: B's 12 or A's 22.
    pub fn for_robots(robots: usize) -> Option<Self> {
        [Self::division_b(), Self::division_a()]
            .into_iter()
            .find(|c| c.robots() == robots)
    }

    /// The division's game on robots with the tag game's real dynamics (latency, weaker and
    /// noisier motors).
    pub fn real(self) -> Self {
        Self {
            motion: MotionLimits {
                dynamics: Dynamics::Real(RealDynamics::default()),
                ..self.motion
            },
            ..self
        }
    }

    fn new(
        division: Division,
        field: FieldGeometry,
        robots_per_team: usize,
        dynamics: Dynamics,
    ) -> Self {
        let tag = WorldConfig::ideal();
        Self {
            division,
            field,
            robots_per_team,
            robot_radius_mm: 90.0,
            ball_radius_mm: 21.5,
            ball_deceleration_mm_s2: 400.0,
            max_kick_speed_mm_s: 6500.0,
            pass_arrival_speed_mm_s: 1500.0,
            dribbler_reach_mm: 40.0,
            dribbler_catch_speed_mm_s: 2500.0,
            dribbler_half_angle_rad: 35f64.to_radians(),
            dribble_speed_mm_s: 700.0,
            max_dribble_mm: 1000.0,
            ball_restitution: 0.5,
            kick_direction_sigma_rad: 1f64.to_radians(),
            kick_speed_sigma: 0.03,
            stop_s: 1.5,
            stop_distance_mm: 500.0,
            touch_line_inset_mm: 200.0,
            motion: MotionLimits {
                dynamics,
                ..tag.motion()
            },
            rate_hz: tag.rate_hz,
        }
    }

    /// Robots on the field.
    pub fn robots(&self) -> usize {
        2 * self.robots_per_team
    }

    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The frames of a stop.
    pub fn stop_frames(&self) -> u32 {
        (self.stop_s * self.rate_hz).round() as u32
    }

    /// The motion limits at this config's rate.
    pub fn limits(&self) -> MotionLimits {
        MotionLimits {
            dt: self.dt(),
            ..self.motion
        }
    }

    /// Refuses parameters under which a game cannot be played.
    pub fn validate(&self) -> Result<(), SoccerConfigError> {
        let per_team_max = seeker_frames::MAX_AGENTS / 2;
        if !(2..=per_team_max).contains(&self.robots_per_team) {
            return Err(SoccerConfigError::RobotsPerTeam {
                found: self.robots_per_team,
                max: per_team_max,
            });
        }
        let f = &self.field;
        let positive = [
            ("field.length_mm", f.length_mm),
            ("field.width_mm", f.width_mm),
            ("field.goal_width_mm", f.goal_width_mm),
            ("field.defense_depth_mm", f.defense_depth_mm),
            ("field.defense_width_mm", f.defense_width_mm),
            ("robot_radius_mm", self.robot_radius_mm),
            ("ball_radius_mm", self.ball_radius_mm),
            ("ball_deceleration_mm_s2", self.ball_deceleration_mm_s2),
            ("max_kick_speed_mm_s", self.max_kick_speed_mm_s),
            ("pass_arrival_speed_mm_s", self.pass_arrival_speed_mm_s),
            ("dribbler_reach_mm", self.dribbler_reach_mm),
            ("dribbler_catch_speed_mm_s", self.dribbler_catch_speed_mm_s),
            ("dribble_speed_mm_s", self.dribble_speed_mm_s),
            ("max_dribble_mm", self.max_dribble_mm),
            ("stop_s", self.stop_s),
            ("stop_distance_mm", self.stop_distance_mm),
            ("max_speed_mm_s", self.motion.max_speed_mm_s),
            ("max_accel_mm_s2", self.motion.max_accel_mm_s2),
            ("rate_hz", self.rate_hz),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SoccerConfigError::NotPositive { name, value });
            }
        }
        if f.goal_width_mm >= f.width_mm || 2.0 * f.defense_depth_mm >= f.length_mm {
            return Err(SoccerConfigError::Markings);
        }
        if !(0.0..=1.0).contains(&self.ball_restitution) {
            return Err(SoccerConfigError::Restitution(self.ball_restitution));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SoccerConfigError {
    #[error("soccer parameter {name} must be a positive finite number, found {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("a team fields 2 to {max} robots (a frame's slots, halved), found {found}")]
    RobotsPerTeam { found: usize, max: usize },
    #[error(
        "the field's markings do not fit: the goal must be narrower than the field and the two defense areas shorter than it"
    )]
    Markings,
    #[error("the ball's restitution must lie in [0, 1], found {0}")]
    Restitution(f64),
}
