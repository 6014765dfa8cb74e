//! The plays, in the style of STP (skills, tactics and plays; CMDragons, the paper's own team):
//! every frame each team gives each of its robots one role, and that role is the robot's
//! activity label. The roles:
//! - the goalie (the team's first robot);
//! - one robot on the ball: going for it, dribbling it, then passing or shooting;
//! - a receiver while a pass is on its way;
//! - walls on the defense area's edge (one in division B, two in A);
//! - the team that last touched the ball attacks: its other robots get open; the other team
//!   defends: its other robots each mark one opponent, the most dangerous first.

use glam::DVec2;
use rand::Rng;

use crate::activity::{Activity, AgentActivity};
use crate::ball_motion::BallState;
use crate::field_geometry::{attack_sign, own_goal};
use crate::referee::{Phase, Restart};
use crate::skills::{self, Drive, OPEN_LANE_MM, OPEN_SHOT_MM};
use crate::soccer_config::SoccerConfig;
use seeker_tagworld::{RobotState, physics::wrap_angle};

/// A kicker keeps its passing or shooting label this many frames after the kick.
pub const FOLLOW_THROUGH_FRAMES: u32 = 15;
/// A robot newly on the ball takes over only if it gets there this much sooner, s.
const CHASER_HYSTERESIS_S: f64 = 0.3;
/// Supporters look for new open spots this often, frames.
const SPOT_REFRESH_FRAMES: u64 = 90;
/// A holder that has dribbled this far stops and kicks, mm (the rules allow 1 m; turning with
/// the ball and braking carry it further).
const DRIBBLE_BEFORE_KICK_MM: f64 = 550.0;
/// A holder kicks by this many frames at the latest.
const HOLD_FRAMES_MAX: u32 = 90;
/// …and looks for a pass or shot from this many on, having turned with the ball.
const HOLD_FRAMES_MIN: u32 = 20;
/// A kick leaves when the robot faces its aim this closely, rad.
const AIM_TOLERANCE_RAD: f64 = 0.07;

/// A pass on its way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PassInFlight {
    pub passer: usize,
    pub receiver: usize,
}

/// What a kick is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum KickKind {
    Pass { to: usize },
    Shot,
}

/// A holder's kick, before the world adds its error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kick {
    pub robot: usize,
    pub direction: f64,
    pub speed: f64,
    pub kind: KickKind,
}

/// What the teams see: the world's true state (the AI is not the recognizer's subject's
/// sensing, so it sees truth).
pub struct Situation<'a> {
    pub cfg: &'a SoccerConfig,
    pub robots: &'a [RobotState],
    pub ball: BallState,
    pub holder: Option<usize>,
    pub phase: Phase,
    pub pass: Option<PassInFlight>,
    pub last_touch: Option<usize>,
    pub frame: u64,
    /// How far the holder has carried the ball, mm.
    pub dribbled_mm: f64,
    /// Frames the holder has held it.
    pub held_frames: u32,
}

impl Situation<'_> {
    fn team_of(&self, robot: usize) -> usize {
        robot / self.cfg.robots_per_team
    }

    fn members(&self, team: usize) -> std::ops::Range<usize> {
        let n = self.cfg.robots_per_team;
        team * n..(team + 1) * n
    }

    /// Whether `team` attacks: it holds the ball or its pass is on the way, it takes the
    /// restart being prepared, or it touched the ball last.
    fn attacking(&self, team: usize) -> bool {
        if let Some(h) = self.holder {
            return self.team_of(h) == team;
        }
        if let Some(p) = self.pass {
            return self.team_of(p.passer) == team;
        }
        if let Some((_, Some(kicking))) = self.phase.restart() {
            return kicking == team;
        }
        self.last_touch.map(|t| self.team_of(t)) == Some(team)
    }
}

/// What a team remembers between frames, so roles do not flicker.
#[derive(Debug, Clone, Default)]
pub struct TeamMemory {
    chaser: Option<usize>,
    walls: Vec<usize>,
    /// Each marker's opponent, by robot.
    marks: Vec<(usize, usize)>,
    /// Each supporter's spot, by robot, and when the spots were drawn.
    spots: Vec<(usize, DVec2)>,
    spots_drawn: Option<u64>,
    follow_through: Option<(usize, AgentActivity, u32)>,
}

/// One team's orders for a frame: each of its robots' drive and activity, and the holder's
/// kick if it kicks now.
pub struct TeamOrders {
    pub orders: Vec<(usize, Drive, AgentActivity)>,
    pub kick: Option<Kick>,
}

/// Plans `team`'s frame.
pub fn plan(team: usize, s: &Situation, memory: &mut TeamMemory, rng: &mut impl Rng) -> TeamOrders {
    let cfg = s.cfg;
    let members = s.members(team);
    let goalie = members.start;
    let opponents_range = s.members(1 - team);
    let mut orders: Vec<(usize, Drive, AgentActivity)> = Vec::with_capacity(members.len());
    let mut kick = None;
    let mut free: Vec<usize> = members.clone().skip(1).collect();

    // The goalie, and the ball in its hands.
    if s.holder == Some(goalie) {
        let (drive, _, goalie_kick) = holder_play(team, goalie, s, true);
        orders.push((goalie, drive, AgentActivity::new(Activity::Goalie)));
        kick = goalie_kick;
    } else {
        let goalie_drive = skills::goalie(cfg, team, &s.robots[goalie], &s.ball);
        orders.push((goalie, goalie_drive, AgentActivity::new(Activity::Goalie)));
    }

    // The kicker following its kick through.
    if let Some((robot, activity, left)) = memory.follow_through {
        if left == 0 || s.holder.is_some() && s.holder != Some(robot) || s.phase.restart().is_some()
        {
            memory.follow_through = None;
        } else {
            memory.follow_through = Some((robot, activity, left - 1));
            let me = &s.robots[robot];
            orders.push((robot, Drive::to(me.pos, s.ball.pos, me.pos, 0.0), activity));
            free.retain(|&r| r != robot);
        }
    }

    // The robot on the ball.
    let on_ball = match s.holder {
        Some(h) if members.contains(&h) && h != goalie => Some(h),
        Some(h) if members.contains(&h) => None,
        _ => match s.pass {
            Some(p) if members.contains(&p.receiver) => None,
            _ => chaser(team, s, memory, &free),
        },
    };
    memory.chaser = on_ball;
    if let Some(robot) = on_ball.filter(|r| free.contains(r)) {
        free.retain(|&r| r != robot);
        if s.holder == Some(robot) {
            let (drive, activity, holder_kick) = holder_play(team, robot, s, false);
            if holder_kick.is_some() {
                kick = holder_kick;
                memory.follow_through = Some((robot, activity, FOLLOW_THROUGH_FRAMES));
            }
            orders.push((robot, drive, activity));
        } else {
            let me = &s.robots[robot];
            let drive = match s.phase {
                Phase::Stop { .. } => {
                    Drive::to(me.pos, s.ball.pos, me.pos, cfg.motion.max_speed_mm_s)
                }
                _ => skills::chase(cfg, me, &s.ball),
            };
            orders.push((robot, drive, AgentActivity::new(Activity::GoingForBall)));
        }
    }

    // The receiver.
    if let Some(p) = s.pass.filter(|p| free.contains(&p.receiver)) {
        free.retain(|&r| r != p.receiver);
        let drive = skills::receive(cfg, &s.robots[p.receiver], &s.ball);
        orders.push((
            p.receiver,
            drive,
            AgentActivity::at(Activity::Receiving, p.passer),
        ));
    }

    // The walls: the robots nearest their spots, keeping last frame's where they can.
    let spots = skills::wall_spots(cfg, team, s.ball.pos, skills::walls(cfg).min(free.len()));
    memory.walls.retain(|r| free.contains(r));
    memory.walls.truncate(spots.len());
    while memory.walls.len() < spots.len() {
        let spot = spots[memory.walls.len()];
        let nearest = nearest(
            &free,
            |r| !memory.walls.contains(&r),
            |r| s.robots[r].pos.distance(spot),
        );
        memory
            .walls
            .push(nearest.expect("a free robot per wall spot"));
    }
    // Wall robots take the spot nearest them in order across the goal.
    let mut walls = memory.walls.clone();
    walls.sort_by(|&a, &b| {
        wall_order(team, s.robots[a].pos).total_cmp(&wall_order(team, s.robots[b].pos))
    });
    for (robot, spot) in walls.into_iter().zip(spots) {
        free.retain(|&r| r != robot);
        let drive = Drive::to(
            spot,
            s.ball.pos,
            s.robots[robot].pos,
            cfg.motion.max_speed_mm_s,
        );
        orders.push((robot, drive, AgentActivity::new(Activity::Defending)));
    }

    if s.attacking(team) {
        memory.marks.clear();
        support(team, s, memory, &free, rng, &mut orders);
    } else {
        memory.spots.clear();
        memory.spots_drawn = None;
        mark_opponents(team, s, memory, &free, opponents_range, &mut orders);
    }

    // Every target obeys the rules.
    let kicker_of_ready = match s.phase {
        Phase::Ready { team: kicking, .. } if kicking == team => on_ball,
        _ => None,
    };
    for (robot, drive, _) in &mut orders {
        drive.target = skills::legal_target(
            cfg,
            team,
            *robot == goalie,
            Some(*robot) == kicker_of_ready || s.holder == Some(*robot),
            &s.phase,
            s.ball.pos,
            drive.target,
        );
    }
    orders.sort_by_key(|o| o.0);
    TeamOrders { orders, kick }
}

/// Along the goal, so two walls do not cross each other's way.
fn wall_order(team: usize, p: DVec2) -> f64 {
    p.y * attack_sign(team)
}

fn nearest(
    candidates: &[usize],
    allowed: impl Fn(usize) -> bool,
    distance: impl Fn(usize) -> f64,
) -> Option<usize> {
    candidates
        .iter()
        .copied()
        .filter(|&r| allowed(r))
        .min_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)))
}

/// The robot that goes for the ball: the one that meets it first, last frame's unless another
/// is much sooner. In a stop, only the team taking the restart sends one; a forced start's
/// stop sends none.
fn chaser(team: usize, s: &Situation, memory: &TeamMemory, free: &[usize]) -> Option<usize> {
    match s.phase {
        Phase::Stop { team: Some(k), .. } | Phase::Ready { team: k, .. } if k != team => {
            return None;
        }
        Phase::Stop { team: None, .. } => return None,
        _ => {}
    }
    let cfg = s.cfg;
    let top = cfg.motion.max_speed_mm_s;
    let reach = cfg.robot_radius_mm + cfg.ball_radius_mm;
    let eta = |r: usize| {
        let me = s.robots[r].pos;
        let meet = crate::field_geometry::interception(
            me,
            top,
            s.ball.pos,
            s.ball.vel,
            cfg.ball_deceleration_mm_s2,
            reach,
        );
        (me.distance(meet) - reach).max(0.0) / top
    };
    let best = nearest(free, |_| true, eta)?;
    match memory.chaser.filter(|c| free.contains(c)) {
        Some(kept) if eta(kept) <= eta(best) + CHASER_HYSTERESIS_S => Some(kept),
        _ => Some(best),
    }
}

/// The holder's frame: carry the ball towards the goal, then stop, face the aim and kick.
/// Returns its drive, its activity (dribbling, or passing or shooting once it aims) and its
/// kick once it faces the aim.
fn holder_play(
    team: usize,
    robot: usize,
    s: &Situation,
    goalie: bool,
) -> (Drive, AgentActivity, Option<Kick>) {
    let cfg = s.cfg;
    let me = &s.robots[robot];
    let members = s.members(team);
    let mates: Vec<(usize, DVec2)> = members
        .clone()
        .skip(1)
        .filter(|&r| r != robot)
        .map(|r| (r, s.robots[r].pos))
        .collect();
    let opponents: Vec<DVec2> = s.members(1 - team).map(|r| s.robots[r].pos).collect();
    let others: Vec<DVec2> = (0..s.robots.len())
        .filter(|&r| r != robot)
        .map(|r| s.robots[r].pos)
        .collect();
    let ball = s.ball.pos;
    let restart = matches!(s.phase, Phase::Ready { .. }) || s.phase.restart().is_some();
    let must = restart
        || goalie
        || s.dribbled_mm >= DRIBBLE_BEFORE_KICK_MM
        || s.held_frames >= HOLD_FRAMES_MAX;
    let looking = must || s.held_frames >= HOLD_FRAMES_MIN;
    let (shot_point, shot_room, shot_distance) = skills::best_shot(cfg, team, ball, &others);
    let pass = skills::best_pass(cfg, team, ball, &mates, &opponents);
    let kickoff = matches!(s.phase.restart(), Some((Restart::KickOff, _)));
    let can_shoot = !goalie && !kickoff && shot_distance <= skills::shot_range(cfg);
    let aim = if can_shoot && shot_room >= OPEN_SHOT_MM {
        Some((shot_point, KickKind::Shot))
    } else {
        match pass {
            Some((to, room)) if room >= OPEN_LANE_MM || must => {
                Some((s.robots[to].pos, KickKind::Pass { to }))
            }
            _ if must && can_shoot => Some((shot_point, KickKind::Shot)),
            // Nobody in range: clear the ball up the field.
            _ if must => {
                let p = DVec2::new(attack_sign(team) * cfg.field.half_length(), 0.0);
                Some((p, KickKind::Shot))
            }
            _ => None,
        }
    };
    let goal = DVec2::new(attack_sign(team) * cfg.field.half_length(), 0.0);
    let toward_goal = (goal - me.pos).normalize_or(DVec2::X);
    match aim.filter(|_| looking) {
        Some((point, kind)) => {
            let d = point - ball;
            let direction = d.y.atan2(d.x);
            let drive = Drive {
                target: me.pos,
                heading: direction,
                max_speed: 0.0,
            };
            let (speed, activity) = match kind {
                KickKind::Pass { to } => (
                    skills::pass_speed(cfg, ball.distance(s.robots[to].pos)),
                    AgentActivity::at(Activity::Passing, to),
                ),
                KickKind::Shot => (
                    cfg.max_kick_speed_mm_s,
                    AgentActivity::new(Activity::Shooting),
                ),
            };
            let aimed = wrap_angle(direction - me.theta).abs() <= AIM_TOLERANCE_RAD;
            let kick = aimed.then_some(Kick {
                robot,
                direction,
                speed,
                kind,
            });
            (drive, activity, kick)
        }
        None => {
            let target = me.pos + toward_goal * 300.0;
            let drive = Drive::to(target, goal, me.pos, cfg.dribble_speed_mm_s);
            (drive, AgentActivity::new(Activity::Dribbling), None)
        }
    }
}

/// The attacking team's other robots get open, at spots drawn afresh every 1.5 s.
fn support(
    team: usize,
    s: &Situation,
    memory: &mut TeamMemory,
    free: &[usize],
    rng: &mut impl Rng,
    orders: &mut Vec<(usize, Drive, AgentActivity)>,
) {
    let cfg = s.cfg;
    let stale = memory
        .spots_drawn
        .is_none_or(|at| s.frame >= at + SPOT_REFRESH_FRAMES)
        || free
            .iter()
            .any(|r| memory.spots.iter().all(|(k, _)| k != r));
    if stale {
        let opponents: Vec<DVec2> = s.members(1 - team).map(|r| s.robots[r].pos).collect();
        let spots = skills::open_spots(cfg, team, s.ball.pos, &opponents, free.len(), rng);
        // Each spot to the nearest supporter still without one.
        memory.spots.clear();
        for spot in spots {
            let taken: Vec<usize> = memory.spots.iter().map(|(r, _)| *r).collect();
            if let Some(r) = nearest(
                free,
                |r| !taken.contains(&r),
                |r| s.robots[r].pos.distance(spot),
            ) {
                memory.spots.push((r, spot));
            }
        }
        memory.spots_drawn = Some(s.frame);
    }
    for &(robot, spot) in &memory.spots {
        if free.contains(&robot) {
            let drive = Drive::to(
                spot,
                s.ball.pos,
                s.robots[robot].pos,
                cfg.motion.max_speed_mm_s,
            );
            orders.push((robot, drive, AgentActivity::new(Activity::GettingOpen)));
        }
    }
}

/// The defending team's other robots each mark one opponent: the opponents nearest this team's
/// goal first, a marker keeping its opponent while that one is still marked, new pairs by
/// distance. Markers left over join the wall.
fn mark_opponents(
    team: usize,
    s: &Situation,
    memory: &mut TeamMemory,
    free: &[usize],
    opponents: std::ops::Range<usize>,
    orders: &mut Vec<(usize, Drive, AgentActivity)>,
) {
    let cfg = s.cfg;
    let goal = own_goal(&cfg.field, team);
    let opponent_goalie = opponents.start;
    let mut threats: Vec<usize> = opponents
        .filter(|&o| o != opponent_goalie && Some(o) != s.holder)
        .collect();
    threats.sort_by(|&a, &b| {
        s.robots[a]
            .pos
            .distance(goal)
            .total_cmp(&s.robots[b].pos.distance(goal))
            .then(a.cmp(&b))
    });
    threats.truncate(free.len());
    memory
        .marks
        .retain(|(m, o)| free.contains(m) && threats.contains(o));
    for &o in &threats {
        if memory.marks.iter().any(|(_, t)| *t == o) {
            continue;
        }
        let taken: Vec<usize> = memory.marks.iter().map(|(m, _)| *m).collect();
        let opponent = s.robots[o].pos;
        if let Some(m) = nearest(
            free,
            |r| !taken.contains(&r),
            |r| s.robots[r].pos.distance(opponent),
        ) {
            memory.marks.push((m, o));
        }
    }
    memory.marks.sort_unstable();
    for &(m, o) in &memory.marks {
        let drive = skills::mark(cfg, team, s.robots[o].pos, s.ball.pos, s.robots[m].pos);
        orders.push((m, drive, AgentActivity::at(Activity::Marking, o)));
    }
    let spare: Vec<usize> = free
        .iter()
        .copied()
        .filter(|r| memory.marks.iter().all(|(m, _)| m != r))
        .collect();
    if !spare.is_empty() {
        let spots = skills::wall_spots(cfg, team, s.ball.pos, skills::walls(cfg) + spare.len());
        for (robot, spot) in spare.into_iter().zip(spots.into_iter().rev()) {
            let drive = Drive::to(
                spot,
                s.ball.pos,
                s.robots[robot].pos,
                cfg.motion.max_speed_mm_s,
            );
            orders.push((robot, drive, AgentActivity::new(Activity::Defending)));
        }
    }
}
