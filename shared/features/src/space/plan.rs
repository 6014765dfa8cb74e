//! A model's selection from a generated space, and the feature server's plan for it: only the
//! quantities the selected candidates read are measured, and each selected candidate becomes a
//! bit of the frame's masks, numbered per family in the selection's order.

use bytemuck::Zeroable;
use serde::{Deserialize, Serialize};

use seeker_frames::{AgentMasks, FeatureFrame, MAX_AGENTS, TrackFrame};

use super::grid::threshold_fires;
use super::measure::Measurer;
use super::table::{FrameFires, NO_TEAM};
use super::{
    CandidateSpace, Direction, Family, Fnv, Parts, Quantity, SPACE_VERSION, SlotKind, Source,
    SpaceError, SpaceSpec,
};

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

/// One selected candidate as a comparison: its value's place among the slot's measured
/// values, the threshold, the bit it sets.
#[derive(Debug, Clone, Copy)]
struct Check {
    value: usize,
    direction: Direction,
    threshold: f64,
    bit: u8,
    crossing: Option<u8>,
}

/// What a slot of one kind measures and checks.
#[derive(Debug, Clone, Default)]
struct KindPlan {
    /// The own quantities read, in value order.
    own: Vec<Quantity>,
    /// Per family (model order), the checks on own values (`value` < own.len()) and on the
    /// frame's (`value` ≥ own.len(): the frame's value own.len() + k).
    checks: [Vec<Check>; 5],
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
    /// The frame's quantities read (by any kind's frame checks, and nobody's own).
    global: Vec<Quantity>,
    pair_quantities: Vec<super::RelQ>,
    pair_checks: Vec<Check>,
    /// Functions evaluated per slot of each kind, and per pair.
    per_agent: usize,
    per_team: usize,
    per_nobody: usize,
    per_pair: usize,
}

impl PlanExtractor {
    pub fn new(selection: &Selection) -> Result<Self, SelectionError> {
        let (space, ids) = selection.resolve()?;
        let mut parts = Parts::default();
        let mut kinds: [KindPlan; 3] = Default::default();
        let mut global: Vec<Quantity> = Vec::new();
        let mut pair_quantities: Vec<super::RelQ> = Vec::new();
        let mut pair_checks = Vec::new();
        let mut k = 0;
        // Pass 1: which quantities each kind reads; pass 2: the checks against them.
        let mut located = Vec::new();
        for (f, list) in selection.lists().iter().enumerate() {
            for (bit, _) in list.iter().enumerate() {
                let (b, step) = space.locate(ids[k]);
                located.push((f, bit, b, step));
                k += 1;
                let block = &space.blocks[b];
                parts = parts.union(block.quantity.spec().parts);
                let plan = &mut kinds[kind_index(block.kind)];
                match (block.source, block.kind) {
                    (Source::Pair, _) => {
                        if let Quantity::Rel(q) = block.quantity
                            && !pair_quantities.contains(&q)
                        {
                            pair_quantities.push(q);
                        }
                    }
                    (Source::Frame, _) | (Source::Own, SlotKind::Nobody) => {
                        if !global.contains(&block.quantity) {
                            global.push(block.quantity);
                        }
                    }
                    (Source::Own, _) => {
                        if !plan.own.contains(&block.quantity) {
                            plan.own.push(block.quantity);
                        }
                    }
                }
            }
        }
        for &(f, bit, b, step) in &located {
            let block = &space.blocks[b];
            let plan = &mut kinds[kind_index(block.kind)];
            let value = match (block.source, block.kind) {
                (Source::Pair, _) => pair_quantities
                    .iter()
                    .position(|q| Quantity::Rel(*q) == block.quantity)
                    .expect("listed"),
                (Source::Frame, _) | (Source::Own, SlotKind::Nobody) => {
                    plan.own.len()
                        + global
                            .iter()
                            .position(|q| *q == block.quantity)
                            .expect("listed")
                }
                (Source::Own, _) => plan
                    .own
                    .iter()
                    .position(|q| *q == block.quantity)
                    .expect("listed"),
            };
            let check = Check {
                value,
                direction: block.ladder.direction,
                threshold: block.ladder.thresholds[step],
                bit: bit as u8,
                crossing: block.crossing,
            };
            if block.source == Source::Pair {
                pair_checks.push(check);
            } else {
                plan.checks[f].push(check);
            }
        }
        let [agent, team, nobody] = kinds;
        let count = |p: &KindPlan| p.checks.iter().map(Vec::len).sum::<usize>();
        Ok(Self {
            fingerprint: selection.fingerprint(),
            measurer: Measurer::new(&space.spec.scale, parts),
            per_agent: count(&agent),
            per_team: count(&team),
            per_nobody: count(&nobody),
            per_pair: pair_checks.len(),
            selection: selection.clone(),
            space,
            agent,
            team,
            nobody,
            global,
            pair_quantities,
            pair_checks,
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
        let n = g.n.min(self.space.max_agents());
        let slots = self.space.slots(n);
        out.agents = slots as u32;
        out.present = 0;
        let mut frame_values = [f64::NAN; super::GlobalQ::COUNT];
        for (k, &q) in self.global.iter().enumerate() {
            frame_values[k] = m.value(q, 0);
        }
        let mut functions = 0;
        let mut values = [f64::NAN; MAX_VALUES];
        for s in 0..slots {
            let (kind, subject, team, present) = match self.space.spec.task {
                crate::agent_catalog::AgentCatalog::Tag => {
                    (SlotKind::Agent, s, g.team[s], g.present[s])
                }
                crate::agent_catalog::AgentCatalog::Holder if s == 0 => {
                    (SlotKind::Nobody, 0, NO_TEAM, true)
                }
                crate::agent_catalog::AgentCatalog::Holder => {
                    (SlotKind::Agent, s - 1, g.team[s - 1], g.present[s - 1])
                }
                crate::agent_catalog::AgentCatalog::Team if s < 2 => {
                    (SlotKind::Team, s, s as u8, true)
                }
                crate::agent_catalog::AgentCatalog::Team => (SlotKind::Nobody, 0, NO_TEAM, true),
            };
            let plan = match kind {
                SlotKind::Agent => &self.agent,
                SlotKind::Team => &self.team,
                SlotKind::Nobody => &self.nobody,
            };
            let mut bits = [0u64; 5];
            if present {
                out.present |= 1 << s;
                let own = plan.own.len();
                for (k, &q) in plan.own.iter().enumerate() {
                    values[k] = m.value(q, subject);
                }
                values[own..own + self.global.len()]
                    .copy_from_slice(&frame_values[..self.global.len()]);
                for (f, checks) in plan.checks.iter().enumerate() {
                    for c in checks {
                        let on = threshold_fires(c.direction, values[c.value], c.threshold)
                            && c.crossing.is_none_or(|t| t == team);
                        bits[f] |= u64::from(on) << c.bit;
                    }
                    functions += checks.len();
                }
            }
            out.unary[s] = bits[0];
            out.stay[s] = bits[2];
            out.enter[s] = bits[3];
            out.leave[s] = bits[4];
        }
        // Pairs of agents (a holder's agent a is slot a + 1); nobody's and a team task's
        // slots have no pair bits.
        let first_agent =
            usize::from(self.space.spec.task == crate::agent_catalog::AgentCatalog::Holder);
        for j in 0..slots {
            out.pair[j * MAX_AGENTS..j * MAX_AGENTS + slots].fill(0);
        }
        if !self.pair_checks.is_empty() {
            let mut pv = [f64::NAN; super::RelQ::COUNT];
            for j in (0..n).filter(|&j| g.present[j]) {
                let row = (j + first_agent) * MAX_AGENTS + first_agent;
                for i in (0..n).filter(|&i| i != j && g.present[i]) {
                    for (k, &q) in self.pair_quantities.iter().enumerate() {
                        pv[k] = g.rel(q, j, i);
                    }
                    let mut bits = 0u32;
                    for c in &self.pair_checks {
                        bits |= u32::from(threshold_fires(c.direction, pv[c.value], c.threshold))
                            << c.bit;
                    }
                    out.pair[row + i] = bits;
                    functions += self.pair_checks.len();
                }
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
        match self.space.spec.task {
            crate::agent_catalog::AgentCatalog::Tag => {
                agents * self.per_agent + agents * agents.saturating_sub(1) * self.per_pair
            }
            crate::agent_catalog::AgentCatalog::Holder => {
                self.per_nobody
                    + agents * self.per_agent
                    + agents * agents.saturating_sub(1) * self.per_pair
            }
            crate::agent_catalog::AgentCatalog::Team => 2 * self.per_team + self.per_nobody,
        }
    }
}

/// The most values a slot reads: its own quantities and the frame's.
const MAX_VALUES: usize = 64;
const _: () = assert!(
    super::AgentQ::COUNT + super::GlobalQ::COUNT <= MAX_VALUES
        && super::TeamQ::COUNT + super::GlobalQ::COUNT <= MAX_VALUES
);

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
    let first_agent = usize::from(space.spec.task == crate::agent_catalog::AgentCatalog::Holder);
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
