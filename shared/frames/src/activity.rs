//! Every agent's activity at one instant, with the agent it concerns: the per-agent labels of
//! a dataset (the truth) beside its [`TrackFrame`](crate::TrackFrame)s. It travels on its own
//! channel, so a recording without it reads as before.

use bytemuck::{Pod, Zeroable};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::validate::{FrameError, check_count, check_finite};
use crate::{Header, LABEL_NONE, LABEL_UNKNOWN, LabelFrame, MAX_AGENTS, StageStamps};

/// Classes an activity vocabulary may have: a byte's values less none and unknown.
pub const MAX_ACTIVITY_CLASSES: usize = LABEL_NONE as usize;

/// Slot i's activity and target, for i < `num_agents`. The classes' names are the recording's
/// (its metadata's `activity_classes`, in class order).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.ActivityFrame.v1")]
pub struct ActivityFrame {
    pub header: Header,
    /// Vision clock, seconds: the TrackFrame's instant.
    pub t_frame: f64,
    /// Slots described, as the TrackFrame's.
    pub num_agents: u32,
    /// Classes of the vocabulary.
    pub num_classes: u32,
    /// Slot i's class, below `num_classes`, or [`LABEL_UNKNOWN`].
    pub activity: [u8; MAX_AGENTS],
    /// The slot slot i's activity concerns (whom it marks, to whom it passes), or
    /// [`LABEL_NONE`].
    pub target: [u8; MAX_AGENTS],
    pub stamps: StageStamps,
}

impl ActivityFrame {
    /// A frame of `num_agents` slots, every activity unknown and no target.
    pub fn unknown(header: Header, t_frame: f64, num_agents: usize, num_classes: usize) -> Self {
        Self {
            header,
            t_frame,
            num_agents: num_agents.min(MAX_AGENTS) as u32,
            num_classes: num_classes.min(MAX_ACTIVITY_CLASSES) as u32,
            activity: [LABEL_UNKNOWN; MAX_AGENTS],
            target: [LABEL_NONE; MAX_AGENTS],
            stamps: StageStamps::default(),
        }
    }

    /// Slot i's class, where known.
    pub fn activity_of(&self, i: usize) -> Option<usize> {
        let a = *self.activity.get(i)?;
        (i < self.num_agents as usize && a != LABEL_UNKNOWN).then_some(a as usize)
    }

    /// The slot slot i's activity concerns, where it has one.
    pub fn target_of(&self, i: usize) -> Option<usize> {
        let t = *self.target.get(i)?;
        (i < self.num_agents as usize && t != LABEL_NONE).then_some(t as usize)
    }
}

/// Row quantities of an activity space a live frame carries per agent.
pub const MAX_ACTIVITY_ROWS: usize = 96;
/// Pair quantities a live frame carries per ordered pair of agents.
pub const MAX_ACTIVITY_PAIRS: usize = 24;
/// Classes a live activity label carries marginals of.
pub const MAX_LIVE_CLASSES: usize = 16;

/// The activity model's features of one frame, the feature server's output for it: for each
/// agent, how many of each row quantity's threshold features fire (a quantity's features fire
/// as a prefix of its ladder, so a count says which), and the same for each ordered pair's
/// quantities. Only the model's selected quantities are measured; the others stay 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.ActivityFeatureFrame.v1")]
pub struct ActivityFeatureFrame {
    pub header: Header,
    pub t_frame: f64,
    /// Nanoseconds the feature server spent measuring.
    pub compute_ns: u64,
    /// The activity space's fingerprint: which quantities, in which order, on which ladders.
    pub space_id: u64,
    /// Slots described, as the TrackFrame's.
    pub num_agents: u32,
    /// Bit i: slot i is present (an absent agent has no features and no answer).
    pub present: u32,
    /// Row quantities of the space (the stride of `rows`' agents is [`MAX_ACTIVITY_ROWS`]).
    pub num_rows: u32,
    /// Pair quantities of the space.
    pub num_pairs: u32,
    /// Quantities measured for this frame (the selected rows, and the selected pairs' per pair).
    pub functions: u32,
    pub _reserved: u32,
    /// `rows[i·MAX_ACTIVITY_ROWS + q]`: agent i's count of quantity q.
    pub rows: [u8; MAX_AGENTS * MAX_ACTIVITY_ROWS],
    /// `pairs[(i·MAX_AGENTS + j)·MAX_ACTIVITY_PAIRS + q]`: what agent j is to agent i.
    pub pairs: [u8; MAX_AGENTS * MAX_AGENTS * MAX_ACTIVITY_PAIRS],
    pub stamps: StageStamps,
}

impl ActivityFeatureFrame {
    pub fn present(&self, i: usize) -> bool {
        i < (self.num_agents as usize).min(MAX_AGENTS) && self.present >> i & 1 == 1
    }

    /// Agent i's row of counts, one per row quantity of the space.
    pub fn row(&self, i: usize) -> &[u8] {
        let at = i * MAX_ACTIVITY_ROWS;
        &self.rows[at..at + (self.num_rows as usize).min(MAX_ACTIVITY_ROWS)]
    }

    pub fn row_mut(&mut self, i: usize) -> &mut [u8] {
        let at = i * MAX_ACTIVITY_ROWS;
        &mut self.rows[at..at + (self.num_rows as usize).min(MAX_ACTIVITY_ROWS)]
    }

    /// What agent j is to agent i, one count per pair quantity.
    pub fn pair(&self, i: usize, j: usize) -> &[u8] {
        let at = (i * MAX_AGENTS + j) * MAX_ACTIVITY_PAIRS;
        &self.pairs[at..at + (self.num_pairs as usize).min(MAX_ACTIVITY_PAIRS)]
    }

    pub fn pair_mut(&mut self, i: usize, j: usize) -> &mut [u8] {
        let at = (i * MAX_AGENTS + j) * MAX_ACTIVITY_PAIRS;
        &mut self.pairs[at..at + (self.num_pairs as usize).min(MAX_ACTIVITY_PAIRS)]
    }

    /// Agent i's count of row quantity q: one store, for a feature server that measures
    /// quantity by quantity.
    #[inline]
    pub fn set_row(&mut self, i: usize, q: usize, count: u8) {
        debug_assert!(i < MAX_AGENTS && q < MAX_ACTIVITY_ROWS);
        self.rows[i * MAX_ACTIVITY_ROWS + q] = count;
    }

    /// Pair quantity q's count of what agent j is to agent i: one store, for a feature server
    /// that measures quantity by quantity.
    #[inline]
    pub fn set_pair(&mut self, i: usize, j: usize, q: usize, count: u8) {
        debug_assert!(i < MAX_AGENTS && j < MAX_AGENTS && q < MAX_ACTIVITY_PAIRS);
        self.pairs[(i * MAX_AGENTS + j) * MAX_ACTIVITY_PAIRS + q] = count;
    }
}

/// Every agent's activity as the classifier decided it, live: per agent the class marginals
/// P(class | the frames so far), the class decided, and the agent it concerns.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.ActivityLabelFrame.v1")]
pub struct ActivityLabelFrame {
    pub header: Header,
    pub t_frame: f64,
    /// Nanoseconds the feature server spent on this frame (copied for the report).
    pub feature_compute_ns: u64,
    /// Quantities the feature server measured for this frame.
    pub functions: u32,
    pub num_agents: u32,
    pub num_classes: u32,
    pub _reserved: u32,
    /// `marginals[i·MAX_LIVE_CLASSES + c]`; all 0 for an absent agent.
    pub marginals: [f64; MAX_AGENTS * MAX_LIVE_CLASSES],
    /// Slot i's class decided (the filter's argmax), or [`LABEL_UNKNOWN`] while it is absent.
    pub activity: [u8; MAX_AGENTS],
    /// The slot slot i's activity concerns, or [`LABEL_NONE`].
    pub target: [u8; MAX_AGENTS],
    pub stamps: StageStamps,
}

impl ActivityLabelFrame {
    /// Slot i's marginals over the classes.
    pub fn marginals_of(&self, i: usize) -> &[f64] {
        let at = i * MAX_LIVE_CLASSES;
        &self.marginals[at..at + (self.num_classes as usize).min(MAX_LIVE_CLASSES)]
    }

    pub fn marginals_of_mut(&mut self, i: usize) -> &mut [f64] {
        let at = i * MAX_LIVE_CLASSES;
        &mut self.marginals[at..at + (self.num_classes as usize).min(MAX_LIVE_CLASSES)]
    }

    /// What a ledger, a report and a view count of an answer, as a [`LabelFrame`]: its frame,
    /// its times and its cost. No one slot holds a role, so it has no label to score.
    pub fn summary(&self) -> LabelFrame {
        let mut label: LabelFrame = Zeroable::zeroed();
        label.header = self.header;
        label.header.truth_label = LABEL_UNKNOWN;
        label.t_frame = self.t_frame;
        label.feature_compute_ns = self.feature_compute_ns;
        label.observation_functions = self.functions;
        label.label = LABEL_NONE;
        label.stamps = self.stamps;
        label
    }

    /// Slot i's class, where it is present.
    pub fn activity_of(&self, i: usize) -> Option<usize> {
        let a = *self.activity.get(i)?;
        (i < self.num_agents as usize && a != LABEL_UNKNOWN).then_some(a as usize)
    }

    /// The slot slot i's activity concerns, where it has one.
    pub fn target_of(&self, i: usize) -> Option<usize> {
        let t = *self.target.get(i)?;
        (i < self.num_agents as usize && t != LABEL_NONE).then_some(t as usize)
    }
}

pub(crate) fn activity_feature_frame(f: &ActivityFeatureFrame) -> Result<(), FrameError> {
    const NAME: &str = "ActivityFeatureFrame";
    let seq = f.header.seq;
    check_count(NAME, seq, "num_agents", f.num_agents as u64, MAX_AGENTS)?;
    check_count(NAME, seq, "num_rows", f.num_rows as u64, MAX_ACTIVITY_ROWS)?;
    check_count(
        NAME,
        seq,
        "num_pairs",
        f.num_pairs as u64,
        MAX_ACTIVITY_PAIRS,
    )?;
    check_finite(NAME, seq, "t_frame", [f.t_frame])
}

pub(crate) fn activity_label_frame(f: &ActivityLabelFrame) -> Result<(), FrameError> {
    const NAME: &str = "ActivityLabelFrame";
    let seq = f.header.seq;
    check_count(NAME, seq, "num_agents", f.num_agents as u64, MAX_AGENTS)?;
    check_count(
        NAME,
        seq,
        "num_classes",
        f.num_classes as u64,
        MAX_LIVE_CLASSES,
    )?;
    let n = f.num_agents as usize;
    check_slots(seq, n, f.num_classes, &f.activity, &f.target)?;
    for i in 0..n {
        check_finite(NAME, seq, "marginals", f.marginals_of(i).iter().copied())?;
    }
    check_finite(NAME, seq, "t_frame", [f.t_frame])
}

/// Each of the first `n` slots names a class below `classes` (or unknown) and a target among
/// the other slots (or none).
fn check_slots(
    seq: u64,
    n: usize,
    classes: u32,
    activity: &[u8],
    target: &[u8],
) -> Result<(), FrameError> {
    for i in 0..n {
        let a = activity[i];
        if a != LABEL_UNKNOWN && a as u32 >= classes {
            return Err(FrameError::BadActivity {
                seq,
                slot: i,
                found: a,
                classes,
            });
        }
        let t = target[i];
        if t != LABEL_NONE && (t as usize >= n || t as usize == i) {
            return Err(FrameError::BadTarget {
                seq,
                slot: i,
                found: t,
                slots: n,
            });
        }
    }
    Ok(())
}

pub(crate) fn activity_frame(f: &ActivityFrame) -> Result<(), FrameError> {
    const NAME: &str = "ActivityFrame";
    let seq = f.header.seq;
    check_count(NAME, seq, "num_agents", f.num_agents as u64, MAX_AGENTS)?;
    check_count(
        NAME,
        seq,
        "num_classes",
        f.num_classes as u64,
        MAX_ACTIVITY_CLASSES,
    )?;
    let n = f.num_agents as usize;
    check_slots(seq, n, f.num_classes, &f.activity, &f.target)?;
    check_finite(NAME, seq, "t_frame", [f.t_frame])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Frame;

    #[test]
    fn an_activity_frame_names_a_class_per_slot_and_a_target_among_the_others() {
        let mut f = ActivityFrame::unknown(Header::new(3, 0, LABEL_UNKNOWN), 0.05, 4, 9);
        f.activity[..4].copy_from_slice(&[0, 2, 8, LABEL_UNKNOWN]);
        f.target[1] = 3;
        assert!(f.validate().is_ok());
        assert_eq!((f.activity_of(1), f.target_of(1)), (Some(2), Some(3)));
        assert_eq!(
            (f.activity_of(3), f.target_of(0), f.activity_of(4)),
            (None, None, None)
        );
        let back: ActivityFrame = bytemuck::pod_read_unaligned(f.as_bytes());
        assert_eq!(back, f);

        let mut bad = f;
        bad.activity[2] = 9;
        let e = bad.validate().unwrap_err();
        assert!(
            e.to_string().contains("slot 2") && e.to_string().contains("9"),
            "{e}"
        );
        let mut bad = f;
        bad.target[1] = 1;
        assert!(matches!(
            bad.validate(),
            Err(FrameError::BadTarget {
                slot: 1,
                found: 1,
                ..
            })
        ));
        let mut bad = f;
        bad.target[0] = 4;
        assert!(matches!(
            bad.validate(),
            Err(FrameError::BadTarget {
                slot: 0,
                found: 4,
                ..
            })
        ));
        let mut bad = f;
        bad.num_agents = 33;
        assert!(matches!(
            bad.validate(),
            Err(FrameError::CountOutOfRange { .. })
        ));
    }
}
