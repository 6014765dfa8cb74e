//! Motion integration, field bounds and contact between robots.

use glam::DVec2;

use crate::world_config::WorldConfig;

/// One robot's true state.
#[derive(Debug, Clone, Copy, PartialEq)]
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

pub(crate) fn integrate(states: &mut [RobotState], dt: f64) {
    for s in states.iter_mut() {
        s.pos += s.vel * dt;
        s.theta += s.omega * dt;
    }
}

/// Keeps every robot inside the field and pushes overlapping robots apart along the line of
/// their centres. An `immovable` robot (the paused seeker) is never pushed. Velocity into a
/// wall or into another robot is removed, so robots slide along what they touch.
pub(crate) fn resolve_contacts(
    states: &mut [RobotState],
    cfg: &WorldConfig,
    immovable: Option<usize>,
) {
    let contact = 2.0 * cfg.robot_radius_mm;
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
                        against_wall(&states[i], -normal, cfg),
                        against_wall(&states[j], normal, cfg),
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
            moved |= clamp_to_field(s, cfg);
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
fn against_wall(s: &RobotState, push: DVec2, cfg: &WorldConfig) -> bool {
    let (xl, yl) = (cfg.x_limit(), cfg.y_limit());
    let eps = 1e-9;
    (s.pos.x >= xl - eps && push.x > 0.0)
        || (s.pos.x <= -xl + eps && push.x < 0.0)
        || (s.pos.y >= yl - eps && push.y > 0.0)
        || (s.pos.y <= -yl + eps && push.y < 0.0)
}

fn clamp_to_field(s: &mut RobotState, cfg: &WorldConfig) -> bool {
    let (xl, yl) = (cfg.x_limit(), cfg.y_limit());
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
