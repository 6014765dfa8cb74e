//! Where each weight sits: the ladders of a task's slots, their families and prefix sums.

use super::*;

/// One ladder read for one kind of slot: where its count is, which family it feeds, and where
/// its prefix sums are.
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    block: u32,
    /// The count's place in the slot's counts: its own row, then the frame's.
    index: u16,
    /// 0 unary, 1 stay, 2 enter, 3 leave (pairs: 0).
    family: u8,
    /// The ladder's prefix sums start here in the table of prefix sums (the sum at count 0 is
    /// always 0, so a count of 0 reads 0 and writes a bin nobody reads: no branch).
    offset: u32,
}

pub(super) const KINDS: usize = 3;
/// A slot's team as the crossings see it: 0, 1, or any other (no crossing applies).
pub(super) const TEAM_CLASSES: usize = 3;

pub(super) fn kind_index(k: SlotKind) -> usize {
    match k {
        SlotKind::Agent => 0,
        SlotKind::Team => 1,
        SlotKind::Nobody => 2,
    }
}

pub(super) fn team_class(team: u8) -> usize {
    usize::from(team.min(2))
}

/// Per kind of slot and team, the ladders that apply (crossings sorted out beforehand), by
/// family (a family's sum then runs in registers); the pairs'.
#[derive(Debug, Clone, Default)]
pub(super) struct Terms {
    pub(super) slot: [[[Vec<Entry>; 4]; TEAM_CLASSES]; KINDS],
    pub(super) pair: Vec<Entry>,
}

/// Where each block's ladder lives in the prefix table: block b's prefix sums are
/// `offset[b] .. offset[b] + len + 1`.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    pub(super) first: Vec<usize>,
    pub(super) len: Vec<usize>,
    offset: Vec<usize>,
    pub(super) table: usize,
    terms: Terms,
}

fn family_index(f: Family) -> u8 {
    match f {
        Family::Unary | Family::Pair => 0,
        Family::Stay => 1,
        Family::Enter => 2,
        Family::Leave => 3,
    }
}

impl Layout {
    pub(super) fn new(space: &CandidateSpace) -> Self {
        let mut offset = Vec::with_capacity(space.blocks.len());
        let mut table = 0;
        let mut terms = Terms::default();
        let own_width = |kind: SlotKind| match kind {
            SlotKind::Agent => space.agent.len(),
            SlotKind::Team => space.team.len(),
            SlotKind::Nobody => 0,
        };
        for (b, block) in space.blocks.iter().enumerate() {
            offset.push(table);
            let index = match block.source {
                Source::Own if block.kind != SlotKind::Nobody => block.row,
                Source::Pair => block.row,
                // Nobody's own row is the frame's.
                _ => own_width(block.kind) + block.row,
            };
            let entry = Entry {
                block: b as u32,
                index: index as u16,
                family: family_index(block.family),
                offset: table as u32,
            };
            match block.family {
                Family::Pair => terms.pair.push(entry),
                _ => {
                    for team in 0..TEAM_CLASSES {
                        if block.crossing.is_none_or(|c| usize::from(c) == team) {
                            terms.slot[kind_index(block.kind)][team][usize::from(entry.family)]
                                .push(entry);
                        }
                    }
                }
            }
            table += block.len() + 1;
        }
        Self {
            first: space.blocks.iter().map(|b| b.first).collect(),
            len: space.blocks.iter().map(|b| b.len()).collect(),
            offset,
            table,
            terms,
        }
    }

    /// The terms of the blocks marked active.
    pub(super) fn restrict(&self, active: &[bool]) -> Terms {
        let keep = |v: &[Entry]| -> Vec<Entry> {
            v.iter()
                .filter(|e| active[e.block as usize])
                .copied()
                .collect()
        };
        Terms {
            slot: std::array::from_fn(|k| {
                std::array::from_fn(|t| std::array::from_fn(|f| keep(&self.terms.slot[k][t][f])))
            }),
            pair: keep(&self.terms.pair),
        }
    }

    /// Every active block's prefix sums of `w` (the rest stay 0).
    pub(super) fn prefix(&self, w: &[f64], active: &[bool], out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.table, 0.0);
        for b in (0..self.first.len()).filter(|&b| active[b]) {
            let (o, first) = (self.offset[b], self.first[b]);
            let mut sum = 0.0;
            for k in 0..self.len[b] {
                sum += w[first + k];
                out[o + k + 1] = sum;
            }
        }
    }

    /// ∂/∂w from the histograms: candidate k of a block fires for every count above k.
    pub(super) fn gradient(&self, histogram: &[f64], active: &[bool], grad: &mut [f64]) {
        grad.fill(0.0);
        for b in (0..self.first.len()).filter(|&b| active[b]) {
            let (o, first, len) = (self.offset[b], self.first[b], self.len[b]);
            let mut suffix = 0.0;
            for k in (0..len).rev() {
                suffix += histogram[o + k + 1];
                grad[first + k] = suffix;
            }
        }
    }
}

/// A slot's potentials in each family: unary, stay, enter, leave.
pub(super) type SlotPotentials = [f64; 4];

/// The sum of every ladder's weights at its count: four partial sums, so the adds do not wait
/// on each other.
#[inline]
pub(super) fn read(entries: &[Entry], counts: &[u8], prefix: &[f64]) -> f64 {
    let at = |e: &Entry| prefix[e.offset as usize + usize::from(counts[usize::from(e.index)])];
    let mut acc = [0.0; 4];
    let mut chunks = entries.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] += at(&c[k]);
        }
    }
    let mut rest = 0.0;
    for e in chunks.remainder() {
        rest += at(e);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

/// Adds the family's gradient `d` into every ladder's histogram at its count.
#[inline]
pub(super) fn write(entries: &[Entry], counts: &[u8], d: f64, histogram: &mut [f64]) {
    if d == 0.0 {
        return;
    }
    for e in entries {
        histogram[e.offset as usize + usize::from(counts[usize::from(e.index)])] += d;
    }
}

const _: () = assert!(
    seeker_features::space::AgentQ::COUNT + seeker_features::space::GlobalQ::COUNT <= 128
        && seeker_features::space::TeamQ::COUNT + seeker_features::space::GlobalQ::COUNT <= 128
);

/// Slot s's counts as its entries index them: its own row, then the frame's.
#[inline]
pub(super) fn slot_counts<'a>(f: &FrameFires<'a>, s: usize, buffer: &'a mut [u8; 128]) -> &'a [u8] {
    if f.kind(s) == SlotKind::Nobody {
        return f.global;
    }
    let own = f.own(s);
    let n = own.len();
    buffer[..n].copy_from_slice(own);
    buffer[n..n + f.global.len()].copy_from_slice(f.global);
    &buffer[..n + f.global.len()]
}

/// The slot of agent a, and whether slots have agents (a holder's start at 1).
pub(super) fn first_agent(task: AgentCatalog) -> usize {
    usize::from(task == AgentCatalog::Holder)
}
