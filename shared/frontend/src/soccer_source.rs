//! The robot-soccer world as frames: every robot a [`TrackFrame`] slot (blue's first, each
//! team's goalie at its first slot), the ball, the true poses, the ball's holder as the
//! frame's truth label, and every robot's activity and target in an [`ActivityFrame`].
//!
//! Two sources, as for the tag game: `sim` reports the true states; `vision` shows the game to
//! the camera model (robots and ball, with the calibrated noise, dropouts and latency, and a
//! ball its holder may hide) and tracks it with the EKF and the ball filter, as a league
//! team's software would.

use bytemuck::Zeroable;
use seeker_camera::{CameraModel, Scene, SeenBall, SeenRobot, VisionConfig};
use seeker_frames::{
    ActivityFrame, GroundTruth, Header, LABEL_NONE, RobotPose, TEAM_BLUE, TEAM_YELLOW,
    TRACK_UPDATED, TrackFrame, TrackedAgent, TrackedBall, VisionFrame,
};
use seeker_soccerworld::{Activity, SoccerConfig, SoccerConfigError, SoccerSnapshot, SoccerWorld};
use seeker_tracker::{RobotKey, Slots, TrackerConfig};

use crate::simulated::SourceKind;
use crate::track::TrackerStage;

/// The activity classes' names, in the order of their values in an [`ActivityFrame`].
pub fn activity_classes() -> Vec<&'static str> {
    Activity::ALL.iter().map(|a| a.name()).collect()
}

/// The robots' team names, in the order of [`TrackedAgent::team`].
pub const SOCCER_TEAMS: [&str; 2] = ["blue", "yellow"];

/// A snapshot's robots and ball as the tracker would report a perfect view of them.
pub fn track_frame(s: &SoccerSnapshot, seq: u64, t_capture_ns: u64) -> TrackFrame {
    let mut f = TrackFrame::zeroed();
    let holder = s.ball_holder.map_or(LABEL_NONE, |h| h as u8);
    f.header = Header::new(seq, t_capture_ns, holder);
    f.t_frame = s.t;
    f.num_agents = s.robots.len() as u32;
    let mut poses = Vec::with_capacity(s.robots.len());
    for (i, r) in s.robots.iter().enumerate() {
        let key = robot_key(s.robots_per_team, i);
        f.agents[i] = TrackedAgent {
            x: r.pos.x as f32,
            y: r.pos.y as f32,
            theta: r.theta as f32,
            vx: r.vel.x as f32,
            vy: r.vel.y as f32,
            omega: r.omega as f32,
            robot_id: key.id,
            team: key.team,
            status: TRACK_UPDATED,
            ..TrackedAgent::default()
        };
        poses.push(RobotPose {
            x: r.pos.x as f32,
            y: r.pos.y as f32,
            theta: r.theta as f32,
        });
    }
    f.ball = TrackedBall {
        x: s.ball.pos.x as f32,
        y: s.ball.pos.y as f32,
        vx: s.ball.vel.x as f32,
        vy: s.ball.vel.y as f32,
        status: TRACK_UPDATED,
        ..TrackedBall::default()
    };
    f.truth = GroundTruth::known(&poses);
    f
}

/// Robot `i`'s pattern: blue's first `robots_per_team`, then yellow's, ids from 0 in each.
pub fn robot_key(robots_per_team: usize, i: usize) -> RobotKey {
    let team = if i < robots_per_team {
        TEAM_BLUE
    } else {
        TEAM_YELLOW
    };
    RobotKey {
        team,
        id: (i % robots_per_team) as u8,
    }
}

/// The camera model of a soccer field: the calibrated cameras, split over its length.
pub fn soccer_vision(cfg: &SoccerConfig) -> VisionConfig {
    VisionConfig::default().covering(cfg.field.length_mm)
}

/// The EKF's and the ball filter's tuning on a soccer field: the defaults, matched to the
/// camera model's, with the field's size.
pub fn soccer_tracker_config(cfg: &SoccerConfig) -> TrackerConfig {
    TrackerConfig {
        field_length_mm: cfg.field.length_mm,
        field_width_mm: cfg.field.width_mm,
        ..TrackerConfig::default()
    }
}

/// The tracker of a soccer field: the EKF and the ball filter, every robot in its fixed slot.
pub fn soccer_tracker(cfg: &SoccerConfig) -> TrackerStage {
    let per_team = cfg.robots() / 2;
    TrackerStage::ekf(
        soccer_tracker_config(cfg),
        Slots::fixed((0..cfg.robots()).map(|i| robot_key(per_team, i))),
    )
}

/// What the cameras see of a snapshot.
pub fn scene_of<'a>(s: &SoccerSnapshot, robots: &'a [SeenRobot<'a>]) -> Scene<'a> {
    Scene {
        t: s.t,
        truth_label: s.ball_holder.map_or(LABEL_NONE, |h| h as u8),
        robots,
        ball: Some(SeenBall {
            pos: s.ball.pos,
            vel: s.ball.vel,
            held: s.ball_holder.is_some(),
        }),
    }
}

/// A snapshot's activities and targets.
pub fn activity_frame(s: &SoccerSnapshot, seq: u64, t_capture_ns: u64) -> ActivityFrame {
    let header = Header::new(
        seq,
        t_capture_ns,
        s.ball_holder.map_or(LABEL_NONE, |h| h as u8),
    );
    let mut f = ActivityFrame::unknown(header, s.t, s.robots.len(), Activity::ALL.len());
    for (i, a) in s.activities.iter().enumerate() {
        f.activity[i] = a.activity.index() as u8;
        f.target[i] = a.target.map_or(LABEL_NONE, |t| t as u8);
    }
    f
}

/// One tick of a soccer source: what the cameras saw (`vision` only), the tracks, and every
/// robot's activity.
#[derive(Debug, Clone, Copy)]
pub struct SoccerFrames {
    pub vision: Option<VisionFrame>,
    pub track: TrackFrame,
    pub activity: ActivityFrame,
}

/// The cameras and the tracker of the `vision` source.
#[derive(Debug, Clone)]
struct Cameras {
    camera: CameraModel,
    tracker: TrackerStage,
}

/// The soccer world, one frame pair per tick.
#[derive(Debug, Clone)]
pub struct SoccerSource {
    world: SoccerWorld,
    seq: u64,
    cameras: Option<Box<Cameras>>,
}

impl SoccerSource {
    /// The `sim` source: the true states.
    pub fn new(cfg: SoccerConfig, seed: u64) -> Result<Self, SoccerConfigError> {
        Self::of_kind(cfg, SourceKind::Sim, seed)
    }

    /// The source of `kind`: the true states (`sim`), or the cameras and the tracker
    /// (`vision`). The game is the same for both: the cameras draw from a stream of their own.
    pub fn of_kind(
        cfg: SoccerConfig,
        kind: SourceKind,
        seed: u64,
    ) -> Result<Self, SoccerConfigError> {
        let cameras = (kind == SourceKind::Vision).then(|| {
            Box::new(Cameras {
                camera: CameraModel::new(soccer_vision(&cfg), seed),
                tracker: soccer_tracker(&cfg),
            })
        });
        Ok(Self {
            world: SoccerWorld::new(cfg, seed)?,
            seq: 0,
            cameras,
        })
    }

    pub fn kind(&self) -> SourceKind {
        if self.cameras.is_some() {
            SourceKind::Vision
        } else {
            SourceKind::Sim
        }
    }

    /// Steps the world one tick: its robots and ball, their activities, and the truth behind
    /// them. `t_capture_ns` as [`VisionSource::next_frame`](crate::VisionSource::next_frame)'s.
    pub fn next_frame(
        &mut self,
        t_capture_ns: Option<u64>,
    ) -> (TrackFrame, ActivityFrame, &SoccerSnapshot) {
        let frames = self.next_frames(t_capture_ns);
        (frames.track, frames.activity, self.world.snapshot_ref())
    }

    /// Steps the world one tick, with what the cameras saw where this is the `vision` source.
    pub fn next_frames(&mut self, t_capture_ns: Option<u64>) -> SoccerFrames {
        let snapshot = self.world.step();
        let stamp = t_capture_ns.unwrap_or((snapshot.t * 1e9).round() as u64);
        let activity = activity_frame(snapshot, self.seq, stamp);
        let (vision, track) = match &mut self.cameras {
            None => (None, track_frame(snapshot, self.seq, stamp)),
            Some(cameras) => {
                let per_team = snapshot.robots_per_team;
                let robots: Vec<SeenRobot> = snapshot
                    .robots
                    .iter()
                    .enumerate()
                    .map(|(i, state)| {
                        let key = robot_key(per_team, i);
                        SeenRobot {
                            state,
                            team: key.team,
                            robot_id: key.id,
                        }
                    })
                    .collect();
                let vision =
                    cameras
                        .camera
                        .observe_scene(&scene_of(snapshot, &robots), self.seq, stamp);
                // The tracker carries the frame's header (its label: the holder) and truth.
                let track = cameras.tracker.track(&vision);
                (Some(vision), track)
            }
        };
        self.seq += 1;
        SoccerFrames {
            vision,
            track,
            activity,
        }
    }

    pub fn world(&self) -> &SoccerWorld {
        &self.world
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::Frame;

    #[test]
    fn a_soccer_frame_pair_carries_every_robot_the_ball_and_every_activity() {
        let mut source = SoccerSource::new(SoccerConfig::division_b(), 2).expect("valid");
        for _ in 0..600 {
            let (track, activity, truth) = source.next_frame(None);
            let truth = truth.clone();
            assert!(track.validate().is_ok() && activity.validate().is_ok());
            assert_eq!(track.agents().len(), 12);
            assert_eq!(track.header.seq, activity.header.seq);
            assert_eq!(track.ball.x, truth.ball.pos.x as f32);
            for (i, a) in truth.activities.iter().enumerate() {
                assert_eq!(activity.activity_of(i), Some(a.activity.index()));
                assert_eq!(activity.target_of(i), a.target);
                let agent = track.agents()[i];
                assert_eq!(
                    (agent.team as usize, agent.robot_id as usize),
                    (i / 6, i % 6)
                );
            }
            let holder = truth.ball_holder.map_or(LABEL_NONE, |h| h as u8);
            assert_eq!(track.header.truth_label, holder);
        }
    }

    /// The `vision` source plays the `sim` source's game, and its tracks follow the truth: every
    /// robot within a few millimetres, the ball within a few centimetres on nearly every
    /// frame (a kick or a ball hidden by its holder costs a few frames), and the same seed
    /// gives the same bytes.
    #[test]
    fn the_vision_source_tracks_the_sim_source_s_game_robots_and_ball() {
        let cfg = SoccerConfig::division_b();
        let mut sim = SoccerSource::new(cfg, 3).expect("valid");
        let mut vision = SoccerSource::of_kind(cfg, SourceKind::Vision, 3).expect("valid");
        assert_eq!(vision.kind(), SourceKind::Vision);
        let (mut robot_errors, mut ball_errors, mut ball_missing) = (Vec::new(), Vec::new(), 0);
        let frames = 3_600;
        let mut bytes = Vec::new();
        for _ in 0..frames {
            let (truth, truth_activity, _) = sim.next_frame(None);
            let seen = vision.next_frames(None);
            let camera_frame = seen
                .vision
                .expect("the vision source shows its cameras' frame");
            assert!(camera_frame.validate().is_ok() && seen.track.validate().is_ok());
            bytes.extend_from_slice(bytemuck::bytes_of(&seen.track));
            assert_eq!(seen.activity, truth_activity);
            assert_eq!(seen.track.header, truth.header);
            for (t, e) in truth.agents().iter().zip(seen.track.agents()) {
                assert_eq!((t.team, t.robot_id), (e.team, e.robot_id));
                if e.present() {
                    robot_errors.push((t.x - e.x).hypot(t.y - e.y));
                }
            }
            if seen.track.ball.status != seeker_frames::TRACK_UNTRACKED {
                ball_errors.push(
                    (truth.ball.x - seen.track.ball.x).hypot(truth.ball.y - seen.track.ball.y),
                );
            } else {
                ball_missing += 1;
            }
        }
        let median = |v: &mut Vec<f32>| {
            v.sort_by(f32::total_cmp);
            v[v.len() / 2]
        };
        let p99 = |v: &mut Vec<f32>| v[v.len() * 99 / 100];
        let (robot_median, ball_median) = (median(&mut robot_errors), median(&mut ball_errors));
        let (robot_p99, ball_p99) = (p99(&mut robot_errors), p99(&mut ball_errors));
        eprintln!(
            "robots: median {robot_median:.2} mm, p99 {robot_p99:.1}; ball: median {ball_median:.2} mm, \
             p99 {ball_p99:.1}, untracked on {ball_missing} of {frames} frames"
        );
        assert!(
            robot_median < 3.0 && robot_p99 < 15.0,
            "robots {robot_median} {robot_p99}"
        );
        assert!(
            ball_median < 5.0 && ball_p99 < 60.0,
            "ball {ball_median} {ball_p99}"
        );
        assert!(
            ball_missing < frames / 100,
            "ball untracked on {ball_missing} frames"
        );

        let mut again = SoccerSource::of_kind(cfg, SourceKind::Vision, 3).expect("valid");
        let replay: Vec<u8> = (0..frames)
            .flat_map(|_| bytemuck::bytes_of(&again.next_frames(None).track).to_vec())
            .collect();
        assert!(replay == bytes, "the same seed gives the same tracks");
    }
}
