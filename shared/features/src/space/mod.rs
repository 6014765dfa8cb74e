//! The agent model's generated candidate space: thousands of observation functions built by
//! rules rather than written by hand, from which the ℓ1 path selects the few worth computing
//! (the paper's point, at team scale).
//!
//! - **Quantities** ([`quantity`]): per agent (distances to the ball, teammates, opponents,
//!   goals and field lines; speeds; headings; closing speeds; ranks; memory), per team (the
//!   team task's slots), per frame (what "nobody" is, and what every change of holder sees),
//!   per ordered pair (what a change of holder from j to i sees of the two).
//! - **Thresholds** ([`grid`]) on geometric grids from the agent's size to the field's, and from
//!   still to the fastest in the data, taken from the recording's [`Scale`]: no sport's
//!   constants.
//! - **Families**: a slot holding the role (unary), the holder staying (stay), a change of
//!   holder's new slot (enter), its old slot (leave), the pair (pair); the unary functions
//!   also crossed with the agent's (or team's) team, so a model can learn that only one team
//!   is labelled.
//! - **Memory** ([`measure::Memory`]): observation features of the past, computed
//!   incrementally, the same offline and live.
//!
//! A candidate's features fire as a prefix of its ladder, so training keeps one count per
//! quantity and slot ([`table::SpaceTable`]); a model keeps the candidates it selected
//! ([`plan::Selection`]), and the feature server computes only those ([`plan::PlanExtractor`]).

pub mod activity;
pub mod cost;
pub mod grid;
pub mod measure;
pub mod plan;
pub mod quantity;
pub mod synthetic;
pub mod table;

use serde::{Deserialize, Serialize};

use crate::agent_catalog::AgentCatalog;
pub use grid::{Direction, Field, Grid, Ladder, Scale, ScaleError};
pub use quantity::{ActorQ, AgentQ, GlobalQ, PairQ, Parts, Quantity, RelQ, Requires, TeamQ};

/// Bumped whenever a quantity, a grid or a name changes: a model of another version is
/// refused by its fingerprint.
pub const SPACE_VERSION: u32 = 1;

/// What a generated space is built from: the task, the recording's sizes, what it has.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpaceSpec {
    /// What the slots stand for (tag: the agents; holder: nobody, then the agents; team: the
    /// two teams, then nobody).
    pub task: AgentCatalog,
    pub scale: Scale,
    /// Teams in the data (the team quantities and crossings need two).
    pub teams: u8,
    /// Whether the data has a ball.
    pub ball: bool,
}

/// What a recording's metadata says of its sizes; the speeds come from its frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sizes {
    pub field_length_mm: f64,
    pub field_width_mm: f64,
    pub agent_radius_mm: f64,
    pub rate_hz: f64,
}

/// The share of speeds below the "fastest in the data": a tracker's rare spike does not
/// stretch the grid.
pub const TOP_SPEED_QUANTILE: f64 = 0.999;

impl SpaceSpec {
    /// The spec of `task` over `recordings`: the sizes as given, the top speeds, the teams and
    /// whether there is a ball as the frames say.
    pub fn of_data(
        task: AgentCatalog,
        sizes: Sizes,
        recordings: &[&[seeker_frames::TrackFrame]],
    ) -> Result<Self, SpaceError> {
        let (scale, teams, ball) = scan(sizes, recordings);
        let spec = SpaceSpec {
            task,
            scale,
            teams,
            ball,
        };
        CandidateSpace::new(spec)?;
        Ok(spec)
    }
}

/// What recordings say of their scale (the sizes as given, the top speeds from the frames),
/// how many of teams 0 and 1 they have, and whether a ball is ever tracked.
pub(crate) fn scan(sizes: Sizes, recordings: &[&[seeker_frames::TrackFrame]]) -> (Scale, u8, bool) {
    let mut agent_speeds = Vec::new();
    let mut ball_speeds = Vec::new();
    let mut teams = [false; 256];
    for frames in recordings {
        for f in frames.iter() {
            for a in f.agents().iter().filter(|a| a.present()) {
                agent_speeds.push(f64::from(a.vx).hypot(f64::from(a.vy)));
                teams[usize::from(a.team)] = true;
            }
            if f.ball.status != seeker_frames::TRACK_UNTRACKED {
                ball_speeds.push(f64::from(f.ball.vx).hypot(f64::from(f.ball.vy)));
            }
        }
    }
    let quantile = |v: &mut Vec<f64>| {
        v.retain(|x| x.is_finite());
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * TOP_SPEED_QUANTILE).round() as usize]
    };
    let scale = Scale {
        field_length_mm: sizes.field_length_mm,
        field_width_mm: sizes.field_width_mm,
        agent_radius_mm: sizes.agent_radius_mm,
        rate_hz: sizes.rate_hz,
        top_speed_mm_s: quantile(&mut agent_speeds),
        ball_top_speed_mm_s: quantile(&mut ball_speeds),
    };
    // The crossings and the team quantities read teams 0 and 1.
    let teams = u8::from(teams[0]) + u8::from(teams[1]);
    (scale, teams, !ball_speeds.is_empty())
}

/// The weight families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// The slot holds the role.
    Unary,
    /// The holder stays.
    Stay,
    /// A change of holder, seen from the new holder.
    Enter,
    /// A change of holder, seen from the old holder.
    Leave,
    /// A change of holder, seen from the two together (agents only).
    Pair,
}

impl Family {
    pub const ALL: [Family; 5] = [
        Family::Unary,
        Family::Stay,
        Family::Enter,
        Family::Leave,
        Family::Pair,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Family::Unary => "unary",
            Family::Stay => "stay",
            Family::Enter => "enter",
            Family::Leave => "leave",
            Family::Pair => "pair",
        }
    }

    /// The most selected functions of the family a feature frame carries.
    pub fn capacity(self) -> usize {
        match self {
            Family::Pair => 32,
            _ => 64,
        }
    }
}

/// What a slot stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlotKind {
    Agent,
    Team,
    Nobody,
}

impl SlotKind {
    pub fn name(self) -> &'static str {
        match self {
            SlotKind::Agent => "agent",
            SlotKind::Team => "team",
            SlotKind::Nobody => "nobody",
        }
    }
}

/// Where a block's quantity is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The slot's own quantities (an agent's, a team's; nobody's are the frame's).
    Own,
    /// The frame's, seen by an agent or team slot (a change of holder to it).
    Frame,
    /// The pair's (the old and the new holder).
    Pair,
}

/// A ladder of candidates: one quantity in one family for one kind of slot, perhaps crossed
/// with a team.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub family: Family,
    pub kind: SlotKind,
    pub source: Source,
    pub quantity: Quantity,
    /// Fires only for a slot of this team.
    pub crossing: Option<u8>,
    pub ladder: Ladder,
    /// The candidate id of the ladder's first feature.
    pub first: usize,
    /// The quantity's place in its source row (see [`CandidateSpace::row`]).
    pub row: usize,
}

impl Block {
    pub fn len(&self) -> usize {
        self.ladder.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ladder.is_empty()
    }

    /// Candidate k's name: `unary:agent:ball_distance<=1.41m&team=1`.
    pub fn name(&self, k: usize) -> String {
        let spec = self.quantity.spec();
        let prefix = match self.source {
            Source::Frame => "frame.",
            _ => "",
        };
        let cond = if spec.grid == Grid::Binary {
            String::new()
        } else {
            let op = match self.ladder.direction {
                Direction::AtMost => "<=",
                Direction::Above => ">",
            };
            format!(
                "{op}{}",
                grid::format_threshold(spec.grid, self.ladder.thresholds[k])
            )
        };
        let crossing = self
            .crossing
            .map_or(String::new(), |t| format!("&team={t}"));
        let kind = match self.source {
            Source::Pair => String::new(),
            _ => format!("{}:", self.kind.name()),
        };
        format!(
            "{}:{kind}{prefix}{}{cond}{crossing}",
            self.family.name(),
            spec.name
        )
    }
}

/// A generated space: its blocks, each a ladder of named candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSpace {
    pub spec: SpaceSpec,
    pub agent: Vec<AgentQ>,
    pub team: Vec<TeamQ>,
    pub global: Vec<GlobalQ>,
    pub rel: Vec<RelQ>,
    pub blocks: Vec<Block>,
    candidates: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceError {
    #[error(transparent)]
    Scale(#[from] ScaleError),
    #[error("the {task} task's space needs a ball in the data, and none is ever seen")]
    NoBall { task: AgentCatalog },
    #[error("the team task needs two teams in the data, found {found}")]
    Teams { found: u8 },
    #[error("no candidate is named {name:?} in this space (version {SPACE_VERSION})")]
    UnknownName { name: String },
}

impl CandidateSpace {
    /// The space of `spec`'s task over what its recording has.
    pub fn new(spec: SpaceSpec) -> Result<Self, SpaceError> {
        spec.scale.validate()?;
        if spec.task != AgentCatalog::Tag && !spec.ball {
            return Err(SpaceError::NoBall { task: spec.task });
        }
        if spec.task == AgentCatalog::Team && spec.teams < 2 {
            return Err(SpaceError::Teams { found: spec.teams });
        }
        let has = |r: Requires| match r {
            Requires::Nothing => true,
            Requires::Ball => spec.ball,
            Requires::Teams => spec.teams >= 2,
            Requires::Sides => spec.ball && spec.teams >= 2,
        };
        let agent: Vec<AgentQ> = AgentQ::ALL
            .iter()
            .copied()
            .filter(|q| has(q.spec().requires))
            .collect();
        let team: Vec<TeamQ> = if spec.task == AgentCatalog::Team {
            TeamQ::ALL
                .iter()
                .copied()
                .filter(|q| has(q.spec().requires))
                .collect()
        } else {
            Vec::new()
        };
        let global: Vec<GlobalQ> = GlobalQ::ALL
            .iter()
            .copied()
            .filter(|q| has(q.spec().requires))
            .collect();
        let rel: Vec<RelQ> = if spec.task == AgentCatalog::Team {
            Vec::new()
        } else {
            RelQ::ALL
                .iter()
                .copied()
                .filter(|q| has(q.spec().requires))
                .collect()
        };
        let mut space = Self {
            spec,
            agent,
            team,
            global,
            rel,
            blocks: Vec::new(),
            candidates: 0,
        };
        space.lay_out();
        Ok(space)
    }

    /// The kinds of slot the task has, in the order their blocks are laid out.
    pub fn kinds(&self) -> Vec<SlotKind> {
        match self.spec.task {
            AgentCatalog::Tag => vec![SlotKind::Agent],
            AgentCatalog::Holder => vec![SlotKind::Agent, SlotKind::Nobody],
            AgentCatalog::Team => vec![SlotKind::Team, SlotKind::Nobody],
        }
    }

    /// The quantities of a kind's own row, in row order.
    pub fn row(&self, kind: SlotKind) -> Vec<Quantity> {
        match kind {
            SlotKind::Agent => self.agent.iter().map(|&q| Quantity::Agent(q)).collect(),
            SlotKind::Team => self.team.iter().map(|&q| Quantity::Team(q)).collect(),
            SlotKind::Nobody => self.global_row(),
        }
    }

    /// The frame's row.
    pub fn global_row(&self) -> Vec<Quantity> {
        self.global.iter().map(|&q| Quantity::Global(q)).collect()
    }

    pub fn pair_row(&self) -> Vec<Quantity> {
        self.rel.iter().map(|&q| Quantity::Rel(q)).collect()
    }

    /// The ladder of `q`'s thresholds (every block of the quantity has the same).
    pub fn ladder_of(&self, q: Quantity) -> Ladder {
        let spec = q.spec();
        Ladder::new(spec.direction, self.spec.scale.thresholds(spec.grid))
    }

    fn lay_out(&mut self) {
        let mut blocks = Vec::new();
        let mut first = 0;
        let crossings: Vec<Option<u8>> = if self.spec.teams >= 2 {
            vec![None, Some(0), Some(1)]
        } else {
            vec![None]
        };
        let mut push = |family, kind, source, row: &[Quantity], crossing, this: &Self| {
            for (r, &q) in row.iter().enumerate() {
                // The frame's bias is a constant across an agent's or a team's slots: only
                // nobody's own bias, and a change of holder's, mean something.
                if q == Quantity::Global(GlobalQ::Bias)
                    && family != Family::Enter
                    && kind != SlotKind::Nobody
                {
                    continue;
                }
                let ladder = this.ladder_of(q);
                if ladder.is_empty() {
                    continue;
                }
                let len = ladder.len();
                blocks.push(Block {
                    family,
                    kind,
                    source,
                    quantity: q,
                    crossing,
                    ladder,
                    first,
                    row: r,
                });
                first += len;
            }
        };
        let kinds = self.kinds();
        for family in Family::ALL {
            if family == Family::Pair {
                push(
                    family,
                    SlotKind::Agent,
                    Source::Pair,
                    &self.pair_row(),
                    None,
                    self,
                );
                continue;
            }
            for &kind in &kinds {
                let own = self.row(kind);
                match (family, kind) {
                    // Crossed with the slot's team: a model can learn that one team's agents
                    // hold the role and the other's never do.
                    (Family::Unary, SlotKind::Agent | SlotKind::Team) => {
                        for &c in &crossings {
                            push(family, kind, Source::Own, &own, c, self);
                        }
                    }
                    // The frame's quantities on a change to an agent or a team (on one to
                    // nobody they are nobody's own). A change from one is the complement of
                    // these and the stays: left out, it would only duplicate them.
                    (Family::Enter, SlotKind::Agent | SlotKind::Team) => {
                        push(family, kind, Source::Own, &own, None, self);
                        push(family, kind, Source::Frame, &self.global_row(), None, self);
                    }
                    // Nobody's own row is the frame's: bias included.
                    _ => push(family, kind, Source::Own, &own, None, self),
                }
            }
        }
        self.candidates = first;
        self.blocks = blocks;
    }

    /// Candidates in the space.
    pub fn len(&self) -> usize {
        self.candidates
    }

    pub fn is_empty(&self) -> bool {
        self.candidates == 0
    }

    /// The block holding candidate `id`, and its place in the ladder.
    pub fn locate(&self, id: usize) -> (usize, usize) {
        let b = self.blocks.partition_point(|b| b.first <= id) - 1;
        (b, id - self.blocks[b].first)
    }

    pub fn name(&self, id: usize) -> String {
        let (b, k) = self.locate(id);
        self.blocks[b].name(k)
    }

    /// Every candidate's name, by id.
    pub fn names(&self) -> Vec<String> {
        self.blocks
            .iter()
            .flat_map(|b| (0..b.len()).map(move |k| b.name(k)))
            .collect()
    }

    /// The candidate of each name, or the first name it lacks.
    pub fn ids_of(&self, names: &[String]) -> Result<Vec<usize>, SpaceError> {
        let index: std::collections::HashMap<String, usize> = self
            .names()
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        names
            .iter()
            .map(|n| {
                index
                    .get(n)
                    .copied()
                    .ok_or_else(|| SpaceError::UnknownName { name: n.clone() })
            })
            .collect()
    }

    /// The slot kind of each of a frame's `labels` slots, for a frame of `agents` agents.
    pub fn slot_kinds(&self, agents: usize) -> Vec<SlotKind> {
        match self.spec.task {
            AgentCatalog::Tag => vec![SlotKind::Agent; agents],
            AgentCatalog::Holder => std::iter::once(SlotKind::Nobody)
                .chain(std::iter::repeat_n(SlotKind::Agent, agents))
                .collect(),
            AgentCatalog::Team => vec![SlotKind::Team, SlotKind::Team, SlotKind::Nobody],
        }
    }

    /// The most agents a frame of the task can carry (a holder's slots have nobody first).
    pub fn max_agents(&self) -> usize {
        match self.spec.task {
            AgentCatalog::Holder => seeker_frames::MAX_AGENTS - 1,
            _ => seeker_frames::MAX_AGENTS,
        }
    }

    /// Slots of a frame of `agents` agents.
    pub fn slots(&self, agents: usize) -> usize {
        match self.spec.task {
            AgentCatalog::Tag => agents,
            AgentCatalog::Holder => agents + 1,
            AgentCatalog::Team => 3,
        }
    }

    /// The agent of slot `s`, where the slot is one.
    pub fn agent_of_slot(&self, s: usize) -> Option<usize> {
        match self.spec.task {
            AgentCatalog::Tag => Some(s),
            AgentCatalog::Holder => s.checked_sub(1),
            AgentCatalog::Team => None,
        }
    }

    /// The parts every quantity of the space reads.
    pub fn parts(&self) -> Parts {
        self.blocks
            .iter()
            .fold(Parts::default(), |p, b| p.union(b.quantity.spec().parts))
            .closed()
    }

    /// Per quantity, its candidates' ids: one group per function the feature server would
    /// compute (its thresholds cost nothing more).
    pub fn quantity_groups(&self) -> Vec<(Quantity, Vec<usize>)> {
        let mut groups: std::collections::BTreeMap<Quantity, Vec<usize>> = Default::default();
        for b in &self.blocks {
            groups
                .entry(b.quantity)
                .or_default()
                .extend(b.first..b.first + b.len());
        }
        groups.into_iter().collect()
    }

    /// FNV-1a over the version, the spec and every name: a space's identity.
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.eat(&SPACE_VERSION.to_le_bytes());
        h.eat(
            serde_json::to_string(&self.spec)
                .expect("a spec serializes")
                .as_bytes(),
        );
        for n in self.names() {
            h.eat(n.as_bytes());
            h.eat(&[0]);
        }
        h.0
    }
}

/// FNV-1a, stable across builds and platforms.
pub(crate) struct Fnv(pub u64);

impl Fnv {
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    pub fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
pub(crate) mod mod_tests {
    use super::*;

    pub fn tag_spec() -> SpaceSpec {
        SpaceSpec {
            task: AgentCatalog::Tag,
            scale: Scale {
                field_length_mm: 4000.0,
                field_width_mm: 3500.0,
                agent_radius_mm: 100.0,
                rate_hz: 60.0,
                top_speed_mm_s: 1000.0,
                ball_top_speed_mm_s: 0.0,
            },
            teams: 1,
            ball: false,
        }
    }

    pub fn ball_spec(task: AgentCatalog) -> SpaceSpec {
        SpaceSpec {
            task,
            scale: Scale {
                field_length_mm: 12_000.0,
                field_width_mm: 9000.0,
                agent_radius_mm: 90.0,
                rate_hz: 60.0,
                top_speed_mm_s: 3000.0,
                ball_top_speed_mm_s: 6500.0,
            },
            teams: 2,
            ball: true,
        }
    }

    #[test]
    fn every_candidate_has_a_unique_name_and_a_place() {
        for spec in [
            tag_spec(),
            ball_spec(AgentCatalog::Holder),
            ball_spec(AgentCatalog::Team),
        ] {
            let space = CandidateSpace::new(spec).unwrap();
            let names = space.names();
            assert_eq!(names.len(), space.len());
            let mut sorted = names.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), names.len(), "{:?}", spec.task);
            for id in [0, space.len() / 3, space.len() - 1] {
                let (b, k) = space.locate(id);
                assert_eq!(space.blocks[b].first + k, id);
                assert_eq!(space.name(id), names[id]);
            }
            assert_eq!(
                space.ids_of(&names).unwrap(),
                (0..space.len()).collect::<Vec<_>>()
            );
            let bad = space.ids_of(&["unary:agent:speed<=99m/s".into()]);
            assert!(matches!(bad, Err(SpaceError::UnknownName { .. })));
        }
    }

    #[test]
    fn the_space_grows_with_what_the_data_has() {
        let tag = CandidateSpace::new(tag_spec()).unwrap();
        let holder = CandidateSpace::new(ball_spec(AgentCatalog::Holder)).unwrap();
        let team = CandidateSpace::new(ball_spec(AgentCatalog::Team)).unwrap();
        assert!(tag.len() > 500, "{}", tag.len());
        assert!(holder.len() > 2000, "{}", holder.len());
        assert!(team.len() > 1000, "{}", team.len());
        assert!(!tag.names().iter().any(|n| n.contains("ball")));
        assert!(
            holder
                .names()
                .iter()
                .any(|n| n == "unary:nobody:ball_unseen")
        );
        assert!(
            holder
                .names()
                .iter()
                .any(|n| n.starts_with("unary:agent:ball_distance<=") && n.ends_with("&team=1"))
        );
        assert!(
            team.names()
                .iter()
                .any(|n| n == "unary:team:has_nearest&team=0")
        );
        assert!(tag.names().iter().any(|n| n == "enter:agent:frame.bias"));
        assert!(
            !tag.names()
                .iter()
                .any(|n| n.starts_with("unary:agent:frame."))
        );
    }

    #[test]
    fn a_space_without_what_its_task_needs_is_refused() {
        let mut spec = ball_spec(AgentCatalog::Team);
        spec.teams = 1;
        assert_eq!(
            CandidateSpace::new(spec).unwrap_err(),
            SpaceError::Teams { found: 1 }
        );
        let mut spec = ball_spec(AgentCatalog::Holder);
        spec.ball = false;
        assert!(
            CandidateSpace::new(spec)
                .unwrap_err()
                .to_string()
                .contains("needs a ball")
        );
    }
}
