//! The activity model split where the live pipeline splits it: [`ActivityFeatures`] is the
//! feature server's half (the model's selected quantities of every agent and pair, as counts in
//! an [`ActivityFeatureFrame`]), [`ActivityDecider`] the classifier's (every agent's filter, and
//! the target of each relational decision, into an [`ActivityLabelFrame`]). The offline
//! [`ActivityRecognizer`](super::ActivityRecognizer) chains the same two, so live and offline
//! answers are the same by construction.

use std::sync::Arc;

use seeker_features::space::Field;
use seeker_features::space::activity::ActivityMeasurer;
use seeker_frames::{
    ActivityFeatureFrame, ActivityLabelFrame, LABEL_NONE, LABEL_UNKNOWN, MAX_ACTIVITY_PAIRS,
    MAX_ACTIVITY_ROWS, MAX_AGENTS, MAX_LIVE_CLASSES, TrackFrame,
};

use super::CompiledActivity;
use super::assign::{Assignment, best_assignment};
use crate::agent::AgentFilter;
use crate::agent::argmax;

/// Why a model or a frame cannot go live.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LiveActivityError {
    #[error(
        "the model's activity space has {rows} row and {pairs} pair quantities; a live frame \
         carries at most {MAX_ACTIVITY_ROWS} and {MAX_ACTIVITY_PAIRS}"
    )]
    SpaceTooWide { rows: usize, pairs: usize },
    #[error("the model has {0} classes; a live label carries at most {MAX_LIVE_CLASSES}")]
    TooManyClasses(usize),
    #[error(
        "the features were measured in activity space {found:016x}, the model's is {model:016x}: \
         the feature server and the classifier must load the same model"
    )]
    OtherSpace { found: u64, model: u64 },
}

/// The feature server's half: measures what the model weighs, and only that.
#[derive(Debug, Clone)]
pub struct ActivityFeatures {
    /// Shared: a stage's rehearsal copies its state, not the model.
    model: Arc<CompiledActivity>,
    measurer: ActivityMeasurer,
    space_id: u64,
    /// The selected pair quantities split by what they read: i's team and j only (measured
    /// once per team and other), or the pair itself.
    of_other: Vec<usize>,
    of_pair: Vec<usize>,
    /// The selected row quantities split the same way: the agent's team's (and the frame's),
    /// or the agent's own.
    of_team: Vec<usize>,
    of_agent: Vec<usize>,
    /// This frame's counts of `of_other`, per team (0, 1) and other.
    other_counts: Vec<u8>,
    /// This frame's counts of `of_team`, per team (0, 1).
    team_rows: Vec<u8>,
}

impl ActivityFeatures {
    pub fn new(model: &CompiledActivity) -> Result<Self, LiveActivityError> {
        let (rows, pairs) = (model.space.rows.len(), model.space.pairs.len());
        if rows > MAX_ACTIVITY_ROWS || pairs > MAX_ACTIVITY_PAIRS {
            return Err(LiveActivityError::SpaceTooWide { rows, pairs });
        }
        let (of_other, of_pair) = model
            .target_active
            .iter()
            .partition(|&&q| model.space.pairs[q].of_team_and_other());
        let (of_team, of_agent) = model
            .active
            .iter()
            .partition(|&&q| model.space.rows[q].of_team());
        Ok(Self {
            measurer: ActivityMeasurer::new(&model.space),
            space_id: model.space.fingerprint(),
            of_other,
            of_pair,
            of_team,
            of_agent,
            other_counts: vec![0; 2 * MAX_AGENTS * MAX_ACTIVITY_PAIRS],
            team_rows: vec![0; 2 * MAX_ACTIVITY_ROWS],
            model: Arc::new(model.clone()),
        })
    }

    /// Measures on `field` (its goals and lines), with the model's thresholds: a model trained
    /// on one division's field serves another's.
    pub fn on_field(mut self, field: Field) -> Self {
        self.measurer = self.measurer.on_field(field);
        self
    }

    /// The quantities measured per agent and per ordered pair.
    pub fn selected(&self) -> (usize, usize) {
        (self.model.active.len(), self.model.target_active.len())
    }

    /// Takes the stream's next frame and writes its counts (every count of an absent agent,
    /// and every unselected quantity's, is 0). An earlier frame starts a new stream.
    pub fn measure(&mut self, frame: &TrackFrame, out: &mut ActivityFeatureFrame) {
        self.measurer.take(frame);
        let n = self.measurer.agents().min(MAX_AGENTS);
        let space = &self.model.space;
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.space_id = self.space_id;
        out.num_agents = n as u32;
        out.num_rows = space.rows.len() as u32;
        out.num_pairs = space.pairs.len() as u32;
        out.rows[..n * MAX_ACTIVITY_ROWS].fill(0);
        out.pairs[..n * MAX_AGENTS * MAX_ACTIVITY_PAIRS].fill(0);
        out.present = 0;
        let mut functions = 0;
        let measurer = &self.measurer;
        let team = |i: usize| measurer.geometry().team[i];
        let (mut slots, mut m) = ([0usize; MAX_AGENTS], 0);
        for i in (0..n).filter(|&i| measurer.present(i)) {
            slots[m] = i;
            m += 1;
        }
        let present = &slots[..m];
        // A team's (and the frame's) quantities, and what j is to any agent of team t, once
        // per team: from a present agent of t (other than j).
        for t in 0..2u8 {
            let at = usize::from(t) * MAX_ACTIVITY_ROWS;
            if let Some(&i) = present.iter().find(|&&i| team(i) == t) {
                let cache = &mut self.team_rows[at..at + MAX_ACTIVITY_ROWS];
                measurer.selected_row_counts(space, &self.of_team, i, cache);
                functions += self.of_team.len();
            }
            for &j in present {
                let Some(&i) = present.iter().find(|&&i| i != j && team(i) == t) else {
                    continue;
                };
                let at = (usize::from(t) * MAX_AGENTS + j) * MAX_ACTIVITY_PAIRS;
                let cache = &mut self.other_counts[at..at + MAX_ACTIVITY_PAIRS];
                measurer.selected_pair_counts(space, &self.of_other, i, j, cache);
                functions += self.of_other.len();
            }
        }
        for &i in present {
            out.present |= 1 << i;
            let t = usize::from(team(i));
            let row = out.row_mut(i);
            if t < 2 {
                for &q in &self.of_team {
                    row[q] = self.team_rows[t * MAX_ACTIVITY_ROWS + q];
                }
            } else {
                measurer.selected_row_counts(space, &self.of_team, i, row);
                functions += self.of_team.len();
            }
            for &j in present.iter().filter(|&&j| j != i) {
                let counts = out.pair_mut(i, j);
                if t < 2 {
                    let at = (t * MAX_AGENTS + j) * MAX_ACTIVITY_PAIRS;
                    for &q in &self.of_other {
                        counts[q] = self.other_counts[at + q];
                    }
                } else {
                    measurer.selected_pair_counts(space, &self.of_other, i, j, counts);
                    functions += self.of_other.len();
                }
            }
        }
        for &q in &self.of_agent {
            measurer.row_counts_of(space, q, present, &mut |i, c| out.set_row(i, q, c));
            functions += present.len();
        }
        let pairs = present.len() * present.len().saturating_sub(1);
        for &q in &self.of_pair {
            measurer.pair_counts_of(space, q, &mut |i, j, c| out.set_pair(i, j, q, c));
            // A symmetric quantity is measured once per unordered pair.
            functions += if space.pairs[q].symmetric() {
                pairs / 2
            } else {
                pairs
            };
        }
        out.functions = functions as u32;
    }
}

/// The classifier's half: every agent's causal filter over its chain, and the target of each
/// relational class decided.
#[derive(Debug, Clone)]
pub struct ActivityDecider {
    /// Shared, as the feature server's.
    model: Arc<CompiledActivity>,
    space_id: u64,
    filters: Vec<AgentFilter>,
    /// exp of the model's transitions: the filter's matrix.
    exp_transitions: Vec<f64>,
    unary: Vec<f64>,
    last_t: Option<f64>,
    /// This frame's target scores: `scores[i·(MAX_AGENTS + 1) + j]` of agent i naming j, its
    /// last entry none.
    scores: Vec<f64>,
    deciders: Vec<usize>,
    assignment: Assignment,
}

impl ActivityDecider {
    pub fn new(model: &CompiledActivity) -> Result<Self, LiveActivityError> {
        let k = model.classes();
        if k > MAX_LIVE_CLASSES {
            return Err(LiveActivityError::TooManyClasses(k));
        }
        Ok(Self {
            space_id: model.space.fingerprint(),
            filters: vec![model.filter(); MAX_AGENTS],
            exp_transitions: model.exp_transitions(),
            unary: vec![0.0; k],
            last_t: None,
            scores: vec![f64::NEG_INFINITY; MAX_AGENTS * (MAX_AGENTS + 1)],
            deciders: Vec::with_capacity(MAX_AGENTS),
            assignment: Assignment::default(),
            model: Arc::new(model.clone()),
        })
    }

    pub fn classes(&self) -> usize {
        self.model.classes()
    }

    /// Refuses features of another space (a feature server on another model).
    pub fn check(&self, frame: &ActivityFeatureFrame) -> Result<(), LiveActivityError> {
        if frame.space_id != self.space_id {
            return Err(LiveActivityError::OtherSpace {
                found: frame.space_id,
                model: self.space_id,
            });
        }
        Ok(())
    }

    /// Every agent's answer to the frame's features. An agent absent for a frame starts its
    /// chain again when it returns; a frame earlier than the last starts a new stream.
    pub fn decide(
        &mut self,
        frame: &ActivityFeatureFrame,
        out: &mut ActivityLabelFrame,
    ) -> Result<(), LiveActivityError> {
        self.check(frame)?;
        if self.last_t.is_some_and(|t| frame.t_frame < t) {
            self.filters.iter_mut().for_each(AgentFilter::reset);
        }
        self.last_t = Some(frame.t_frame);
        let n = (frame.num_agents as usize).min(MAX_AGENTS);
        let k = self.model.classes();
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.feature_compute_ns = frame.compute_ns;
        out.functions = frame.functions;
        out.num_agents = n as u32;
        out.num_classes = k as u32;
        out.marginals[..n * MAX_LIVE_CLASSES].fill(0.0);
        out.activity = [LABEL_UNKNOWN; MAX_AGENTS];
        out.target = [LABEL_NONE; MAX_AGENTS];
        for i in 0..n {
            if !frame.present(i) {
                self.filters[i].reset();
                continue;
            }
            self.model.unary(frame.row(i), &mut self.unary);
            let transitions = self.model.transitions();
            let belief = self.filters[i].step(&self.unary, &self.exp_transitions, |log| {
                log.copy_from_slice(transitions)
            });
            let class = argmax(belief);
            out.marginals_of_mut(i).copy_from_slice(belief);
            out.activity[i] = class as u8;
        }
        self.decide_targets(frame, n, out);
        Ok(())
    }

    /// The targets of the agents whose class names one: each agent's most likely alone, or,
    /// for an exclusive class, the frame's most likely set of distinct targets (none may be
    /// shared).
    fn decide_targets(
        &mut self,
        frame: &ActivityFeatureFrame,
        n: usize,
        out: &mut ActivityLabelFrame,
    ) {
        const W: usize = MAX_AGENTS + 1;
        for class in 0..self.model.classes() {
            let Some(r) = self.model.layout.relational_index(class) else {
                continue;
            };
            self.deciders.clear();
            self.deciders
                .extend((0..n).filter(|&i| out.activity[i] == class as u8));
            for &i in &self.deciders {
                let row = &mut self.scores[i * W..(i + 1) * W];
                row.fill(f64::NEG_INFINITY);
                for j in (0..n).filter(|&j| j != i && frame.present(j)) {
                    row[j] = self.model.target_score(r, frame.pair(i, j));
                }
                row[MAX_AGENTS] = self.model.none_score(r);
            }
            let together = self.model.exclusive[class] && self.deciders.len() > 1;
            if !together {
                for &i in &self.deciders {
                    let row = &self.scores[i * W..(i + 1) * W];
                    // Ties to none, then to the lower slot.
                    let mut best = (row[MAX_AGENTS], LABEL_NONE);
                    for (j, &s) in row[..n].iter().enumerate() {
                        if s > best.0 {
                            best = (s, j as u8);
                        }
                    }
                    out.target[i] = best.1;
                }
                continue;
            }
            // Columns: the n slots, then one none per decider (none is never exclusive).
            let (deciders, scores) = (&self.deciders, &self.scores);
            let rows = deciders.len();
            let score = |row: usize, column: usize| {
                let i = deciders[row];
                if column < n {
                    scores[i * W + column]
                } else {
                    scores[i * W + MAX_AGENTS]
                }
            };
            let answer = best_assignment(rows, n + rows, &score, &mut self.assignment);
            for (&i, &column) in deciders.iter().zip(answer) {
                out.target[i] = if column < n { column as u8 } else { LABEL_NONE };
            }
        }
    }
}
