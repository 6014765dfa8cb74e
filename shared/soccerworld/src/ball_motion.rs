//! The ball on its own: it rolls with constant deceleration, bounces off robots, and leaves
//! the field over a line or into a goal.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::soccer_config::FieldGeometry;

/// The ball's true state, mm and mm/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallState {
    pub pos: DVec2,
    pub vel: DVec2,
}

/// One step of rolling under a constant deceleration `decel`: the speed falls by `decel · dt`,
/// the ball travels the step's mean speed, and a ball that would turn back stops where its
/// speed reaches zero (v² / 2a from where it was).
pub fn roll(ball: &mut BallState, decel: f64, dt: f64) {
    let speed = ball.vel.length();
    if speed == 0.0 {
        return;
    }
    let direction = ball.vel / speed;
    let next = speed - decel * dt;
    if next <= 0.0 {
        ball.pos += direction * (speed * speed / (2.0 * decel));
        ball.vel = DVec2::ZERO;
    } else {
        ball.pos += direction * (0.5 * (speed + next) * dt);
        ball.vel = direction * next;
    }
}

/// Bounces a ball that overlaps a robot (centres closer than `contact`): it is put back on
/// the robot's surface, and its velocity towards the robot, relative to the robot, is
/// reflected with `restitution`. Returns whether the ball touched the robot.
pub fn bounce_off(
    ball: &mut BallState,
    robot_pos: DVec2,
    robot_vel: DVec2,
    contact: f64,
    restitution: f64,
) -> bool {
    let delta = ball.pos - robot_pos;
    let distance = delta.length();
    if distance >= contact {
        return false;
    }
    let normal = if distance > 1e-9 {
        delta / distance
    } else {
        DVec2::X
    };
    ball.pos = robot_pos + normal * contact;
    let relative = ball.vel - robot_vel;
    let towards = relative.dot(normal);
    if towards < 0.0 {
        ball.vel -= normal * ((1.0 + restitution) * towards);
    }
    true
}

/// How the ball left the field in a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Crossing {
    /// Wholly over a goal line between the posts: a goal against the side that defends it
    /// (`side` −1: the goal at −x, blue's; +1: yellow's).
    Goal { side: i8 },
    /// Wholly over a goal line outside the posts, at `y`.
    GoalLine { side: i8, y: f64 },
    /// Wholly over a touch line (`side` −1: y < 0), at `x`.
    TouchLine { side: i8, x: f64 },
}

/// Where the ball, moving from `from` to `to`, left the field, if it did: the ball is out once
/// its whole body is over a line.
pub fn crossing(
    from: DVec2,
    to: DVec2,
    field: &FieldGeometry,
    ball_radius: f64,
) -> Option<Crossing> {
    let x_line = field.half_length() + ball_radius;
    let y_line = field.half_width() + ball_radius;
    let out_x = to.x.abs() > x_line;
    let out_y = to.y.abs() > y_line;
    if !out_x && !out_y {
        return None;
    }
    // The share of the step at which each line was crossed; the earlier one is the crossing.
    let at = |from: f64, to: f64, line: f64| {
        let line = line * to.signum();
        if (to - from).abs() < 1e-12 {
            1.0
        } else {
            ((line - from) / (to - from)).clamp(0.0, 1.0)
        }
    };
    let sx = if out_x {
        at(from.x, to.x, x_line)
    } else {
        f64::INFINITY
    };
    let sy = if out_y {
        at(from.y, to.y, y_line)
    } else {
        f64::INFINITY
    };
    if sx <= sy {
        let y = from.y + (to.y - from.y) * sx;
        let side = to.x.signum() as i8;
        if y.abs() < field.goal_width_mm / 2.0 {
            Some(Crossing::Goal { side })
        } else {
            Some(Crossing::GoalLine { side, y })
        }
    } else {
        let x = from.x + (to.x - from.x) * sy;
        Some(Crossing::TouchLine {
            side: to.y.signum() as i8,
            x,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rolling_ball_loses_the_deceleration_each_step_and_stops_at_v_squared_over_2a() {
        let (decel, dt) = (400.0, 1.0 / 60.0);
        let mut ball = BallState {
            pos: DVec2::ZERO,
            vel: DVec2::new(3000.0, 4000.0),
        };
        let mut speeds = vec![ball.vel.length()];
        while ball.vel != DVec2::ZERO {
            roll(&mut ball, decel, dt);
            speeds.push(ball.vel.length());
            assert!(speeds.len() < 10_000, "the ball never stopped");
        }
        for w in speeds.windows(2).take(speeds.len() - 2) {
            assert!(
                (w[0] - w[1] - decel * dt).abs() < 1e-9,
                "{} -> {}",
                w[0],
                w[1]
            );
        }
        let travelled = ball.pos.length();
        let expected = 5000.0f64.powi(2) / (2.0 * decel);
        assert!(
            (travelled - expected).abs() < 1e-6,
            "{travelled} against {expected}"
        );
        assert!(
            ball.pos.angle_to(DVec2::new(3.0, 4.0)).abs() < 1e-12,
            "it rolls straight"
        );
    }

    #[test]
    fn a_ball_hitting_a_still_robot_head_on_comes_back_at_the_restitutions_share() {
        let mut ball = BallState {
            pos: DVec2::new(100.0, 0.0),
            vel: DVec2::new(-2000.0, 0.0),
        };
        assert!(bounce_off(&mut ball, DVec2::ZERO, DVec2::ZERO, 111.5, 0.5));
        assert_eq!(ball.pos, DVec2::new(111.5, 0.0));
        assert!(
            (ball.vel - DVec2::new(1000.0, 0.0)).length() < 1e-9,
            "{}",
            ball.vel
        );
        let mut clear = BallState {
            pos: DVec2::new(200.0, 0.0),
            vel: DVec2::new(-2000.0, 0.0),
        };
        assert!(!bounce_off(
            &mut clear,
            DVec2::ZERO,
            DVec2::ZERO,
            111.5,
            0.5
        ));
    }

    #[test]
    fn the_ball_is_out_only_when_wholly_over_a_line_and_a_goal_only_between_the_posts() {
        let field = FieldGeometry::division_b();
        let r = 21.5;
        let inside = DVec2::new(4400.0, 0.0);
        assert_eq!(
            crossing(inside, DVec2::new(4500.0 + r - 1.0, 0.0), &field, r),
            None
        );
        assert_eq!(
            crossing(inside, DVec2::new(4530.0, 100.0), &field, r),
            Some(Crossing::Goal { side: 1 })
        );
        match crossing(
            DVec2::new(-4400.0, 900.0),
            DVec2::new(-4600.0, 900.0),
            &field,
            r,
        ) {
            Some(Crossing::GoalLine { side: -1, y }) => assert!((y - 900.0).abs() < 1e-9),
            other => panic!("expected the goal line at y 900, found {other:?}"),
        }
        match crossing(
            DVec2::new(100.0, 2990.0),
            DVec2::new(140.0, 3030.0),
            &field,
            r,
        ) {
            Some(Crossing::TouchLine { side: 1, x }) => {
                assert!((x - 131.5).abs() < 1e-9, "crossed at x {x}")
            }
            other => panic!("expected the touch line, found {other:?}"),
        }
    }
}
