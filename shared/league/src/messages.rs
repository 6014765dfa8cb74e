//! The league's messages, generated at build time from its own `.proto` files (`proto/`, as
//! `RoboCup-SSL/ssl-go-tools` publishes them; see `proto/README.md`): ssl-vision's
//! `SSL_WrapperPacket`, the trackers' `TrackerWrapperPacket` and the game controller's
//! `Referee`. Everything that reads one of them — the log reader, the live feeds, `seeker
//! play` — decodes it here, into the plain structs below.
//!
//! proto2's `required` fields: prost reads an absent one as its default (0), as a reader that
//! skips the required-field check would. ssl-vision's C++ writer cannot send a message that
//! lacks one.

use prost::Message;

use seeker_frames::{BallDetection, TEAM_BLUE, TEAM_YELLOW};

/// The generated types (prost's naming: `SSL_WrapperPacket` is [`proto::SslWrapperPacket`]).
#[allow(clippy::all, clippy::pedantic, missing_docs)]
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/_.rs"));
}

/// The 2010 wrapper still in logs (type 2): the same detection frame, an older geometry.
#[allow(clippy::all, clippy::pedantic, missing_docs)]
pub mod legacy {
    pub mod wrapper {
        include!(concat!(
            env!("OUT_DIR"),
            "/legacy/robo_cup2014_legacy.wrapper.rs"
        ));
    }
    pub mod geometry {
        include!(concat!(
            env!("OUT_DIR"),
            "/legacy/robo_cup2014_legacy.geometry.rs"
        ));
    }
}

pub use prost::DecodeError;

/// Which wrapper a vision message is: ssl-vision's current one (a log's type 4, every live
/// datagram) or the legacy one (a log's type 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrapper {
    Current,
    Legacy,
}

/// What one `SSL_WrapperPacket` says: a camera frame, a field size, both or neither.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionPacket {
    pub detection: Option<CameraFrame>,
    /// Field length and width, mm, from a geometry message.
    pub field_size_mm: Option<(f64, f64)>,
    /// Robot detections without a robot id (they cannot be tracked).
    pub detections_without_id: usize,
}

/// Decodes one `SSL_WrapperPacket` (one ssl-vision datagram, or a log's vision record);
/// `receive_ns` is when it arrived (the logger's clock, or this host's).
pub fn decode_vision(
    body: &[u8],
    wrapper: Wrapper,
    receive_ns: i64,
) -> Result<VisionPacket, DecodeError> {
    let (detection, field) = match wrapper {
        Wrapper::Current => {
            let p = proto::SslWrapperPacket::decode(body)?;
            let field = p
                .geometry
                .map(|g| (g.field.field_length, g.field.field_width));
            (p.detection, field)
        }
        Wrapper::Legacy => {
            let p = legacy::wrapper::SslWrapperPacket::decode(body)?;
            let field = p
                .geometry
                .map(|g| (g.field.field_length, g.field.field_width));
            (p.detection, field)
        }
    };
    let mut without_id = 0;
    let detection = detection.map(|d| camera_frame(&d, receive_ns, &mut without_id));
    // A geometry without a field size (proto2 defaults of 0) says nothing about the field.
    let field_size_mm = field
        .map(|(length, width)| (f64::from(length), f64::from(width)))
        .filter(|&(length, width)| length > 0.0 && width > 0.0);
    Ok(VisionPacket {
        detection,
        field_size_mm,
        detections_without_id: without_id,
    })
}

fn camera_frame(
    d: &proto::SslDetectionFrame,
    receive_ns: i64,
    without_id: &mut usize,
) -> CameraFrame {
    let mut robots = Vec::with_capacity(d.robots_yellow.len() + d.robots_blue.len());
    let teams = [(TEAM_YELLOW, &d.robots_yellow), (TEAM_BLUE, &d.robots_blue)];
    for (team, list) in teams {
        for r in list.iter() {
            match r.robot_id.and_then(|id| u8::try_from(id).ok()) {
                Some(robot_id) => robots.push(RobotDetection {
                    team,
                    robot_id,
                    confidence: r.confidence,
                    x: r.x,
                    y: r.y,
                    orientation: r.orientation.unwrap_or(f32::NAN),
                }),
                None => *without_id += 1,
            }
        }
    }
    CameraFrame {
        camera_id: d.camera_id,
        frame_number: d.frame_number,
        t_capture: d.t_capture,
        t_sent: d.t_sent,
        receive_ns,
        robots,
        balls: d
            .balls
            .iter()
            .map(|b| BallDetection {
                confidence: b.confidence,
                x: b.x,
                y: b.y,
                z: b.z.unwrap_or(0.0),
            })
            .collect(),
    }
}

/// One robot as a tracker reports it: metres, as the message has it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedRobotState {
    pub team: u8,
    pub robot_id: u8,
    /// Metres.
    pub x: f32,
    pub y: f32,
    /// Radians.
    pub orientation: f32,
    /// Metres per second; `None` where the tracker gives none.
    pub velocity: Option<(f32, f32)>,
    pub angular_velocity: Option<f32>,
    pub visibility: Option<f32>,
}

/// The ball as a tracker reports it: metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedBallState {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub velocity: Option<(f32, f32)>,
}

/// One `TrackerWrapperPacket`: who sent it and what it tracked.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerPacket {
    pub uuid: String,
    /// The tracker's name ("TIGERs", "ER-Force"), where it gives one.
    pub source_name: Option<String>,
    pub frame_number: u32,
    /// Capture time of the frame it stands for, seconds (Unix time).
    pub timestamp: f64,
    pub robots: Vec<TrackedRobotState>,
    /// The first ball, where there is one (a tracker may report several).
    pub ball: Option<TrackedBallState>,
    /// Robots of no known team or with an id past 255: left out.
    pub robots_unidentified: usize,
}

impl TrackerPacket {
    /// Whether the packet is from the tracker `wanted` names: its uuid or its source name.
    pub fn is_from(&self, wanted: &str) -> bool {
        self.uuid == wanted || self.source_name.as_deref() == Some(wanted)
    }
}

/// Decodes one `TrackerWrapperPacket` (one tracker datagram, or a log's type-5 record).
pub fn decode_tracker(body: &[u8]) -> Result<TrackerPacket, DecodeError> {
    let packet = proto::TrackerWrapperPacket::decode(body)?;
    let (frame_number, timestamp, robots_in, balls) = match packet.tracked_frame {
        Some(f) => (f.frame_number, f.timestamp, f.robots, f.balls),
        None => (0, 0.0, Vec::new(), Vec::new()),
    };
    let mut unidentified = 0;
    let mut robots = Vec::with_capacity(robots_in.len());
    for r in robots_in {
        let team = match r.robot_id.team.map(proto::Team::try_from) {
            Some(Ok(proto::Team::Yellow)) => TEAM_YELLOW,
            Some(Ok(proto::Team::Blue)) => TEAM_BLUE,
            _ => {
                unidentified += 1;
                continue;
            }
        };
        let Some(robot_id) = r.robot_id.id.and_then(|id| u8::try_from(id).ok()) else {
            unidentified += 1;
            continue;
        };
        robots.push(TrackedRobotState {
            team,
            robot_id,
            x: r.pos.x,
            y: r.pos.y,
            orientation: r.orientation,
            velocity: r.vel.map(|v| (v.x, v.y)),
            angular_velocity: r.vel_angular,
            visibility: r.visibility,
        });
    }
    Ok(TrackerPacket {
        uuid: packet.uuid,
        source_name: packet.source_name,
        frame_number,
        timestamp,
        robots,
        ball: balls.first().map(|b| TrackedBallState {
            x: b.pos.x,
            y: b.pos.y,
            z: b.pos.z,
            velocity: b.vel.map(|v| (v.x, v.y)),
        }),
        robots_unidentified: unidentified,
    })
}

/// What the game controller says, as far as a recognizer needs it: the league's own codes,
/// named by [`stage_name`] and [`command_name`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefereeState {
    /// When the game controller sent it, µs since the Unix epoch.
    pub packet_timestamp_us: u64,
    pub command_timestamp_us: u64,
    pub stage: i32,
    pub command: i32,
    pub command_counter: u32,
    /// Where the ball is to be placed (ball placement), mm.
    pub designated_position: Option<(f32, f32)>,
    /// Which team the command is for: yellow, blue, or neither (`None`).
    pub team: Option<u8>,
    pub next_command: Option<i32>,
    /// Whether blue defends the positive half, where it says.
    pub blue_on_positive_half: Option<bool>,
}

/// A stage's name as the league spells it ("NORMAL_FIRST_HALF"), or its code.
pub fn stage_name(code: i32) -> String {
    proto::referee::Stage::try_from(code)
        .map_or_else(|_| format!("STAGE_{code}"), |s| s.as_str_name().to_string())
}

/// A command's name as the league spells it ("DIRECT_FREE_YELLOW"), or its code.
pub fn command_name(code: i32) -> String {
    proto::referee::Command::try_from(code).map_or_else(
        |_| format!("COMMAND_{code}"),
        |c| c.as_str_name().to_string(),
    )
}

/// Decodes one `Referee` message (the game controller's datagram, or a log's type-3 record).
pub fn decode_referee(body: &[u8]) -> Result<RefereeState, DecodeError> {
    let r = proto::Referee::decode(body)?;
    let name = command_name(r.command);
    let team = if name.ends_with("_YELLOW") {
        Some(TEAM_YELLOW)
    } else if name.ends_with("_BLUE") {
        Some(TEAM_BLUE)
    } else {
        None
    };
    Ok(RefereeState {
        packet_timestamp_us: r.packet_timestamp,
        command_timestamp_us: r.command_timestamp,
        stage: r.stage,
        command: r.command,
        command_counter: r.command_counter,
        designated_position: r.designated_position.map(|p| (p.x, p.y)),
        team,
        next_command: r.next_command,
        blue_on_positive_half: r.blue_team_on_positive_half,
    })
}

impl RefereeState {
    /// The state as the bus and the recordings carry it (header and stamps left to the
    /// publisher).
    pub fn to_frame(&self) -> seeker_frames::RefereeFrame {
        use seeker_frames::TEAM_NONE;
        let (x, y) = self.designated_position.unwrap_or((f32::NAN, f32::NAN));
        let mut f: seeker_frames::RefereeFrame = bytemuck::Zeroable::zeroed();
        f.packet_timestamp_us = self.packet_timestamp_us;
        f.command_timestamp_us = self.command_timestamp_us;
        f.command_counter = self.command_counter;
        f.stage = self.stage;
        f.command = self.command;
        f.next_command = self.next_command.unwrap_or(-1);
        f.designated_x = x;
        f.designated_y = y;
        f.team = self.team.unwrap_or(TEAM_NONE);
        f.blue_on_positive_half = self.blue_on_positive_half.map_or(TEAM_NONE, u8::from);
        f
    }
}

/// Which of the league's feeds a message belongs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channel {
    Vision,
    Tracker,
    Referee,
}

/// A datagram of one of the league's feeds: borrowed from a log's record, or re-encoded.
pub type Datagram<'a> = (Channel, std::borrow::Cow<'a, [u8]>);

/// One detected robot as decoded, before it is fitted into a fixed-size frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotDetection {
    pub team: u8,
    pub robot_id: u8,
    pub confidence: f32,
    pub x: f32,
    pub y: f32,
    /// NaN where the detection carried no orientation.
    pub orientation: f32,
}

/// One camera's detection frame from the log.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    pub camera_id: u32,
    pub frame_number: u32,
    pub t_capture: f64,
    pub t_sent: f64,
    /// The logger's receive time, ns.
    pub receive_ns: i64,
    pub robots: Vec<RobotDetection>,
    /// Every ball ssl-vision found (the ball, and any orange blob it took for one).
    pub balls: Vec<BallDetection>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ssl_log::{TYPE_REFEREE_2013, TYPE_TRACKER_2020};
    use seeker_frames::Frame;

    fn real_records(kind: i32) -> Vec<crate::ssl_log::Record> {
        crate::real_log::records(Some(kind))
    }

    /// The real match's 400 tracker packets: TIGERs' AutoReferee, all 16 robots.
    #[test]
    fn the_real_logs_tracker_packets_decode() {
        let packets: Vec<TrackerPacket> = real_records(TYPE_TRACKER_2020)
            .iter()
            .map(|r| decode_tracker(&r.body).unwrap())
            .collect();
        assert_eq!(packets.len(), 400);
        assert!(
            packets
                .iter()
                .all(|p| p.source_name.as_deref() == Some("TIGERs"))
        );
        assert_eq!(packets.iter().map(|p| p.robots.len()).max(), Some(16));
        // TIGERs sends a new frame at an unchanged time now and then (7 times here).
        assert!(
            packets
                .windows(2)
                .all(|w| w[0].timestamp <= w[1].timestamp && w[0].frame_number < w[1].frame_number)
        );
        assert!(packets.iter().all(|p| p.robots_unidentified == 0));
        // Metres, on a 12 × 9 m field.
        let r = packets[0].robots[0];
        assert!(r.x.abs() < 6.5 && r.y.abs() < 5.0, "{r:?}");
    }

    /// The real match's 396 referee messages: known stages and commands, valid frames.
    #[test]
    fn the_real_logs_referee_messages_decode() {
        let states: Vec<RefereeState> = real_records(TYPE_REFEREE_2013)
            .iter()
            .map(|r| decode_referee(&r.body).unwrap())
            .collect();
        assert_eq!(states.len(), 396);
        for s in &states {
            assert!(!stage_name(s.stage).starts_with("STAGE_"), "{s:?}");
            assert!(!command_name(s.command).starts_with("COMMAND_"), "{s:?}");
            assert!(s.to_frame().validate().is_ok());
        }
        assert!(
            states
                .windows(2)
                .all(|w| w[0].packet_timestamp_us <= w[1].packet_timestamp_us)
        );
    }

    #[test]
    fn a_command_for_a_team_names_it() {
        let r = proto::Referee {
            command: proto::referee::Command::DirectFreeYellow as i32,
            designated_position: Some(proto::referee::Point { x: 100.0, y: -50.0 }),
            ..Default::default()
        };
        let s = decode_referee(&r.encode_to_vec()).unwrap();
        assert_eq!(s.team, Some(TEAM_YELLOW));
        assert_eq!(command_name(s.command), "DIRECT_FREE_YELLOW");
        let f = s.to_frame();
        assert_eq!(
            (f.team, f.designated_x, f.next_command),
            (TEAM_YELLOW, 100.0, -1)
        );
        let stop = proto::Referee {
            command: proto::referee::Command::Stop as i32,
            ..Default::default()
        };
        let f = decode_referee(&stop.encode_to_vec()).unwrap().to_frame();
        assert_eq!(f.team, seeker_frames::TEAM_NONE);
        assert!(f.designated_x.is_nan());
    }
}
