//! The paper's seven feature families (§IV-A) as observation functions g(x), and the
//! label-conditioned features f = I(labels)·g(x) they make.
//!
//! Choices where the text is open, written down here and in the README:
//! - vel(j) in the velocity and threshold families is the **speed** |vel(j)| (mm/s): the
//!   seeker's tell is that it stops, whatever the direction.
//! - The chasing feature for robot k uses only **the closest other robot** j, as the text says
//!   ("whether robot k appears to be chasing the closest other robot j"), and the formula as
//!   printed, (pos(j) − pos(k))ᵀ vel(k), unnormalized (mm²/s).
//! - Velocity correlations vel(j)ᵀvel(k) are over the three unordered pairs j < k.
//! - Distance thresholds use the three unordered pairs (a, b), a < b, 17 thresholds
//!   200–1000 mm, both ≤ and >, each conditioned on the label pair (y_{t−1}, y_t).
//! - vel(j) is the difference of two adjacent positions over their time step; it is 0 at the
//!   first frame of a recording.
//!
//! That gives 3 + 9 + 36 + 9 + 9 + 9 + 180 + 918 = 1,173 features, one short of the paper's
//! 1,174.
//!
//! [`Layout::Extended`] adds 162 causal functions of the track history after the paper's 185
//! (whose ids do not change), each conditioned on the current label: the EKF's velocity in
//! place of differencing (speeds, correlations, chasing), mean speeds and net displacements
//! over 5, 15, 30 and 60 frames, the paper's 20 speed thresholds on the EKF speed and on the
//! 30-frame mean speed, and per pair the frames since the two were last within 300 mm and which
//! of them has walked farther from that spot, and per robot the frames it has been still
//! (EKF speed below 50 mm/s). 1,659 features in all.

use serde::{Deserialize, Serialize};

/// Speed thresholds of the velocity-threshold family, mm/s: 5, 10, …, 100.
pub const SPEED_THRESHOLDS: usize = 20;
pub fn speed_threshold_mm_s(index: usize) -> f64 {
    5.0 * (index + 1) as f64
}

/// Distance thresholds of the distance-threshold family, mm: 200, 250, …, 1000.
pub const DISTANCE_THRESHOLDS: usize = 17;
pub fn distance_threshold_mm(index: usize) -> f64 {
    200.0 + 50.0 * index as f64
}

/// Windows of the extended catalog's smoothed quantities, frames (at 60 Hz: 1/12 s to 1 s).
pub const WINDOWS: [usize; 4] = [5, 15, 30, 60];
/// The window whose mean speed gets the paper's speed thresholds (index into [`WINDOWS`]).
pub const SMOOTHED_WINDOW: u8 = 2;
/// The paper's game: three robots, and one CRF label per robot (label i = "robot i is
/// seeker"). The paper's catalog reads the first three slots of a frame, whatever else it
/// carries.
pub const PAPER_ROBOTS: usize = 3;
pub const PAPER_LABELS: usize = PAPER_ROBOTS;

/// Two robots this close have met (a tag happens at 240 mm; tracking noise is tens of mm).
pub const CLOSE_APPROACH_MM: f64 = 300.0;
/// A robot whose EKF speed is below this is still, mm/s.
pub const STILL_MM_S: f64 = 50.0;
/// Frame counters (since a close approach, still for) stop here: 10 s at 60 Hz.
pub const MAX_COUNT_FRAMES: u32 = 600;

/// The unordered robot pairs, in the order distances and correlations use.
pub const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// The paper's families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Intercept,
    Transition,
    Raw,
    Velocity,
    Chasing,
    VelocityCorrelation,
    VelocityThreshold,
    DistanceThreshold,
    /// Extended catalog: the EKF's velocity in place of differencing.
    EkfVelocity,
    /// Extended catalog: speeds and displacements over windows.
    Smoothed,
    /// Extended catalog: the speed thresholds on the EKF's and the windowed speed.
    SmoothedThreshold,
    /// Extended catalog: frames since a pair met, who walked away, frames still.
    Events,
}

impl Family {
    pub const ALL: [Family; 8] = [
        Family::Intercept,
        Family::Transition,
        Family::Raw,
        Family::Velocity,
        Family::Chasing,
        Family::VelocityCorrelation,
        Family::VelocityThreshold,
        Family::DistanceThreshold,
    ];

    /// The paper's families, then the extended catalog's.
    pub const EVERY: [Family; 12] = [
        Family::Intercept,
        Family::Transition,
        Family::Raw,
        Family::Velocity,
        Family::Chasing,
        Family::VelocityCorrelation,
        Family::VelocityThreshold,
        Family::DistanceThreshold,
        Family::EkfVelocity,
        Family::Smoothed,
        Family::SmoothedThreshold,
        Family::Events,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Family::EkfVelocity => "ekf_velocity",
            Family::Smoothed => "smoothed",
            Family::SmoothedThreshold => "smoothed_threshold",
            Family::Events => "events",
            Family::Intercept => "intercept",
            Family::Transition => "transition",
            Family::Raw => "raw",
            Family::Velocity => "velocity",
            Family::Chasing => "chasing",
            Family::VelocityCorrelation => "velocity_correlation",
            Family::VelocityThreshold => "velocity_threshold",
            Family::DistanceThreshold => "distance_threshold",
        }
    }
}

/// What an observation function computes from the frame (and the one before it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ObsKind {
    /// 1: the intercept (state) or the transition (pair).
    Constant,
    /// x (axis 0) or y (axis 1) of a robot, mm.
    Coord { robot: u8, axis: u8 },
    /// Its square, mm².
    CoordSquared { robot: u8, axis: u8 },
    /// |vel(robot)|, mm/s.
    Speed { robot: u8 },
    /// (pos(j) − pos(k))ᵀ vel(k) with j the robot closest to k, mm²/s.
    Chase { robot: u8 },
    /// vel(a)ᵀ vel(b) for pair index p of [`PAIRS`], mm²/s².
    VelCorr { pair: u8 },
    /// I(|vel(robot)| ≤ [`speed_threshold_mm_s`]\(index)).
    SpeedAtMost { robot: u8, index: u8 },
    /// I(|pos(a) − pos(b)|² ≤ k²), k = [`distance_threshold_mm`]\(index).
    DistanceAtMost { pair: u8, index: u8 },
    /// I(|pos(a) − pos(b)|² > k²).
    DistanceAbove { pair: u8, index: u8 },
    // The extended catalog: causal functions of the track history.
    /// |EKF velocity(robot)|, mm/s.
    EkfSpeed { robot: u8 },
    /// I(|EKF velocity(robot)| ≤ [`speed_threshold_mm_s`]\(index)).
    EkfSpeedAtMost { robot: u8, index: u8 },
    /// EKF vel(a)ᵀ vel(b) for pair index p, mm²/s².
    EkfVelCorr { pair: u8 },
    /// (pos(j) − pos(k))ᵀ EKF vel(k), j the robot closest to k, mm²/s.
    EkfChase { robot: u8 },
    /// Mean differenced speed over the last [`WINDOWS`]\[window\] frames, mm/s.
    MeanSpeed { robot: u8, window: u8 },
    /// I(mean speed over [`WINDOWS`]\[[`SMOOTHED_WINDOW`]\] ≤ [`speed_threshold_mm_s`]\(index)).
    MeanSpeedAtMost { robot: u8, index: u8 },
    /// Net displacement over the last [`WINDOWS`]\[window\] frames, mm.
    Displacement { robot: u8, window: u8 },
    /// Frames since pair p was last within [`CLOSE_APPROACH_MM`] (at most [`MAX_COUNT_FRAMES`]).
    FramesSinceClose { pair: u8 },
    /// For pair (a, b): |pos(a) − m| − |pos(b) − m|, m their midpoint when last close, mm:
    /// which of the two walked away.
    MovedAway { pair: u8 },
    /// Frames the robot's EKF speed has stayed below [`STILL_MM_S`] (at most [`MAX_COUNT_FRAMES`]).
    FramesStill { robot: u8 },
}

impl ObsKind {
    pub fn family(self, conditioning: Conditioning) -> Family {
        match self {
            ObsKind::Constant => match conditioning {
                Conditioning::State => Family::Intercept,
                Conditioning::Pair => Family::Transition,
            },
            ObsKind::Coord { .. } | ObsKind::CoordSquared { .. } => Family::Raw,
            ObsKind::Speed { .. } => Family::Velocity,
            ObsKind::Chase { .. } => Family::Chasing,
            ObsKind::VelCorr { .. } => Family::VelocityCorrelation,
            ObsKind::SpeedAtMost { .. } => Family::VelocityThreshold,
            ObsKind::DistanceAtMost { .. } | ObsKind::DistanceAbove { .. } => {
                Family::DistanceThreshold
            }
            ObsKind::EkfSpeed { .. } | ObsKind::EkfVelCorr { .. } | ObsKind::EkfChase { .. } => {
                Family::EkfVelocity
            }
            ObsKind::MeanSpeed { .. } | ObsKind::Displacement { .. } => Family::Smoothed,
            ObsKind::EkfSpeedAtMost { .. } | ObsKind::MeanSpeedAtMost { .. } => {
                Family::SmoothedThreshold
            }
            ObsKind::FramesSinceClose { .. }
            | ObsKind::MovedAway { .. }
            | ObsKind::FramesStill { .. } => Family::Events,
        }
    }

    /// A stable, readable name.
    pub fn name(self, conditioning: Conditioning) -> String {
        let axis = |a: u8| if a == 0 { 'x' } else { 'y' };
        let pair = |p: u8| {
            let (a, b) = PAIRS[p as usize];
            format!("{a}{b}")
        };
        match self {
            ObsKind::Constant => match conditioning {
                Conditioning::State => "intercept".to_string(),
                Conditioning::Pair => "transition".to_string(),
            },
            ObsKind::Coord { robot, axis: a } => format!("{}{robot}", axis(a)),
            ObsKind::CoordSquared { robot, axis: a } => format!("{}{robot}^2", axis(a)),
            ObsKind::Speed { robot } => format!("speed{robot}"),
            ObsKind::Chase { robot } => format!("chase{robot}"),
            ObsKind::VelCorr { pair: p } => format!("velcorr{}", pair(p)),
            ObsKind::SpeedAtMost { robot, index } => {
                format!("speed{robot}<={}", speed_threshold_mm_s(index as usize))
            }
            ObsKind::DistanceAtMost { pair: p, index } => {
                format!("dist{}<={}", pair(p), distance_threshold_mm(index as usize))
            }
            ObsKind::DistanceAbove { pair: p, index } => {
                format!("dist{}>{}", pair(p), distance_threshold_mm(index as usize))
            }
            ObsKind::EkfSpeed { robot } => format!("ekf_speed{robot}"),
            ObsKind::EkfSpeedAtMost { robot, index } => {
                format!("ekf_speed{robot}<={}", speed_threshold_mm_s(index as usize))
            }
            ObsKind::EkfVelCorr { pair: p } => format!("ekf_velcorr{}", pair(p)),
            ObsKind::EkfChase { robot } => format!("ekf_chase{robot}"),
            ObsKind::MeanSpeed { robot, window } => {
                format!("mean_speed{robot}_w{}", WINDOWS[window as usize])
            }
            ObsKind::MeanSpeedAtMost { robot, index } => format!(
                "mean_speed{robot}_w{}<={}",
                WINDOWS[SMOOTHED_WINDOW as usize],
                speed_threshold_mm_s(index as usize)
            ),
            ObsKind::Displacement { robot, window } => {
                format!("displacement{robot}_w{}", WINDOWS[window as usize])
            }
            ObsKind::FramesSinceClose { pair: p } => format!("since_close{}", pair(p)),
            ObsKind::MovedAway { pair: p } => format!("moved_away{}", pair(p)),
            ObsKind::FramesStill { robot } => format!("still{robot}"),
        }
    }

    /// Indicator functions: standardized by their firing rate.
    pub fn is_indicator(self) -> bool {
        matches!(
            self,
            ObsKind::SpeedAtMost { .. }
                | ObsKind::DistanceAtMost { .. }
                | ObsKind::DistanceAbove { .. }
                | ObsKind::EkfSpeedAtMost { .. }
                | ObsKind::MeanSpeedAtMost { .. }
        )
    }
}

/// Which labels a feature is conditioned on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Conditioning {
    /// I(y_t = i): one feature per label.
    State,
    /// I(y_{t−1} = i) I(y_t = j): one feature per label pair.
    Pair,
}

impl Conditioning {
    pub fn features(self) -> usize {
        match self {
            Conditioning::State => PAPER_LABELS,
            Conditioning::Pair => PAPER_LABELS * PAPER_LABELS,
        }
    }
}

/// An attribute name as CRFsuite's data format writes it: ':' and '\\' escaped with a
/// backslash (a bare ':' would start the attribute's value).
pub fn crfsuite_attribute(name: &str) -> String {
    name.replace('\\', "\\\\").replace(':', "\\:")
}

/// Which features a model has: the paper's, or the state-only set CRFsuite can express.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// The paper's 1,173: distance thresholds conditioned on the label pair.
    #[default]
    Full,
    /// Every observation function conditioned on the current label only, plus transitions:
    /// what CRFsuite and sklearn-crfsuite can train (their attributes × labels).
    StateOnly,
    /// The paper's 1,173, then the extended catalog's causal functions of the track history
    /// (EKF velocity, window means and displacements, thresholds on the smoothed speeds, close
    /// approaches, stillness), each conditioned on the current label.
    Extended,
}

impl Layout {
    pub fn name(self) -> &'static str {
        match self {
            Layout::Full => "full",
            Layout::StateOnly => "state_only",
            Layout::Extended => "extended",
        }
    }
}

impl std::str::FromStr for Layout {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        [Layout::Full, Layout::StateOnly, Layout::Extended]
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| {
                format!("unknown feature catalog {s:?}: expected \"full\", \"state_only\" or \"extended\"")
            })
    }
}

/// One observation function of a layout, with its conditioning and where its features start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Observation {
    pub kind: ObsKind,
    pub conditioning: Conditioning,
    /// Id of its first feature; the others follow (label i, or label pair (i, j) as 3i + j).
    pub first_feature: usize,
}

/// All observation functions and features of a layout, in a fixed order: feature ids and
/// names are stable for a given [`CATALOG_VERSION`].
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSpace {
    pub layout: Layout,
    observations: Vec<Observation>,
    features: usize,
}

/// Bumped whenever an observation function is added, removed, reordered or redefined: a model
/// records it and is refused by a build whose catalog differs.
pub const CATALOG_VERSION: u32 = 1;

impl FeatureSpace {
    pub fn new(layout: Layout) -> Self {
        let mut kinds: Vec<(ObsKind, Conditioning)> = Vec::new();
        let pair_conditioned = match layout {
            Layout::Full | Layout::Extended => Conditioning::Pair,
            Layout::StateOnly => Conditioning::State,
        };
        kinds.push((ObsKind::Constant, Conditioning::State));
        for axis in 0..2 {
            for robot in 0..PAPER_ROBOTS as u8 {
                kinds.push((ObsKind::Coord { robot, axis }, Conditioning::State));
            }
        }
        for axis in 0..2 {
            for robot in 0..PAPER_ROBOTS as u8 {
                kinds.push((ObsKind::CoordSquared { robot, axis }, Conditioning::State));
            }
        }
        for robot in 0..PAPER_ROBOTS as u8 {
            kinds.push((ObsKind::Speed { robot }, Conditioning::State));
        }
        for robot in 0..PAPER_ROBOTS as u8 {
            kinds.push((ObsKind::Chase { robot }, Conditioning::State));
        }
        for pair in 0..PAIRS.len() as u8 {
            kinds.push((ObsKind::VelCorr { pair }, Conditioning::State));
        }
        for robot in 0..PAPER_ROBOTS as u8 {
            for index in 0..SPEED_THRESHOLDS as u8 {
                kinds.push((ObsKind::SpeedAtMost { robot, index }, Conditioning::State));
            }
        }
        kinds.push((ObsKind::Constant, Conditioning::Pair));
        for pair in 0..PAIRS.len() as u8 {
            for index in 0..DISTANCE_THRESHOLDS as u8 {
                kinds.push((ObsKind::DistanceAtMost { pair, index }, pair_conditioned));
            }
            for index in 0..DISTANCE_THRESHOLDS as u8 {
                kinds.push((ObsKind::DistanceAbove { pair, index }, pair_conditioned));
            }
        }
        if layout == Layout::Extended {
            kinds.extend(
                extended_kinds()
                    .into_iter()
                    .map(|k| (k, Conditioning::State)),
            );
        }
        let mut first_feature = 0;
        let observations = kinds
            .into_iter()
            .map(|(kind, conditioning)| {
                let o = Observation {
                    kind,
                    conditioning,
                    first_feature,
                };
                first_feature += conditioning.features();
                o
            })
            .collect();
        Self {
            layout,
            observations,
            features: first_feature,
        }
    }

    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    pub fn num_features(&self) -> usize {
        self.features
    }

    /// The observation function a feature belongs to, and which of its features it is.
    pub fn feature(&self, id: usize) -> Option<(usize, usize)> {
        if id >= self.features {
            return None;
        }
        let obs = self
            .observations
            .partition_point(|o| o.first_feature <= id)
            .checked_sub(1)?;
        Some((obs, id - self.observations[obs].first_feature))
    }

    /// A feature's readable name: `obs[y=i]` or `obs[y'=i,y=j]`.
    pub fn feature_name(&self, id: usize) -> String {
        let Some((obs, k)) = self.feature(id) else {
            return format!("<no feature {id}>");
        };
        let o = &self.observations[obs];
        match o.conditioning {
            Conditioning::State => format!("{}[y={k}]", o.kind.name(o.conditioning)),
            Conditioning::Pair => format!(
                "{}[y'={},y={}]",
                o.kind.name(o.conditioning),
                k / PAPER_LABELS,
                k % PAPER_LABELS
            ),
        }
    }

    pub fn feature_family(&self, id: usize) -> Option<Family> {
        let (obs, _) = self.feature(id)?;
        let o = &self.observations[obs];
        Some(o.kind.family(o.conditioning))
    }

    /// Features per family, in [`Family::EVERY`] order; the extended families only for a
    /// space that has them.
    pub fn family_counts(&self) -> Vec<(Family, usize)> {
        let families: &[Family] = match self.layout {
            Layout::Extended => &Family::EVERY,
            _ => &Family::ALL,
        };
        families
            .iter()
            .map(|&f| {
                let n = self
                    .observations
                    .iter()
                    .filter(|o| o.kind.family(o.conditioning) == f)
                    .map(|o| o.conditioning.features())
                    .sum();
                (f, n)
            })
            .collect()
    }

    /// Pairs of features (d > k, d ≤ k) of the same robot pair, threshold and labels. Once
    /// standardized the two are exact negatives of each other (I(d > k) = 1 − I(d ≤ k)), so a
    /// weight on the first can move to the second, negated, without changing any prediction,
    /// and |a| + |b| ≥ |a − b| says the ℓ1 penalty never grows by it.
    pub fn negated_pairs(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for above in &self.observations {
            let ObsKind::DistanceAbove { pair, index } = above.kind else {
                continue;
            };
            let twin = self.observations.iter().find(|o| {
                o.kind == ObsKind::DistanceAtMost { pair, index }
                    && o.conditioning == above.conditioning
            });
            if let Some(at_most) = twin {
                for k in 0..above.conditioning.features() {
                    out.push((above.first_feature + k, at_most.first_feature + k));
                }
            }
        }
        out
    }

    /// A fingerprint of the whole catalog (names and conditioning, in order): what a model
    /// file checks against the build that loads it.
    pub fn fingerprint(&self) -> u64 {
        // FNV-1a: stable across builds and platforms, unlike std's hasher.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(&CATALOG_VERSION.to_le_bytes());
        eat(self.layout.name().as_bytes());
        for o in &self.observations {
            eat(o.kind.name(o.conditioning).as_bytes());
            eat(&[o.conditioning as u8]);
        }
        h
    }
}

/// The extended catalog's functions, in their fixed order.
fn extended_kinds() -> Vec<ObsKind> {
    let robots = 0..PAPER_ROBOTS as u8;
    let pairs = 0..PAIRS.len() as u8;
    let mut kinds = Vec::new();
    kinds.extend(robots.clone().map(|robot| ObsKind::EkfSpeed { robot }));
    kinds.extend(pairs.clone().map(|pair| ObsKind::EkfVelCorr { pair }));
    kinds.extend(robots.clone().map(|robot| ObsKind::EkfChase { robot }));
    for robot in robots.clone() {
        for window in 0..WINDOWS.len() as u8 {
            kinds.push(ObsKind::MeanSpeed { robot, window });
        }
    }
    for robot in robots.clone() {
        for window in 0..WINDOWS.len() as u8 {
            kinds.push(ObsKind::Displacement { robot, window });
        }
    }
    for robot in robots.clone() {
        for index in 0..SPEED_THRESHOLDS as u8 {
            kinds.push(ObsKind::EkfSpeedAtMost { robot, index });
        }
    }
    for robot in robots.clone() {
        for index in 0..SPEED_THRESHOLDS as u8 {
            kinds.push(ObsKind::MeanSpeedAtMost { robot, index });
        }
    }
    kinds.extend(pairs.clone().map(|pair| ObsKind::FramesSinceClose { pair }));
    kinds.extend(pairs.map(|pair| ObsKind::MovedAway { pair }));
    kinds.extend(robots.map(|robot| ObsKind::FramesStill { robot }));
    kinds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_full_layout_has_1173_features_in_the_papers_families() {
        let space = FeatureSpace::new(Layout::Full);
        assert_eq!(space.num_features(), 1173);
        let counts: Vec<usize> = space.family_counts().iter().map(|c| c.1).collect();
        // intercept, transition, raw, velocity, chasing, correlation, speed thr., distance thr.
        assert_eq!(counts, [3, 9, 36, 9, 9, 9, 180, 918]);
        assert_eq!(space.observations().len(), 185);
    }

    #[test]
    fn the_state_only_layout_conditions_distances_on_the_current_label() {
        let space = FeatureSpace::new(Layout::StateOnly);
        assert_eq!(space.num_features(), 184 * 3 + 9);
        assert_ne!(
            space.fingerprint(),
            FeatureSpace::new(Layout::Full).fingerprint()
        );
    }

    #[test]
    fn the_extended_layout_adds_the_history_functions_after_the_papers() {
        let paper = FeatureSpace::new(Layout::Full);
        let extended = FeatureSpace::new(Layout::Extended);
        assert_eq!(extended.observations().len(), 185 + 162);
        assert_eq!(extended.num_features(), 1173 + 162 * 3);
        // The paper's functions keep their ids, so a paper feature names the same thing.
        for (a, b) in paper.observations().iter().zip(extended.observations()) {
            assert_eq!(a, b);
        }
        let names: std::collections::HashSet<String> = (0..extended.num_features())
            .map(|i| extended.feature_name(i))
            .collect();
        assert_eq!(names.len(), extended.num_features(), "names are unique");
        let counts: Vec<usize> = extended.family_counts().iter().map(|c| c.1).collect();
        assert_eq!(counts, [3, 9, 36, 9, 9, 9, 180, 918, 27, 72, 360, 27]);
        assert_ne!(extended.fingerprint(), paper.fingerprint());
    }

    #[test]
    fn every_above_feature_has_its_at_most_twin() {
        let space = FeatureSpace::new(Layout::Full);
        let pairs = space.negated_pairs();
        assert_eq!(pairs.len(), 3 * 17 * 9);
        let (a, b) = pairs[10];
        assert_eq!(
            space.feature_name(a).replace('>', "<="),
            space.feature_name(b)
        );
    }

    #[test]
    fn feature_ids_map_to_names_and_back() {
        let space = FeatureSpace::new(Layout::Full);
        assert_eq!(space.feature_name(0), "intercept[y=0]");
        assert_eq!(space.feature_name(2), "intercept[y=2]");
        assert_eq!(space.feature_name(3), "x0[y=0]");
        let names: std::collections::HashSet<String> = (0..space.num_features())
            .map(|i| space.feature_name(i))
            .collect();
        assert_eq!(names.len(), space.num_features(), "names are unique");
        let transition = space
            .observations()
            .iter()
            .position(|o| o.conditioning == Conditioning::Pair)
            .unwrap();
        let first = space.observations()[transition].first_feature;
        assert_eq!(space.feature_name(first + 5), "transition[y'=1,y=2]");
        assert_eq!(
            space.feature_name(space.num_features() - 1),
            "dist12>1000[y'=2,y=2]"
        );
        assert_eq!(space.feature(space.num_features()), None);
    }
}
