//! What a ball game's frame says about each agent and each team, as quantities: the agent's
//! distance to the ball, whether the ball is heading for it, how fast it closes on the ball;
//! the ball's speed; and per team its centroid, spread, mean velocity along the field and how
//! far up the field its back line stands. A model thresholds them into its features (the agent
//! model's catalog); here they are measured once and tested on their own.
//!
//! When the ball is unseen there is no ball-relative quantity at all ([`ball_relative`] gives
//! `None`), never a zero: a model must tell "the ball is at this player's feet" from "nobody
//! knows where the ball is".
//!
//! "Along the field" is the team's attack direction: +1 where it attacks +x, −1 where it
//! attacks −x (the import's convention for the converted football: home attacks +x).

use seeker_frames::{MAX_AGENTS, TRACK_UNTRACKED, TrackFrame};

/// Below this ball speed its heading means nothing, mm/s.
pub const BALL_MOVING_MM_S: f64 = 1000.0;

/// One agent's relation to the ball in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentBall {
    /// Centre to centre, mm.
    pub distance_mm: f64,
    /// 0 for the agent nearest the ball, 1 for the next, …
    pub rank: usize,
    /// cos(ball velocity, agent − ball): 1 when the ball travels straight at the agent; `None`
    /// when the ball is slower than [`BALL_MOVING_MM_S`] or on the agent.
    pub ball_heading_to_agent: Option<f64>,
    /// The agent's velocity relative to the ball, along the line from the agent to the ball:
    /// positive while the two close in, mm/s.
    pub closing_mm_s: f64,
}

/// The ball-relative quantities of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BallRelative {
    pub ball_speed_mm_s: f64,
    /// Per slot of the frame; `None` for an absent agent.
    pub agents: Vec<Option<AgentBall>>,
}

/// The ball-relative quantities of `frame`, or `None` when the ball is unseen.
pub fn ball_relative(frame: &TrackFrame) -> Option<BallRelative> {
    let ball = &frame.ball;
    if ball.status == TRACK_UNTRACKED {
        return None;
    }
    let (bx, by) = (f64::from(ball.x), f64::from(ball.y));
    let (bvx, bvy) = (f64::from(ball.vx), f64::from(ball.vy));
    let ball_speed = bvx.hypot(bvy);
    let agents = frame.agents();
    let mut out: Vec<Option<AgentBall>> = agents
        .iter()
        .map(|a| {
            a.present().then(|| {
                let (dx, dy) = (f64::from(a.x) - bx, f64::from(a.y) - by);
                let distance = dx.hypot(dy);
                let heading = (ball_speed >= BALL_MOVING_MM_S && distance > 0.0)
                    .then(|| (bvx * dx + bvy * dy) / (ball_speed * distance));
                // Relative velocity of the agent to the ball, projected on agent → ball.
                let (rvx, rvy) = (f64::from(a.vx) - bvx, f64::from(a.vy) - bvy);
                let closing = if distance > 0.0 {
                    -(rvx * dx + rvy * dy) / distance
                } else {
                    0.0
                };
                AgentBall {
                    distance_mm: distance,
                    rank: 0,
                    ball_heading_to_agent: heading,
                    closing_mm_s: closing,
                }
            })
        })
        .collect();
    let mut order: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_some()).collect();
    order.sort_by(|&i, &j| {
        let d = |k: usize| out[k].map_or(f64::INFINITY, |a| a.distance_mm);
        d(i).total_cmp(&d(j)).then(i.cmp(&j))
    });
    for (rank, &i) in order.iter().enumerate() {
        if let Some(a) = out[i].as_mut() {
            a.rank = rank;
        }
    }
    Some(BallRelative {
        ball_speed_mm_s: ball_speed,
        agents: out,
    })
}

/// One team's shape in one frame, over its agents present.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamShape {
    pub team: u8,
    pub players: usize,
    /// Mean position, mm.
    pub centroid_mm: [f64; 2],
    /// Root mean square distance of its players to the centroid, mm.
    pub spread_mm: f64,
    /// Mean velocity along its attack direction, mm/s: positive while it moves up the field.
    pub forward_mm_s: f64,
    /// How far up the field its back line stands, along its attack direction (mm from the
    /// centre line): the second-rearmost player, since the rearmost is usually its goalkeeper;
    /// `None` with fewer than two players seen.
    pub back_line_mm: Option<f64>,
}

/// Each team's shape; `attack[team]` is +1 or −1, the sign of the team's attack direction on
/// x. Teams without an entry in `attack`, or without a player present, are left out.
pub fn team_shapes(frame: &TrackFrame, attack: &[f64]) -> Vec<TeamShape> {
    let mut out = Vec::new();
    for (team, &sign) in attack.iter().enumerate() {
        let mut along = [0.0f64; MAX_AGENTS];
        let (mut n, mut sx, mut sy, mut svx) = (0usize, 0.0, 0.0, 0.0);
        for a in frame
            .agents()
            .iter()
            .filter(|a| a.present() && usize::from(a.team) == team)
        {
            along[n] = sign * f64::from(a.x);
            n += 1;
            sx += f64::from(a.x);
            sy += f64::from(a.y);
            svx += sign * f64::from(a.vx);
        }
        if n == 0 {
            continue;
        }
        let centroid = [sx / n as f64, sy / n as f64];
        let spread = (frame
            .agents()
            .iter()
            .filter(|a| a.present() && usize::from(a.team) == team)
            .map(|a| {
                let (dx, dy) = (f64::from(a.x) - centroid[0], f64::from(a.y) - centroid[1]);
                dx * dx + dy * dy
            })
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let along = &mut along[..n];
        along.sort_by(f64::total_cmp);
        out.push(TeamShape {
            team: team as u8,
            players: n,
            centroid_mm: centroid,
            spread_mm: spread,
            forward_mm_s: svx / n as f64,
            back_line_mm: (n >= 2).then(|| along[1]),
        });
    }
    out
}

/// How long the ball has been out of sight: "nobody has it" grows likelier the longer.
#[derive(Debug, Clone, Default)]
struct UnseenClock {
    since: Option<f64>,
}

impl UnseenClock {
    /// Seconds the ball has been unseen at `t_s` (`None` while it is seen).
    fn tick(&mut self, seen: bool, t_s: f64) -> Option<f64> {
        if seen {
            self.since = None;
        } else if self.since.is_none() {
            self.since = Some(t_s);
        }
        self.since.map(|since| t_s - since)
    }
}

/// The "nobody has the ball" slot's bits (16–21 of both tasks' layouts): a bias, the ball
/// unseen and for how long, the ball fast, and nobody within `within_mm` of it.
fn nobody_bits(
    seen: bool,
    unseen_s: Option<f64>,
    ball_speed_mm_s: f64,
    nearest_mm: f64,
    within_mm: [f64; 2],
) -> u32 {
    let mut bits = 1 << 16;
    let mut set = |k: usize, on: bool| {
        if on {
            bits |= 1 << k;
        }
    };
    set(17, !seen);
    set(18, unseen_s.is_some_and(|s| s > 1.0));
    set(19, seen && ball_speed_mm_s > 10_000.0);
    set(20, seen && nearest_mm > within_mm[0]);
    set(21, seen && nearest_mm > within_mm[1]);
    bits
}

/// The team in possession as the agent model's task: three "agents" per frame, the two teams
/// (slots 0 and 1, by class) and nobody (slot 2), described by bit masks in the agent model's
/// layout (22 unary, 9 switch, 5 staying bits), so the agent model's training and inference
/// serve it unchanged. The teams share their weights (they are exchangeable: a team's bits say
/// what it is doing, never which team it is); nobody's bits are its own.
///
/// An experiment of `seeker benchmark real`, not yet a catalog a model file can name.
pub mod team_task {
    use super::{UnseenClock, ball_relative, nobody_bits, team_shapes};
    use crate::agent::{AgentFeatures, PairBits, StayBits, UnaryBits};
    use seeker_frames::TrackFrame;

    /// The slot of "nobody has the ball".
    pub const NOBODY: usize = 2;

    pub const UNARY_NAMES: [&str; 22] = [
        "team_nearest<=1m",
        "team_nearest<=2m",
        "team_nearest<=4m",
        "team_nearest<=8m",
        "has_the_nearest",
        "has_the_two_nearest",
        "unseen:had_the_nearest",
        "unseen:had_the_nearest_within_2m",
        "ball_heading_to_its_nearest>0.9",
        "forward>1m/s",
        "forward>3m/s",
        "backward>1m/s",
        "ball_in_its_attacking_half",
        "back_line_past_halfway",
        "more_players_seen",
        "its_nearest_closing>1m/s",
        "nobody:bias",
        "nobody:ball_unseen",
        "nobody:ball_unseen>1s",
        "nobody:ball>10m/s",
        "nobody:none_within_2m",
        "nobody:none_within_5m",
    ];
    pub const PAIR_NAMES: [&str; 7] = [
        "switch",
        "to_the_team_with_the_nearest",
        "ball>5m/s",
        "ball_unseen",
        "from_a_team_4m_off",
        "to_nobody",
        "from_nobody",
    ];
    pub const STAY_NAMES: [&str; 3] = ["keeps_the_nearest", "ball_unseen", "nobody_stays"];

    /// Per team class, what the last frame with the ball said, and since when it is unseen.
    #[derive(Debug, Clone, Default)]
    pub struct TeamTaskExtractor {
        last_nearest: Option<(usize, f64)>,
        unseen: UnseenClock,
    }

    impl TeamTaskExtractor {
        /// The features of `frame`; `class_of[team]` is the class (0 home, 1 away) of each
        /// team index of its agents, and home attacks +x.
        pub fn process(&mut self, frame: &TrackFrame, class_of: &[u8]) -> AgentFeatures {
            let class = |team: u8| class_of.get(usize::from(team)).map(|&c| usize::from(c));
            let attack: Vec<f64> = class_of
                .iter()
                .map(|&c| if c == 0 { 1.0 } else { -1.0 })
                .collect();
            let shapes = team_shapes(frame, &attack);
            let relative = ball_relative(frame);
            let agents = frame.agents();
            // Per class: the nearest player's distance and closing speed, how many of the two
            // nearest it has, the ball heading to its nearest.
            let mut nearest = [None::<(f64, f64, Option<f64>)>; 2];
            let mut top_two = [0usize; 2];
            let mut overall: Option<(usize, f64)> = None;
            let mut ball_speed = 0.0;
            if let Some(r) = &relative {
                ball_speed = r.ball_speed_mm_s;
                for (slot, a) in r.agents.iter().enumerate() {
                    let (Some(a), Some(c)) = (a, class(agents[slot].team)) else {
                        continue;
                    };
                    if c > 1 {
                        continue;
                    }
                    if nearest[c].is_none_or(|(d, ..)| a.distance_mm < d) {
                        nearest[c] = Some((a.distance_mm, a.closing_mm_s, a.ball_heading_to_agent));
                    }
                    if a.rank < 2 {
                        top_two[c] += 1;
                    }
                    if overall.is_none_or(|(_, d)| a.distance_mm < d) {
                        overall = Some((c, a.distance_mm));
                    }
                }
                self.last_nearest = overall;
            }
            let unseen_s = self.unseen.tick(relative.is_some(), frame.t_frame);
            let players = |c: usize| {
                shapes
                    .iter()
                    .filter(|s| class_of.get(usize::from(s.team)) == Some(&(c as u8)))
                    .map(|s| s.players)
                    .sum::<usize>()
            };
            let shape = |c: usize| {
                shapes
                    .iter()
                    .find(|s| class_of.get(usize::from(s.team)) == Some(&(c as u8)))
                    .copied()
            };
            let mut unary: Vec<Option<UnaryBits>> = vec![Some(0); 3];
            for c in 0..2 {
                let mut bits: UnaryBits = 0;
                let mut set = |k: usize, on: bool| {
                    if on {
                        bits |= 1 << k;
                    }
                };
                if let Some((d, closing, heading)) = nearest[c] {
                    for (k, within) in [1000.0, 2000.0, 4000.0, 8000.0].into_iter().enumerate() {
                        set(k, d <= within);
                    }
                    set(8, heading.is_some_and(|h| h > 0.9));
                    set(15, closing > 1000.0);
                }
                set(4, overall.is_some_and(|(o, _)| o == c));
                set(5, top_two[c] == 2);
                if relative.is_none() {
                    set(6, self.last_nearest.is_some_and(|(o, _)| o == c));
                    set(
                        7,
                        self.last_nearest
                            .is_some_and(|(o, d)| o == c && d <= 2000.0),
                    );
                }
                if let Some(s) = shape(c) {
                    set(9, s.forward_mm_s > 1000.0);
                    set(10, s.forward_mm_s > 3000.0);
                    set(11, s.forward_mm_s < -1000.0);
                    set(13, s.back_line_mm.is_some_and(|b| b > 0.0));
                }
                let sign = if c == 0 { 1.0 } else { -1.0 };
                set(
                    12,
                    relative.is_some() && sign * f64::from(frame.ball.x) > 0.0,
                );
                set(14, players(c) > players(1 - c));
                unary[c] = Some(bits);
            }
            let nearest_mm = overall.map_or(f64::INFINITY, |(_, d)| d);
            let none = nobody_bits(
                relative.is_some(),
                unseen_s,
                ball_speed,
                nearest_mm,
                [2000.0, 5000.0],
            );
            unary[NOBODY] = Some(UnaryBits::from(none));
            let mut pair: Vec<PairBits> = vec![0; 9];
            let mut stay: Vec<StayBits> = vec![0; 3];
            let has_nearest = |c: usize| c < 2 && overall.is_some_and(|(o, _)| o == c);
            for j in 0..3 {
                for i in (0..3).filter(|&i| i != j) {
                    let far =
                        j < 2 && relative.is_some() && nearest[j].is_none_or(|(d, ..)| d > 4000.0);
                    pair[j * 3 + i] = 1
                        | PairBits::from(has_nearest(i)) << 1
                        | PairBits::from(relative.is_some() && ball_speed > 5000.0) << 2
                        | PairBits::from(relative.is_none()) << 3
                        | PairBits::from(far) << 4
                        | PairBits::from(i == NOBODY) << 5
                        | PairBits::from(j == NOBODY) << 6;
                }
                stay[j] = StayBits::from(has_nearest(j))
                    | StayBits::from(relative.is_none()) << 1
                    | StayBits::from(j == NOBODY) << 2;
            }
            AgentFeatures {
                agents: 3,
                unary,
                pair,
                stay,
                enter: Vec::new(),
                leave: Vec::new(),
            }
        }
    }
}

/// The ball holder as the agent model's task: slot 0 is "nobody holds it", slot s + 1 the
/// frame's agent s; bit masks in the agent model's layout (22 unary, 9 switch, 5 staying bits)
/// relative to the ball, so the agent model's training and inference serve it unchanged. The
/// players share their weights (their ids are not features); nobody's bits are its own.
///
/// An experiment of `seeker benchmark real`, not yet a catalog a model file can name.
pub mod holder_task {
    use super::{UnseenClock, ball_relative, nobody_bits};
    use crate::agent::{AgentFeatures, PairBits, StayBits, UnaryBits};
    use seeker_frames::{MAX_AGENTS, TrackFrame};

    /// The slot of "nobody holds the ball".
    pub const NOBODY: usize = 0;

    pub const UNARY_NAMES: [&str; 22] = [
        "ball<=0.5m",
        "ball<=1m",
        "ball<=2m",
        "ball<=4m",
        "nearest_to_ball",
        "second_nearest",
        "ball_heading_to_it>0.9",
        "closing_on_ball>1m/s",
        "unseen:was_nearest",
        "unseen:was_nearest_within_1m",
        "unseen:was_second",
        "speed<2m/s",
        "speed<5m/s",
        "nearest_opponent<=2m",
        "nearest_teammate<=5m",
        "unused",
        "nobody:bias",
        "nobody:ball_unseen",
        "nobody:ball_unseen>1s",
        "nobody:ball>10m/s",
        "nobody:none_within_1m",
        "nobody:none_within_2m",
    ];
    pub const PAIR_NAMES: [&str; 8] = [
        "switch",
        "same_team",
        "to_the_nearest",
        "ball_heading_to_new>0.9",
        "ball>5m/s",
        "ball_unseen",
        "to_nobody",
        "from_nobody",
    ];
    pub const STAY_NAMES: [&str; 4] = ["stays_nearest", "ball_unseen", "nobody_stays", "ball<=1m"];

    /// What the last frame with the ball said: each slot's rank and distance.
    #[derive(Debug, Clone, Default)]
    pub struct HolderTaskExtractor {
        last_seen: Option<Vec<Option<(usize, f64)>>>,
        unseen: UnseenClock,
    }

    impl HolderTaskExtractor {
        pub fn process(&mut self, frame: &TrackFrame) -> AgentFeatures {
            let agents = frame.agents();
            let n = agents.len().min(MAX_AGENTS - 1);
            let labels = n + 1;
            let relative = ball_relative(frame);
            let mut rank_distance: Vec<Option<(usize, f64)>> = vec![None; n];
            let (mut heading, mut closing) = (vec![None; n], vec![0.0; n]);
            let mut ball_speed = 0.0;
            if let Some(r) = &relative {
                ball_speed = r.ball_speed_mm_s;
                for s in 0..n {
                    if let Some(a) = r.agents[s] {
                        rank_distance[s] = Some((a.rank, a.distance_mm));
                        heading[s] = a.ball_heading_to_agent;
                        closing[s] = a.closing_mm_s;
                    }
                }
                self.last_seen = Some(rank_distance.clone());
            }
            let unseen_s = self.unseen.tick(relative.is_some(), frame.t_frame);
            let last = |s: usize| {
                self.last_seen
                    .as_ref()
                    .and_then(|l| l.get(s).copied().flatten())
            };
            let pos = |s: usize| (f64::from(agents[s].x), f64::from(agents[s].y));
            let gap = |a: usize, b: usize| {
                let ((ax, ay), (bx, by)) = (pos(a), pos(b));
                (ax - bx).hypot(ay - by)
            };
            let mut unary: Vec<Option<UnaryBits>> = vec![None; labels];
            let mut nearest_any = f64::INFINITY;
            for s in 0..n {
                if !agents[s].present() {
                    continue;
                }
                let mut bits: UnaryBits = 0;
                let mut set = |k: usize, on: bool| {
                    if on {
                        bits |= 1 << k;
                    }
                };
                if let Some((rank, d)) = rank_distance[s] {
                    nearest_any = nearest_any.min(d);
                    for (k, within) in [500.0, 1000.0, 2000.0, 4000.0].into_iter().enumerate() {
                        set(k, d <= within);
                    }
                    set(4, rank == 0);
                    set(5, rank == 1);
                    set(6, heading[s].is_some_and(|h| h > 0.9));
                    set(7, closing[s] > 1000.0);
                } else if relative.is_none() {
                    set(8, last(s).is_some_and(|(r, _)| r == 0));
                    set(9, last(s).is_some_and(|(r, d)| r == 0 && d <= 1000.0));
                    set(10, last(s).is_some_and(|(r, _)| r == 1));
                }
                let speed = f64::from(agents[s].vx).hypot(f64::from(agents[s].vy));
                set(11, speed < 2000.0);
                set(12, speed < 5000.0);
                let others = (0..n).filter(|&o| o != s && agents[o].present());
                let (mut opponent, mut mate) = (f64::INFINITY, f64::INFINITY);
                for o in others {
                    if agents[o].team == agents[s].team {
                        mate = mate.min(gap(s, o));
                    } else {
                        opponent = opponent.min(gap(s, o));
                    }
                }
                set(13, opponent <= 2000.0);
                set(14, mate <= 5000.0);
                unary[s + 1] = Some(bits);
            }
            let none = nobody_bits(
                relative.is_some(),
                unseen_s,
                ball_speed,
                nearest_any,
                [1000.0, 2000.0],
            );
            unary[NOBODY] = Some(UnaryBits::from(none));
            let mut pair: Vec<PairBits> = vec![0; labels * labels];
            let mut stay: Vec<StayBits> = vec![0; labels];
            let rank0 =
                |label: usize| label > 0 && rank_distance[label - 1].is_some_and(|(r, _)| r == 0);
            for j in 0..labels {
                if unary[j].is_none() {
                    continue;
                }
                for i in (0..labels).filter(|&i| i != j && unary[i].is_some()) {
                    let same_team = i > 0 && j > 0 && agents[i - 1].team == agents[j - 1].team;
                    pair[j * labels + i] = 1
                        | PairBits::from(same_team) << 1
                        | PairBits::from(rank0(i)) << 2
                        | PairBits::from(i > 0 && heading[i - 1].is_some_and(|h| h > 0.9)) << 3
                        | PairBits::from(relative.is_some() && ball_speed > 5000.0) << 4
                        | PairBits::from(relative.is_none()) << 5
                        | PairBits::from(i == NOBODY) << 6
                        | PairBits::from(j == NOBODY) << 7;
                }
                stay[j] = StayBits::from(rank0(j))
                    | StayBits::from(relative.is_none()) << 1
                    | StayBits::from(j == NOBODY) << 2
                    | StayBits::from(
                        j > 0 && rank_distance[j - 1].is_some_and(|(_, d)| d <= 1000.0),
                    ) << 3;
            }
            AgentFeatures {
                agents: labels,
                unary,
                pair,
                stay,
                enter: Vec::new(),
                leave: Vec::new(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::TRACK_UPDATED;

    /// Agents as (team, x, y, vx, vy) in mm; the ball at `ball` (x, y, vx, vy) if seen.
    fn frame(
        agents: &[(u8, f32, f32, f32, f32)],
        ball: Option<(f32, f32, f32, f32)>,
    ) -> TrackFrame {
        let mut f = TrackFrame::zeroed();
        f.num_agents = agents.len() as u32;
        for (slot, &(team, x, y, vx, vy)) in f.agents.iter_mut().zip(agents) {
            *slot = seeker_frames::TrackedAgent {
                x,
                y,
                vx,
                vy,
                team,
                status: TRACK_UPDATED,
                ..Default::default()
            };
        }
        if let Some((x, y, vx, vy)) = ball {
            f.ball.x = x;
            f.ball.y = y;
            f.ball.vx = vx;
            f.ball.vy = vy;
            f.ball.status = TRACK_UPDATED;
        }
        f
    }

    #[test]
    fn the_team_task_bits_say_who_is_near_the_ball_and_remember_it_when_unseen() {
        use crate::agent::AgentView;
        use team_task::{NOBODY, TeamTaskExtractor, UNARY_NAMES};
        let bit = |name: &str| UNARY_NAMES.iter().position(|n| *n == name).unwrap();
        // Home (team 0, class 0) has a player 0.8 m from the ball; away's nearest is 6 m off.
        let agents = [
            (0, 800.0, 0.0, 0.0, 0.0),
            (1, 6000.0, 0.0, 0.0, 0.0),
            (0, -9000.0, 0.0, 0.0, 0.0),
        ];
        let seen = frame(&agents, Some((0.0, 0.0, 0.0, 0.0)));
        let mut x = TeamTaskExtractor::default();
        let f = x.process(&seen, &[0, 1]);
        assert_eq!(f.agents, 3);
        let (home, away, nobody) = (
            f.unary(0).unwrap(),
            f.unary(1).unwrap(),
            f.unary(NOBODY).unwrap(),
        );
        assert!(
            home >> bit("team_nearest<=1m") & 1 == 1 && home >> bit("has_the_nearest") & 1 == 1
        );
        assert!(
            away >> bit("team_nearest<=8m") & 1 == 1 && away >> bit("team_nearest<=4m") & 1 == 0
        );
        assert_eq!(away >> bit("has_the_nearest") & 1, 0);
        // Nobody's bits are its own: the teams never set them, it sets no team bit.
        let nobody_bits: u64 = (16..22).map(|k| 1 << k).sum();
        assert_eq!((home | away) & nobody_bits, 0);
        assert_eq!(nobody & !nobody_bits, 0);
        assert_eq!(nobody >> bit("nobody:bias") & 1, 1);
        assert_eq!(nobody >> bit("nobody:ball_unseen") & 1, 0);
        // The ball goes out of view: home had the nearest, within 2 m, and nobody sees it.
        let mut unseen = frame(&agents, None);
        unseen.t_frame = 0.1;
        let g = x.process(&unseen, &[0, 1]);
        let (home, away, nobody) = (
            g.unary(0).unwrap(),
            g.unary(1).unwrap(),
            g.unary(NOBODY).unwrap(),
        );
        assert_eq!(home >> bit("unseen:had_the_nearest_within_2m") & 1, 1);
        assert_eq!(away >> bit("unseen:had_the_nearest") & 1, 0);
        assert_eq!(
            home >> bit("team_nearest<=8m") & 1,
            0,
            "no distance without a ball"
        );
        assert_eq!(nobody >> bit("nobody:ball_unseen") & 1, 1);
        unseen.t_frame = 1.5;
        let g = x.process(&unseen, &[0, 1]);
        assert_eq!(
            g.unary(NOBODY).unwrap() >> bit("nobody:ball_unseen>1s") & 1,
            1
        );
        // The classes follow the team's class, not its index.
        let swapped = x.process(&seen, &[1, 0]);
        assert_eq!(swapped.unary(1).unwrap() >> bit("has_the_nearest") & 1, 1);
        // Transitions to and from nobody say so; staying says who keeps the nearest.
        assert_eq!(f.pair(0, NOBODY) >> 5 & 1, 1);
        assert_eq!(f.pair(NOBODY, 0) >> 6 & 1, 1);
        assert_eq!(f.pair(1, 0) >> 1 & 1, 1, "to the team with the nearest");
        assert_eq!((f.stay(0) & 1, f.stay(1) & 1), (1, 0));
    }

    #[test]
    fn the_holder_task_puts_nobody_first_and_remembers_the_last_nearest() {
        use crate::agent::AgentView;
        use holder_task::{HolderTaskExtractor, NOBODY, UNARY_NAMES};
        let bit = |name: &str| UNARY_NAMES.iter().position(|n| *n == name).unwrap();
        let agents = [
            (0, 400.0, 0.0, 0.0, 0.0),
            (1, 3000.0, 0.0, 0.0, 0.0),
            (0, 9000.0, 0.0, 0.0, 0.0),
        ];
        let mut seen = frame(&agents, Some((0.0, 0.0, 0.0, 0.0)));
        seen.agents[2].status = TRACK_UNTRACKED;
        let mut x = HolderTaskExtractor::default();
        let f = x.process(&seen);
        assert_eq!(
            (f.agents, NOBODY),
            (4, 0),
            "nobody, then the frame's three slots"
        );
        let first = f.unary(1).unwrap();
        assert!(first >> bit("ball<=0.5m") & 1 == 1 && first >> bit("nearest_to_ball") & 1 == 1);
        assert_eq!(f.unary(2).unwrap() >> bit("second_nearest") & 1, 1);
        assert_eq!(f.unary(3), None, "absent, so it cannot hold the ball");
        assert_eq!(f.pair(1, 3) | f.pair(3, 1), 0);
        assert_eq!(f.pair(2, 1) >> 2 & 1, 1, "to the nearest");
        assert_eq!(f.pair(1, NOBODY) >> 6 & 1, 1);
        assert_eq!(
            f.unary(NOBODY).unwrap() >> bit("nobody:none_within_1m") & 1,
            0
        );
        let unseen = frame(&agents, None);
        let g = x.process(&unseen);
        assert_eq!(
            g.unary(1).unwrap() >> bit("unseen:was_nearest_within_1m") & 1,
            1
        );
        assert_eq!(g.unary(2).unwrap() >> bit("unseen:was_second") & 1, 1);
        assert_eq!(g.unary(1).unwrap() >> bit("ball<=4m") & 1, 0);
        assert_eq!(g.unary(NOBODY).unwrap() >> bit("nobody:ball_unseen") & 1, 1);
    }

    #[test]
    fn an_unseen_ball_gives_no_ball_quantity_at_all() {
        let f = frame(&[(0, 0.0, 0.0, 0.0, 0.0)], None);
        assert_eq!(ball_relative(&f), None);
    }

    #[test]
    fn distances_ranks_headings_and_closing_speeds_are_the_geometry() {
        // The ball at the origin rolls at 5 m/s along +x: straight at agent 0 (10 m ahead),
        // away from agent 1 (3 m behind), across agent 2 (4 m to the side). Agent 1 runs
        // after it at 6 m/s; agent 3 is absent.
        let mut f = frame(
            &[
                (0, 10_000.0, 0.0, 0.0, 0.0),
                (1, -3000.0, 0.0, 6000.0, 0.0),
                (0, 0.0, 4000.0, 0.0, 0.0),
                (1, 0.0, 0.0, 0.0, 0.0),
            ],
            Some((0.0, 0.0, 5000.0, 0.0)),
        );
        f.agents[3].status = TRACK_UNTRACKED;
        let r = ball_relative(&f).unwrap();
        assert_eq!(r.ball_speed_mm_s, 5000.0);
        let a: Vec<AgentBall> = r.agents[..3].iter().map(|a| a.unwrap()).collect();
        assert_eq!(r.agents[3], None, "absent, not at the ball");
        assert_eq!(
            a.iter().map(|a| a.distance_mm).collect::<Vec<_>>(),
            [10_000.0, 3000.0, 4000.0]
        );
        assert_eq!(a.iter().map(|a| a.rank).collect::<Vec<_>>(), [2, 0, 1]);
        assert_eq!(a[0].ball_heading_to_agent, Some(1.0));
        assert_eq!(a[1].ball_heading_to_agent, Some(-1.0));
        assert!(a[2].ball_heading_to_agent.unwrap().abs() < 1e-12);
        // Agent 0 stands while the ball comes at 5 m/s; agent 1 gains 1 m/s on it; agent 2
        // sees it pass across.
        assert!((a[0].closing_mm_s - 5000.0).abs() < 1e-9);
        assert!((a[1].closing_mm_s - 1000.0).abs() < 1e-9);
        assert!(a[2].closing_mm_s.abs() < 1e-9);
        // A slow ball has no heading.
        let slow = frame(&[(0, 1000.0, 0.0, 0.0, 0.0)], Some((0.0, 0.0, 300.0, 0.0)));
        assert_eq!(
            ball_relative(&slow).unwrap().agents[0]
                .unwrap()
                .ball_heading_to_agent,
            None
        );
    }

    #[test]
    fn a_teams_shape_is_measured_along_its_own_attack() {
        // Team 0 attacks +x, team 1 −x; team 1's goalkeeper stands at +50 m.
        let f = frame(
            &[
                (0, -40_000.0, 0.0, 1000.0, 0.0),
                (0, -10_000.0, 3000.0, 3000.0, 0.0),
                (0, 5000.0, -3000.0, 2000.0, 0.0),
                (1, 50_000.0, 0.0, 0.0, 0.0),
                (1, 20_000.0, 0.0, -2000.0, 0.0),
                (1, 0.0, 0.0, -4000.0, 0.0),
            ],
            None,
        );
        let shapes = team_shapes(&f, &[1.0, -1.0]);
        assert_eq!(shapes.len(), 2);
        let (home, away) = (shapes[0], shapes[1]);
        assert_eq!((home.team, home.players), (0, 3));
        assert_eq!(home.centroid_mm, [-15_000.0, 0.0]);
        assert!((home.forward_mm_s - 2000.0).abs() < 1e-9);
        assert_eq!(home.back_line_mm, Some(-10_000.0));
        // Away's line is 20 m in front of its goalkeeper, −20 m along its attack.
        assert_eq!(away.back_line_mm, Some(-20_000.0));
        assert!((away.forward_mm_s - 2000.0).abs() < 1e-9);
        let expected_spread = ((25_000.0f64.powi(2)
            + 5000.0f64.powi(2)
            + 3000.0f64.powi(2) * 2.0
            + 20_000.0f64.powi(2))
            / 3.0)
            .sqrt();
        assert!(
            (home.spread_mm - expected_spread).abs() < 1e-6,
            "{}",
            home.spread_mm
        );
        // One player seen: no line; a team without players: no shape.
        let lone = frame(&[(0, 100.0, 0.0, 0.0, 0.0)], None);
        let shapes = team_shapes(&lone, &[1.0, -1.0]);
        assert_eq!(shapes.len(), 1);
        assert_eq!(shapes[0].back_line_mm, None);
    }
}
