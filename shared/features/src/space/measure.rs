//! One frame's quantities, measured from its tracks: the shared parts first (distances,
//! neighbours, the ball's order, the teams' aggregates), only those a plan reads, then each
//! quantity as a value read off them. The memory quantities read [`Memory`], which the frame
//! updates first, in O(1) per agent: training and the feature server run this same code.
//!
//! A value is NaN where the quantity does not exist this frame (the ball unseen, an agent
//! absent, a heading while still): NaN fires no threshold.

use seeker_frames::{MAX_AGENTS, TRACK_UNTRACKED, TrackFrame};

use super::grid::{Field, Scale};
use super::quantity::{AgentQ, GlobalQ, Parts, RelQ, TeamQ};

mod memory;
pub use memory::Memory;

mod read;

/// No neighbour in this place.
const NO_SLOT: u8 = u8::MAX;
/// The contact radius and the ball's reach, in agent radii.
const CONTACT_RADII: f64 = 3.0;

/// The constants a frame's measurement derives from its [`Scale`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// At or below this speed an agent is still, and its heading means nothing, mm/s.
    pub still_mm_s: f64,
    /// Below this speed the ball's heading means nothing, mm/s.
    pub ball_still_mm_s: f64,
    /// Within this distance two agents are in contact, and an agent is at the ball, mm.
    pub contact_mm: f64,
    /// The decay times of the shares: a 16th, a quarter and one field crossing at top speed, s.
    pub tau_s: [f64; 3],
    pub half_length_mm: f64,
    pub half_width_mm: f64,
}

impl Derived {
    pub fn new(scale: &Scale) -> Self {
        let crossing = scale.field_length_mm / scale.top_speed_mm_s;
        Self {
            still_mm_s: scale.top_speed_mm_s / 32.0,
            ball_still_mm_s: scale.ball_top_speed_mm_s / 32.0,
            contact_mm: CONTACT_RADII * scale.agent_radius_mm,
            tau_s: [crossing / 16.0, crossing / 4.0, crossing],
            half_length_mm: scale.field_length_mm / 2.0,
            half_width_mm: scale.field_width_mm / 2.0,
        }
    }

    /// The same constants on `field`: the goals and lines move, the thresholds' scale (the
    /// speeds, the contact, the decay times) does not.
    pub fn on_field(self, field: Field) -> Self {
        Self {
            half_length_mm: field.length_mm / 2.0,
            half_width_mm: field.width_mm / 2.0,
            ..self
        }
    }
}

/// A team's aggregates in one frame (the team task's slots, and its memory's input).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamAggregate {
    pub players: usize,
    /// Its player nearest the ball (ball seen).
    pub nearest: Option<usize>,
    pub ball_distance: f64,
    pub among_three: f64,
    pub max_closing: f64,
    pub forward: f64,
    pub centroid: f64,
    pub back_line: f64,
    pub spread: f64,
}

impl TeamAggregate {
    const EMPTY: TeamAggregate = TeamAggregate {
        players: 0,
        nearest: None,
        ball_distance: f64::NAN,
        among_three: f64::NAN,
        max_closing: f64::NAN,
        forward: f64::NAN,
        centroid: f64::NAN,
        back_line: f64::NAN,
        spread: f64::NAN,
    };
}

/// One frame's shared parts. Reused frame after frame: nothing is allocated per frame.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub derived: Derived,
    pub parts: Parts,
    pub n: usize,
    pub t: f64,
    pub present: [bool; MAX_AGENTS],
    pub team: [u8; MAX_AGENTS],
    pub pos: [[f64; 2]; MAX_AGENTS],
    pub vel: [[f64; 2]; MAX_AGENTS],
    pub speed: [f64; MAX_AGENTS],
    /// The way each agent faces, rad (the activity space's facing quantities).
    pub theta: [f64; MAX_AGENTS],
    /// `distance[i·MAX_AGENTS + j]` (DISTANCES).
    distance: Box<[f64; MAX_AGENTS * MAX_AGENTS]>,
    /// Each agent's three nearest present others, nearest first (NEIGHBOURS).
    pub neighbours: [[u8; 3]; MAX_AGENTS],
    pub nearest_mate: [f64; MAX_AGENTS],
    pub nearest_opponent: [f64; MAX_AGENTS],
    pub approach: [f64; MAX_AGENTS],
    pub ball_seen: bool,
    pub ball_pos: [f64; 2],
    pub ball_vel: [f64; 2],
    pub ball_speed: f64,
    pub ball_distance: [f64; MAX_AGENTS],
    pub ball_heading: [f64; MAX_AGENTS],
    pub ball_closing: [f64; MAX_AGENTS],
    /// Rank by distance to the ball (BALL_RANKS); `NO_SLOT` for absent agents or no ball.
    pub ball_rank: [u8; MAX_AGENTS],
    /// The nearest and second nearest to the ball.
    pub ball_first: Option<usize>,
    pub ball_second: Option<usize>,
    pub teams: [TeamAggregate; 2],
}

fn norm(x: f64, y: f64) -> f64 {
    // √(x² + y²), not hypot: field coordinates in mm cannot overflow, and hypot's care is a
    // large share of a frame at 22 agents.
    (x * x + y * y).sqrt()
}

/// The sign of team k's attack along x: team 0 attacks +x, team 1 −x (the imports'
/// convention); other teams have none.
pub fn attack_sign(team: u8) -> f64 {
    match team {
        0 => 1.0,
        1 => -1.0,
        _ => f64::NAN,
    }
}

impl Geometry {
    pub fn new(scale: &Scale) -> Self {
        Self {
            derived: Derived::new(scale),
            parts: Parts::default(),
            n: 0,
            t: 0.0,
            present: [false; MAX_AGENTS],
            team: [0; MAX_AGENTS],
            pos: [[0.0; 2]; MAX_AGENTS],
            vel: [[0.0; 2]; MAX_AGENTS],
            speed: [0.0; MAX_AGENTS],
            theta: [0.0; MAX_AGENTS],
            distance: Box::new([f64::NAN; MAX_AGENTS * MAX_AGENTS]),
            neighbours: [[NO_SLOT; 3]; MAX_AGENTS],
            nearest_mate: [f64::NAN; MAX_AGENTS],
            nearest_opponent: [f64::NAN; MAX_AGENTS],
            approach: [f64::NAN; MAX_AGENTS],
            ball_seen: false,
            ball_pos: [0.0; 2],
            ball_vel: [0.0; 2],
            ball_speed: f64::NAN,
            ball_distance: [f64::NAN; MAX_AGENTS],
            ball_heading: [f64::NAN; MAX_AGENTS],
            ball_closing: [f64::NAN; MAX_AGENTS],
            ball_rank: [NO_SLOT; MAX_AGENTS],
            ball_first: None,
            ball_second: None,
            teams: [TeamAggregate::EMPTY; 2],
        }
    }

    /// The distance of agents i and j (DISTANCES).
    #[inline]
    pub fn distance(&self, i: usize, j: usize) -> f64 {
        self.distance[i * MAX_AGENTS + j]
    }

    /// Measures `frame`'s `parts` (closed over what they read); the rest is left stale.
    pub fn measure(&mut self, frame: &TrackFrame, parts: Parts) {
        let parts = parts.closed();
        self.parts = parts;
        let agents = frame.agents();
        let n = agents.len();
        self.n = n;
        self.t = frame.t_frame;
        for (i, a) in agents.iter().enumerate() {
            self.present[i] = a.present();
            self.team[i] = a.team;
            self.pos[i] = [f64::from(a.x), f64::from(a.y)];
            self.vel[i] = [f64::from(a.vx), f64::from(a.vy)];
            self.speed[i] = norm(self.vel[i][0], self.vel[i][1]);
            self.theta[i] = f64::from(a.theta);
        }
        if parts.contains(Parts::DISTANCES) {
            for i in 0..n {
                self.distance[i * MAX_AGENTS + i] = 0.0;
                for j in i + 1..n {
                    let d = if self.present[i] && self.present[j] {
                        norm(
                            self.pos[j][0] - self.pos[i][0],
                            self.pos[j][1] - self.pos[i][1],
                        )
                    } else {
                        f64::NAN
                    };
                    self.distance[i * MAX_AGENTS + j] = d;
                    self.distance[j * MAX_AGENTS + i] = d;
                }
            }
        }
        if parts.contains(Parts::NEIGHBOURS) {
            self.measure_neighbours();
        }
        if parts.contains(Parts::MATES) {
            for i in 0..n {
                let (mut mate, mut opponent) = (f64::INFINITY, f64::INFINITY);
                for j in (0..n).filter(|&j| j != i && self.present[j]) {
                    let d = self.distance(i, j);
                    if self.team[j] == self.team[i] {
                        mate = mate.min(d);
                    } else {
                        opponent = opponent.min(d);
                    }
                }
                let known = |d: f64| if d.is_finite() { d } else { f64::NAN };
                self.nearest_mate[i] = if self.present[i] {
                    known(mate)
                } else {
                    f64::NAN
                };
                self.nearest_opponent[i] = if self.present[i] {
                    known(opponent)
                } else {
                    f64::NAN
                };
            }
        }
        if parts.contains(Parts::APPROACH) {
            for i in 0..n {
                let mut fastest = f64::NAN;
                if self.present[i] {
                    for j in (0..n).filter(|&j| j != i && self.present[j]) {
                        // f64::max keeps the number over NaN: the first pair starts it.
                        fastest = fastest.max(self.closing(i, j));
                    }
                }
                self.approach[i] = fastest;
            }
        }
        let ball = &frame.ball;
        self.ball_seen = ball.status != TRACK_UNTRACKED;
        self.ball_pos = [f64::from(ball.x), f64::from(ball.y)];
        self.ball_vel = [f64::from(ball.vx), f64::from(ball.vy)];
        self.ball_speed = if self.ball_seen {
            norm(self.ball_vel[0], self.ball_vel[1])
        } else {
            f64::NAN
        };
        if parts.contains(Parts::BALL) {
            self.measure_ball();
        }
        if parts.contains(Parts::BALL_RANKS) {
            self.measure_ball_ranks();
        }
        if parts.contains(Parts::TEAMS) {
            for k in 0..2 {
                self.teams[k] = self.aggregate(k as u8);
            }
        }
    }

    fn measure_neighbours(&mut self) {
        let n = self.n;
        for i in 0..n {
            let mut best = [(f64::INFINITY, NO_SLOT); 3];
            if self.present[i] {
                for j in (0..n).filter(|&j| j != i && self.present[j]) {
                    let d = self.distance(i, j);
                    // Insert into the three nearest, ties to the lower slot (scanned first).
                    if d < best[2].0 {
                        best[2] = (d, j as u8);
                        if best[2].0 < best[1].0 {
                            best.swap(1, 2);
                            if best[1].0 < best[0].0 {
                                best.swap(0, 1);
                            }
                        }
                    }
                }
            }
            self.neighbours[i] = best.map(|(_, s)| s);
        }
    }

    fn measure_ball(&mut self) {
        for i in 0..self.n {
            if !(self.ball_seen && self.present[i]) {
                self.ball_distance[i] = f64::NAN;
                self.ball_heading[i] = f64::NAN;
                self.ball_closing[i] = f64::NAN;
                continue;
            }
            let (dx, dy) = (
                self.pos[i][0] - self.ball_pos[0],
                self.pos[i][1] - self.ball_pos[1],
            );
            let d = norm(dx, dy);
            self.ball_distance[i] = d;
            self.ball_heading[i] = if self.ball_speed > self.derived.ball_still_mm_s && d > 0.0 {
                (self.ball_vel[0] * dx + self.ball_vel[1] * dy) / (self.ball_speed * d)
            } else {
                f64::NAN
            };
            // The agent's velocity relative to the ball, along agent → ball.
            let (rvx, rvy) = (
                self.vel[i][0] - self.ball_vel[0],
                self.vel[i][1] - self.ball_vel[1],
            );
            self.ball_closing[i] = if d > 0.0 {
                -(rvx * dx + rvy * dy) / d
            } else {
                0.0
            };
        }
    }

    fn measure_ball_ranks(&mut self) {
        self.ball_rank[..self.n].fill(NO_SLOT);
        self.ball_first = None;
        self.ball_second = None;
        if !self.ball_seen {
            return;
        }
        // Rank by counting those nearer (ties to the lower slot): O(N²) compares, no sort.
        for i in (0..self.n).filter(|&i| self.present[i]) {
            let d = self.ball_distance[i];
            let mut rank = 0usize;
            for j in (0..self.n).filter(|&j| j != i && self.present[j]) {
                let e = self.ball_distance[j];
                rank += usize::from(e < d || (e == d && j < i));
            }
            self.ball_rank[i] = rank.min(usize::from(NO_SLOT) - 1) as u8;
            match rank {
                0 => self.ball_first = Some(i),
                1 => self.ball_second = Some(i),
                _ => {}
            }
        }
    }

    fn aggregate(&self, team: u8) -> TeamAggregate {
        let sign = attack_sign(team);
        let mut agg = TeamAggregate::EMPTY;
        let (mut sx, mut sy, mut svx) = (0.0, 0.0, 0.0);
        let mut along = [f64::INFINITY; 2];
        let mut among = 0usize;
        for i in (0..self.n).filter(|&i| self.present[i] && self.team[i] == team) {
            agg.players += 1;
            sx += self.pos[i][0];
            sy += self.pos[i][1];
            svx += self.vel[i][0];
            let a = sign * self.pos[i][0];
            if a < along[0] {
                along = [a, along[0]];
            } else if a < along[1] {
                along[1] = a;
            }
            if self.ball_seen {
                if agg
                    .nearest
                    .is_none_or(|k| self.ball_distance[i] < self.ball_distance[k])
                {
                    agg.nearest = Some(i);
                }
                among += usize::from(self.ball_rank[i] < 3);
                agg.max_closing = agg.max_closing.max(self.ball_closing[i]);
            }
        }
        if agg.players == 0 {
            return agg;
        }
        let p = agg.players as f64;
        let centroid = [sx / p, sy / p];
        agg.centroid = sign * centroid[0];
        agg.forward = sign * svx / p;
        agg.back_line = if agg.players >= 2 { along[1] } else { f64::NAN };
        let mut sq = 0.0;
        for i in (0..self.n).filter(|&i| self.present[i] && self.team[i] == team) {
            let (dx, dy) = (self.pos[i][0] - centroid[0], self.pos[i][1] - centroid[1]);
            sq += dx * dx + dy * dy;
        }
        agg.spread = (sq / p).sqrt();
        if self.ball_seen {
            agg.ball_distance = agg.nearest.map_or(f64::NAN, |k| self.ball_distance[k]);
            agg.among_three = among as f64;
        }
        agg
    }
}

/// A stream's measurement: the frame's parts, then the memory, then any quantity's value.
#[derive(Debug, Clone)]
pub struct Measurer {
    pub geometry: Geometry,
    pub memory: Memory,
    pub parts: Parts,
}

impl Measurer {
    /// Measures what `parts` read (closed over their dependencies).
    pub fn new(scale: &Scale, parts: Parts) -> Self {
        Self {
            geometry: Geometry::new(scale),
            memory: Memory::default(),
            parts: parts.closed(),
        }
    }

    /// Measures on `field` (where its goals and lines are) with the scale's thresholds.
    pub fn on_field(mut self, field: Field) -> Self {
        self.geometry.derived = self.geometry.derived.on_field(field);
        self
    }

    /// Takes in the stream's next frame.
    pub fn take(&mut self, frame: &TrackFrame) {
        self.geometry.measure(frame, self.parts);
        self.memory.update(&self.geometry, self.parts);
    }

    /// Forgets the stream.
    pub fn reset(&mut self) {
        self.memory = Memory::default();
    }

    /// A slot's quantity: `subject` is the agent (agent quantities) or the team (team
    /// quantities); ignored for the frame's.
    #[inline(always)]
    pub fn value(&self, q: super::Quantity, subject: usize) -> f64 {
        match q {
            super::Quantity::Agent(q) => self.geometry.agent(&self.memory, q, subject),
            super::Quantity::Team(q) => self.geometry.team_value(&self.memory, q, subject),
            super::Quantity::Global(q) => self.geometry.global(&self.memory, q),
            super::Quantity::Rel(_) => f64::NAN,
        }
    }
}
