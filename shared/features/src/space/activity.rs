//! The activity model's candidate space: what every agent is doing at once, with one set of
//! weights tied across agents and teams, so one model serves any team size.
//!
//! - **An agent's row** ([`ActivityQ`]): the agent's own quantities (the agent model's, memory
//!   included, and the way it faces), its own team's and the other team's (a team with the ball
//!   plays differently from one without), and the frame's. Each is seen from the agent, so a
//!   weight means the same for a robot of either team.
//! - **A pair's row** ([`PairQ`]): what an agent i and another j are to each other, for the
//!   relations: whom a defender marks, to whom a pass goes, from whom it comes.
//!
//! Thresholds are the generated space's grids on the recording's [`Scale`]; a quantity's
//! features fire as a prefix of its ladder, so a row is one count per quantity.

use serde::{Deserialize, Serialize};

use seeker_frames::{MAX_AGENTS, TrackFrame};

use super::grid::{Direction, Field, Grid, Ladder, Scale, format_threshold};
use super::measure::{Geometry, Measurer, attack_sign};
use super::quantity::{ActorQ, AgentQ, GlobalQ, PairQ, Parts, Quantity, Requires, Spec, TeamQ};
use super::{Fnv, Sizes, SpaceError};

mod table;
pub use table::{ActivityTable, AgentStream, PairItem};

/// Bumped whenever an activity quantity, a grid or a name changes: a model of another version
/// is refused by its fingerprint.
pub const ACTIVITY_SPACE_VERSION: u32 = 1;

/// A quantity of an agent's row, seen from the agent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActivityQ {
    Agent(AgentQ),
    Actor(ActorQ),
    /// Its own team's.
    Team(TeamQ),
    /// The other team's.
    Opponents(TeamQ),
    Frame(GlobalQ),
}

impl ActivityQ {
    pub fn spec(self) -> Spec {
        match self {
            ActivityQ::Agent(q) => q.spec(),
            ActivityQ::Actor(q) => q.spec(),
            ActivityQ::Team(q) | ActivityQ::Opponents(q) => q.spec(),
            ActivityQ::Frame(q) => q.spec(),
        }
    }

    /// Whether its value for a present agent is a function of the agent's team alone (team,
    /// opponents and frame quantities): the live feature server measures it once per team.
    pub fn of_team(self) -> bool {
        matches!(
            self,
            ActivityQ::Team(_) | ActivityQ::Opponents(_) | ActivityQ::Frame(_)
        )
    }

    /// `agent:speed`, `agent:faces_ball`, `team:has_nearest`, `opponents:has_nearest`,
    /// `frame:ball_speed`.
    pub fn name(self) -> String {
        let kind = match self {
            ActivityQ::Agent(_) | ActivityQ::Actor(_) => "agent",
            ActivityQ::Team(_) => "team",
            ActivityQ::Opponents(_) => "opponents",
            ActivityQ::Frame(_) => "frame",
        };
        format!("{kind}:{}", self.spec().name)
    }
}

/// What an activity space is built from: the recording's sizes, its teams, whether it has a
/// ball.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActivitySpec {
    pub scale: Scale,
    pub teams: u8,
    pub ball: bool,
}

impl ActivitySpec {
    /// The spec of `recordings`: the sizes as given, the top speeds, the teams and the ball as
    /// the frames say.
    pub fn of_data(sizes: Sizes, recordings: &[&[TrackFrame]]) -> Result<Self, SpaceError> {
        let (scale, teams, ball) = super::scan(sizes, recordings);
        let spec = Self { scale, teams, ball };
        ActivitySpace::new(spec)?;
        Ok(spec)
    }
}

/// The generated activity space: the rows' quantities and the pairs', each with its ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct ActivitySpace {
    pub spec: ActivitySpec,
    pub rows: Vec<ActivityQ>,
    pub ladders: Vec<Ladder>,
    /// Row r's first candidate (its ladder's features are `first[r]..first[r] + len`).
    pub first: Vec<usize>,
    pub pairs: Vec<PairQ>,
    pub pair_ladders: Vec<Ladder>,
    pub pair_first: Vec<usize>,
}

impl ActivitySpace {
    pub fn new(spec: ActivitySpec) -> Result<Self, SpaceError> {
        spec.scale.validate()?;
        let has = |r: Requires| match r {
            Requires::Nothing => true,
            Requires::Ball => spec.ball,
            Requires::Teams => spec.teams >= 2,
            Requires::Sides => spec.ball && spec.teams >= 2,
        };
        let ladder = |s: Spec| {
            Ladder::new(
                s.direction,
                if has(s.requires) {
                    spec.scale.thresholds(s.grid)
                } else {
                    Vec::new()
                },
            )
        };
        let teams = spec.teams >= 2;
        let candidates = AgentQ::ALL
            .iter()
            .map(|&q| ActivityQ::Agent(q))
            .chain(ActorQ::ALL.iter().map(|&q| ActivityQ::Actor(q)))
            .chain(
                TeamQ::ALL
                    .iter()
                    .filter(|_| teams)
                    .flat_map(|&q| [ActivityQ::Team(q), ActivityQ::Opponents(q)]),
            )
            .chain(GlobalQ::ALL.iter().map(|&q| ActivityQ::Frame(q)));
        let (mut rows, mut ladders) = (Vec::new(), Vec::new());
        for q in candidates {
            let l = ladder(q.spec());
            if !l.is_empty() {
                rows.push(q);
                ladders.push(l);
            }
        }
        let (mut pairs, mut pair_ladders) = (Vec::new(), Vec::new());
        for &q in PairQ::ALL {
            let l = ladder(q.spec());
            if !l.is_empty() {
                pairs.push(q);
                pair_ladders.push(l);
            }
        }
        let offsets = |ladders: &[Ladder]| {
            ladders
                .iter()
                .scan(0, |next, l| {
                    let first = *next;
                    *next += l.len();
                    Some(first)
                })
                .collect()
        };
        Ok(Self {
            spec,
            first: offsets(&ladders),
            rows,
            ladders,
            pair_first: offsets(&pair_ladders),
            pairs,
            pair_ladders,
        })
    }

    /// Candidates of an agent's row.
    pub fn row_candidates(&self) -> usize {
        self.first
            .last()
            .map_or(0, |f| f + self.ladders.last().map_or(0, Ladder::len))
    }

    /// Candidates of a pair's row.
    pub fn pair_candidates(&self) -> usize {
        self.pair_first
            .last()
            .map_or(0, |f| f + self.pair_ladders.last().map_or(0, Ladder::len))
    }

    /// The row candidate `id`'s row and place in its ladder.
    pub fn locate(&self, id: usize) -> (usize, usize) {
        let r = self.first.partition_point(|&f| f <= id) - 1;
        (r, id - self.first[r])
    }

    pub fn locate_pair(&self, id: usize) -> (usize, usize) {
        let r = self.pair_first.partition_point(|&f| f <= id) - 1;
        (r, id - self.pair_first[r])
    }

    /// Row candidate `id`'s name: `agent:ball_distance<=0.25m`, `team:has_nearest`.
    pub fn name(&self, id: usize) -> String {
        let (r, k) = self.locate(id);
        let q = self.rows[r];
        format!("{}{}", q.name(), condition(q.spec(), &self.ladders[r], k))
    }

    /// Pair candidate `id`'s name: `pair:goal_side>0.9`.
    pub fn pair_name(&self, id: usize) -> String {
        let (r, k) = self.locate_pair(id);
        let q = self.pairs[r];
        format!(
            "pair:{}{}",
            q.spec().name,
            condition(q.spec(), &self.pair_ladders[r], k)
        )
    }

    pub fn names(&self) -> Vec<String> {
        (0..self.row_candidates()).map(|i| self.name(i)).collect()
    }

    pub fn pair_names(&self) -> Vec<String> {
        (0..self.pair_candidates())
            .map(|i| self.pair_name(i))
            .collect()
    }

    /// FNV-1a over the version, the spec and every name: the space's identity.
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.eat(&ACTIVITY_SPACE_VERSION.to_le_bytes());
        h.eat(
            serde_json::to_string(&self.spec)
                .expect("a spec serializes")
                .as_bytes(),
        );
        for n in self.names().into_iter().chain(self.pair_names()) {
            h.eat(n.as_bytes());
            h.eat(&[0]);
        }
        h.0
    }
}

fn condition(spec: Spec, ladder: &Ladder, k: usize) -> String {
    if spec.grid == Grid::Binary {
        return String::new();
    }
    let op = match ladder.direction {
        Direction::AtMost => "<=",
        Direction::Above => ">",
    };
    format!("{op}{}", format_threshold(spec.grid, ladder.thresholds[k]))
}

/// A stream's measurement for the activity space: the generated space's [`Measurer`] (every
/// part), the facing and pair quantities on top, and the pairs' memory. The same values
/// offline and live.
#[derive(Debug, Clone)]
pub struct ActivityMeasurer {
    pub measurer: Measurer,
    /// `nearest_share[i·MAX_AGENTS + j]`: j's decayed share of being the nearest of its team
    /// to i.
    nearest_share: Vec<f64>,
    last_t: Option<f64>,
    /// The shares' decay time, s.
    tau_s: f64,
    /// This frame's places, computed once for every pair: `other_rank[i·MAX_AGENTS + j]` is
    /// j's among its team (i left out) by distance to i; `threat_rank[t·MAX_AGENTS + j]` is
    /// j's among its team by distance to the goal team t (0 or 1) defends.
    other_rank: Vec<u8>,
    threat_rank: Vec<u8>,
    /// Each agent's unit heading, [cos θ, sin θ].
    facing: Vec<[f64; 2]>,
    /// The goal each team (0, 1) defends, and whether the ball rolls, this frame.
    own_goal: [[f64; 2]; 2],
    ball_moves: bool,
    /// The last frame's sorted others, per agent (and per goal, after the agents): where this
    /// frame's sorts start. `ranked` is the set of agents they hold.
    rank_order: Vec<u8>,
    ranked: Option<u32>,
}

impl ActivityMeasurer {
    pub fn new(space: &ActivitySpace) -> Self {
        let measurer = Measurer::new(&space.spec.scale, Parts::ALL);
        let tau_s = measurer.geometry.derived.tau_s[1];
        Self {
            measurer,
            nearest_share: vec![0.0; MAX_AGENTS * MAX_AGENTS],
            last_t: None,
            tau_s,
            other_rank: vec![0; MAX_AGENTS * MAX_AGENTS],
            threat_rank: vec![0; 2 * MAX_AGENTS],
            facing: vec![[0.0; 2]; MAX_AGENTS],
            own_goal: [[0.0; 2]; 2],
            ball_moves: false,
            rank_order: vec![0; (MAX_AGENTS + 2) * MAX_AGENTS],
            ranked: None,
        }
    }

    /// Measures on `field`, not the space's own: a model trained on one field size reads
    /// another's goals and lines where they are.
    pub fn on_field(mut self, field: Field) -> Self {
        self.measurer = self.measurer.on_field(field);
        self
    }

    /// Forgets the stream.
    pub fn reset(&mut self) {
        self.measurer.reset();
        self.nearest_share.fill(0.0);
        self.last_t = None;
    }

    pub fn geometry(&self) -> &Geometry {
        &self.measurer.geometry
    }

    /// Takes in the stream's next frame (an earlier one starts a new stream).
    pub fn take(&mut self, frame: &TrackFrame) {
        if self.last_t.is_some_and(|last| frame.t_frame < last) {
            self.reset();
        }
        self.measurer.take(frame);
        let dt = self.last_t.map_or(0.0, |last| frame.t_frame - last);
        self.last_t = Some(frame.t_frame);
        let a = (-dt / self.tau_s).exp();
        let g = &self.measurer.geometry;
        for i in 0..g.n {
            let nearest = nearest_of_teams(g, i);
            for j in 0..g.n {
                let s = &mut self.nearest_share[i * MAX_AGENTS + j];
                if !(g.present[i] && g.present[j]) || i == j {
                    *s = 0.0;
                    continue;
                }
                let is = nearest[usize::from(g.team[j].min(1))] == Some(j);
                *s = *s * a + (1.0 - a) * f64::from(u8::from(is));
            }
        }
        self.rank_pairs();
    }

    /// The places every pair reads, once a frame: each agent's others sorted by (team,
    /// distance, index), so a place is its distance among its team, ties to the lower index.
    /// Each sort starts from the last frame's order, which is nearly this one's.
    fn rank_pairs(&mut self) {
        let g = &self.measurer.geometry;
        let n = g.n.min(MAX_AGENTS);
        for (f, &theta) in self.facing.iter_mut().zip(&g.theta[..n]) {
            *f = facing(theta);
        }
        let (mut present, mut m, mut mask) = ([0usize; MAX_AGENTS], 0, 0u32);
        for k in (0..n).filter(|&k| g.present[k]) {
            present[m] = k;
            m += 1;
            mask |= 1 << k;
        }
        let present = &present[..m];
        // Another set of agents: the orders start again from the slots' order.
        if self.ranked != Some(mask) {
            for i in 0..MAX_AGENTS + 2 {
                let order = &mut self.rank_order[i * MAX_AGENTS..(i + 1) * MAX_AGENTS];
                let others = present.iter().filter(|&&k| k != i);
                for (o, &k) in order.iter_mut().zip(others) {
                    *o = k as u8;
                }
            }
            self.ranked = Some(mask);
        }
        let mut items = [(0u8, 0.0f64, 0usize); MAX_AGENTS];
        let mut sort = |slot: usize, len: usize, key: &dyn Fn(usize) -> f64, out: &mut [u8]| {
            let order = &mut self.rank_order[slot * MAX_AGENTS..slot * MAX_AGENTS + len];
            for (item, &k) in items.iter_mut().zip(order.iter()) {
                let k = usize::from(k);
                *item = (g.team[k], key(k), k);
            }
            places(&mut items[..len], out);
            for (o, item) in order.iter_mut().zip(&items) {
                *o = item.2 as u8;
            }
        };
        for &i in present {
            sort(
                i,
                m - 1,
                &|k| g.distance(i, k),
                &mut self.other_rank[i * MAX_AGENTS..(i + 1) * MAX_AGENTS],
            );
        }
        self.ball_moves = g.ball_seen && g.ball_speed > g.derived.ball_still_mm_s;
        for team in 0..2u8 {
            let goal = [-attack_sign(team) * g.derived.half_length_mm, 0.0];
            self.own_goal[usize::from(team)] = goal;
            let at = usize::from(team) * MAX_AGENTS;
            // Slots MAX_AGENTS and MAX_AGENTS + 1 keep the goals' orders (no agent is left out).
            sort(
                MAX_AGENTS + usize::from(team),
                m,
                &|k| length(sub(goal, g.pos[k])),
                &mut self.threat_rank[at..at + MAX_AGENTS],
            );
        }
    }

    /// Agents in the last frame.
    pub fn agents(&self) -> usize {
        self.measurer.geometry.n
    }

    pub fn present(&self, i: usize) -> bool {
        self.measurer.geometry.present[i]
    }

    /// Agent i's `q` in the last frame.
    #[inline(always)]
    pub fn value(&self, q: ActivityQ, i: usize) -> f64 {
        let g = &self.measurer.geometry;
        if !g.present[i] {
            return f64::NAN;
        }
        let team = usize::from(g.team[i]);
        match q {
            ActivityQ::Agent(q) => self.measurer.value(Quantity::Agent(q), i),
            ActivityQ::Actor(q) => actor(g, q, i),
            ActivityQ::Team(q) if team < 2 => self.measurer.value(Quantity::Team(q), team),
            ActivityQ::Opponents(q) if team < 2 => self.measurer.value(Quantity::Team(q), 1 - team),
            ActivityQ::Team(_) | ActivityQ::Opponents(_) => f64::NAN,
            ActivityQ::Frame(q) => self.measurer.value(Quantity::Global(q), i),
        }
    }

    /// What j is to agent i in the last frame.
    pub fn pair_value(&self, q: PairQ, i: usize, j: usize) -> f64 {
        let g = &self.measurer.geometry;
        if !(g.present[i] && g.present[j]) || i == j {
            return f64::NAN;
        }
        self.present_pair_value(q, i, j)
    }

    /// The places by distance among a team (below [`MAX_AGENTS`]), read off this frame's
    /// ranking; `None` for any other quantity.
    #[inline(always)]
    fn pair_place(&self, q: PairQ, i: usize, j: usize) -> Option<u8> {
        match q {
            PairQ::OtherRank => Some(self.other_rank[i * MAX_AGENTS + j]),
            // i's place among its team seen from j is j's view of i.
            PairQ::AgentRank => Some(self.other_rank[j * MAX_AGENTS + i]),
            _ => None,
        }
    }

    /// [`Self::pair_value`] of present agents i ≠ j.
    #[inline(always)]
    fn present_pair_value(&self, q: PairQ, i: usize, j: usize) -> f64 {
        let g = &self.measurer.geometry;
        let own_goal = match g.team[i] {
            team @ 0..=1 => self.own_goal[usize::from(team)],
            team => [-attack_sign(team) * g.derived.half_length_mm, 0.0],
        };
        let ball_moves = self.ball_moves;
        match q {
            PairQ::Distance => g.distance(i, j),
            PairQ::SameTeam => f64::from(u8::from(g.team[i] == g.team[j])),
            PairQ::GoalSide => cosine(sub(g.pos[i], g.pos[j]), sub(own_goal, g.pos[j])),
            PairQ::OtherToOwnGoal => length(sub(own_goal, g.pos[j])),
            // A team other than the two defends no goal: nobody is nearer it.
            PairQ::ThreatRank if g.team[i] > 1 => 0.0,
            PairQ::ThreatRank => {
                f64::from(self.threat_rank[usize::from(g.team[i]) * MAX_AGENTS + j])
            }
            PairQ::OtherRank | PairQ::AgentRank => {
                f64::from(self.pair_place(q, i, j).expect("a place"))
            }
            PairQ::Closing => g.closing(i, j),
            PairQ::HeadsToOther => g.heading(i, j),
            PairQ::FacesOther => cosine(self.facing[i], sub(g.pos[j], g.pos[i])),
            PairQ::OtherFacesAgent => cosine(self.facing[j], sub(g.pos[i], g.pos[j])),
            PairQ::BallToOther if ball_moves => cosine(g.ball_vel, sub(g.pos[j], g.ball_pos)),
            PairQ::BallFromOther if ball_moves => cosine(g.ball_vel, sub(g.ball_pos, g.pos[j])),
            PairQ::BallToOther | PairQ::BallFromOther => f64::NAN,
            PairQ::OtherBallDistance => g.ball_distance[j],
            PairQ::OtherBallRank => match g.ball_rank[j] {
                u8::MAX => f64::NAN,
                r => f64::from(r),
            },
            PairQ::NearestShare => self.nearest_share[i * MAX_AGENTS + j],
            PairQ::OtherSinceAtBall => self.measurer.value(Quantity::Agent(AgentQ::SinceAtBall), j),
            PairQ::OtherNearestOpponent => g.nearest_opponent[j],
        }
    }

    /// Agent i's row: how many of each row quantity's features fire.
    pub fn row_counts(&self, space: &ActivitySpace, i: usize, out: &mut [u8]) {
        for ((o, &q), ladder) in out.iter_mut().zip(&space.rows).zip(&space.ladders) {
            *o = ladder.count(self.value(q, i));
        }
    }

    /// The pair (i, j)'s row.
    pub fn pair_counts(&self, space: &ActivitySpace, i: usize, j: usize, out: &mut [u8]) {
        for ((o, &q), ladder) in out.iter_mut().zip(&space.pairs).zip(&space.pair_ladders) {
            *o = ladder.count(self.pair_value(q, i, j));
        }
    }

    /// Agent i's counts of the row quantities `selected` only (indices into the space's
    /// rows): what a model that weighs only those needs measured. The others are left alone.
    pub fn selected_row_counts(
        &self,
        space: &ActivitySpace,
        selected: &[usize],
        i: usize,
        out: &mut [u8],
    ) {
        for &q in selected {
            out[q] = space.ladders[q].count(self.value(space.rows[q], i));
        }
    }

    /// Row quantity `q`'s count (an index into the space's rows) for each of `agents`, handed
    /// to `put(i, count)`: what [`Self::row_counts`] gives, measured quantity by quantity as
    /// [`Self::pair_counts_of`] does.
    pub fn row_counts_of(
        &self,
        space: &ActivitySpace,
        q: usize,
        agents: &[usize],
        put: &mut impl FnMut(usize, u8),
    ) {
        let ladder = &space.ladders[q];
        // Each arm reads the value with a constant quantity: inlined, its match folds away.
        macro_rules! per_quantity {
            ($($kind:ident($of:ident): $($v:ident)+;)+) => {
                match space.rows[q] {
                    $($(ActivityQ::$kind($of::$v) => {
                        for &i in agents {
                            put(i, ladder.count(self.value(ActivityQ::$kind($of::$v), i)));
                        }
                    })+)+
                    other => {
                        for &i in agents {
                            put(i, ladder.count(self.value(other, i)));
                        }
                    }
                }
            };
        }
        per_quantity!(
            Agent(AgentQ): Speed Nearest SecondNearest NearestMate NearestOpponent ChasesNearest
                NearestHeadsHere ClosingNearest FastestApproach StillFor SinceContact
                ContactShareShort ContactShare ContactShareLong LineDistance AlongAttack
                BallDistance BallRank BallHeadsHere BallClosing SinceNearestToBall SinceAtBall
                LastBallDistance RankAtLastSighting BallShareShort BallShare BallShareLong OwnGoal
                OpponentGoal;
            Actor(ActorQ): FacesBall FacesOpponentGoal FacesMate;
        );
    }

    /// The pair (i, j)'s counts of the pair quantities `selected` only.
    pub fn selected_pair_counts(
        &self,
        space: &ActivitySpace,
        selected: &[usize],
        i: usize,
        j: usize,
        out: &mut [u8],
    ) {
        for &q in selected {
            out[q] = space.pair_ladders[q].count(self.pair_value(space.pairs[q], i, j));
        }
    }

    /// Pair quantity `q`'s count (an index into the space's pairs) for every ordered pair of
    /// present agents, handed to `put(i, j, count)`: what [`Self::pair_counts`] gives, measured
    /// quantity by quantity, so the loop over the pairs knows its quantity (and a symmetric
    /// one is measured once per unordered pair).
    pub fn pair_counts_of(
        &self,
        space: &ActivitySpace,
        q: usize,
        put: &mut impl FnMut(usize, usize, u8),
    ) {
        let ladder = &space.pair_ladders[q];
        // A place's count read off a table, not searched for.
        let mut by_place = [0u8; MAX_AGENTS];
        if self.pair_place(space.pairs[q], 0, 0).is_some() {
            for (r, c) in by_place.iter_mut().enumerate() {
                *c = ladder.count(r as f64);
            }
        }
        let by_place = &by_place;
        // Each arm reads the value with a constant quantity: inlined, its match folds away.
        macro_rules! per_quantity {
            ($($v:ident)+) => {
                match space.pairs[q] {
                    $(PairQ::$v => self.each_present_pair(
                        PairQ::$v.symmetric(),
                        |i, j| match self.pair_place(PairQ::$v, i, j) {
                            Some(r) => by_place[usize::from(r)],
                            None => ladder.count(self.present_pair_value(PairQ::$v, i, j)),
                        },
                        put,
                    ),)+
                }
            };
        }
        per_quantity!(
            Distance SameTeam GoalSide OtherToOwnGoal ThreatRank OtherRank AgentRank Closing
            HeadsToOther FacesOther OtherFacesAgent BallToOther BallFromOther OtherBallDistance
            OtherBallRank NearestShare OtherSinceAtBall OtherNearestOpponent
        );
    }

    #[inline(always)]
    fn each_present_pair(
        &self,
        symmetric: bool,
        count: impl Fn(usize, usize) -> u8,
        put: &mut impl FnMut(usize, usize, u8),
    ) {
        let g = &self.measurer.geometry;
        let (mut present, mut m) = ([0usize; MAX_AGENTS], 0);
        for k in (0..g.n.min(MAX_AGENTS)).filter(|&k| g.present[k]) {
            present[m] = k;
            m += 1;
        }
        let present = &present[..m];
        for (a, &i) in present.iter().enumerate() {
            if symmetric {
                for &j in &present[a + 1..] {
                    let c = count(i, j);
                    put(i, j, c);
                    put(j, i, c);
                }
            } else {
                for &j in present.iter().filter(|&&j| j != i) {
                    put(i, j, count(i, j));
                }
            }
        }
    }
}

/// Sorts `items` (team, key, agent) and writes each agent's place among its team by key, ties
/// to the lower index. An insertion sort: a few dozen items.
fn places(items: &mut [(u8, f64, usize)], out: &mut [u8]) {
    let before = |a: &(u8, f64, usize), b: &(u8, f64, usize)| {
        (a.0, a.1, a.2) < (b.0, b.1, b.2)
            || (a.0 == b.0 && a.1.partial_cmp(&b.1).is_none() && a.2 < b.2)
    };
    for k in 1..items.len() {
        let mut at = k;
        while at > 0 && before(&items[at], &items[at - 1]) {
            items.swap(at, at - 1);
            at -= 1;
        }
    }
    let mut run = (u8::MAX, 0u8);
    for &(team, _, agent) in items.iter() {
        if team != run.0 {
            run = (team, 0);
        }
        out[agent] = run.1;
        run.1 += 1;
    }
}

/// Per team (0, 1), its present agent nearest i, other than i.
fn nearest_of_teams(g: &Geometry, i: usize) -> [Option<usize>; 2] {
    let mut best: [Option<(f64, usize)>; 2] = [None; 2];
    if !g.present[i] {
        return [None; 2];
    }
    for k in (0..g.n).filter(|&k| k != i && g.present[k]) {
        let t = usize::from(g.team[k].min(1));
        let d = g.distance(i, k);
        if best[t].is_none_or(|(b, _)| d < b) {
            best[t] = Some((d, k));
        }
    }
    best.map(|b| b.map(|(_, k)| k))
}

fn actor(g: &Geometry, q: ActorQ, i: usize) -> f64 {
    let faces = facing(g.theta[i]);
    let sign = attack_sign(g.team[i]);
    match q {
        ActorQ::FacesBall if g.ball_seen => cosine(faces, sub(g.ball_pos, g.pos[i])),
        ActorQ::FacesBall => f64::NAN,
        ActorQ::FacesOpponentGoal => {
            cosine(faces, sub([sign * g.derived.half_length_mm, 0.0], g.pos[i]))
        }
        ActorQ::FacesMate => (0..g.n)
            .filter(|&j| {
                j != i
                    && g.present[j]
                    && g.team[j] == g.team[i]
                    && g.distance(i, j) > g.derived.contact_mm
            })
            .map(|j| cosine(faces, sub(g.pos[j], g.pos[i])))
            .fold(f64::NAN, f64::max),
    }
}

fn facing(theta: f64) -> [f64; 2] {
    [theta.cos(), theta.sin()]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn length(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// The cosine of two vectors; NaN if either is zero (or NaN).
fn cosine(a: [f64; 2], b: [f64; 2]) -> f64 {
    let n = length(a) * length(b);
    if n > 0.0 {
        (a[0] * b[0] + a[1] * b[1]) / n
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests;
