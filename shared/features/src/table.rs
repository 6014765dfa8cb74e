//! The training representation of a recording's observations, and their standardization.
//!
//! Real-valued observation functions are stored as columns; each threshold family (a robot's
//! speed against 20 thresholds, a pair's distance against 17, ≤ and >) as one bucket index per
//! frame: the number of thresholds below the value. A threshold feature fires for thresholds
//! at or above the bucket (≤) or below it (>), so the objective sums its weights with one
//! comparison and a cumulative sum instead of 20 or 34 products. The values come from the same
//! [`Geometry`] the live feature server uses.

use serde::{Deserialize, Serialize};

use seeker_frames::{LABEL_UNKNOWN, TrackFrame};

use crate::catalog::{PAPER_LABELS, PAPER_ROBOTS};

use crate::catalog::{Conditioning, FeatureSpace, ObsKind, SMOOTHED_WINDOW};
use crate::compute::{Geometry, History, Needs, speed_bucket};

/// One threshold family over one robot (speed) or pair (distance).
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdGroup {
    /// Observation indices of the ≤ thresholds, ascending threshold.
    pub at_most: Vec<usize>,
    /// Observation indices of the > thresholds, ascending threshold (empty for speeds).
    pub above: Vec<usize>,
    pub conditioning: Conditioning,
    /// Per frame: how many thresholds lie below the value.
    pub buckets: Vec<u8>,
    /// Thresholds in the family (buckets range over 0..=thresholds).
    pub thresholds: usize,
}

impl ThresholdGroup {
    /// Whether threshold `m`'s ≤ (or >) indicator fires in bucket `b`.
    pub fn fires(above: bool, m: usize, b: usize) -> bool {
        if above { m < b } else { m >= b }
    }
}

/// A recording's observations, ready for training and decoding.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationTable {
    pub frames: usize,
    /// The recordings the frames come from, in order: no sequence crosses a boundary, as no
    /// track history does.
    pub recordings: Vec<std::ops::Range<usize>>,
    /// The seeker label of each frame.
    pub labels: Vec<u8>,
    /// Observation indices of the constant functions: intercept (state), transition (pair).
    pub intercept: Option<usize>,
    pub transition: Option<usize>,
    /// Observation indices of the real-valued columns.
    pub dense_obs: Vec<usize>,
    /// Frames × dense columns, row-major.
    pub dense: Vec<f64>,
    pub groups: Vec<ThresholdGroup>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error(
        "frame {index} (seq {seq}) has no seeker label: training and evaluation need labelled data"
    )]
    Unlabelled { index: usize, seq: u64 },
    #[error("frame {index} (seq {seq}) has a non-finite position for robot {robot}")]
    NotFinite {
        index: usize,
        seq: u64,
        robot: usize,
    },
    #[error("no frames")]
    Empty,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum GroupKey {
    Speed(u8),
    Distance(u8),
    EkfSpeed(u8),
    MeanSpeed(u8),
}

impl ObservationTable {
    /// Computes every observation function of `space` on `frames` (a recording, in order).
    pub fn new(space: &FeatureSpace, frames: &[TrackFrame]) -> Result<Self, TableError> {
        if frames.is_empty() {
            return Err(TableError::Empty);
        }
        let mut intercept = None;
        let mut transition = None;
        let mut dense_obs = Vec::new();
        let mut keys: Vec<GroupKey> = Vec::new();
        let mut groups: Vec<ThresholdGroup> = Vec::new();
        for (i, o) in space.observations().iter().enumerate() {
            let key = match o.kind {
                ObsKind::Constant => {
                    match o.conditioning {
                        Conditioning::State => intercept = Some(i),
                        Conditioning::Pair => transition = Some(i),
                    }
                    continue;
                }
                ObsKind::SpeedAtMost { robot, .. } => GroupKey::Speed(robot),
                ObsKind::EkfSpeedAtMost { robot, .. } => GroupKey::EkfSpeed(robot),
                ObsKind::MeanSpeedAtMost { robot, .. } => GroupKey::MeanSpeed(robot),
                ObsKind::DistanceAtMost { pair, .. } | ObsKind::DistanceAbove { pair, .. } => {
                    GroupKey::Distance(pair)
                }
                _ => {
                    dense_obs.push(i);
                    continue;
                }
            };
            let g = match keys.iter().position(|&k| k == key) {
                Some(g) => g,
                None => {
                    keys.push(key);
                    groups.push(ThresholdGroup {
                        at_most: Vec::new(),
                        above: Vec::new(),
                        conditioning: o.conditioning,
                        buckets: Vec::with_capacity(frames.len()),
                        thresholds: 0,
                    });
                    groups.len() - 1
                }
            };
            match o.kind {
                ObsKind::DistanceAbove { .. } => groups[g].above.push(i),
                _ => groups[g].at_most.push(i),
            }
        }
        for g in &mut groups {
            g.thresholds = g.at_most.len().max(g.above.len());
        }

        let kinds: Vec<ObsKind> = dense_obs
            .iter()
            .map(|&i| space.observations()[i].kind)
            .collect();
        let mut dense = Vec::with_capacity(frames.len() * kinds.len());
        let mut labels = Vec::with_capacity(frames.len());
        // The same history the feature server keeps, so training sees what the live run sees;
        // only the parts this space's functions read (a paper table keeps none).
        let mut history = History::default();
        let needs = space
            .observations()
            .iter()
            .fold(Needs::NONE, |n, o| n.union(Needs::of(o.kind)));
        for (index, frame) in frames.iter().enumerate() {
            let label = frame.header.truth_label;
            if label == LABEL_UNKNOWN || label as usize >= PAPER_LABELS {
                return Err(TableError::Unlabelled {
                    index,
                    seq: frame.header.seq,
                });
            }
            if let Some(robot) = frame.agents[..PAPER_ROBOTS]
                .iter()
                .position(|r| !(r.x.is_finite() && r.y.is_finite()))
            {
                return Err(TableError::NotFinite {
                    index,
                    seq: frame.header.seq,
                    robot,
                });
            }
            labels.push(label);
            let prev = index.checked_sub(1).map(|p| &frames[p]);
            let geometry = Geometry::observe(frame, prev, &mut history, needs);
            dense.extend(kinds.iter().map(|&k| geometry.value(k)));
            for (g, key) in groups.iter_mut().zip(&keys) {
                g.buckets.push(match *key {
                    GroupKey::Speed(r) => geometry.speed_bucket(r as usize),
                    GroupKey::Distance(p) => geometry.distance_bucket(p as usize),
                    GroupKey::EkfSpeed(r) => speed_bucket(geometry.ekf_speed[r as usize]),
                    GroupKey::MeanSpeed(r) => {
                        speed_bucket(geometry.mean_speed[SMOOTHED_WINDOW as usize][r as usize])
                    }
                });
            }
        }
        Ok(Self {
            frames: frames.len(),
            recordings: std::iter::once(0..frames.len()).collect(),
            labels,
            intercept,
            transition,
            dense_obs,
            dense,
            groups,
        })
    }

    /// Appends another recording's table (of the same feature space) after this one's frames.
    pub fn append(&mut self, other: ObservationTable) {
        assert_eq!(
            (&self.dense_obs, self.groups.len()),
            (&other.dense_obs, other.groups.len()),
            "tables of different feature spaces"
        );
        let offset = self.frames;
        self.recordings.extend(
            other
                .recordings
                .iter()
                .map(|r| r.start + offset..r.end + offset),
        );
        self.frames += other.frames;
        self.labels.extend(other.labels);
        self.dense.extend(other.dense);
        for (g, o) in self.groups.iter_mut().zip(other.groups) {
            g.buckets.extend(o.buckets);
        }
    }

    /// The raw value of observation `obs` at frame `t`, from the table: for tests and exports.
    pub fn value(&self, space: &FeatureSpace, obs: usize, t: usize) -> f64 {
        if Some(obs) == self.intercept || Some(obs) == self.transition {
            return 1.0;
        }
        if let Some(c) = self.dense_obs.iter().position(|&o| o == obs) {
            return self.dense[t * self.dense_obs.len() + c];
        }
        for g in &self.groups {
            for (above, list) in [(false, &g.at_most), (true, &g.above)] {
                if let Some(m) = list.iter().position(|&o| o == obs) {
                    let fires = ThresholdGroup::fires(above, m, g.buckets[t] as usize);
                    return if fires { 1.0 } else { 0.0 };
                }
            }
        }
        panic!(
            "observation {obs} is not in the table of {} observations",
            space.observations().len()
        )
    }
}

/// Mean and σ of each observation function on the training data: a feature's weight applies
/// to (g − mean) / σ, so that one λ penalizes a coordinate in mm² and an indicator alike. The
/// constant functions keep mean 0, σ 1; a function constant on the training data (σ = 0) is
/// dead: its features stay at zero.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardization {
    pub mean: Vec<f64>,
    pub sigma: Vec<f64>,
}

impl Standardization {
    /// No standardization (mean 0, σ 1 everywhere).
    pub fn identity(observations: usize) -> Self {
        Self {
            mean: vec![0.0; observations],
            sigma: vec![1.0; observations],
        }
    }

    pub fn from_table(space: &FeatureSpace, table: &ObservationTable) -> Self {
        let n_obs = space.observations().len();
        let mut s = Self::identity(n_obs);
        let frames = table.frames as f64;
        let cols = table.dense_obs.len();
        for (c, &obs) in table.dense_obs.iter().enumerate() {
            let values = table.dense.iter().skip(c).step_by(cols);
            let mean = values.clone().sum::<f64>() / frames;
            let var = values.map(|v| (v - mean).powi(2)).sum::<f64>() / frames;
            s.mean[obs] = mean;
            s.sigma[obs] = var.sqrt();
        }
        for g in &table.groups {
            let mut histogram = vec![0usize; g.thresholds + 1];
            for &b in &g.buckets {
                histogram[b as usize] += 1;
            }
            for (above, list) in [(false, &g.at_most), (true, &g.above)] {
                for (m, &obs) in list.iter().enumerate() {
                    let fired: usize = histogram
                        .iter()
                        .enumerate()
                        .filter(|&(b, _)| ThresholdGroup::fires(above, m, b))
                        .map(|(_, n)| n)
                        .sum();
                    let rate = fired as f64 / frames;
                    s.mean[obs] = rate;
                    s.sigma[obs] = (rate * (1.0 - rate)).sqrt();
                }
            }
        }
        for sigma in &mut s.sigma {
            if !(sigma.is_finite() && *sigma > 1e-12) {
                *sigma = 0.0;
            }
        }
        s
    }

    /// Per feature of `space`: whether its observation function varies on the training data
    /// (the features training may move; a dead one stays at zero).
    pub fn live_features(&self, space: &FeatureSpace) -> Vec<bool> {
        (0..space.num_features())
            .map(|i| {
                let (obs, _) = space
                    .feature(i)
                    .expect("every feature id has an observation");
                !self.is_dead(obs)
            })
            .collect()
    }

    /// Whether observation `obs` is constant on the training data.
    pub fn is_dead(&self, obs: usize) -> bool {
        self.sigma[obs] == 0.0
    }

    /// The standardized value of observation `obs`.
    pub fn apply(&self, obs: usize, raw: f64) -> f64 {
        if self.sigma[obs] == 0.0 {
            0.0
        } else {
            (raw - self.mean[obs]) / self.sigma[obs]
        }
    }
}
