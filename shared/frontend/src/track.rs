//! The tracker stage: [`VisionFrame`] in, [`TrackFrame`] out.

use seeker_frames::{
    NUM_ROBOTS, TEAM_BLUE, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame, TrackedRobot, VisionFrame,
};
use seeker_tracker::{RobotKey, Tracker, TrackerConfig, TrackerStats};

use crate::source::SourceKind;

/// The tag robots: blue 0, 1, 2.
pub const DEFAULT_SLOTS: [RobotKey; NUM_ROBOTS] = [
    RobotKey {
        team: TEAM_BLUE,
        id: 0,
    },
    RobotKey {
        team: TEAM_BLUE,
        id: 1,
    },
    RobotKey {
        team: TEAM_BLUE,
        id: 2,
    },
];

/// Turns detections into the three robots' state.
#[derive(Debug, Clone)]
pub enum TrackerStage {
    /// The EKF (the `vision` source and real logs).
    Ekf {
        tracker: Box<Tracker>,
        slots: [RobotKey; NUM_ROBOTS],
    },
    /// The `sim` source's perfect cameras report the truth: take the first detection of each
    /// robot as its position, velocity from the difference with the previous one.
    Truth {
        slots: [RobotKey; NUM_ROBOTS],
        last: [Option<(f64, TrackedRobot)>; NUM_ROBOTS],
    },
}

impl TrackerStage {
    pub fn for_source(kind: SourceKind, cfg: TrackerConfig) -> Self {
        match kind {
            SourceKind::Sim => Self::truth(DEFAULT_SLOTS),
            SourceKind::Vision => Self::ekf(cfg, DEFAULT_SLOTS),
        }
    }

    pub fn ekf(cfg: TrackerConfig, slots: [RobotKey; NUM_ROBOTS]) -> Self {
        Self::Ekf {
            tracker: Box::new(Tracker::new(cfg)),
            slots,
        }
    }

    pub fn truth(slots: [RobotKey; NUM_ROBOTS]) -> Self {
        Self::Truth {
            slots,
            last: [None; NUM_ROBOTS],
        }
    }

    /// The one per-frame function of the tracker stage.
    pub fn process(&mut self, frame: &VisionFrame) -> TrackFrame {
        match self {
            Self::Ekf { tracker, slots } => {
                tracker.process(frame);
                tracker.track_frame(frame, slots)
            }
            Self::Truth { slots, last } => truth_frame(frame, slots, last),
        }
    }

    /// The EKF's counts (`None` for the truth stage).
    pub fn stats(&self) -> Option<&TrackerStats> {
        match self {
            Self::Ekf { tracker, .. } => Some(tracker.stats()),
            Self::Truth { .. } => None,
        }
    }
}

fn truth_frame(
    frame: &VisionFrame,
    slots: &[RobotKey; NUM_ROBOTS],
    last: &mut [Option<(f64, TrackedRobot)>; NUM_ROBOTS],
) -> TrackFrame {
    let mut out: TrackFrame = bytemuck::Zeroable::zeroed();
    out.header = frame.header;
    out.t_frame = frame.t_frame;
    out.truth = frame.truth;
    out.stamps = frame.stamps;
    for (slot, key) in slots.iter().enumerate() {
        let seen = frame
            .cameras()
            .iter()
            .flat_map(|c| c.robots())
            .find(|d| d.team == key.team && d.robot_id == key.id);
        let robot = match (seen, last[slot]) {
            (Some(d), previous) => {
                let mut r = TrackedRobot {
                    x: d.x,
                    y: d.y,
                    theta: d.orientation,
                    robot_id: key.id,
                    team: key.team,
                    status: TRACK_UPDATED,
                    ..TrackedRobot::default()
                };
                if let Some((t, p)) = previous {
                    let dt = (frame.t_frame - t) as f32;
                    if dt > 0.0 {
                        r.vx = (r.x - p.x) / dt;
                        r.vy = (r.y - p.y) / dt;
                    }
                }
                last[slot] = Some((frame.t_frame, r));
                r
            }
            (None, _) => TrackedRobot {
                robot_id: key.id,
                team: key.team,
                status: TRACK_UNTRACKED,
                ..TrackedRobot::default()
            },
        };
        out.robots[slot] = robot;
    }
    out
}
