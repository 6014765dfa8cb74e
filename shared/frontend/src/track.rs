//! The tracker stage: [`VisionFrame`] in, [`TrackFrame`] out.

use seeker_frames::{
    MAX_AGENTS, Stage, TEAM_BLUE, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame, TrackedAgent,
    VisionFrame,
};
use seeker_process::stage::{PipelineStage, stamp_arrival};
use seeker_tracker::{Slots, Tracker, TrackerConfig, TrackerStats};

use crate::simulated::SourceConfig;
use crate::simulated::SourceKind;

/// Turns detections into every slot's agent state.
#[derive(Debug, Clone)]
pub enum TrackerStage {
    /// The EKF (the `vision` source and real logs).
    Ekf { tracker: Box<Tracker>, slots: Slots },
    /// The `sim` source's perfect cameras report the truth: take the first detection of each
    /// robot as its position, velocity from the difference with the previous one.
    Truth {
        slots: Slots,
        last: Box<[Option<(f64, TrackedAgent)>; MAX_AGENTS]>,
    },
}

impl TrackerStage {
    /// The tracker of a simulated source: its robots, blue 0..N, in fixed slots.
    pub fn for_source(cfg: &SourceConfig) -> Self {
        let slots = Slots::team(cfg.vision.team, cfg.world.robots);
        match cfg.kind {
            SourceKind::Sim => Self::truth(slots),
            SourceKind::Vision => Self::ekf(cfg.tracker, slots),
        }
    }

    /// The tracker of a real league log or feed on a `length × width` mm field: the EKF tuned
    /// for the league's cameras, blue robots 0..`robots` in the first slots, then every other
    /// robot as it appears.
    pub fn for_ssl(length_mm: f64, width_mm: f64, robots: usize) -> Self {
        Self::ekf(
            TrackerConfig::for_ssl_log(length_mm, width_mm),
            Slots::team(TEAM_BLUE, robots),
        )
    }

    pub fn ekf(cfg: TrackerConfig, slots: Slots) -> Self {
        Self::Ekf {
            tracker: Box::new(Tracker::new(cfg)),
            slots,
        }
    }

    pub fn truth(slots: Slots) -> Self {
        Self::Truth {
            slots,
            last: Box::new([None; MAX_AGENTS]),
        }
    }

    /// The one per-frame function of the tracker stage: the frame's tracks, its stamps as they
    /// came (the live stage marks its own on them: [`PipelineStage::process`]).
    pub fn track(&mut self, frame: &VisionFrame) -> TrackFrame {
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

impl PipelineStage for TrackerStage {
    type Input = VisionFrame;
    type Output = TrackFrame;
    type Error = std::convert::Infallible;
    const STAGE: Stage = Stage::Tracker;

    fn process(
        &mut self,
        frame: &VisionFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&TrackFrame),
    ) -> Result<(), Self::Error> {
        let mut out = self.track(frame);
        out.stamps = stamp_arrival(frame.stamps, Stage::Tracker, arrived_ns);
        out.stamps.mark_published(Stage::Tracker);
        emit(&out);
        Ok(())
    }

    /// [`Self::track`] on a copy, its result dropped: the stage's state is small, so the copy
    /// reads all of it and the pass runs all of its code, and changes nothing.
    fn rehearse(&mut self, frame: &VisionFrame) {
        std::hint::black_box(self.clone().track(frame));
    }
}

fn truth_frame(
    frame: &VisionFrame,
    slots: &Slots,
    last: &mut [Option<(f64, TrackedAgent)>; MAX_AGENTS],
) -> TrackFrame {
    let mut out: TrackFrame = bytemuck::Zeroable::zeroed();
    out.header = frame.header;
    out.t_frame = frame.t_frame;
    out.truth = frame.truth;
    out.stamps = frame.stamps;
    out.num_agents = slots.len() as u32;
    for (slot, key) in slots.keys().iter().enumerate() {
        let seen = frame
            .cameras()
            .iter()
            .flat_map(|c| c.robots())
            .find(|d| d.team == key.team && d.robot_id == key.id);
        let robot = match (seen, last[slot]) {
            (Some(d), previous) => {
                let mut r = TrackedAgent {
                    x: d.x,
                    y: d.y,
                    theta: d.orientation,
                    robot_id: key.id,
                    team: key.team,
                    status: TRACK_UPDATED,
                    ..TrackedAgent::default()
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
            (None, _) => TrackedAgent {
                robot_id: key.id,
                team: key.team,
                status: TRACK_UNTRACKED,
                ..TrackedAgent::default()
            },
        };
        out.agents[slot] = robot;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::TRACK_UNTRACKED;

    /// The real RoboCup log's balls reach the tracker: ssl-vision saw the ball in one camera
    /// or the other through the 5 s, and the ball filter follows it on every frame after the
    /// first, on the field, at the speeds a league ball moves.
    #[test]
    fn the_real_logs_ball_is_tracked() {
        let path = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log"
        ));
        let log = seeker_league::ssl_stream::read_path(path).expect("the real log reads");
        let (frames, stats) = log.vision_frames();
        assert_eq!(stats.ball_detections_dropped, 0);
        let with_ball = frames
            .iter()
            .filter(|f| f.cameras().iter().any(|c| !c.balls().is_empty()))
            .count();
        // The log's two cameras each see half the field; the ball is in one of them.
        assert!(
            with_ball * 100 > frames.len() * 45,
            "a ball in {with_ball} of {} camera frames",
            frames.len()
        );
        let (length, width) = (12_000.0, 9_000.0);
        let mut stage = TrackerStage::for_ssl(length, width, 11);
        let tracks: Vec<TrackFrame> = frames.iter().map(|f| stage.track(f)).collect();
        let untracked = tracks
            .iter()
            .skip(1)
            .filter(|t| t.ball.status == TRACK_UNTRACKED)
            .count();
        assert_eq!(untracked, 0, "the ball lost on {untracked} frames");
        let fastest = tracks
            .iter()
            .map(|t| t.ball.vx.hypot(t.ball.vy))
            .fold(0.0f32, f32::max);
        assert!(fastest < 10_000.0, "a ball at {fastest} mm/s");
        for t in &tracks {
            assert!(
                t.ball.x.abs() < 7_000.0 && t.ball.y.abs() < 5_500.0,
                "{:?}",
                t.ball
            );
        }
    }
}
