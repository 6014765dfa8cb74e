//! A model's selection from a generated space, and the feature server's plan for it: only the
//! quantities the selected candidates read are measured, and each selected candidate becomes a
//! bit of the frame's masks, numbered per family in the selection's order.

use bytemuck::Zeroable;
use serde::{Deserialize, Serialize};

use seeker_frames::{AgentMasks, FeatureFrame, MAX_AGENTS, TrackFrame};

use super::measure::Measurer;
use super::table::{FrameFires, NO_TEAM};
use super::{
    CandidateSpace, Family, Fnv, Parts, Quantity, SPACE_VERSION, SlotKind, Source, SpaceError,
    SpaceSpec,
};
use crate::agent_catalog::AgentCatalog;

/// The candidates a model selected, by name, per family in bit order, with the space they
/// come from: what a model file keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    pub version: u32,
    pub spec: SpaceSpec,
    pub unary: Vec<String>,
    pub pair: Vec<String>,
    pub stay: Vec<String>,
    pub enter: Vec<String>,
    pub leave: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SelectionError {
    #[error(transparent)]
    Space(#[from] SpaceError),
    #[error(
        "the selection holds {found} {family} functions; a feature frame carries at most {capacity}"
    )]
    Capacity {
        family: &'static str,
        found: usize,
        capacity: usize,
    },
    #[error("a selection of space version {found}; this build's is {SPACE_VERSION}")]
    Version { found: u32 },
    #[error("{name:?} is listed as a {listed} function, but it is a {actual} one")]
    WrongFamily {
        name: String,
        listed: &'static str,
        actual: &'static str,
    },
}

impl Selection {
    /// The candidates of `space` whose weight in `w` (one per candidate) is not zero, and
    /// their weights in the model's order: unary, pair, stay, enter, leave.
    pub fn from_weights(
        space: &CandidateSpace,
        w: &[f64],
    ) -> Result<(Selection, Vec<f64>), SelectionError> {
        let mut lists: [Vec<(String, f64)>; 5] = Default::default();
        for block in &space.blocks {
            for k in 0..block.len() {
                let v = w[block.first + k];
                if v != 0.0 {
                    lists[family_slot(block.family)].push((block.name(k), v));
                }
            }
        }
        let take = |l: &[(String, f64)]| l.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        let selection = Selection {
            version: SPACE_VERSION,
            spec: space.spec,
            unary: take(&lists[0]),
            pair: take(&lists[1]),
            stay: take(&lists[2]),
            enter: take(&lists[3]),
            leave: take(&lists[4]),
        };
        selection.check_capacity()?;
        let weights = lists.iter().flatten().map(|(_, v)| *v).collect();
        Ok((selection, weights))
    }

    /// Whether a selection of these family sizes fits a feature frame.
    pub fn fits(sizes: [usize; 5]) -> bool {
        MODEL_ORDER
            .iter()
            .zip(sizes)
            .all(|(f, n)| n <= f.capacity())
    }

    fn check_capacity(&self) -> Result<(), SelectionError> {
        for (family, list) in MODEL_ORDER.iter().zip(self.lists()) {
            if list.len() > family.capacity() {
                return Err(SelectionError::Capacity {
                    family: family.name(),
                    found: list.len(),
                    capacity: family.capacity(),
                });
            }
        }
        Ok(())
    }

    /// The families' lists in the model's weight order: unary, pair, stay, enter, leave.
    pub fn lists(&self) -> [&[String]; 5] {
        [
            &self.unary,
            &self.pair,
            &self.stay,
            &self.enter,
            &self.leave,
        ]
    }

    /// The families' sizes in the model's weight order.
    pub fn sizes(&self) -> [usize; 5] {
        self.lists().map(<[String]>::len)
    }

    /// Selected candidates in all.
    pub fn len(&self) -> usize {
        self.sizes().iter().sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every selected name, in the model's weight order.
    pub fn names(&self) -> Vec<String> {
        self.lists()
            .iter()
            .flat_map(|l| l.iter().cloned())
            .collect()
    }

    /// The space the selection comes from, rebuilt from its spec, and the selected
    /// candidates' ids in the model's order; checks the names and the capacity.
    pub fn resolve(&self) -> Result<(CandidateSpace, Vec<usize>), SelectionError> {
        if self.version != SPACE_VERSION {
            return Err(SelectionError::Version {
                found: self.version,
            });
        }
        self.check_capacity()?;
        let space = CandidateSpace::new(self.spec)?;
        let ids = space.ids_of(&self.names())?;
        let mut k = 0;
        for (family, list) in MODEL_ORDER.iter().zip(self.lists()) {
            for name in list {
                let (b, _) = space.locate(ids[k]);
                let actual = space.blocks[b].family;
                if actual != *family {
                    return Err(SelectionError::WrongFamily {
                        name: name.clone(),
                        listed: family.name(),
                        actual: actual.name(),
                    });
                }
                k += 1;
            }
        }
        Ok((space, ids))
    }

    /// The identity a feature frame of this plan carries (its `plan_id`).
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.eat(b"selection");
        h.eat(&self.version.to_le_bytes());
        h.eat(
            serde_json::to_string(&self.spec)
                .expect("a spec serializes")
                .as_bytes(),
        );
        for (family, list) in MODEL_ORDER.iter().zip(self.lists()) {
            h.eat(family.name().as_bytes());
            for n in list {
                h.eat(n.as_bytes());
                h.eat(&[0]);
            }
        }
        h.0
    }
}

/// The families in a model's weight order (the hand-written catalogs' unary, pair, stay, then
/// the generated space's enter and leave).
pub const MODEL_ORDER: [Family; 5] = [
    Family::Unary,
    Family::Pair,
    Family::Stay,
    Family::Enter,
    Family::Leave,
];

fn family_slot(f: Family) -> usize {
    MODEL_ORDER
        .iter()
        .position(|&m| m == f)
        .expect("every family")
}

/// Team classes a slot's crossings tell apart: team 0, team 1, any other (no crossing fires).
const TEAM_CLASSES: usize = 3;

fn team_class(team: u8) -> usize {
    usize::from(team.min(2))
}

/// One quantity a plan measures, the thresholds of its ladder that some selected candidate
/// reads (in firing order: they fire as a prefix too), and for each count of those the bits of
/// every family (model order) and team class it sets: a slot's work is one value, a short scan
/// and one OR per family, however many candidates of the ladder were selected.
#[derive(Debug, Clone)]
struct Read {
    quantity: Quantity,
    direction: super::Direction,
    ladder: super::Ladder,
    /// The selected places of the ladder, ascending: `(place, family, bit, crossing)`.
    selected: Vec<(usize, usize, u8, Option<u8>)>,
    thresholds: Vec<f64>,
    /// `masks[c][family][team class]` for c of `thresholds` firing.
    masks: Vec<[[u64; TEAM_CLASSES]; 5]>,
}

impl Read {
    fn new(quantity: Quantity, ladder: super::Ladder) -> Self {
        Self {
            quantity,
            direction: ladder.direction,
            ladder,
            selected: Vec::new(),
            thresholds: Vec::new(),
            masks: Vec::new(),
        }
    }

    /// Candidate k of the ladder sets `bit` of `family` (for `crossing`'s team, or any).
    fn select(&mut self, k: usize, family: usize, bit: u8, crossing: Option<u8>) {
        self.selected.push((k, family, bit, crossing));
    }

    /// Lays out the thresholds and masks once every candidate is selected.
    fn finish(&mut self) {
        let mut places: Vec<usize> = self.selected.iter().map(|s| s.0).collect();
        places.sort_unstable();
        places.dedup();
        self.thresholds = places.iter().map(|&k| self.ladder.thresholds[k]).collect();
        self.masks = vec![[[0; TEAM_CLASSES]; 5]; places.len() + 1];
        for &(k, family, bit, crossing) in &self.selected {
            // Candidate k fires once the places up to and including k fire.
            let first = places.iter().position(|&p| p == k).expect("a place") + 1;
            for mask in &mut self.masks[first..] {
                for (team, m) in mask[family].iter_mut().enumerate() {
                    if crossing.is_none_or(|t| usize::from(t) == team) {
                        *m |= 1 << bit;
                    }
                }
            }
        }
    }

    #[inline]
    fn bits(&self, value: f64) -> &[[u64; TEAM_CLASSES]; 5] {
        let t = &self.thresholds;
        // The same comparisons as the ladder's (`Ladder::count`), on the selected places.
        let c = match self.direction {
            super::Direction::AtMost => t.iter().take_while(|&&x| value <= x).count(),
            super::Direction::Above => t.iter().take_while(|&&x| value > x).count(),
        };
        &self.masks[c]
    }
}

/// What a slot of one kind measures: its own quantities, and the frame's as it sees them.
#[derive(Debug, Clone, Default)]
struct KindPlan {
    own: Vec<Read>,
    frame: Vec<Read>,
    /// Functions evaluated per slot of the kind.
    functions: usize,
}

fn read_of<'a>(reads: &'a mut Vec<Read>, space: &CandidateSpace, q: Quantity) -> &'a mut Read {
    match reads.iter().position(|r| r.quantity == q) {
        Some(i) => &mut reads[i],
        None => {
            reads.push(Read::new(q, space.ladder_of(q)));
            reads.last_mut().expect("just pushed")
        }
    }
}

/// The feature server's per-frame work for a selection: measure what it reads, set its bits.
#[derive(Debug, Clone)]
pub struct PlanExtractor {
    selection: Selection,
    space: CandidateSpace,
    measurer: Measurer,
    fingerprint: u64,
    agent: KindPlan,
    team: KindPlan,
    nobody: KindPlan,
    pair: Vec<(super::RelQ, Read)>,
    per_pair: usize,
}

impl PlanExtractor {
    pub fn new(selection: &Selection) -> Result<Self, SelectionError> {
        let (space, ids) = selection.resolve()?;
        let mut parts = Parts::default();
        let mut kinds: [KindPlan; 3] = Default::default();
        let mut pair: Vec<Read> = Vec::new();
        let mut k = 0;
        for (f, list) in selection.lists().iter().enumerate() {
            for bit in 0..list.len() {
                let (b, step) = space.locate(ids[k]);
                k += 1;
                let block = &space.blocks[b];
                parts = parts.union(block.quantity.spec().parts);
                let plan = &mut kinds[kind_index(block.kind)];
                plan.functions += 1;
                let read = match (block.source, block.kind) {
                    (Source::Pair, _) => read_of(&mut pair, &space, block.quantity),
                    // Nobody's own quantities are the frame's.
                    (Source::Frame, _) | (Source::Own, SlotKind::Nobody) => {
                        read_of(&mut plan.frame, &space, block.quantity)
                    }
                    (Source::Own, _) => read_of(&mut plan.own, &space, block.quantity),
                };
                read.select(step, f, bit as u8, block.crossing);
            }
        }
        for plan in &mut kinds {
            for r in plan.own.iter_mut().chain(&mut plan.frame) {
                r.finish();
            }
        }
        for r in &mut pair {
            r.finish();
        }
        let [agent, team, nobody] = kinds;
        let per_pair = selection.pair.len();
        let pair = pair
            .into_iter()
            .map(|r| match r.quantity {
                Quantity::Rel(q) => (q, r),
                _ => unreachable!("a pair block reads a pair quantity"),
            })
            .collect();
        Ok(Self {
            fingerprint: selection.fingerprint(),
            measurer: Measurer::new(&space.spec.scale, parts),
            selection: selection.clone(),
            space,
            agent,
            team,
            nobody,
            pair,
            per_pair,
        })
    }

    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    pub fn space(&self) -> &CandidateSpace {
        &self.space
    }

    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The parts of a frame the plan measures.
    pub fn parts(&self) -> Parts {
        self.measurer.parts
    }

    /// Forgets the stream's history.
    pub fn reset(&mut self) {
        self.measurer.reset();
    }

    /// The masks of `frame`, which follows the frames given before: every field of `out`
    /// written over the frame's slots. Returns the functions evaluated.
    pub fn process_into(&mut self, frame: &TrackFrame, out: &mut AgentMasks) -> usize {
        self.measurer.take(frame);
        let m = &self.measurer;
        let g = &m.geometry;
        let task = self.space.spec.task;
        let n = g.n.min(self.space.max_agents());
        let slots = self.space.slots(n);
        out.agents = slots as u32;
        out.present = 0;
        // The frame's quantities are the same for every slot: their bits once per kind.
        let frame_bits = |plan: &KindPlan| {
            let mut bits = [[0u64; TEAM_CLASSES]; 5];
            for r in &plan.frame {
                let masks = r.bits(m.value(r.quantity, 0));
                for (b, mask) in bits.iter_mut().zip(masks) {
                    for (x, y) in b.iter_mut().zip(mask) {
                        *x |= y;
                    }
                }
            }
            bits
        };
        let frames = [
            frame_bits(&self.agent),
            frame_bits(&self.team),
            frame_bits(&self.nobody),
        ];
        let mut functions = 0;
        for s in 0..slots {
            let (kind, subject, team, present) = match task {
                AgentCatalog::Tag => (SlotKind::Agent, s, g.team[s], g.present[s]),
                AgentCatalog::Holder if s == 0 => (SlotKind::Nobody, 0, NO_TEAM, true),
                AgentCatalog::Holder => (SlotKind::Agent, s - 1, g.team[s - 1], g.present[s - 1]),
                AgentCatalog::Team if s < 2 => (SlotKind::Team, s, s as u8, true),
                AgentCatalog::Team => (SlotKind::Nobody, 0, NO_TEAM, true),
            };
            let k = kind_index(kind);
            let plan = [&self.agent, &self.team, &self.nobody][k];
            let mut bits = [0u64; 5];
            if present {
                out.present |= 1 << s;
                let tc = team_class(team);
                for (b, f) in bits.iter_mut().zip(&frames[k]) {
                    *b = f[tc];
                }
                for r in &plan.own {
                    let masks = r.bits(m.value(r.quantity, subject));
                    for (b, mask) in bits.iter_mut().zip(masks) {
                        *b |= mask[tc];
                    }
                }
                functions += plan.functions;
            }
            out.unary[s] = bits[0];
            out.stay[s] = bits[2];
            out.enter[s] = bits[3];
            out.leave[s] = bits[4];
        }
        // Pairs of agents (a holder's agent a is slot a + 1); nobody's and a team task's
        // slots have no pair bits.
        let first_agent = usize::from(task == AgentCatalog::Holder);
        for j in 0..slots {
            out.pair[j * MAX_AGENTS..j * MAX_AGENTS + slots].fill(0);
        }
        if !self.pair.is_empty() {
            // Quantity by quantity along each holder's row (the row's bits were cleared above).
            let others = |j: usize| (0..n).filter(move |&i| i != j && g.present[i]);
            let mut values = [f64::NAN; MAX_AGENTS];
            for j in (0..n).filter(|&j| g.present[j]) {
                let row = (j + first_agent) * MAX_AGENTS + first_agent;
                let bits = &mut out.pair[row..row + n];
                for (q, r) in &self.pair {
                    g.rel_row(*q, j, &mut values[..n]);
                    for i in others(j) {
                        bits[i] |= r.bits(values[i])[1][0] as u32;
                    }
                }
                functions += self.per_pair * others(j).count();
            }
        }
        functions
    }

    /// The feature server's per-frame function: `out` gets the masks, the frame's header and
    /// stamps, the plan's fingerprint, the functions evaluated and the nanoseconds they took.
    pub fn process_frame(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) -> u64 {
        let start = std::time::Instant::now();
        let functions = self.process_into(frame, &mut out.agent);
        let ns = start.elapsed().as_nanos() as u64;
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.compute_ns = ns;
        out.plan_id = self.fingerprint;
        out.num_values = 0;
        out.functions = functions as u32;
        out.stamps = frame.stamps;
        ns
    }

    /// The masks of `frame` alone (a fresh mask): what training-side code reads.
    pub fn masks(&mut self, frame: &TrackFrame) -> AgentMasks {
        let mut out = AgentMasks::zeroed();
        self.process_into(frame, &mut out);
        out
    }

    /// The functions a frame of `agents` agents evaluates (every slot present).
    pub fn functions(&self, agents: usize) -> usize {
        let pairs = agents * agents.saturating_sub(1) * self.per_pair;
        match self.space.spec.task {
            AgentCatalog::Tag => agents * self.agent.functions + pairs,
            AgentCatalog::Holder => self.nobody.functions + agents * self.agent.functions + pairs,
            AgentCatalog::Team => 2 * self.team.functions + self.nobody.functions,
        }
    }
}

fn kind_index(kind: SlotKind) -> usize {
    match kind {
        SlotKind::Agent => 0,
        SlotKind::Team => 1,
        SlotKind::Nobody => 2,
    }
}

/// The masks the offline table's fires give for `selection` (resolved against `space`, ids in
/// the model's order): what the feature server writes for the same frame.
pub fn masks_of_fires(space: &CandidateSpace, ids: &[usize], f: &FrameFires) -> AgentMasks {
    let mut out = AgentMasks::zeroed();
    out.agents = f.slots as u32;
    let first_agent = usize::from(space.spec.task == AgentCatalog::Holder);
    let mut bit = [0usize; 5];
    for &id in ids {
        let (b, k) = space.locate(id);
        let block = &space.blocks[b];
        let family = family_slot(block.family);
        let this_bit = bit[family];
        bit[family] += 1;
        if block.source == Source::Pair {
            for j in 0..f.agents {
                for i in (0..f.agents).filter(|&i| i != j) {
                    if !(f.present(j + first_agent) && f.present(i + first_agent)) {
                        continue;
                    }
                    if k < usize::from(f.pair(j, i)[block.row]) {
                        out.pair[(j + first_agent) * MAX_AGENTS + i + first_agent] |= 1 << this_bit;
                    }
                }
            }
            continue;
        }
        for s in (0..f.slots).filter(|&s| f.present(s) && f.kind(s) == block.kind) {
            if block.crossing.is_some_and(|c| f.team[s] != c) {
                continue;
            }
            let row = match block.source {
                Source::Frame => f.global,
                _ => f.own(s),
            };
            if k < usize::from(row[block.row]) {
                let mask = match block.family {
                    Family::Unary => &mut out.unary[s],
                    Family::Stay => &mut out.stay[s],
                    Family::Enter => &mut out.enter[s],
                    Family::Leave => &mut out.leave[s],
                    Family::Pair => unreachable!("pairs are above"),
                };
                *mask |= 1 << this_bit;
            }
        }
    }
    out.present = f.present;
    out
}
