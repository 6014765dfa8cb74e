//! The robots' motion, shared by every world: a command becomes velocity and turning
//! ([`actuate`]), positions integrate, robots stay inside their bounds and never overlap
//! ([`resolve_contacts`]).

use std::collections::VecDeque;

use glam::DVec2;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::world_config::{Dynamics, WorldConfig};

/// One robot's true state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// mm, field frame.
    pub pos: DVec2,
    /// mm/s.
    pub vel: DVec2,
    /// rad, in (−π, π].
    pub theta: f64,
    /// rad/s.
    pub omega: f64,
}

/// The limits of a robot's motion: the tag game's, and any world's that moves robots as it
/// does ([`WorldConfig::motion`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionLimits {
    /// mm/s.
    pub max_speed_mm_s: f64,
    /// The planner's acceleration limit, mm/s².
    pub max_accel_mm_s2: f64,
    /// rad/s.
    pub max_turn_rate_rad_s: f64,
    /// rad/s².
    pub max_angular_accel_rad_s2: f64,
    /// The world's step, s.
    pub dt: f64,
    pub dynamics: Dynamics,
}

/// The rectangle a robot's centre stays in, mm about the origin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Largest |x| of a centre.
    pub x_limit: f64,
    /// Largest |y| of a centre.
    pub y_limit: f64,
}

/// What stands between a robot's planner and its wheels.
#[derive(Debug, Clone, PartialEq)]
pub struct Motors {
    /// The planner's own velocity command (acceleration-limited), mm/s.
    pub command: DVec2,
    /// Commands in flight to the robot ([`Dynamics::Real`] only).
    pub in_flight: VecDeque<DVec2>,
    /// Constant speed gain of this robot's motors ([`Dynamics::Real`] only).
    pub gain: f64,
}

impl Motors {
    /// Still motors of gain `gain`.
    pub fn new(gain: f64) -> Self {
        Self {
            command: DVec2::ZERO,
            in_flight: VecDeque::new(),
            gain,
        }
    }

    /// Moves the planner's command towards `desired` by at most one frame's acceleration.
    pub fn steer(&mut self, desired: DVec2, limits: &MotionLimits) {
        let max_dv = limits.max_accel_mm_s2 * limits.dt;
        self.command += (desired - self.command).clamp_length_max(max_dv);
    }
}

/// The speed that stops a robot on a point `distance` mm away: v = √(2·a·d), at most the top
/// speed.
pub fn braking_speed(distance: f64, limits: &MotionLimits) -> f64 {
    (2.0 * limits.max_accel_mm_s2 * distance)
        .sqrt()
        .min(limits.max_speed_mm_s)
}

/// Applies this frame's command to a robot's velocity and turning. A `hold`ing robot stands
/// still; `heading` is where the robot should face (`None`: where it drives, as in the tag
/// game). [`Dynamics::Real`] draws its velocity noise from `rng`.
pub fn actuate(
    state: &mut RobotState,
    motors: &mut Motors,
    hold: bool,
    heading: Option<f64>,
    limits: &MotionLimits,
    rng: &mut impl Rng,
) {
    let dt = limits.dt;
    let max_turn = limits.max_turn_rate_rad_s;
    let dynamics = limits.dynamics;
    let noise = match dynamics {
        Dynamics::Real(real) if real.velocity_noise_mm_s > 0.0 => {
            Normal::new(0.0, real.velocity_noise_mm_s).ok()
        }
        _ => None,
    };
    let (nx, ny) = match noise {
        Some(n) => (n.sample(rng), n.sample(rng)),
        None => (0.0, 0.0),
    };
    match dynamics {
        Dynamics::Ideal => {
            state.vel = motors.command;
        }
        Dynamics::Real(real) => {
            motors.in_flight.push_back(motors.command);
            let applied = if motors.in_flight.len() > real.command_latency_frames as usize {
                motors.in_flight.pop_front().unwrap_or(DVec2::ZERO)
            } else {
                DVec2::ZERO
            };
            let wanted = applied * motors.gain;
            let max_dv = real.motor_accel_mm_s2 * dt;
            state.vel += (wanted - state.vel).clamp_length_max(max_dv);
            // Motors on a stopped robot do not jitter it.
            if wanted != DVec2::ZERO || state.vel.length() > 1.0 {
                state.vel += DVec2::new(nx, ny);
            } else if hold {
                state.vel = DVec2::ZERO;
            }
        }
    }
    // Turn to the heading, as fast as the turn limits allow and braking so as to stop on it:
    // ω = √(2·α·|error|).
    let max_alpha = limits.max_angular_accel_rad_s2;
    let wanted_heading = match heading {
        _ if hold => None,
        Some(h) => Some(h),
        None if state.vel.length() < 50.0 => None,
        None => Some(state.vel.y.atan2(state.vel.x)),
    };
    let wanted_omega = match wanted_heading {
        None => 0.0,
        Some(h) => {
            let error = wrap_angle(h - state.theta);
            error.signum() * (2.0 * max_alpha * error.abs()).sqrt().min(max_turn)
        }
    };
    state.omega += (wanted_omega - state.omega).clamp(-max_alpha * dt, max_alpha * dt);
    if hold && dynamics == Dynamics::Ideal {
        state.omega = 0.0;
    }
}

/// Angle in (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Moves every robot by its velocity for one step.
pub fn integrate(states: &mut [RobotState], dt: f64) {
    for s in states.iter_mut() {
        s.pos += s.vel * dt;
        s.theta += s.omega * dt;
    }
}

/// Keeps every robot inside the field and pushes overlapping robots apart along the line of
/// their centres. An `immovable` robot (the paused seeker) is never pushed. Velocity into a
/// wall or into another robot is removed, so robots slide along what they touch. Robots touch
/// when their centres are `contact` mm apart.
pub fn resolve_contacts(
    states: &mut [RobotState],
    contact: f64,
    bounds: Bounds,
    immovable: Option<usize>,
) {
    // Sweeps until nothing overlaps; a few bodies settle in a few sweeps, a robot squeezed between
    // the paused seeker and a wall in a few dozen. Bounds are exact after every sweep.
    for _ in 0..200 {
        let mut moved = false;
        for i in 0..states.len() {
            for j in (i + 1)..states.len() {
                let delta = states[j].pos - states[i].pos;
                let distance = delta.length();
                if distance >= contact {
                    continue;
                }
                moved = true;
                let normal = if distance > 1e-9 {
                    delta / distance
                } else {
                    DVec2::X
                };
                let overlap = contact - distance;
                // A robot that cannot give way (paused, or against a wall in the direction of
                // the push) leaves the whole correction to the other.
                // The paused seeker never moves; clamping the other one to the field afterwards
                // turns a push into the wall into a slide along it.
                let (share_i, share_j) = if immovable == Some(i) {
                    (0.0, 1.0)
                } else if immovable == Some(j) {
                    (1.0, 0.0)
                } else {
                    match (
                        against_wall(&states[i], -normal, bounds),
                        against_wall(&states[j], normal, bounds),
                    ) {
                        (true, false) => (0.0, 1.0),
                        (false, true) => (1.0, 0.0),
                        _ => (0.5, 0.5),
                    }
                };
                states[i].pos -= normal * overlap * share_i;
                states[j].pos += normal * overlap * share_j;
                remove_component_towards(&mut states[i].vel, normal);
                remove_component_towards(&mut states[j].vel, -normal);
            }
        }
        for s in states.iter_mut() {
            moved |= clamp_to_field(s, bounds);
        }
        if !moved {
            break;
        }
    }
}

/// Drops the part of `vel` that points along `direction` (a unit vector).
fn remove_component_towards(vel: &mut DVec2, direction: DVec2) {
    let along = vel.dot(direction);
    if along > 0.0 {
        *vel -= direction * along;
    }
}

/// Whether pushing `s` along `push` would drive it through a wall it already touches.
fn against_wall(s: &RobotState, push: DVec2, bounds: Bounds) -> bool {
    let (xl, yl) = (bounds.x_limit, bounds.y_limit);
    let eps = 1e-9;
    (s.pos.x >= xl - eps && push.x > 0.0)
        || (s.pos.x <= -xl + eps && push.x < 0.0)
        || (s.pos.y >= yl - eps && push.y > 0.0)
        || (s.pos.y <= -yl + eps && push.y < 0.0)
}

fn clamp_to_field(s: &mut RobotState, bounds: Bounds) -> bool {
    let (xl, yl) = (bounds.x_limit, bounds.y_limit);
    let mut moved = false;
    if s.pos.x.abs() > xl {
        s.pos.x = s.pos.x.clamp(-xl, xl);
        remove_component_towards(&mut s.vel, DVec2::new(s.pos.x.signum(), 0.0));
        moved = true;
    }
    if s.pos.y.abs() > yl {
        s.pos.y = s.pos.y.clamp(-yl, yl);
        remove_component_towards(&mut s.vel, DVec2::new(0.0, s.pos.y.signum()));
        moved = true;
    }
    moved
}

impl WorldConfig {
    /// The robots' motion limits in this game.
    pub fn motion(&self) -> MotionLimits {
        MotionLimits {
            max_speed_mm_s: self.max_speed_mm_s,
            max_accel_mm_s2: self.max_accel_mm_s2,
            max_turn_rate_rad_s: self.max_turn_rate_rad_s,
            max_angular_accel_rad_s2: self.max_angular_accel_rad_s2,
            dt: self.dt(),
            dynamics: self.dynamics,
        }
    }

    /// Where a robot's centre may be on this field.
    pub fn bounds(&self) -> Bounds {
        Bounds {
            x_limit: self.x_limit(),
            y_limit: self.y_limit(),
        }
    }
}
