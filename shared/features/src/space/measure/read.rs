//! Each quantity's value read off the measured geometry (and the memory, for memory's quantities).

use super::*;

/// Each quantity read off the measured geometry (and, for memory's quantities, the memory).
impl Geometry {
    /// How fast agents i and j close in (−d/dt of their distance), mm/s (DISTANCES).
    #[inline]
    pub fn closing(&self, i: usize, j: usize) -> f64 {
        let d = self.distance(i, j);
        if d.is_nan() {
            return f64::NAN;
        }
        if d <= 0.0 {
            return 0.0;
        }
        let (dx, dy) = (
            self.pos[i][0] - self.pos[j][0],
            self.pos[i][1] - self.pos[j][1],
        );
        let (dvx, dvy) = (
            self.vel[i][0] - self.vel[j][0],
            self.vel[i][1] - self.vel[j][1],
        );
        -(dvx * dx + dvy * dy) / d
    }

    /// cos(v_a, p_b − p_a): how straight a heads for b, while a moves (DISTANCES).
    #[inline]
    pub fn heading(&self, a: usize, b: usize) -> f64 {
        let d = self.distance(a, b);
        if !(self.speed[a] > self.derived.still_mm_s && d > 0.0) {
            return f64::NAN;
        }
        (self.vel[a][0] * (self.pos[b][0] - self.pos[a][0])
            + self.vel[a][1] * (self.pos[b][1] - self.pos[a][1]))
            / (self.speed[a] * d)
    }

    /// The distance of a point to the field's nearest edge (negative outside).
    fn line_distance(&self, p: [f64; 2]) -> f64 {
        (self.derived.half_length_mm - p[0].abs()).min(self.derived.half_width_mm - p[1].abs())
    }

    /// Agent i's `q` this frame (its parts measured, `memory` updated with this frame).
    #[inline(always)]
    pub fn agent(&self, memory: &Memory, q: AgentQ, i: usize) -> f64 {
        if !self.present[i] {
            return f64::NAN;
        }
        let nn = |k: usize| {
            let s = self.neighbours[i][k];
            (s != NO_SLOT).then_some(usize::from(s))
        };
        let sign = attack_sign(self.team[i]);
        match q {
            AgentQ::Speed => self.speed[i],
            AgentQ::Nearest => nn(0).map_or(f64::NAN, |j| self.distance(i, j)),
            AgentQ::SecondNearest => nn(1).map_or(f64::NAN, |j| self.distance(i, j)),
            AgentQ::NearestMate => self.nearest_mate[i],
            AgentQ::NearestOpponent => self.nearest_opponent[i],
            AgentQ::ChasesNearest => nn(0).map_or(f64::NAN, |j| self.heading(i, j)),
            AgentQ::NearestHeadsHere => nn(0).map_or(f64::NAN, |j| self.heading(j, i)),
            AgentQ::ClosingNearest => nn(0).map_or(f64::NAN, |j| self.closing(i, j)),
            AgentQ::FastestApproach => self.approach[i],
            AgentQ::StillFor => memory.still_for(i, self.t),
            AgentQ::SinceContact => since(self.t, memory.contact_at[i]),
            AgentQ::ContactShareShort => memory.contact_share[0][i],
            AgentQ::ContactShare => memory.contact_share[1][i],
            AgentQ::ContactShareLong => memory.contact_share[2][i],
            AgentQ::LineDistance => self.line_distance(self.pos[i]),
            AgentQ::AlongAttack => sign * self.pos[i][0],
            AgentQ::BallDistance => self.ball_distance[i],
            AgentQ::BallRank => rank_value(self.ball_rank[i]),
            AgentQ::BallHeadsHere => self.ball_heading[i],
            AgentQ::BallClosing => self.ball_closing[i],
            AgentQ::SinceNearestToBall => since(self.t, memory.nearest_at[i]),
            AgentQ::SinceAtBall => since(self.t, memory.at_ball_at[i]),
            AgentQ::LastBallDistance => memory.last_ball.map_or(f64::NAN, |b| {
                norm(self.pos[i][0] - b[0], self.pos[i][1] - b[1])
            }),
            AgentQ::RankAtLastSighting => rank_value(memory.rank_at_last[i]),
            AgentQ::BallShareShort => memory.ball_share[0][i],
            AgentQ::BallShare => memory.ball_share[1][i],
            AgentQ::BallShareLong => memory.ball_share[2][i],
            AgentQ::OwnGoal => norm(
                self.pos[i][0] + sign * self.derived.half_length_mm,
                self.pos[i][1],
            ),
            AgentQ::OpponentGoal => norm(
                self.pos[i][0] - sign * self.derived.half_length_mm,
                self.pos[i][1],
            ),
        }
    }

    /// Team k's `q` this frame (k is 0 or 1).
    pub fn team_value(&self, memory: &Memory, q: TeamQ, k: usize) -> f64 {
        let agg = &self.teams[k];
        let other = &self.teams[1 - k];
        if agg.players == 0 {
            return f64::NAN;
        }
        let sign = attack_sign(k as u8);
        let of_nearest = |f: &dyn Fn(usize) -> f64| agg.nearest.map_or(f64::NAN, f);
        match q {
            TeamQ::BallDistance => agg.ball_distance,
            TeamQ::HasNearest => f64::from(u8::from(
                self.ball_first.is_some() && agg.nearest == self.ball_first,
            )),
            TeamQ::AmongThreeNearest => agg.among_three,
            TeamQ::BallDistanceGap => agg.ball_distance - other.ball_distance,
            TeamQ::NearestSpeed => of_nearest(&|s| self.speed[s]),
            TeamQ::MaxClosing => agg.max_closing,
            TeamQ::BallHeadsToNearest => of_nearest(&|s| self.ball_heading[s]),
            TeamQ::Forward => agg.forward,
            TeamQ::Centroid => agg.centroid,
            TeamQ::BackLine => agg.back_line,
            TeamQ::BallAlongAttack => {
                if self.ball_seen {
                    sign * self.ball_pos[0]
                } else {
                    f64::NAN
                }
            }
            TeamQ::PlayersMore => agg.players as f64 - other.players as f64,
            TeamQ::Spread => agg.spread,
            TeamQ::SinceHadNearest => since(self.t, memory.team_nearest_at[k]),
            TeamQ::HadNearestAtLastSighting => {
                f64::from(u8::from(memory.team_nearest_at_last == Some(k as u8)))
            }
            TeamQ::LastBallDistance => memory.last_ball.map_or(f64::NAN, |b| {
                let mut best = f64::NAN;
                for i in (0..self.n).filter(|&i| self.present[i] && usize::from(self.team[i]) == k)
                {
                    best = best.min(norm(self.pos[i][0] - b[0], self.pos[i][1] - b[1]));
                }
                best
            }),
            TeamQ::NearestShareShort => memory.team_share[0][k],
            TeamQ::NearestShare => memory.team_share[1][k],
            TeamQ::NearestShareLong => memory.team_share[2][k],
        }
    }

    /// The frame's `q`.
    pub fn global(&self, memory: &Memory, q: GlobalQ) -> f64 {
        let ball = |v: f64| if self.ball_seen { v } else { f64::NAN };
        match q {
            GlobalQ::Bias => 1.0,
            GlobalQ::ClosestPair => {
                let mut best = f64::NAN;
                for i in (0..self.n).filter(|&i| self.present[i]) {
                    let s = self.neighbours[i][0];
                    if s != NO_SLOT {
                        // f64::min keeps the number over NaN.
                        best = best.min(self.distance(i, usize::from(s)));
                    }
                }
                best
            }
            GlobalQ::BallUnseen => f64::from(u8::from(!self.ball_seen)),
            GlobalQ::SinceBallSeen => {
                if self.ball_seen {
                    0.0
                } else {
                    since(self.t, memory.ball_seen_at)
                }
            }
            GlobalQ::BallSpeed => self.ball_speed,
            GlobalQ::NearestToBall => self.ball_first.map_or(f64::NAN, |s| self.ball_distance[s]),
            GlobalQ::BallGap => match (self.ball_first, self.ball_second) {
                (Some(a), Some(b)) => self.ball_distance[b] - self.ball_distance[a],
                _ => f64::NAN,
            },
            GlobalQ::BallLineDistance => ball(self.line_distance(self.ball_pos)),
        }
    }

    /// The pair's `q`, from the old holder j to the new holder i.
    pub fn rel(&self, q: RelQ, j: usize, i: usize) -> f64 {
        self.rel_of(q, j, i)
    }

    /// `out[i]` = [`Self::rel`]`(q, j, i)` for every i below `out.len()`: one holder's row of
    /// the feature server's pairs, the quantity chosen once for the row (the same arithmetic,
    /// so the same values, as `rel`).
    pub fn rel_row(&self, q: RelQ, j: usize, out: &mut [f64]) {
        macro_rules! row {
            ($q:expr) => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = self.rel_of($q, j, i);
                }
            };
        }
        match q {
            RelQ::Distance => row!(RelQ::Distance),
            RelQ::NewRankForOld => row!(RelQ::NewRankForOld),
            RelQ::OldRankForNew => row!(RelQ::OldRankForNew),
            RelQ::SameTeam => row!(RelQ::SameTeam),
            RelQ::Closing => row!(RelQ::Closing),
            RelQ::OldHeadsToNew => row!(RelQ::OldHeadsToNew),
            RelQ::NewHeadsToOld => row!(RelQ::NewHeadsToOld),
            RelQ::BallFromOldToNew => row!(RelQ::BallFromOldToNew),
        }
    }

    #[inline(always)]
    fn rel_of(&self, q: RelQ, j: usize, i: usize) -> f64 {
        if !(self.present[i] && self.present[j]) || i == j {
            return f64::NAN;
        }
        let rank_among = |of: usize, who: usize| {
            let r = self.neighbours[of]
                .iter()
                .position(|&s| usize::from(s) == who)
                .unwrap_or(3);
            r as f64
        };
        match q {
            RelQ::Distance => self.distance(j, i),
            RelQ::NewRankForOld => rank_among(j, i),
            RelQ::OldRankForNew => rank_among(i, j),
            RelQ::SameTeam => f64::from(u8::from(self.team[i] == self.team[j])),
            RelQ::Closing => self.closing(j, i),
            RelQ::OldHeadsToNew => self.heading(j, i),
            RelQ::NewHeadsToOld => self.heading(i, j),
            RelQ::BallFromOldToNew => {
                let d = self.distance(j, i);
                if !(self.ball_seen && self.ball_speed > self.derived.ball_still_mm_s && d > 0.0) {
                    return f64::NAN;
                }
                (self.ball_vel[0] * (self.pos[i][0] - self.pos[j][0])
                    + self.ball_vel[1] * (self.pos[i][1] - self.pos[j][1]))
                    / (self.ball_speed * d)
            }
        }
    }
}

fn since(t: f64, at: f64) -> f64 {
    t - at
}

fn rank_value(rank: u8) -> f64 {
    if rank == NO_SLOT {
        f64::NAN
    } else {
        f64::from(rank)
    }
}
