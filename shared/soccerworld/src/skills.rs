//! The skills a role is made of: where a robot drives and where it faces, for the goalie, the
//! robot going for the ball, the holder's aim, a receiver, a marker, a wall and a supporter;
//! and the rules every target obeys (defense areas, the stop distance, the kick-off's halves).

use glam::DVec2;
use rand::Rng;

use crate::ball_motion::BallState;
use crate::field_geometry::{
    attack_sign, in_defense_area, interception, lane_clearance, outside_defense_areas, own_goal,
    robot_bounds,
};
use crate::referee::{Phase, Restart};
use crate::soccer_config::{Division, SoccerConfig};
use seeker_tagworld::RobotState;

/// A marker stands this far goal-side of its opponent, mm.
pub const MARK_DISTANCE_MM: f64 = 400.0;
/// A pass lane with less room than this is closed, mm (a robot's width and a margin).
pub const OPEN_LANE_MM: f64 = 250.0;
/// A shot needs this much room beside its line, mm.
pub const OPEN_SHOT_MM: f64 = 80.0;
/// Targets keep this much more than the rules' distances, mm, so a robot that overshoots stays
/// legal.
const MARGIN_MM: f64 = 60.0;

/// One robot's order for a frame: where to drive, how fast at most, where to face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub target: DVec2,
    pub heading: f64,
    pub max_speed: f64,
}

impl Drive {
    pub fn to(target: DVec2, face: DVec2, from: DVec2, max_speed: f64) -> Self {
        let d = face - from;
        let heading = if d.length_squared() > 1.0 {
            d.y.atan2(d.x)
        } else {
            0.0
        };
        Self {
            target,
            heading,
            max_speed,
        }
    }
}

/// The dribbler's point of a robot: its front, where a held ball's centre sits.
pub fn dribbler_point(cfg: &SoccerConfig, robot: &RobotState) -> DVec2 {
    robot.pos + DVec2::from_angle(robot.theta) * (cfg.robot_radius_mm + cfg.ball_radius_mm)
}

/// Where a robot stands to meet a ball at `p` coming from direction `from_dir` (a unit vector
/// pointing from `p` back along the ball's way): its front on `p`.
fn stand_behind(cfg: &SoccerConfig, p: DVec2, from_dir: DVec2) -> DVec2 {
    p + from_dir * (cfg.robot_radius_mm + cfg.ball_radius_mm)
}

/// The goalie: on the line from its goal's centre to the ball, 350 mm out and between the
/// posts; out to a slow ball in its own defense area.
pub fn goalie(cfg: &SoccerConfig, team: usize, me: &RobotState, ball: &BallState) -> Drive {
    let field = &cfg.field;
    let goal = own_goal(field, team);
    let side = -attack_sign(team);
    let top = cfg.motion.max_speed_mm_s;
    if in_defense_area(field, side, ball.pos, 0.0) && ball.vel.length() < 1500.0 {
        return chase(cfg, me, ball);
    }
    let post = field.goal_width_mm / 2.0 - cfg.robot_radius_mm;
    // A ball on its way into the goal: to where it will cross the goalie's line.
    let line_x = goal.x - side * (cfg.robot_radius_mm + 60.0);
    if ball.vel.x * side > 300.0 {
        let y = ball.pos.y + ball.vel.y * (line_x - ball.pos.x) / ball.vel.x;
        if y.abs() < field.goal_width_mm / 2.0 + 200.0 {
            let p = DVec2::new(line_x, y.clamp(-post, post));
            return Drive::to(p, ball.pos, p, top);
        }
    }
    let to_ball = (ball.pos - goal).normalize_or(DVec2::new(attack_sign(team), 0.0));
    let mut p = goal + to_ball * 350.0;
    p.y = p.y.clamp(-post, post);
    let inside = field.half_length() - cfg.robot_radius_mm;
    p.x = p.x.clamp(-inside, inside);
    Drive::to(p, ball.pos, p, top)
}

/// Going for a loose ball: to where it can be met first, the front towards it. A held ball is
/// pressed: the front on the ball from this robot's side.
pub fn chase(cfg: &SoccerConfig, me: &RobotState, ball: &BallState) -> Drive {
    let meet = meeting_point(cfg, me, ball);
    let back = (me.pos - meet).normalize_or(DVec2::X);
    Drive::to(
        stand_behind(cfg, meet, back),
        meet,
        me.pos,
        cfg.motion.max_speed_mm_s,
    )
}

/// Meeting a pass: on the ball's way, the front against it.
pub fn receive(cfg: &SoccerConfig, me: &RobotState, ball: &BallState) -> Drive {
    let meet = meeting_point(cfg, me, ball);
    let back = (-ball.vel).normalize_or((ball.pos - meet).normalize_or(DVec2::X));
    Drive::to(
        stand_behind(cfg, meet, back),
        ball.pos,
        me.pos,
        cfg.motion.max_speed_mm_s,
    )
}

/// Where a robot at its top speed first meets the rolling ball with its front.
fn meeting_point(cfg: &SoccerConfig, me: &RobotState, ball: &BallState) -> DVec2 {
    let reach = cfg.robot_radius_mm + cfg.ball_radius_mm;
    let top = cfg.motion.max_speed_mm_s;
    interception(
        me.pos,
        top,
        ball.pos,
        ball.vel,
        cfg.ball_deceleration_mm_s2,
        reach,
    )
}

/// Marking: goal-side of the opponent, facing the ball.
pub fn mark(cfg: &SoccerConfig, team: usize, opponent: DVec2, ball: DVec2, me: DVec2) -> Drive {
    let goal = own_goal(&cfg.field, team);
    let p = opponent + (goal - opponent).normalize_or(DVec2::X) * MARK_DISTANCE_MM;
    Drive::to(p, ball, me, cfg.motion.max_speed_mm_s)
}

/// Walls a team puts on its defense area's edge: one in division B, two in A.
pub fn walls(cfg: &SoccerConfig) -> usize {
    match cfg.division {
        Division::B => 1,
        Division::A => 2,
    }
}

/// The wall's spots: on a circle about the goal just outside the defense area, towards the
/// ball, side by side.
pub fn wall_spots(cfg: &SoccerConfig, team: usize, ball: DVec2, count: usize) -> Vec<DVec2> {
    let field = &cfg.field;
    let goal = own_goal(field, team);
    let inward = attack_sign(team);
    let radius = field.defense_depth_mm.hypot(field.defense_width_mm / 2.0)
        + cfg.robot_radius_mm
        + MARGIN_MM;
    let d = ball - goal;
    let angle = d.y.atan2(d.x * inward).clamp(-1.2, 1.2);
    let step = (2.0 * cfg.robot_radius_mm + 20.0) / radius;
    (0..count)
        .map(|k| {
            let a = angle + (k as f64 - (count as f64 - 1.0) / 2.0) * step;
            goal + DVec2::new(a.cos() * inward, a.sin()) * radius
        })
        .collect()
}

/// The holder's best pass: the teammate with the clearest lane within range, and its lane's
/// room. `mates` are (index, position) of the holder's field teammates but itself.
pub fn best_pass(
    cfg: &SoccerConfig,
    team: usize,
    from: DVec2,
    mates: &[(usize, DVec2)],
    opponents: &[DVec2],
) -> Option<(usize, f64)> {
    let range = match cfg.division {
        Division::B => 5000.0,
        Division::A => 6500.0,
    };
    let r = cfg.robot_radius_mm;
    mates
        .iter()
        .filter(|(_, p)| (800.0..=range).contains(&from.distance(*p)))
        .map(|&(i, p)| {
            let room = lane_clearance(from, p, opponents.iter().copied(), r);
            let progress = (p.x - from.x) * attack_sign(team);
            (i, room, room.min(1000.0) + 0.3 * progress)
        })
        .max_by(|a, b| a.2.total_cmp(&b.2).then(b.0.cmp(&a.0)))
        .map(|(i, room, _)| (i, room))
}

/// The holder's best shot: the point on the opponents' goal line with the most room beside the
/// ball's line, the room, and the distance to it.
pub fn best_shot(
    cfg: &SoccerConfig,
    team: usize,
    from: DVec2,
    blockers: &[DVec2],
) -> (DVec2, f64, f64) {
    let field = &cfg.field;
    let x = attack_sign(team) * field.half_length();
    let usable = field.goal_width_mm / 2.0 - cfg.ball_radius_mm - 20.0;
    let r = cfg.robot_radius_mm;
    [-0.8, -0.4, 0.0, 0.4, 0.8]
        .into_iter()
        .map(|s| {
            let p = DVec2::new(x, s * usable);
            (
                p,
                lane_clearance(from, p, blockers.iter().copied(), r),
                from.distance(p),
            )
        })
        .max_by(|a, b| {
            a.1.total_cmp(&b.1)
                .then(b.0.y.abs().total_cmp(&a.0.y.abs()))
        })
        .expect("five candidate points")
}

/// The speed that brings a pass over `distance` to its receiver at the config's arrival speed:
/// v₀ = √(v² + 2·a·d), at most the top kick speed.
pub fn pass_speed(cfg: &SoccerConfig, distance: f64) -> f64 {
    let v = cfg.pass_arrival_speed_mm_s;
    (v * v + 2.0 * cfg.ball_deceleration_mm_s2 * distance)
        .sqrt()
        .min(cfg.max_kick_speed_mm_s)
}

/// Shots are taken from at most this far from the goal, mm.
pub fn shot_range(cfg: &SoccerConfig) -> f64 {
    0.4 * cfg.field.length_mm
}

/// Open spots for `count` supporters: drawn about a grid ahead of the ball, each scored by its
/// room from the opponents and its lane from the ball, at least 1.2 m apart. Drawn from `rng`
/// so that games differ by seed.
pub fn open_spots(
    cfg: &SoccerConfig,
    team: usize,
    ball: DVec2,
    opponents: &[DVec2],
    count: usize,
    rng: &mut impl Rng,
) -> Vec<DVec2> {
    let field = &cfg.field;
    let sign = attack_sign(team);
    let bounds = robot_bounds(cfg);
    let mut candidates = Vec::new();
    for fx in [-0.15, 0.05, 0.2, 0.33] {
        for fy in [-0.38, -0.15, 0.15, 0.38] {
            let jitter = DVec2::new(
                rng.random_range(-400.0..400.0),
                rng.random_range(-400.0..400.0),
            );
            let mut p = DVec2::new(sign * fx * field.length_mm, fy * field.width_mm) + jitter;
            p.x = p.x.clamp(-bounds.x_limit + 300.0, bounds.x_limit - 300.0);
            p.y =
                p.y.clamp(-field.half_width() + 300.0, field.half_width() - 300.0);
            candidates.push(outside_defense_areas(
                field,
                p,
                cfg.robot_radius_mm + MARGIN_MM,
            ));
        }
    }
    let r = cfg.robot_radius_mm;
    let score = |p: DVec2| {
        let room = opponents
            .iter()
            .map(|o| o.distance(p))
            .fold(f64::INFINITY, f64::min)
            .min(1500.0);
        let lane = lane_clearance(ball, p, opponents.iter().copied(), r).min(800.0);
        let far = (ball.distance(p) - 3500.0).max(0.0);
        room + lane - 0.5 * far
    };
    let mut chosen: Vec<DVec2> = Vec::with_capacity(count);
    while chosen.len() < count {
        let best = candidates
            .iter()
            .copied()
            .filter(|p| chosen.iter().all(|c| c.distance(*p) >= 1200.0))
            .max_by(|a, b| score(*a).total_cmp(&score(*b)));
        match best {
            Some(p) => chosen.push(p),
            // Too few far-apart spots: the rest take the best left.
            None => chosen.push(candidates[chosen.len() % candidates.len()]),
        }
    }
    chosen
}

/// What the rules let a robot's target be: field players stay out of both defense areas; in a
/// stop, and for the team not taking a restart, everyone keeps the stop distance from the ball;
/// at a kick-off each team stays in its own half and the team not kicking off out of the centre
/// circle. `kicker` is the robot taking a restart that is ready.
pub fn legal_target(
    cfg: &SoccerConfig,
    team: usize,
    is_goalie: bool,
    kicker: bool,
    phase: &Phase,
    ball: DVec2,
    target: DVec2,
) -> DVec2 {
    let field = &cfg.field;
    let r = cfg.robot_radius_mm;
    let mut p = target;
    let restart = phase.restart();
    if let Some((Restart::KickOff, kicking)) = restart
        && !kicker
    {
        let own = -attack_sign(team);
        // Own half: x·own ≥ r.
        if p.x * own < r + MARGIN_MM {
            p.x = own * (r + MARGIN_MM);
        }
        if kicking != Some(team) {
            let circle = field.centre_circle_radius_mm + r + MARGIN_MM;
            if p.length() < circle {
                p = p.normalize_or(DVec2::new(own, 0.0)) * circle;
                if p.x * own < r + MARGIN_MM {
                    p.x = own * (r + MARGIN_MM);
                    p.y = (circle * circle - p.x * p.x).max(0.0).sqrt()
                        * if target.y < 0.0 { -1.0 } else { 1.0 };
                }
            }
        }
    }
    let keep_away = match *phase {
        Phase::Stop { .. } => true,
        Phase::Ready { team: kicking, .. } => kicking != team || !kicker,
        Phase::Running => false,
    };
    if keep_away {
        let distance = cfg.stop_distance_mm + r + MARGIN_MM;
        let d = p - ball;
        if d.length() < distance {
            p = ball + d.normalize_or(DVec2::new(-attack_sign(team), 0.0)) * distance;
        }
    }
    if !is_goalie {
        p = outside_defense_areas(field, p, r + MARGIN_MM);
    }
    let bounds = robot_bounds(cfg);
    p.x = p.x.clamp(-bounds.x_limit, bounds.x_limit);
    p.y = p.y.clamp(-bounds.y_limit, bounds.y_limit);
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field_geometry::{BLUE, YELLOW};

    #[test]
    fn a_pass_reaches_its_receiver_at_the_arrival_speed() {
        let cfg = SoccerConfig::division_b();
        let d = 3000.0;
        let v0 = pass_speed(&cfg, d);
        let arrival = (v0 * v0 - 2.0 * cfg.ball_deceleration_mm_s2 * d).sqrt();
        assert!(
            (arrival - cfg.pass_arrival_speed_mm_s).abs() < 1e-9,
            "{arrival}"
        );
        assert_eq!(pass_speed(&cfg, 1e9), cfg.max_kick_speed_mm_s);
    }

    #[test]
    fn wall_spots_lie_outside_the_defense_area_towards_the_ball() {
        for cfg in [SoccerConfig::division_b(), SoccerConfig::division_a()] {
            for team in [BLUE, YELLOW] {
                for ball in [
                    DVec2::ZERO,
                    DVec2::new(-3000.0, 2500.0),
                    DVec2::new(3000.0, -2500.0),
                ] {
                    for p in wall_spots(&cfg, team, ball, walls(&cfg)) {
                        let side = -attack_sign(team);
                        assert!(
                            !in_defense_area(&cfg.field, side, p, cfg.robot_radius_mm),
                            "{p}"
                        );
                        let goal = own_goal(&cfg.field, team);
                        assert!((p - goal).dot(ball - goal) > 0.0 || ball.x * side > 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn a_legal_target_keeps_the_stop_distance_the_halves_and_the_defense_areas() {
        let cfg = SoccerConfig::division_b();
        let stop = Phase::Stop {
            frames_left: 10,
            restart: Restart::KickOff,
            team: Some(BLUE),
        };
        let ball = DVec2::ZERO;
        let p = legal_target(
            &cfg,
            YELLOW,
            false,
            false,
            &stop,
            ball,
            DVec2::new(-200.0, 50.0),
        );
        assert!(p.x >= cfg.robot_radius_mm, "yellow keeps to its half: {p}");
        assert!(
            p.length() >= cfg.stop_distance_mm + cfg.robot_radius_mm,
            "{p}"
        );
        assert!(
            p.length() >= cfg.field.centre_circle_radius_mm + cfg.robot_radius_mm,
            "{p}"
        );
        let inside_area = DVec2::new(-4300.0, 0.0);
        let p = legal_target(&cfg, BLUE, false, false, &Phase::Running, ball, inside_area);
        assert!(
            !in_defense_area(&cfg.field, -1.0, p, cfg.robot_radius_mm),
            "{p}"
        );
        let goalie = legal_target(&cfg, BLUE, true, false, &Phase::Running, ball, inside_area);
        assert_eq!(goalie, inside_area, "the goalie may stand in its area");
    }
}
