//! What the measurer remembers between frames: times since, the ball's last sighting, decayed
//! shares.

use super::*;

/// What the past says, updated frame by frame in O(1) per agent: the same state offline and
/// live, so a memory quantity is the same value in training and in the feature server.
/// A time that never happened is NaN ("since" it is then unknown: no threshold fires).
#[derive(Debug, Clone)]
pub struct Memory {
    last_t: Option<f64>,
    /// The time the agent's current still spell began (NaN while it moves or is absent).
    still_since: [f64; MAX_AGENTS],
    pub contact_at: [f64; MAX_AGENTS],
    pub contact_share: [[f64; MAX_AGENTS]; 3],
    pub ball_seen_at: f64,
    pub last_ball: Option<[f64; 2]>,
    pub rank_at_last: [u8; MAX_AGENTS],
    pub nearest_at: [f64; MAX_AGENTS],
    pub at_ball_at: [f64; MAX_AGENTS],
    pub ball_share: [[f64; MAX_AGENTS]; 3],
    pub team_nearest_at: [f64; 2],
    pub team_nearest_at_last: Option<u8>,
    pub team_share: [[f64; 2]; 3],
}

impl Default for Memory {
    fn default() -> Self {
        Self {
            last_t: None,
            still_since: [f64::NAN; MAX_AGENTS],
            contact_at: [f64::NAN; MAX_AGENTS],
            contact_share: [[0.0; MAX_AGENTS]; 3],
            ball_seen_at: f64::NAN,
            last_ball: None,
            rank_at_last: [NO_SLOT; MAX_AGENTS],
            nearest_at: [f64::NAN; MAX_AGENTS],
            at_ball_at: [f64::NAN; MAX_AGENTS],
            ball_share: [[0.0; MAX_AGENTS]; 3],
            team_nearest_at: [f64::NAN; 2],
            team_nearest_at_last: None,
            team_share: [[0.0; 2]; 3],
        }
    }
}

impl Memory {
    pub(super) fn still_for(&self, i: usize, t: f64) -> f64 {
        let since = self.still_since[i];
        if since.is_nan() { 0.0 } else { t - since }
    }

    /// Takes in the frame `g` measured (its parts include what `parts` reads). A frame
    /// earlier than the last starts a new stream: everything is forgotten.
    pub fn update(&mut self, g: &Geometry, parts: Parts) {
        if self.last_t.is_some_and(|last| g.t < last) {
            *self = Memory::default();
        }
        let dt = self.last_t.map_or(0.0, |last| g.t - last);
        self.last_t = Some(g.t);
        let decay = g.derived.tau_s.map(|tau| (-dt / tau).exp());
        let n = g.n;
        if parts.contains(Parts::STILL_MEMORY) {
            for i in 0..n {
                self.still_since[i] = if g.present[i] && g.speed[i] <= g.derived.still_mm_s {
                    if self.still_since[i].is_nan() {
                        g.t
                    } else {
                        self.still_since[i]
                    }
                } else {
                    f64::NAN
                };
            }
        }
        if parts.contains(Parts::CONTACT_MEMORY) {
            for i in 0..n {
                let s = g.neighbours[i][0];
                let contact = g.present[i]
                    && s != NO_SLOT
                    && g.distance(i, usize::from(s)) <= g.derived.contact_mm;
                if contact {
                    self.contact_at[i] = g.t;
                }
                for (share, a) in self.contact_share.iter_mut().zip(decay) {
                    share[i] = share[i] * a + (1.0 - a) * f64::from(u8::from(contact));
                }
            }
        }
        if parts.contains(Parts::BALL_MEMORY) {
            if g.ball_seen {
                self.ball_seen_at = g.t;
                self.last_ball = Some(g.ball_pos);
                self.rank_at_last[..n].copy_from_slice(&g.ball_rank[..n]);
                self.rank_at_last[n..].fill(NO_SLOT);
            }
            for i in 0..n {
                let nearest = g.ball_seen && g.ball_first == Some(i);
                if nearest {
                    self.nearest_at[i] = g.t;
                }
                if g.ball_seen && g.present[i] && g.ball_distance[i] <= g.derived.contact_mm {
                    self.at_ball_at[i] = g.t;
                }
                for (share, a) in self.ball_share.iter_mut().zip(decay) {
                    share[i] = share[i] * a + (1.0 - a) * f64::from(u8::from(nearest));
                }
            }
        }
        if parts.contains(Parts::TEAM_MEMORY) {
            let holder = g
                .ball_first
                .filter(|_| g.ball_seen)
                .map(|s| g.team[s])
                .filter(|&t| t < 2);
            if g.ball_seen {
                self.team_nearest_at_last = holder;
            }
            for k in 0..2 {
                let has = holder == Some(k as u8);
                if has {
                    self.team_nearest_at[k] = g.t;
                }
                for (share, a) in self.team_share.iter_mut().zip(decay) {
                    share[k] = share[k] * a + (1.0 - a) * f64::from(u8::from(has));
                }
            }
        }
    }
}
