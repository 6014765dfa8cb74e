//! Recordings in the activity space as training reads them: per agent-frame, how many of each
//! row quantity's features fire, laid out agent by agent so that an agent's chain is one
//! contiguous run; and, for the agent-frames asked for, every other agent's pair row (the
//! relations' training items).

use std::ops::Range;

use seeker_frames::TrackFrame;

use super::{ActivityMeasurer, ActivitySpace};
use crate::space::Field;

/// One agent's frames of one recording.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentStream {
    pub recording: usize,
    pub agent: usize,
    /// Its agent-frames in the table, one per frame of the recording.
    pub rows: Range<usize>,
}

/// An agent-frame whose relations were measured: the other agents, each with its pair row.
#[derive(Debug, Clone, PartialEq)]
pub struct PairItem {
    /// The agent-frame (a row of the table).
    pub row: usize,
    pub recording: usize,
    /// The recording's frame.
    pub frame: usize,
    pub agent: usize,
    /// Its others: `others[k]` in [`ActivityTable::other`], pair rows by
    /// [`ActivityTable::pair_row`].
    pub others: Range<usize>,
}

#[derive(Debug, Clone)]
pub struct ActivityTable {
    /// Row quantities (bytes a row).
    pub width: usize,
    pub pair_width: usize,
    counts: Vec<u8>,
    present: Vec<bool>,
    pub streams: Vec<AgentStream>,
    pub items: Vec<PairItem>,
    others: Vec<u8>,
    pair_counts: Vec<u8>,
    recordings: usize,
}

impl ActivityTable {
    pub fn new(space: &ActivitySpace) -> Self {
        Self {
            width: space.rows.len(),
            pair_width: space.pairs.len(),
            counts: Vec::new(),
            present: Vec::new(),
            streams: Vec::new(),
            items: Vec::new(),
            others: Vec::new(),
            pair_counts: Vec::new(),
            recordings: 0,
        }
    }

    /// Measures `frames` as one stream and appends every agent slot's frames; for each
    /// (frame, agent) that `wants_pairs` names (and is present), every other present agent's
    /// pair row too. Returns the new streams' indices.
    pub fn append_recording(
        &mut self,
        space: &ActivitySpace,
        field: Field,
        frames: &[TrackFrame],
        wants_pairs: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Range<usize> {
        let recording = self.recordings;
        self.recordings += 1;
        let agents = frames.iter().map(|f| f.agents().len()).max().unwrap_or(0);
        let w = self.width;
        let mut per_agent = vec![vec![0u8; frames.len() * w]; agents];
        let mut present = vec![vec![false; frames.len()]; agents];
        let first_row = self.counts.len() / w.max(1);
        let mut measurer = ActivityMeasurer::new(space).on_field(field);
        let mut pair = vec![0u8; self.pair_width];
        for (t, frame) in frames.iter().enumerate() {
            measurer.take(frame);
            let n = measurer.agents();
            for i in 0..n {
                if !measurer.present(i) {
                    continue;
                }
                present[i][t] = true;
                measurer.row_counts(space, i, &mut per_agent[i][t * w..(t + 1) * w]);
                if wants_pairs(t, i) {
                    let start = self.others.len();
                    for j in (0..n).filter(|&j| j != i && measurer.present(j)) {
                        measurer.pair_counts(space, i, j, &mut pair);
                        self.others.push(j as u8);
                        self.pair_counts.extend_from_slice(&pair);
                    }
                    self.items.push(PairItem {
                        row: first_row + i * frames.len() + t,
                        recording,
                        frame: t,
                        agent: i,
                        others: start..self.others.len(),
                    });
                }
            }
        }
        let first_stream = self.streams.len();
        for (agent, (rows, seen)) in per_agent.into_iter().zip(present).enumerate() {
            let start = self.counts.len() / w.max(1);
            self.counts.extend_from_slice(&rows);
            self.present.extend_from_slice(&seen);
            self.streams.push(AgentStream {
                recording,
                agent,
                rows: start..start + frames.len(),
            });
        }
        first_stream..self.streams.len()
    }

    /// Agent-frames in the table.
    pub fn rows(&self) -> usize {
        self.present.len()
    }

    /// Agent-frame `r`'s row (all zero where the agent is absent).
    pub fn row(&self, r: usize) -> &[u8] {
        &self.counts[r * self.width..(r + 1) * self.width]
    }

    pub fn present(&self, r: usize) -> bool {
        self.present[r]
    }

    /// The other agent of an item's k-th pair row.
    pub fn other(&self, k: usize) -> usize {
        usize::from(self.others[k])
    }

    pub fn pair_row(&self, k: usize) -> &[u8] {
        &self.pair_counts[k * self.pair_width..(k + 1) * self.pair_width]
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.counts.len() + self.present.len() + self.others.len() + self.pair_counts.len()
    }
}
