//! Checks of frames that come from outside the process (files, shared memory).

use crate::{
    FeatureFrame, LABEL_NONE, LABEL_UNKNOWN, LabelFrame, MAX_AGENTS, MAX_BALL_DETECTIONS,
    MAX_CAMERAS, MAX_DETECTIONS, MAX_LAG, MAX_OBSERVATIONS, RefereeFrame, TEAM_BLUE, TEAM_NONE,
    TEAM_YELLOW, TRACK_COASTING, TrackFrame, VisionFrame,
};

/// A frame whose contents cannot be what a stage wrote.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("{frame} seq {seq}: {field} is {found}, expected at most {max}")]
    CountOutOfRange {
        frame: &'static str,
        seq: u64,
        field: &'static str,
        found: u64,
        max: u64,
    },
    #[error("{frame} seq {seq}: {field} is {found}, expected a finite number")]
    NotFinite {
        frame: &'static str,
        seq: u64,
        field: &'static str,
        found: f64,
    },
    #[error("{frame} seq {seq}: {field} is {found}, expected a slot 0..{slots}, {none} (none) or {unknown} (unknown)", none = LABEL_NONE, unknown = LABEL_UNKNOWN)]
    BadLabel {
        frame: &'static str,
        seq: u64,
        field: &'static str,
        found: u8,
        slots: usize,
    },
    #[error("ActivityFrame seq {seq}: slot {slot}'s activity is {found}, expected a class 0..{classes} or {unknown} (unknown)", unknown = LABEL_UNKNOWN)]
    BadActivity {
        seq: u64,
        slot: usize,
        found: u8,
        classes: u32,
    },
    #[error("ActivityFrame seq {seq}: slot {slot}'s target is {found}, expected another slot 0..{slots} or {none} (none)", none = LABEL_NONE)]
    BadTarget {
        seq: u64,
        slot: usize,
        found: u8,
        slots: usize,
    },
}

/// A label names one of `slots` slots, or none, or is unknown.
fn check_label(
    frame: &'static str,
    seq: u64,
    field: &'static str,
    label: u8,
    slots: usize,
) -> Result<(), FrameError> {
    if (label as usize) < slots || label == LABEL_UNKNOWN || label == LABEL_NONE {
        Ok(())
    } else {
        Err(FrameError::BadLabel {
            frame,
            seq,
            field,
            found: label,
            slots,
        })
    }
}

pub(crate) fn check_finite(
    frame: &'static str,
    seq: u64,
    field: &'static str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), FrameError> {
    match values.into_iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(found) => Err(FrameError::NotFinite {
            frame,
            seq,
            field,
            found,
        }),
    }
}

pub(crate) fn check_count(
    frame: &'static str,
    seq: u64,
    field: &'static str,
    found: u64,
    max: usize,
) -> Result<(), FrameError> {
    if found as usize <= max {
        Ok(())
    } else {
        Err(FrameError::CountOutOfRange {
            frame,
            seq,
            field,
            found,
            max: max as u64,
        })
    }
}

pub(crate) fn vision_frame(f: &VisionFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_label(
        "VisionFrame",
        seq,
        "truth label",
        f.header.truth_label,
        MAX_AGENTS,
    )?;
    check_count(
        "VisionFrame",
        seq,
        "truth count",
        f.truth.count as u64,
        MAX_AGENTS,
    )?;
    check_count(
        "VisionFrame",
        seq,
        "num_cameras",
        f.num_cameras as u64,
        MAX_CAMERAS,
    )?;
    for cam in f.cameras() {
        check_count(
            "VisionFrame",
            seq,
            "num_robots",
            cam.num_robots as u64,
            MAX_DETECTIONS,
        )?;
        check_count(
            "VisionFrame",
            seq,
            "num_balls",
            cam.num_balls as u64,
            MAX_BALL_DETECTIONS,
        )?;
    }
    // A detection's own values are the tracker's to judge (it counts the invalid ones).
    check_finite("VisionFrame", seq, "t_frame", [f.t_frame])
}

pub(crate) fn track_frame(f: &TrackFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_count(
        "TrackFrame",
        seq,
        "num_agents",
        f.num_agents as u64,
        MAX_AGENTS,
    )?;
    // A label is a slot or, for a task of classes (an import's team in possession), a class;
    // whether it names an agent present in the frame is the agent model's check
    // (`AgentDataError::AbsentHolder`).
    check_label(
        "TrackFrame",
        seq,
        "truth label",
        f.header.truth_label,
        MAX_AGENTS,
    )?;
    check_count(
        "TrackFrame",
        seq,
        "truth count",
        f.truth.count as u64,
        MAX_AGENTS,
    )?;
    check_count(
        "TrackFrame",
        seq,
        "ball status",
        f.ball.status as u64,
        TRACK_COASTING as usize,
    )?;
    for r in f.agents() {
        check_count(
            "TrackFrame",
            seq,
            "robot status",
            r.status as u64,
            TRACK_COASTING as usize,
        )?;
    }
    check_finite(
        "TrackFrame",
        seq,
        "an agent's state",
        f.agents()
            .iter()
            .flat_map(|r| [r.x, r.y, r.theta, r.vx, r.vy, r.omega].map(f64::from)),
    )?;
    check_finite(
        "TrackFrame",
        seq,
        "the ball's state",
        [f.ball.x, f.ball.y, f.ball.z, f.ball.vx, f.ball.vy].map(f64::from),
    )?;
    check_finite("TrackFrame", seq, "t_frame", [f.t_frame])
}

pub(crate) fn feature_frame(f: &FeatureFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_label(
        "FeatureFrame",
        seq,
        "truth label",
        f.header.truth_label,
        MAX_AGENTS,
    )?;
    check_count(
        "FeatureFrame",
        seq,
        "num_values",
        f.num_values as u64,
        MAX_OBSERVATIONS,
    )?;
    check_count(
        "FeatureFrame",
        seq,
        "agent.agents",
        f.agent.agents as u64,
        MAX_AGENTS,
    )?;
    check_finite("FeatureFrame", seq, "a value", f.values().iter().copied())
}

/// A referee frame names a team or none, says a side or not, and places the ball at a finite
/// point or nowhere (NaN).
pub(crate) fn referee_frame(f: &RefereeFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    let side = |field: &'static str, v: u8| {
        if [TEAM_BLUE, TEAM_YELLOW, TEAM_NONE].contains(&v) {
            Ok(())
        } else {
            Err(FrameError::CountOutOfRange {
                frame: "RefereeFrame",
                seq,
                field,
                found: u64::from(v),
                max: 1,
            })
        }
    };
    side("team", f.team)?;
    side("blue_on_positive_half", f.blue_on_positive_half)?;
    for (field, v) in [
        ("designated_x", f.designated_x),
        ("designated_y", f.designated_y),
    ] {
        if v.is_infinite() {
            return Err(FrameError::NotFinite {
                frame: "RefereeFrame",
                seq,
                field,
                found: f64::from(v),
            });
        }
    }
    Ok(())
}

pub(crate) fn label_frame(f: &LabelFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_count(
        "LabelFrame",
        seq,
        "num_labels",
        f.num_labels as u64,
        MAX_AGENTS,
    )?;
    check_label(
        "LabelFrame",
        seq,
        "truth label",
        f.header.truth_label,
        MAX_AGENTS,
    )?;
    if f.label == LABEL_UNKNOWN {
        // A decision is always made: "unknown" is for the truth only.
        return Err(FrameError::BadLabel {
            frame: "LabelFrame",
            seq,
            field: "label",
            found: f.label,
            slots: f.num_labels as usize,
        });
    }
    check_label("LabelFrame", seq, "label", f.label, f.num_labels as usize)?;
    check_count("LabelFrame", seq, "lag", f.lag as u64, MAX_LAG)?;
    check_finite(
        "LabelFrame",
        seq,
        "a marginal",
        f.marginals().iter().copied().chain([f.marginal_none]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Frame, Header, TrackFrame};
    use bytemuck::Zeroable;

    fn track(agents: u32, label: u8) -> TrackFrame {
        let mut f = TrackFrame::zeroed();
        f.header = Header::new(4, 0, label);
        f.num_agents = agents;
        f
    }

    #[test]
    fn a_track_frame_names_a_slot_or_class_or_none_or_unknown() {
        assert!(track(3, 2).validate().is_ok());
        assert!(track(3, LABEL_NONE).validate().is_ok());
        assert!(track(0, LABEL_UNKNOWN).validate().is_ok());
        // A class of a task of classes (the team in possession) with one agent seen.
        assert!(track(1, 1).validate().is_ok());
        let err = track(3, 40).validate().unwrap_err().to_string();
        assert!(
            err.contains("truth label is 40") && err.contains("0..32"),
            "{err}"
        );
        let err = track(MAX_AGENTS as u32 + 1, 0)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("num_agents is 33") && err.contains("at most 32"),
            "{err}"
        );
    }

    #[test]
    fn only_slots_in_use_must_be_finite() {
        let mut f = track(2, 0);
        f.agents[5].x = f32::NAN;
        assert!(f.validate().is_ok(), "slot 5 is not in use");
        f.agents[1].vy = f32::INFINITY;
        assert!(f.validate().is_err());
        let mut f = track(2, 0);
        f.ball.x = f32::NAN;
        assert!(f.validate().unwrap_err().to_string().contains("ball"));
    }

    #[test]
    fn a_label_frame_decides_a_label_it_weighs() {
        let mut l = LabelFrame::zeroed();
        l.num_labels = 3;
        l.label = 2;
        assert!(l.validate().is_ok());
        l.label = LABEL_NONE;
        assert!(l.validate().is_ok());
        for bad in [3, LABEL_UNKNOWN] {
            l.label = bad;
            assert!(l.validate().is_err(), "label {bad}");
        }
        l.label = 0;
        l.marginals[2] = f64::NAN;
        assert!(l.validate().is_err());
        l.marginals[2] = 0.0;
        l.marginals[7] = f64::NAN;
        assert!(l.validate().is_ok(), "marginal 7 is not weighed");
        l.num_labels = 33;
        assert!(l.validate().is_err());
    }
}
