//! A recording's candidate space as training reads it: per frame, how many of each quantity's
//! ladder fire, for the frame, for each slot, and for each ordered pair of agents. One byte per
//! quantity, whatever the ladder's length: a 22-player match's hour fits in memory.

use seeker_frames::TrackFrame;

use super::measure::Measurer;
use super::{CandidateSpace, SlotKind};

/// No team (the nobody slot).
pub const NO_TEAM: u8 = u8::MAX;

/// One frame's fires, borrowed from a [`SpaceTable`].
#[derive(Debug, Clone, Copy)]
pub struct FrameFires<'a> {
    /// Slots of the frame (the task's labels).
    pub slots: usize,
    /// Agents of the frame (its pair rows are agents × agents).
    pub agents: usize,
    /// Bit s: slot s can hold the role.
    pub present: u32,
    /// Per slot: the team a crossing reads ([`NO_TEAM`] for nobody).
    pub team: &'a [u8],
    /// The frame's row.
    pub global: &'a [u8],
    /// Slot s's own row (`None` for nobody, whose own row is the frame's).
    rows: &'a [u8],
    row_width: usize,
    /// Pairs of agents, `pair(j, i)` for the old holder j and the new i.
    pairs: &'a [u8],
    pair_width: usize,
    kinds: &'a [SlotKind],
}

impl<'a> FrameFires<'a> {
    pub fn kind(&self, s: usize) -> SlotKind {
        self.kinds[s]
    }

    pub fn present(&self, s: usize) -> bool {
        self.present >> s & 1 == 1
    }

    /// The own row of slot `s` (the frame's for nobody).
    pub fn own(&self, s: usize) -> &'a [u8] {
        match self.kinds[s] {
            SlotKind::Nobody => self.global,
            _ => {
                let r = self.row_of(s);
                &self.rows[r * self.row_width..(r + 1) * self.row_width]
            }
        }
    }

    /// Which own row slot s has: slots are laid out in order, nobody (first or last, never
    /// between) having none.
    #[inline]
    fn row_of(&self, s: usize) -> usize {
        s - usize::from(self.kinds[0] == SlotKind::Nobody)
    }

    /// The pair row of agents j → i.
    pub fn pair(&self, j: usize, i: usize) -> &'a [u8] {
        let p = j * self.agents + i;
        &self.pairs[p * self.pair_width..(p + 1) * self.pair_width]
    }
}

/// The fires of every frame of some recordings, each measured as one stream.
#[derive(Debug, Clone, Default)]
pub struct SpaceTable {
    pub global_width: usize,
    pub row_width: usize,
    pub pair_width: usize,
    /// Per frame.
    slots: Vec<u8>,
    agents: Vec<u8>,
    present: Vec<u32>,
    /// Per frame, where its teams and its fires start.
    team_start: Vec<usize>,
    fires_start: Vec<usize>,
    pairs_start: Vec<usize>,
    teams: Vec<u8>,
    fires: Vec<u8>,
    /// The slots' kinds of the widest frame: every frame's are a prefix (tag, holder) or the
    /// same (team).
    kinds: Vec<SlotKind>,
}

impl SpaceTable {
    /// An empty table of `space`'s rows.
    pub fn new(space: &CandidateSpace) -> Self {
        let kind_width = match space.spec.task {
            crate::agent_catalog::AgentCatalog::Team => space.team.len(),
            _ => space.agent.len(),
        };
        Self {
            global_width: space.global.len(),
            row_width: kind_width,
            pair_width: space.rel.len(),
            kinds: space.slot_kinds(space.max_agents()),
            ..Self::default()
        }
    }

    /// Measures `frames` as one stream and appends them.
    pub fn append_stream(&mut self, space: &CandidateSpace, frames: &[TrackFrame]) {
        let mut m = Measurer::new(&space.spec.scale, space.parts());
        let global = space.global_row();
        let own = match space.spec.task {
            crate::agent_catalog::AgentCatalog::Team => space.row(SlotKind::Team),
            _ => space.row(SlotKind::Agent),
        };
        let ladders = |row: &[super::Quantity]| -> Vec<super::Ladder> {
            row.iter().map(|&q| space.ladder_of(q)).collect()
        };
        let (global_l, own_l) = (ladders(&global), ladders(&own));
        let rel_l: Vec<(super::RelQ, super::Ladder)> = space
            .rel
            .iter()
            .map(|&q| (q, space.ladder_of(super::Quantity::Rel(q))))
            .collect();
        for frame in frames {
            m.take(frame);
            let g = &m.geometry;
            let n = g.n.min(space.max_agents());
            let slots = space.slots(n);
            let kinds = space.slot_kinds(n);
            self.slots.push(slots as u8);
            self.agents.push(n as u8);
            self.team_start.push(self.teams.len());
            self.fires_start.push(self.fires.len());
            for (&q, l) in global.iter().zip(&global_l) {
                self.fires.push(l.count(m.value(q, 0)));
            }
            let mut present = 0u32;
            for (s, kind) in kinds.iter().enumerate() {
                match kind {
                    SlotKind::Nobody => {
                        present |= 1 << s;
                        self.teams.push(NO_TEAM);
                    }
                    SlotKind::Agent => {
                        let a = space.agent_of_slot(s).expect("an agent slot");
                        if g.present[a] {
                            present |= 1 << s;
                        }
                        self.teams.push(g.team[a]);
                        for (&q, l) in own.iter().zip(&own_l) {
                            self.fires.push(l.count(m.value(q, a)));
                        }
                    }
                    SlotKind::Team => {
                        // Both teams can hold the ball, seen or not (the broadcast hides
                        // players): always present.
                        present |= 1 << s;
                        self.teams.push(s as u8);
                        for (&q, l) in own.iter().zip(&own_l) {
                            self.fires.push(l.count(m.value(q, s)));
                        }
                    }
                }
            }
            self.present.push(present);
            self.pairs_start.push(self.fires.len());
            if !rel_l.is_empty() {
                for j in 0..n {
                    for i in 0..n {
                        for (q, l) in &rel_l {
                            self.fires.push(l.count(g.rel(*q, j, i)));
                        }
                    }
                }
            }
        }
    }

    pub fn frames(&self) -> usize {
        self.slots.len()
    }

    /// Frame t's fires.
    pub fn frame(&self, t: usize) -> FrameFires<'_> {
        let slots = usize::from(self.slots[t]);
        let agents = usize::from(self.agents[t]);
        let start = self.fires_start[t];
        let global = &self.fires[start..start + self.global_width];
        let rows_start = start + self.global_width;
        let pairs_start = self.pairs_start[t];
        let pairs_end = pairs_start + agents * agents * self.pair_width;
        FrameFires {
            slots,
            agents,
            present: self.present[t],
            team: &self.teams[self.team_start[t]..self.team_start[t] + slots],
            global,
            rows: &self.fires[rows_start..pairs_start],
            row_width: self.row_width,
            pairs: &self.fires[pairs_start..pairs_end],
            pair_width: self.pair_width,
            kinds: &self.kinds[..slots],
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.fires.len() + self.teams.len() + self.slots.len() * 30
    }

    /// How often each block's ladder takes each count over the data, where the block applies
    /// (present slots of its kind and team; pairs of present agents).
    pub fn count_histograms(&self, space: &CandidateSpace) -> Vec<Vec<u64>> {
        let mut seen: Vec<Vec<u64>> = space.blocks.iter().map(|b| vec![0; b.len() + 1]).collect();
        let mark = |set: &mut Vec<u64>, c: u8| set[usize::from(c)] += 1;
        for t in 0..self.frames() {
            let f = self.frame(t);
            let a0 = f.slots.saturating_sub(f.agents);
            for (b, block) in space.blocks.iter().enumerate() {
                let set = &mut seen[b];
                match block.source {
                    super::Source::Pair => {
                        for j in (0..f.agents).filter(|&j| f.present(j + a0)) {
                            for i in (0..f.agents).filter(|&i| i != j && f.present(i + a0)) {
                                mark(set, f.pair(j, i)[block.row]);
                            }
                        }
                    }
                    source => {
                        for s in (0..f.slots).filter(|&s| f.present(s) && f.kind(s) == block.kind) {
                            if block.crossing.is_some_and(|c| f.team[s] != c) {
                                continue;
                            }
                            let row = match source {
                                super::Source::Frame => f.global,
                                _ => f.own(s),
                            };
                            mark(set, row[block.row]);
                        }
                    }
                }
            }
        }
        seen
    }

    /// Each candidate's share of the places its block applies where it fires: how much data
    /// speaks to it (a rare feature's curvature is small).
    pub fn firing_shares(&self, space: &CandidateSpace) -> Vec<f64> {
        let seen = self.count_histograms(space);
        let mut out = vec![0.0; space.len()];
        for (b, block) in space.blocks.iter().enumerate() {
            let total: u64 = seen[b].iter().sum();
            let mut above: u64 = total;
            for k in 0..block.len() {
                above -= seen[b][k];
                out[block.first + k] = if total == 0 {
                    0.0
                } else {
                    above as f64 / total as f64
                };
            }
        }
        out
    }

    /// The candidates worth learning on this data: each ladder's candidates that tell some
    /// applicable slots (or pairs) from others, one per distinct set of them (a threshold no
    /// value falls near fires where its neighbour does: the same feature twice, which ℓ1 could
    /// split between the two at will). A candidate firing wherever its family applies is a
    /// bias of that family, which the space's own biases already are (the frame's bias on a
    /// change of holder, nobody's): left out too, except the biases themselves.
    pub fn distinct(&self, space: &CandidateSpace) -> Vec<bool> {
        let seen = self.count_histograms(space);
        let mut keep = vec![false; space.len()];
        for (b, block) in space.blocks.iter().enumerate() {
            let has = |c: usize| seen[b][c] > 0;
            let counts: Vec<usize> = (0..=block.len()).filter(|&c| has(c)).collect();
            if block.quantity == super::Quantity::Global(super::GlobalQ::Bias) {
                // The bias fires wherever it applies: it is kept where it applies at all.
                if counts.iter().any(|&c| c > 0) {
                    keep[block.first] = true;
                }
                continue;
            }
            // Candidate k fires where the count exceeds k: between two observed counts
            // c₁ < c₂ every k in [c₁, c₂) fires on the same set. Keep one of them: the
            // tightest threshold, k = c₂ − 1. Below the smallest observed count a candidate
            // fires everywhere; above the largest, nowhere.
            for pair in counts.windows(2) {
                keep[block.first + pair[1] - 1] = true;
            }
        }
        keep
    }
}
