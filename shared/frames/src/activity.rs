//! Every agent's activity at one instant, with the agent it concerns: the per-agent labels of
//! a dataset (the truth) beside its [`TrackFrame`](crate::TrackFrame)s. It travels on its own
//! channel, so a recording without it reads as before.

use bytemuck::{Pod, Zeroable};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::validate::{FrameError, check_count, check_finite};
use crate::{Header, LABEL_NONE, LABEL_UNKNOWN, MAX_AGENTS, StageStamps};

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
    for i in 0..n {
        let a = f.activity[i];
        if a != LABEL_UNKNOWN && a as u32 >= f.num_classes {
            return Err(FrameError::BadActivity {
                seq,
                slot: i,
                found: a,
                classes: f.num_classes,
            });
        }
        let t = f.target[i];
        if t != LABEL_NONE && (t as usize >= n || t as usize == i) {
            return Err(FrameError::BadTarget {
                seq,
                slot: i,
                found: t,
                slots: n,
            });
        }
    }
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
