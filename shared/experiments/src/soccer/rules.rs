//! The rules a user would write first for every robot's activity, from the tracks alone: the
//! baseline an activity model must beat. The referee tells which goal each team defends and
//! which robot is each team's goalie (robot id 0 in the simulated league); the rest is
//! geometry:
//! - dribbling: the ball on a robot's front, moving with it;
//! - passing / shooting: the holder the ball just left fast (a shot if its line enters the
//!   goal), for the plays' follow-through;
//! - receiving: the passer's teammate nearest the ball's way ahead, while the pass rolls;
//! - going for the ball: a team's robot nearest the ball that is closing on it;
//! - marking: the nearest opponent within 2.5 m that the robot is goal-side of (within 1.6 rad
//!   of the opponent's line to its goal);
//! - defending: near its own defense area; getting open: the attackers' others.
//!
//! The three distances and the angle were chosen on seeds 1 and 2 of division B (macro-F1
//! 0.658 → 0.702); the benchmark's games are other seeds.

use glam::DVec2;
use seeker_frames::TrackFrame;
use seeker_soccerworld::field_geometry::{
    attack_sign, distance_to_segment, in_defense_area, own_goal,
};
use seeker_soccerworld::tactics::FOLLOW_THROUGH_FRAMES;
use seeker_soccerworld::{Activity, SoccerConfig};

/// A marker stands within this of its opponent, mm.
const MARK_RANGE_MM: f64 = 2500.0;
/// …and within this angle of the opponent's line to the goal, rad.
const MARK_ANGLE_RAD: f64 = 1.6;
/// A robot this near its own defense area (beyond its edge) is defending, mm.
const WALL_RANGE_MM: f64 = 500.0;
/// The ball leaving a holder faster than this is a kick, mm/s.
const KICK_SPEED_MM_S: f64 = 1200.0;
/// A pass is rolling while faster than this, mm/s.
const ROLLING_MM_S: f64 = 300.0;

#[derive(Debug, Clone, Copy)]
enum Kicked {
    Pass { to: usize },
    Shot,
}

/// One agent-frame's answer: its class (an [`Activity`] index) and target slot.
pub type Answer = (Option<usize>, Option<usize>);

/// The rules, frame by frame (they remember the holder and the last kick).
#[derive(Debug, Clone)]
pub struct SoccerRules {
    cfg: SoccerConfig,
    holder: Option<usize>,
    last_holder_team: Option<usize>,
    kick: Option<(usize, Kicked, u32)>,
    pass: Option<(usize, u32)>,
}

impl SoccerRules {
    pub fn new(cfg: &SoccerConfig) -> Self {
        Self {
            cfg: *cfg,
            holder: None,
            last_holder_team: None,
            kick: None,
            pass: None,
        }
    }

    /// Every slot's answer for the next frame of a game.
    pub fn label(&mut self, f: &TrackFrame) -> Vec<Answer> {
        let cfg = &self.cfg;
        let agents = f.agents();
        let n = agents.len();
        let pos: Vec<DVec2> = agents
            .iter()
            .map(|a| DVec2::new(a.x.into(), a.y.into()))
            .collect();
        let vel: Vec<DVec2> = agents
            .iter()
            .map(|a| DVec2::new(a.vx.into(), a.vy.into()))
            .collect();
        let team: Vec<usize> = agents.iter().map(|a| usize::from(a.team)).collect();
        let ball = DVec2::new(f.ball.x.into(), f.ball.y.into());
        let ball_vel = DVec2::new(f.ball.vx.into(), f.ball.vy.into());
        let reach = cfg.robot_radius_mm + cfg.ball_radius_mm;

        // The holder: the ball on a robot's front, moving with it.
        let holder = (0..n)
            .filter(|&i| {
                let front = pos[i] + DVec2::from_angle(agents[i].theta.into()) * reach;
                front.distance(ball) < cfg.dribbler_reach_mm + 10.0
                    && (ball_vel - vel[i]).length() < 500.0
            })
            .min_by(|&a, &b| pos[a].distance(ball).total_cmp(&pos[b].distance(ball)));
        // A kick: the holder of the frame before, the ball now away and fast.
        if let (Some(h), None) = (self.holder, holder)
            && ball_vel.length() > KICK_SPEED_MM_S
        {
            let kind = self.kind_of_kick(h, ball, ball_vel, &pos, &team);
            self.kick = Some((h, kind, FOLLOW_THROUGH_FRAMES + 1));
            if let Kicked::Pass { .. } = kind {
                self.pass = Some((h, 240));
            }
        }
        if holder.is_some() {
            self.pass = None;
        }
        self.holder = holder;
        if let Some(h) = holder {
            self.last_holder_team = Some(team[h]);
        }
        self.kick = self
            .kick
            .and_then(|(k, kind, left)| (left > 1).then_some((k, kind, left - 1)));
        self.pass = self.pass.and_then(|(p, left)| {
            (left > 1 && ball_vel.length() > ROLLING_MM_S).then_some((p, left - 1))
        });

        let mut out: Vec<Answer> = vec![(None, None); n];
        let is_goalie = |i: usize| agents[i].robot_id == 0;
        for (i, slot) in out.iter_mut().enumerate() {
            if is_goalie(i) {
                *slot = (Some(Activity::Goalie.index()), None);
            }
        }
        if let Some(h) = holder.filter(|&h| !is_goalie(h)) {
            out[h] = (Some(Activity::Dribbling.index()), None);
        }
        if let Some((k, kind, _)) = self
            .kick
            .filter(|(k, ..)| !is_goalie(*k) && out[*k].0.is_none())
        {
            out[k] = match kind {
                Kicked::Pass { to } => (Some(Activity::Passing.index()), Some(to)),
                Kicked::Shot => (Some(Activity::Shooting.index()), None),
            };
        }
        if let Some((passer, _)) = self.pass {
            let receiver = (0..n)
                .filter(|&i| {
                    i != passer && team[i] == team[passer] && !is_goalie(i) && out[i].0.is_none()
                })
                .min_by(|&a, &b| {
                    ray_distance(pos[a], ball, ball_vel)
                        .total_cmp(&ray_distance(pos[b], ball, ball_vel))
                });
            if let Some(r) = receiver {
                out[r] = (Some(Activity::Receiving.index()), Some(passer));
            }
        }
        let attacking = holder
            .map(|h| team[h])
            .or(self.pass.map(|(p, _)| team[p]))
            .or(self.last_holder_team);
        for t in 0..2 {
            let on_ball = (0..n).any(|i| team[i] == t && matches!(out[i].0, Some(c) if c == Activity::Dribbling.index() || c == Activity::Receiving.index()));
            if on_ball {
                continue;
            }
            let closing = |i: usize| {
                let d = ball - pos[i];
                d.length() < 300.0 || vel[i].dot(d.normalize_or_zero()) > 100.0
            };
            let chaser = (0..n)
                .filter(|&i| team[i] == t && !is_goalie(i) && out[i].0.is_none() && closing(i))
                .min_by(|&a, &b| pos[a].distance(ball).total_cmp(&pos[b].distance(ball)));
            if let Some(c) = chaser {
                out[c] = (Some(Activity::GoingForBall.index()), None);
            }
        }
        let field = &cfg.field;
        for i in 0..n {
            if out[i].0.is_some() {
                continue;
            }
            let t = team[i];
            let goal = own_goal(field, t);
            let near_area = in_defense_area(
                field,
                -attack_sign(t),
                pos[i],
                WALL_RANGE_MM + cfg.robot_radius_mm,
            );
            if attacking == Some(t) {
                out[i] = if near_area {
                    (Some(Activity::Defending.index()), None)
                } else {
                    (Some(Activity::GettingOpen.index()), None)
                };
                continue;
            }
            // The nearest opponent it stands between and its goal.
            let marked = (0..n)
                .filter(|&o| team[o] != t && !is_goalie(o))
                .filter(|&o| {
                    let to_me = pos[i] - pos[o];
                    let to_goal = goal - pos[o];
                    to_me.length() < MARK_RANGE_MM && to_me.angle_to(to_goal).abs() < MARK_ANGLE_RAD
                })
                .min_by(|&a, &b| pos[a].distance(pos[i]).total_cmp(&pos[b].distance(pos[i])));
            out[i] = match marked {
                Some(o) if !near_area => (Some(Activity::Marking.index()), Some(o)),
                _ => (Some(Activity::Defending.index()), None),
            };
        }
        out
    }

    /// A shot if the ball's line enters the opponents' goal, else a pass to the kicker's
    /// teammate nearest the ball's way ahead.
    fn kind_of_kick(
        &self,
        kicker: usize,
        ball: DVec2,
        vel: DVec2,
        pos: &[DVec2],
        team: &[usize],
    ) -> Kicked {
        let field = &self.cfg.field;
        let sign = attack_sign(team[kicker]);
        let line_x = sign * field.half_length();
        if vel.x * sign > 0.0 {
            let y = ball.y + vel.y * (line_x - ball.x) / vel.x;
            if y.abs() < field.goal_width_mm / 2.0 + 100.0 {
                return Kicked::Shot;
            }
        }
        let to = (0..pos.len())
            .filter(|&i| i != kicker && team[i] == team[kicker])
            .min_by(|&a, &b| {
                ray_distance(pos[a], ball, vel).total_cmp(&ray_distance(pos[b], ball, vel))
            });
        match to {
            Some(to) => Kicked::Pass { to },
            None => Kicked::Shot,
        }
    }
}

/// How far `p` lies from a ball's way ahead (6 m of it), mm.
fn ray_distance(p: DVec2, ball: DVec2, vel: DVec2) -> f64 {
    let ahead = ball + vel.normalize_or_zero() * 6000.0;
    distance_to_segment(p, ball, ahead)
}
