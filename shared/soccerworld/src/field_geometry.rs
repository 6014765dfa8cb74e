//! Questions the plays ask of the field: which side a team defends, the defense areas, how
//! clear a lane is, where a rolling ball can be met.

use glam::DVec2;

use crate::soccer_config::{FieldGeometry, SoccerConfig};

/// Blue, which defends the goal at −x and kicks off first.
pub const BLUE: usize = 0;
/// Yellow, which defends the goal at +x.
pub const YELLOW: usize = 1;

/// The direction a team attacks along x: blue +1, yellow −1.
pub fn attack_sign(team: usize) -> f64 {
    if team == BLUE { 1.0 } else { -1.0 }
}

/// The centre of the goal `team` defends.
pub fn own_goal(field: &FieldGeometry, team: usize) -> DVec2 {
    DVec2::new(-attack_sign(team) * field.half_length(), 0.0)
}

/// The team a goal side (−1: the goal at −x) belongs to.
pub fn team_of_side(side: i8) -> usize {
    if side < 0 { BLUE } else { YELLOW }
}

/// Whether `p` lies in the defense area of the goal at `side` (−1 or +1), grown by `margin`.
pub fn in_defense_area(field: &FieldGeometry, side: f64, p: DVec2, margin: f64) -> bool {
    let line = side * field.half_length();
    let depth = (line - p.x) * side; // distance inside the field from the goal line
    depth <= field.defense_depth_mm + margin
        && depth >= -field.boundary_mm - margin
        && p.y.abs() <= field.defense_width_mm / 2.0 + margin
}

/// `p` moved out of both defense areas (and their `margin`) by the shortest way, onto the
/// field side: where a field player may stand.
pub fn outside_defense_areas(field: &FieldGeometry, p: DVec2, margin: f64) -> DVec2 {
    let mut q = p;
    for side in [-1.0, 1.0] {
        if in_defense_area(field, side, q, margin) {
            let line = side * field.half_length();
            let front = line - side * (field.defense_depth_mm + margin);
            let to_front = (q.x - front).abs();
            let edge = field.defense_width_mm / 2.0 + margin;
            let to_edge = edge - q.y.abs();
            if to_front <= to_edge {
                q.x = front;
            } else {
                q.y = edge * if q.y < 0.0 { -1.0 } else { 1.0 };
            }
        }
    }
    q
}

/// The largest |x| and |y| of a robot's centre: the field and its run-off.
pub fn robot_bounds(cfg: &SoccerConfig) -> seeker_tagworld::Bounds {
    seeker_tagworld::Bounds {
        x_limit: cfg.field.half_length() + cfg.field.boundary_mm - cfg.robot_radius_mm,
        y_limit: cfg.field.half_width() + cfg.field.boundary_mm - cfg.robot_radius_mm,
    }
}

/// The distance from `p` to the segment from `a` to `b`.
pub fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let length2 = ab.length_squared();
    if length2 < 1e-12 {
        return p.distance(a);
    }
    let s = ((p - a).dot(ab) / length2).clamp(0.0, 1.0);
    p.distance(a + ab * s)
}

/// How much room a ball kicked from `from` to `to` has: the least distance from the lane to
/// any of `blockers`, less a robot's radius (∞ with none).
pub fn lane_clearance(
    from: DVec2,
    to: DVec2,
    blockers: impl Iterator<Item = DVec2>,
    radius: f64,
) -> f64 {
    blockers
        .map(|p| distance_to_segment(p, from, to) - radius)
        .fold(f64::INFINITY, f64::min)
}

/// Where a ball now at `pos` with velocity `vel`, decelerating at `decel`, is `t` s later.
pub fn ball_at(pos: DVec2, vel: DVec2, decel: f64, t: f64) -> DVec2 {
    let speed = vel.length();
    if speed == 0.0 {
        return pos;
    }
    let t = t.min(speed / decel);
    pos + vel / speed * (speed * t - 0.5 * decel * t * t)
}

/// The earliest point where a robot at `robot` driving at `speed` can meet the ball, looked
/// for every 50 ms up to 3 s ahead; the ball's resting point if none.
pub fn interception(
    robot: DVec2,
    speed: f64,
    ball: DVec2,
    vel: DVec2,
    decel: f64,
    reach: f64,
) -> DVec2 {
    for k in 1..=60 {
        let t = k as f64 * 0.05;
        let p = ball_at(ball, vel, decel, t);
        if robot.distance(p) - reach <= speed * t {
            return p;
        }
    }
    ball_at(ball, vel, decel, f64::INFINITY)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_pushed_out_of_a_defense_area_lands_on_its_nearest_edge() {
        let field = FieldGeometry::division_b();
        let inside = DVec2::new(-4200.0, 100.0);
        assert!(in_defense_area(&field, -1.0, inside, 0.0));
        let out = outside_defense_areas(&field, inside, 0.0);
        assert_eq!(out, DVec2::new(-3500.0, 100.0));
        let near_edge = DVec2::new(-4400.0, 950.0);
        assert_eq!(
            outside_defense_areas(&field, near_edge, 0.0),
            DVec2::new(-4400.0, 1000.0)
        );
        let far = DVec2::new(0.0, 0.0);
        assert_eq!(outside_defense_areas(&field, far, 90.0), far);
    }

    #[test]
    fn the_interception_is_on_the_balls_path_and_reachable_in_time() {
        let (ball, vel, decel) = (DVec2::new(0.0, 0.0), DVec2::new(2000.0, 0.0), 400.0);
        let robot = DVec2::new(2000.0, 1000.0);
        let p = interception(robot, 1000.0, ball, vel, decel, 111.5);
        assert!(p.y.abs() < 1e-9 && p.x > 0.0, "{p}");
        let t = (2000.0 - (2000.0f64.powi(2) - 2.0 * decel * p.x).sqrt()) / decel;
        assert!(robot.distance(p) - 111.5 <= 1000.0 * t + 1e-6);
        assert_eq!(ball_at(ball, vel, decel, 100.0), DVec2::new(5000.0, 0.0));
    }
}
