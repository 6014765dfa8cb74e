//! The robot-soccer world as frames: every robot a [`TrackFrame`] slot (blue's first, each
//! team's goalie at its first slot), the ball, the true poses, the ball's holder as the
//! frame's truth label, and every robot's activity and target in an [`ActivityFrame`].
//!
//! This is the `sim` source (the observations are the true states, as the tag game's `sim`):
//! the camera model and the EKF do not yet see the ball.

use bytemuck::Zeroable;
use seeker_frames::{
    ActivityFrame, GroundTruth, Header, LABEL_NONE, RobotPose, TEAM_BLUE, TEAM_YELLOW,
    TRACK_UPDATED, TrackFrame, TrackedAgent, TrackedBall,
};
use seeker_soccerworld::{Activity, SoccerConfig, SoccerConfigError, SoccerSnapshot, SoccerWorld};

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
        let team = if s.team_of(i) == 0 {
            TEAM_BLUE
        } else {
            TEAM_YELLOW
        };
        f.agents[i] = TrackedAgent {
            x: r.pos.x as f32,
            y: r.pos.y as f32,
            theta: r.theta as f32,
            vx: r.vel.x as f32,
            vy: r.vel.y as f32,
            omega: r.omega as f32,
            robot_id: (i % s.robots_per_team) as u8,
            team,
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

/// The soccer world, one frame pair per tick.
#[derive(Debug, Clone)]
pub struct SoccerSource {
    world: SoccerWorld,
    seq: u64,
}

impl SoccerSource {
    pub fn new(cfg: SoccerConfig, seed: u64) -> Result<Self, SoccerConfigError> {
        Ok(Self {
            world: SoccerWorld::new(cfg, seed)?,
            seq: 0,
        })
    }

    /// Steps the world one tick: its robots and ball, their activities, and the truth behind
    /// them. `t_capture_ns` as [`VisionSource::next_frame`](crate::VisionSource::next_frame)'s.
    pub fn next_frame(
        &mut self,
        t_capture_ns: Option<u64>,
    ) -> (TrackFrame, ActivityFrame, &SoccerSnapshot) {
        let snapshot = self.world.step();
        let stamp = t_capture_ns.unwrap_or((snapshot.t * 1e9).round() as u64);
        let track = track_frame(snapshot, self.seq, stamp);
        let activity = activity_frame(snapshot, self.seq, stamp);
        self.seq += 1;
        (track, activity, snapshot)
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
}
