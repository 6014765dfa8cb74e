//! Checks of frames that come from outside the process (files, shared memory).

use crate::{
    FeatureFrame, LABEL_UNKNOWN, LabelFrame, MAX_CAMERAS, MAX_DETECTIONS, MAX_LAG,
    MAX_OBSERVATIONS, NUM_LABELS, TRACK_COASTING, TrackFrame, VisionFrame,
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
    #[error("{frame} seq {seq}: truth label is {found}, expected 0..{labels} or {unknown} (unknown)", labels = NUM_LABELS, unknown = LABEL_UNKNOWN)]
    BadLabel {
        frame: &'static str,
        seq: u64,
        found: u8,
    },
}

fn check_label(frame: &'static str, seq: u64, label: u8) -> Result<(), FrameError> {
    if (label as usize) < NUM_LABELS || label == LABEL_UNKNOWN {
        Ok(())
    } else {
        Err(FrameError::BadLabel {
            frame,
            seq,
            found: label,
        })
    }
}

fn check_finite(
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

fn check_count(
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
    check_label("VisionFrame", seq, f.header.truth_seeker)?;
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
    }
    // A detection's own values are the tracker's to judge (it counts the invalid ones).
    check_finite("VisionFrame", seq, "t_frame", [f.t_frame])
}

pub(crate) fn track_frame(f: &TrackFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_label("TrackFrame", seq, f.header.truth_seeker)?;
    for r in &f.robots {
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
        "a robot's state",
        f.robots
            .iter()
            .flat_map(|r| [r.x, r.y, r.theta, r.vx, r.vy, r.omega].map(f64::from)),
    )?;
    check_finite("TrackFrame", seq, "t_frame", [f.t_frame])
}

pub(crate) fn feature_frame(f: &FeatureFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_label("FeatureFrame", seq, f.header.truth_seeker)?;
    check_count(
        "FeatureFrame",
        seq,
        "num_values",
        f.num_values as u64,
        MAX_OBSERVATIONS,
    )?;
    check_finite("FeatureFrame", seq, "a value", f.values().iter().copied())
}

pub(crate) fn label_frame(f: &LabelFrame) -> Result<(), FrameError> {
    let seq = f.header.seq;
    check_label("LabelFrame", seq, f.header.truth_seeker)?;
    check_count("LabelFrame", seq, "label", f.label as u64, NUM_LABELS - 1)?;
    check_count("LabelFrame", seq, "lag", f.lag as u64, MAX_LAG)?;
    check_finite("LabelFrame", seq, "a marginal", f.marginals)
}
