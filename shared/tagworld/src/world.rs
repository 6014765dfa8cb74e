//! The game state and its one-frame step.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::physics::{self, Motors, RobotState, wrap_angle};
use crate::world_config::{ConfigError, Dynamics, WorldConfig};

/// A tag that happened in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tag {
    /// The seeker that made the tag.
    pub by: usize,
    /// The robot tagged: the new seeker.
    pub tagged: usize,
}

/// The game after one step: what the cameras would see, and what tests check.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Frames stepped since the start (0 = the initial placement).
    pub frame: u64,
    /// Seconds since the start.
    pub t: f64,
    /// Robot i's state; `robots.len()` is the game's [`WorldConfig::robots`].
    pub robots: Vec<RobotState>,
    /// The label: which robot is seeker.
    pub seeker: usize,
    /// Frames of pause the seeker still has to serve before it may move.
    pub pause_left: u32,
    /// Set in the frame a tag happened.
    pub tag: Option<Tag>,
    /// Every robot's current target (the seeker's is the one it had when tagged; unused).
    pub targets: Vec<DVec2>,
    /// Which robots drew a new target this frame, with the seeker's position at the draw.
    pub drew_target: Vec<Option<DVec2>>,
}

#[derive(Debug, Clone)]
struct Robot {
    state: RobotState,
    motors: Motors,
    target: DVec2,
    frames_on_target: u32,
}

/// The tag game. Create with a seed, then call [`World::step`] once per frame.
#[derive(Debug, Clone)]
pub struct World {
    cfg: WorldConfig,
    rng: ChaCha8Rng,
    robots: Vec<Robot>,
    seeker: usize,
    pause_left: u32,
    frame: u64,
    tags: u64,
    last: Snapshot,
}

impl World {
    pub fn new(cfg: WorldConfig, seed: u64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = cfg.robots;
        let seeker = rng.random_range(0..n);
        let positions = initial_positions(&cfg, &mut rng, seeker);
        let gain_noise = match cfg.dynamics {
            Dynamics::Real(real) => Normal::new(1.0, real.gain_sigma.max(0.0)).ok(),
            Dynamics::Ideal => None,
        };
        let robots = (0..n)
            .map(|i| {
                let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let gain = gain_noise.map_or(1.0, |n| n.sample(&mut rng).clamp(0.5, 1.5));
                Robot {
                    state: RobotState {
                        pos: positions[i],
                        vel: DVec2::ZERO,
                        theta,
                        omega: 0.0,
                    },
                    motors: Motors::new(gain),
                    target: positions[i],
                    frames_on_target: 0,
                }
            })
            .collect();
        let mut world = Self {
            cfg,
            rng,
            robots,
            seeker,
            pause_left: 0,
            frame: 0,
            tags: 0,
            last: Snapshot {
                frame: 0,
                t: 0.0,
                robots: Vec::new(),
                seeker,
                pause_left: 0,
                tag: None,
                targets: Vec::new(),
                drew_target: Vec::new(),
            },
        };
        let mut drew = vec![None; n];
        for (i, slot) in drew.iter_mut().enumerate() {
            if i != seeker {
                *slot = Some(world.draw_target(i));
            }
        }
        world.last = world.snapshot(None, drew);
        Ok(world)
    }

    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The state after the last step (or the initial placement).
    pub fn snapshot_ref(&self) -> &Snapshot {
        &self.last
    }

    /// Tags so far.
    pub fn tags(&self) -> u64 {
        self.tags
    }

    /// Advances the game by one frame.
    pub fn step(&mut self) -> &Snapshot {
        let dt = self.cfg.dt();
        let limits = self.cfg.motion();
        let paused = self.pause_left > 0;
        let n = self.robots.len();
        let mut drew = vec![None; n];

        // Behaviours act on the state at the start of the frame.
        for (i, drew_i) in drew.iter_mut().enumerate() {
            let desired = if i == self.seeker {
                if paused {
                    DVec2::ZERO
                } else {
                    let prey = self.closest_other(i);
                    let to_prey = self.robots[prey].state.pos - self.robots[i].state.pos;
                    // Full speed at the prey: a tag happens before contact, so no braking.
                    to_prey.normalize_or_zero() * self.cfg.max_speed_mm_s
                }
            } else {
                let robot = &self.robots[i];
                let arrived =
                    robot.state.pos.distance(robot.target) <= self.cfg.arrival_tolerance_mm;
                if arrived || robot.frames_on_target >= self.cfg.give_up_frames {
                    *drew_i = Some(self.draw_target(i));
                }
                let robot = &self.robots[i];
                let to_target = robot.target - robot.state.pos;
                let distance = to_target.length();
                // Brake so as to stop at the target.
                to_target.normalize_or_zero() * physics::braking_speed(distance, &limits)
            };
            let robot = &mut self.robots[i];
            robot.motors.steer(desired, &limits);
            if i == self.seeker && paused {
                // Pausing means stopping: the planner does not ramp down.
                robot.motors.command = DVec2::ZERO;
            }
            robot.frames_on_target += 1;
        }

        for (i, robot) in self.robots.iter_mut().enumerate() {
            let hold = i == self.seeker && paused;
            physics::actuate(
                &mut robot.state,
                &mut robot.motors,
                hold,
                None,
                &limits,
                &mut self.rng,
            );
        }

        let mut states: Vec<RobotState> = self.robots.iter().map(|r| r.state).collect();
        let immovable = paused.then_some(self.seeker);
        physics::integrate(&mut states, dt);
        let contact = 2.0 * self.cfg.robot_radius_mm;
        physics::resolve_contacts(&mut states, contact, self.cfg.bounds(), immovable);
        for (robot, state) in self.robots.iter_mut().zip(states) {
            robot.state = state;
        }

        if paused {
            self.pause_left -= 1;
        }
        let mut tag = None;
        if !paused {
            let prey = self.closest_other(self.seeker);
            let distance = self.robots[prey]
                .state
                .pos
                .distance(self.robots[self.seeker].state.pos);
            if distance <= self.cfg.tag_distance_mm {
                let by = self.seeker;
                tag = Some(Tag { by, tagged: prey });
                self.tags += 1;
                self.seeker = prey;
                self.pause_left = self.cfg.pause_frames;
                let new_seeker = &mut self.robots[prey];
                new_seeker.motors.command = DVec2::ZERO;
                if self.cfg.dynamics == Dynamics::Ideal {
                    new_seeker.state.vel = DVec2::ZERO;
                    new_seeker.state.omega = 0.0;
                }
                // The old seeker turns passive and picks a target away from the new one.
                drew[by] = Some(self.draw_target(by));
            }
        }

        self.frame += 1;
        self.last = self.snapshot(tag, drew);
        &self.last
    }

    fn closest_other(&self, i: usize) -> usize {
        let p = self.robots[i].state.pos;
        (0..self.robots.len())
            .filter(|&j| j != i)
            .min_by(|&a, &b| {
                let da = self.robots[a].state.pos.distance_squared(p);
                let db = self.robots[b].state.pos.distance_squared(p);
                da.total_cmp(&db)
            })
            .unwrap_or(i)
    }

    /// Draws robot `i` a target uniformly over the field, rejecting candidates within the
    /// rejection radius of the seeker. Returns the seeker's position at the draw.
    fn draw_target(&mut self, i: usize) -> DVec2 {
        let seeker_pos = self.robots[self.seeker].state.pos;
        let (xl, yl) = (self.cfg.x_limit(), self.cfg.y_limit());
        let target = loop {
            let candidate = DVec2::new(
                self.rng.random_range(-xl..=xl),
                self.rng.random_range(-yl..=yl),
            );
            // The circle of rejection covers at most π m² of the 13 m² field: this ends fast.
            if candidate.distance(seeker_pos) >= self.cfg.target_rejection_mm {
                break candidate;
            }
        };
        self.robots[i].target = target;
        self.robots[i].frames_on_target = 0;
        seeker_pos
    }

    fn snapshot(&self, tag: Option<Tag>, drew_target: Vec<Option<DVec2>>) -> Snapshot {
        Snapshot {
            frame: self.frame,
            t: self.frame as f64 * self.cfg.dt(),
            robots: self
                .robots
                .iter()
                .map(|r| RobotState {
                    theta: wrap_angle(r.state.theta),
                    ..r.state
                })
                .collect(),
            seeker: self.seeker,
            pause_left: self.pause_left,
            tag,
            targets: self.robots.iter().map(|r| r.target).collect(),
            drew_target,
        }
    }
}

/// Initial placement: no overlaps, and the passive robots at least the rejection radius from
/// the seeker so that the game does not open with a tag. Whole placements are drawn until one
/// fits (at the default density about one in five fits at 32 robots).
fn initial_positions(cfg: &WorldConfig, rng: &mut ChaCha8Rng, seeker: usize) -> Vec<DVec2> {
    let (xl, yl) = (cfg.x_limit(), cfg.y_limit());
    let n = cfg.robots;
    loop {
        let p: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(rng.random_range(-xl..=xl), rng.random_range(-yl..=yl)))
            .collect();
        let separated = (0..n).all(|i| {
            (0..n).all(|j| {
                let d = p[i].distance(p[j]);
                let min = if i == seeker || j == seeker {
                    cfg.target_rejection_mm
                } else {
                    3.0 * cfg.robot_radius_mm
                };
                i == j || d >= min
            })
        });
        if separated {
            return p;
        }
    }
}

impl World {
    /// Convenience: advances `n` frames, returning the snapshots.
    pub fn run(&mut self, n: usize) -> Vec<Snapshot> {
        (0..n).map(|_| self.step().clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        use std::f64::consts::PI;
        for k in -20..=20 {
            let a = k as f64 * 0.7;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(
                ((a - w) / (2.0 * PI)).fract().abs() < 1e-9
                    || ((a - w) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9
            );
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
    }
}
