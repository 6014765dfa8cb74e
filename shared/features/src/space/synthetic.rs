//! A deterministic synthetic ball game, for tests and examples: players of two teams wander a
//! 12 × 9 m field at 60 Hz, the ball follows its holder and is passed now and then, goes unseen
//! in spells, and players leave the picture for a while. Each frame's label is the holder.
//! Not a simulation of any sport: a fixture whose geometry exercises every quantity.

use bytemuck::Zeroable;
use seeker_frames::{Header, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame, TrackedAgent};

/// A deterministic little generator (xorshift).
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A ball game of `players` (half each team) on a 12 × 9 m field at 60 Hz: players wander,
/// the ball follows one of them and is passed now and then, and goes unseen in spells; some
/// players leave the picture for a while.
pub fn ball_game(players: usize, frames: usize, seed: u64) -> Vec<TrackFrame> {
    let mut rng = Rng(seed | 1);
    let mut pos: Vec<[f64; 2]> = (0..players)
        .map(|_| {
            [
                rng.uniform() * 10_000.0 - 5000.0,
                rng.uniform() * 8000.0 - 4000.0,
            ]
        })
        .collect();
    let mut vel = vec![[0.0f64; 2]; players];
    let mut holder = 0usize;
    let mut ball = pos[0];
    let mut out = Vec::with_capacity(frames);
    let dt = seeker_frames::FrameRate::SIMULATOR.period_s();
    for t in 0..frames {
        for p in 0..players {
            for k in 0..2 {
                vel[p][k] = (vel[p][k] + (rng.uniform() - 0.5) * 400.0).clamp(-2500.0, 2500.0);
                pos[p][k] += vel[p][k] * dt;
            }
            // The field's edges turn a player back.
            for (k, edge) in [5900.0, 4400.0].into_iter().enumerate() {
                if pos[p][k].abs() > edge {
                    pos[p][k] = pos[p][k].clamp(-edge, edge);
                    vel[p][k] = -vel[p][k];
                }
            }
        }
        if rng.uniform() < 0.01 {
            holder = (rng.uniform() * players as f64) as usize % players;
        }
        let target = pos[holder];
        let ball_vel = [(target[0] - ball[0]) * 4.0, (target[1] - ball[1]) * 4.0];
        ball = [ball[0] + ball_vel[0] * dt, ball[1] + ball_vel[1] * dt];
        let mut f = TrackFrame::zeroed();
        f.header = Header::new(t as u64, (t as f64 * dt * 1e9) as u64, holder as u8);
        f.t_frame = t as f64 * dt;
        f.num_agents = players as u32;
        for p in 0..players {
            let hidden = (t / 50 + p) % 11 == 0;
            f.agents[p] = TrackedAgent {
                x: pos[p][0] as f32,
                y: pos[p][1] as f32,
                vx: vel[p][0] as f32,
                vy: vel[p][1] as f32,
                team: (p % 2) as u8,
                status: if hidden {
                    TRACK_UNTRACKED
                } else {
                    TRACK_UPDATED
                },
                ..Default::default()
            };
        }
        let unseen = (t / 40) % 5 == 3;
        if !unseen {
            f.ball.x = ball[0] as f32;
            f.ball.y = ball[1] as f32;
            f.ball.vx = ball_vel[0] as f32;
            f.ball.vy = ball_vel[1] as f32;
            f.ball.status = TRACK_UPDATED;
        }
        out.push(f);
    }
    out
}
