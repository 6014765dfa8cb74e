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
