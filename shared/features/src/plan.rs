//! Which observation functions to compute, and computing just those, frame after frame.
//!
//! A model's plan lists the observation functions at least one of its non-zero weights uses;
//! the others, and the geometry only they need, are never computed. That saving is what the
//! live benchmarks measure.

use seeker_frames::{FeatureFrame, MAX_OBSERVATIONS, TrackFrame};

use crate::catalog::{FeatureSpace, ObsKind};
use crate::compute::{Geometry, History, Needs, Previous};

/// An ordered list of observation functions of a feature space.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationPlan {
    /// Indices into [`FeatureSpace::observations`], ascending.
    obs: Vec<usize>,
    kinds: Vec<ObsKind>,
    needs: Needs,
    id: u64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("observation {index} does not exist: the feature space has {len}")]
    NoSuchObservation { index: usize, len: usize },
    #[error("a plan of {found} observation functions does not fit a FeatureFrame (at most {max})")]
    TooMany { found: usize, max: usize },
}

impl ObservationPlan {
    /// Every observation function of the space.
    pub fn full(space: &FeatureSpace) -> Self {
        Self::new(space, (0..space.observations().len()).collect()).expect("all indices exist")
    }

    /// The given observation functions (any order, duplicates ignored).
    pub fn new(space: &FeatureSpace, obs: Vec<usize>) -> Result<Self, PlanError> {
        Self::with_needs(space, obs, Needs::NONE)
    }

    /// The given functions, computing `extra` parts besides theirs: how the cost bench
    /// measures a part alone.
    pub fn with_needs(
        space: &FeatureSpace,
        mut obs: Vec<usize>,
        extra: Needs,
    ) -> Result<Self, PlanError> {
        obs.sort_unstable();
        obs.dedup();
        let all = space.observations();
        if let Some(&bad) = obs.iter().find(|&&i| i >= all.len()) {
            return Err(PlanError::NoSuchObservation {
                index: bad,
                len: all.len(),
            });
        }
        if obs.len() > MAX_OBSERVATIONS {
            return Err(PlanError::TooMany {
                found: obs.len(),
                max: MAX_OBSERVATIONS,
            });
        }
        let kinds: Vec<ObsKind> = obs.iter().map(|&i| all[i].kind).collect();
        let needs = kinds.iter().fold(extra, |n, &k| n.union(Needs::of(k)));
        // FNV-1a of the space's fingerprint and the indices.
        let mut id = 0xcbf2_9ce4_8422_2325u64 ^ space.fingerprint();
        for &i in &obs {
            for b in (i as u32).to_le_bytes() {
                id ^= u64::from(b);
                id = id.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        Ok(Self {
            obs,
            kinds,
            needs,
            id,
        })
    }

    pub fn observations(&self) -> &[usize] {
        &self.obs
    }

    pub fn len(&self) -> usize {
        self.obs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }

    pub fn needs(&self) -> Needs {
        self.needs
    }

    /// Identifies the plan: a [`FeatureFrame`] of another plan is refused by the classifier.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Position of observation `obs` in the plan's values, if it is in the plan.
    pub fn position(&self, obs: usize) -> Option<usize> {
        self.obs.binary_search(&obs).ok()
    }

    /// The plan's values for `frame` (given the frame before it, and the history before
    /// that, which takes the frame in) into `out[..self.len()]`; `g` is the geometry buffer.
    pub fn evaluate(
        &self,
        frame: &TrackFrame,
        prev: Option<&Previous>,
        history: &mut History,
        g: &mut Geometry,
        out: &mut [f64],
    ) {
        g.observe_into(frame, prev, history, self.needs);
        for (slot, &kind) in out.iter_mut().zip(&self.kinds) {
            *slot = g.value(kind);
        }
    }
}

/// Runs a plan over a stream of frames: the feature server's per-frame function.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    plan: ObservationPlan,
    prev: Option<Previous>,
    history: History,
    geometry: Geometry,
}

impl FeatureExtractor {
    pub fn new(plan: ObservationPlan) -> Self {
        Self {
            plan,
            prev: None,
            history: History::default(),
            geometry: Geometry::default(),
        }
    }

    pub fn plan(&self) -> &ObservationPlan {
        &self.plan
    }

    /// Forgets the previous frame and the history (a new recording: velocities restart at 0,
    /// windows start empty). A gap longer than
    /// [`HISTORY_GAP_S`](crate::compute::HISTORY_GAP_S) resets the history by itself.
    pub fn reset(&mut self) {
        self.prev = None;
        self.history.reset();
    }

    /// This frame's values into `values[..plan.len()]`, and the frame kept as the previous
    /// one: the work the feature server times and the cost table counts.
    pub fn compute(&mut self, frame: &TrackFrame, values: &mut [f64]) {
        self.plan.evaluate(
            frame,
            self.prev.as_ref(),
            &mut self.history,
            &mut self.geometry,
            &mut values[..self.plan.len()],
        );
        self.prev = Some(Previous::of(frame));
    }

    /// Fills `out` with this frame's values, header, time and stage stamps; returns the
    /// nanoseconds spent computing the values.
    pub fn process(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) -> u64 {
        let start = std::time::Instant::now();
        self.compute(frame, &mut out.values);
        let ns = start.elapsed().as_nanos() as u64;
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.compute_ns = ns;
        out.plan_id = self.plan.id();
        out.num_values = self.plan.len() as u32;
        out.functions = out.num_values;
        out.agent.agents = 0;
        out.agent.present = 0;
        out.stamps = frame.stamps;
        ns
    }
}

/// Every observation function of a layout but the constants, in catalog order, computed frame
/// by frame by the feature server's extractor: the columns of `seeker export --features` and
/// of Python's `seeker.features`.
#[derive(Debug, Clone)]
pub struct AllObservations {
    names: Vec<String>,
    extractor: FeatureExtractor,
    values: Vec<f64>,
}

impl AllObservations {
    pub fn new(layout: crate::catalog::Layout) -> Result<Self, PlanError> {
        let space = FeatureSpace::new(layout);
        let obs: Vec<usize> = (0..space.observations().len())
            .filter(|&o| space.observations()[o].kind != ObsKind::Constant)
            .collect();
        let names = obs
            .iter()
            .map(|&o| {
                let ob = &space.observations()[o];
                ob.kind.name(ob.conditioning)
            })
            .collect();
        let plan = ObservationPlan::new(&space, obs)?;
        Ok(Self {
            names,
            values: vec![0.0; plan.len()],
            extractor: FeatureExtractor::new(plan),
        })
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// This frame's values, one per name; the frame is kept as the previous one.
    pub fn values(&mut self, frame: &TrackFrame) -> &[f64] {
        self.extractor.compute(frame, &mut self.values);
        &self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::Layout;

    #[test]
    fn a_plan_without_velocity_features_needs_no_previous_frame() {
        let space = FeatureSpace::new(Layout::Full);
        let coords: Vec<usize> = space
            .observations()
            .iter()
            .enumerate()
            .filter(|(_, o)| matches!(o.kind, ObsKind::Coord { .. }))
            .map(|(i, _)| i)
            .collect();
        let plan = ObservationPlan::new(&space, coords).unwrap();
        assert_eq!(plan.len(), 6);
        assert_eq!(plan.needs(), Needs::default());
        let paper =
            Needs::of_part(crate::Part::Velocity).union(Needs::of_part(crate::Part::Distance));
        assert_eq!(ObservationPlan::full(&space).needs(), paper);
        let extended = FeatureSpace::new(Layout::Extended);
        assert_eq!(ObservationPlan::full(&extended).needs(), Needs::ALL);
        assert_ne!(plan.id(), ObservationPlan::full(&space).id());
    }

    #[test]
    fn out_of_range_plans_are_refused() {
        let space = FeatureSpace::new(Layout::Full);
        assert!(matches!(
            ObservationPlan::new(&space, vec![3, 999]),
            Err(PlanError::NoSuchObservation { index: 999, .. })
        ));
    }
}
