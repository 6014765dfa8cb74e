//! A league tracker's frames in place of the EKF: each [`TrackerPacket`] (metres, as the
//! tracker sends them) becomes a [`TrackFrame`] (millimetres), its robots in the same slots the
//! EKF would give them ([`Slots`]), so a model cannot tell which of the two tracked the game.

use seeker_frames::{
    GroundTruth, Header, LABEL_UNKNOWN, MAX_AGENTS, StageStamps, TRACK_UNTRACKED, TRACK_UPDATED,
    TrackFrame, TrackedAgent, TrackedBall,
};
use seeker_league::messages::TrackerPacket;
use seeker_tracker::{RobotKey, Slots};

/// Metres to the frames' millimetres.
const MM: f32 = 1000.0;

/// Turns a tracker's packets into TrackFrames.
#[derive(Debug, Clone)]
pub struct TrackedFeedStage {
    slots: Slots,
    unseen: [u32; MAX_AGENTS],
    t0: Option<f64>,
}

impl TrackedFeedStage {
    pub fn new(slots: Slots) -> Self {
        Self {
            slots,
            unseen: [0; MAX_AGENTS],
            t0: None,
        }
    }

    /// Robots that found every slot taken.
    pub fn overflow(&self) -> &[RobotKey] {
        self.slots.overflow()
    }

    /// The frame `seq` of the stream: `packet`'s robots in their slots, the others absent.
    pub fn process(&mut self, packet: &TrackerPacket, seq: u64) -> TrackFrame {
        let mut keys: Vec<RobotKey> = packet
            .robots
            .iter()
            .map(|r| RobotKey {
                team: r.team,
                id: r.robot_id,
            })
            .collect();
        keys.sort_unstable();
        self.slots.admit(keys);
        let t0 = *self.t0.get_or_insert(packet.timestamp);
        let mut out: TrackFrame = bytemuck::Zeroable::zeroed();
        let t_ns = ((packet.timestamp - t0) * 1e9).round().max(0.0) as u64;
        out.header = Header::new(seq, t_ns, LABEL_UNKNOWN);
        out.t_frame = packet.timestamp;
        out.truth = GroundTruth::UNKNOWN;
        out.stamps = StageStamps::default();
        out.num_agents = self.slots.len() as u32;
        for (slot, key) in self.slots.keys().iter().enumerate() {
            let seen = packet
                .robots
                .iter()
                .find(|r| r.team == key.team && r.robot_id == key.id);
            out.agents[slot] = match seen {
                Some(r) => {
                    self.unseen[slot] = 0;
                    let (vx, vy) = r.velocity.unwrap_or((0.0, 0.0));
                    TrackedAgent {
                        x: r.x * MM,
                        y: r.y * MM,
                        theta: wrap(r.orientation),
                        vx: vx * MM,
                        vy: vy * MM,
                        omega: r.angular_velocity.unwrap_or(0.0),
                        robot_id: key.id,
                        team: key.team,
                        status: TRACK_UPDATED,
                        ..TrackedAgent::default()
                    }
                }
                None => {
                    self.unseen[slot] = self.unseen[slot].saturating_add(1);
                    TrackedAgent {
                        frames_unseen: self.unseen[slot],
                        robot_id: key.id,
                        team: key.team,
                        status: TRACK_UNTRACKED,
                        ..TrackedAgent::default()
                    }
                }
            };
        }
        out.ball = match packet.ball {
            Some(b) => {
                let (vx, vy) = b.velocity.unwrap_or((0.0, 0.0));
                TrackedBall {
                    x: b.x * MM,
                    y: b.y * MM,
                    z: b.z * MM,
                    vx: vx * MM,
                    vy: vy * MM,
                    status: TRACK_UPDATED,
                    ..TrackedBall::default()
                }
            }
            None => TrackedBall::default(),
        };
        out
    }
}

/// An angle in (−π, π].
fn wrap(theta: f32) -> f32 {
    use std::f32::consts::PI;
    let t = (theta + PI).rem_euclid(2.0 * PI) - PI;
    if t <= -PI { t + 2.0 * PI } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::{TEAM_BLUE, TEAM_YELLOW};
    use seeker_league::messages::{TrackedBallState, TrackedRobotState};

    fn robot(team: u8, id: u8, x: f32) -> TrackedRobotState {
        TrackedRobotState {
            team,
            robot_id: id,
            x,
            y: -1.0,
            orientation: 4.0,
            velocity: Some((0.5, 0.0)),
            angular_velocity: None,
            visibility: Some(1.0),
        }
    }

    fn packet(t: f64, robots: Vec<TrackedRobotState>) -> TrackerPacket {
        TrackerPacket {
            uuid: "u".into(),
            source_name: None,
            frame_number: 1,
            timestamp: t,
            robots,
            ball: Some(TrackedBallState {
                x: 0.1,
                y: 0.2,
                z: 0.0,
                velocity: None,
            }),
            robots_unidentified: 0,
        }
    }

    #[test]
    fn metres_become_millimetres_in_the_ekfs_slots() {
        let mut stage = TrackedFeedStage::new(Slots::team(TEAM_BLUE, 2));
        let f = stage.process(
            &packet(
                100.0,
                vec![robot(TEAM_YELLOW, 5, 1.5), robot(TEAM_BLUE, 1, 2.0)],
            ),
            0,
        );
        // Blue 0 and 1 are declared; yellow 5 takes the next slot when first seen.
        assert_eq!(f.num_agents, 3);
        assert_eq!(f.agents[0].status, TRACK_UNTRACKED);
        assert_eq!((f.agents[1].x, f.agents[1].vx), (2000.0, 500.0));
        assert_eq!(
            (f.agents[2].team, f.agents[2].robot_id, f.agents[2].x),
            (TEAM_YELLOW, 5, 1500.0)
        );
        assert!((f.agents[2].theta - (4.0 - 2.0 * std::f32::consts::PI)).abs() < 1e-6);
        assert_eq!(
            (f.ball.x, f.ball.y, f.ball.status),
            (100.0, 200.0, TRACK_UPDATED)
        );
        let g = stage.process(&packet(100.5, vec![robot(TEAM_BLUE, 1, 2.1)]), 1);
        assert_eq!(g.header.t_capture_ns, 500_000_000);
        assert_eq!(
            (g.agents[2].status, g.agents[2].frames_unseen),
            (TRACK_UNTRACKED, 1)
        );
        assert_eq!(g.agents[0].frames_unseen, 2);
    }
}
