//! The league's live feeds, one datagram at a time: what a live source does with each packet
//! before it goes on the bus. ssl-vision's datagrams become [`VisionFrame`]s by the log's own
//! path ([`league::decode_vision`], [`CameraSequencer`], [`to_vision_frame`]); a tracker's
//! become [`TrackerPacket`]s from the one tracker chosen. Whatever a datagram is — cut short,
//! of another message type, a repeat, from a second sender — it is counted, never a crash.

use std::collections::BTreeMap;
use std::net::Ipv4Addr;

use seeker_frames::VisionFrame;

use crate::messages::CameraFrame;
use crate::messages::{self as league, TrackerPacket};
use crate::ssl_stream::{CameraSequencer, ConversionStats, to_vision_frame};

/// One camera as the feed saw it.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraCount {
    pub frames: u64,
    /// Frame numbers never received between the first and the last (lost on the way, or
    /// never sent); a frame that comes late fills its gap.
    pub missing: u64,
    /// Frames that came with a lower frame number than the last (reordered on the way).
    pub reordered: u64,
    /// Times it went quiet for longer than [`PAUSE_NS`] and came back (a camera that
    /// stalled, a network that went down).
    pub pauses: u64,
    /// Silent for longer than [`PAUSE_NS`] when the feed ended: it stopped.
    pub stopped: bool,
}

/// A camera (or tracker) silent this long has paused: 15 frames at 60 Hz.
pub const PAUSE_NS: u64 = 250_000_000;

/// What a feed's datagrams were.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedCounts {
    pub datagrams: u64,
    /// Longer than the receive buffer: cut, and dropped.
    pub oversized: u64,
    /// Not the feed's message (bad protobuf: cut short, garbage, another message type).
    pub malformed: u64,
    /// A valid message with nothing the feed wants in it (another type that happened to
    /// decode, an empty wrapper, a tracker packet without a frame).
    pub foreign: u64,
    /// Said what no real sender says (a time that is not a finite, positive number, a
    /// position that is not finite): dropped.
    pub implausible: u64,
    /// From another sender than the one the feed follows (a second ssl-vision, another
    /// tracker).
    pub other_sender: u64,
    /// A repeat of a frame already taken.
    pub duplicates: u64,
    /// Messages carrying the field's geometry.
    pub geometry: u64,
    /// Frames passed on.
    pub frames: u64,
    /// Frames passed on whose capture came before one already passed on (the tracker takes
    /// them at its own time).
    pub late: u64,
    /// Detections without a robot id, and detections beyond a frame's capacity.
    pub detections_without_id: u64,
    pub detections_dropped: u64,
    /// By camera id (vision); a tracker's frames are camera 0's.
    pub cameras: BTreeMap<u32, CameraCount>,
}

impl FeedCounts {
    /// Another incarnation's counts added to these.
    pub fn add(&mut self, other: &FeedCounts) {
        self.datagrams += other.datagrams;
        self.oversized += other.oversized;
        self.malformed += other.malformed;
        self.foreign += other.foreign;
        self.implausible += other.implausible;
        self.other_sender += other.other_sender;
        self.duplicates += other.duplicates;
        self.geometry += other.geometry;
        self.frames += other.frames;
        self.late += other.late;
        self.detections_without_id += other.detections_without_id;
        self.detections_dropped += other.detections_dropped;
        for (id, c) in &other.cameras {
            let mine = self.cameras.entry(*id).or_default();
            mine.frames += c.frames;
            mine.missing += c.missing;
            mine.reordered += c.reordered;
            mine.pauses += c.pauses;
            mine.stopped = c.stopped;
        }
    }

    /// Datagrams that did not become a frame, whatever the reason.
    pub fn refused(&self) -> u64 {
        self.oversized
            + self.malformed
            + self.foreign
            + self.implausible
            + self.other_sender
            + self.duplicates
    }

    /// One camera's (or the tracker's) frame passed on; `last` holds, per camera, the highest
    /// frame number and the last arrival.
    fn camera(&mut self, frame: &CameraFrame, last: &mut BTreeMap<u32, (u32, u64)>) {
        let arrived = frame.receive_ns as u64;
        let cam = self.cameras.entry(frame.camera_id).or_default();
        cam.frames += 1;
        if let Some(&(number, heard)) = last.get(&frame.camera_id) {
            if frame.frame_number > number {
                cam.missing += u64::from(frame.frame_number - number - 1);
            } else {
                // Not a repeat (those were dropped before): it fills a gap counted missing.
                cam.reordered += 1;
                cam.missing = cam.missing.saturating_sub(1);
            }
            if arrived.saturating_sub(heard) > PAUSE_NS {
                cam.pauses += 1;
            }
        }
        let entry = last
            .entry(frame.camera_id)
            .or_insert((frame.frame_number, arrived));
        *entry = (entry.0.max(frame.frame_number), arrived);
    }

    /// Marks the cameras silent at `now_ns` for longer than [`PAUSE_NS`] as stopped.
    fn finish(&mut self, last: &BTreeMap<u32, (u32, u64)>, now_ns: u64) {
        for (id, &(_, heard)) in last {
            if let Some(cam) = self.cameras.get_mut(id) {
                cam.stopped = now_ns.saturating_sub(heard) > PAUSE_NS;
            }
        }
    }
}

/// Which sender a feed follows: the first one heard (by host), unless told.
#[derive(Debug, Clone, Default)]
struct SenderLock(Option<Ipv4Addr>);

impl SenderLock {
    /// Whether a datagram from `from` is the followed sender's (the first heard becomes it).
    fn admits(&mut self, from: Option<Ipv4Addr>) -> bool {
        match (from, self.0) {
            (None, _) => true,
            (Some(ip), None) => {
                self.0 = Some(ip);
                true
            }
            (Some(ip), Some(locked)) => ip == locked,
        }
    }
}

/// ssl-vision's live datagrams as VisionFrames.
pub struct VisionFeed {
    sequencer: CameraSequencer,
    sender: SenderLock,
    /// Per camera: the highest frame number and the last arrival.
    last_number: BTreeMap<u32, (u32, u64)>,
    t0: Option<f64>,
    latest_capture: f64,
    next_seq: u64,
    conversion: ConversionStats,
    pub counts: FeedCounts,
    /// From the last geometry message.
    pub field_size_mm: Option<(f64, f64)>,
}

impl VisionFeed {
    /// A feed whose first frame is numbered `first_seq`, holding back `reorder` frames to put
    /// the cameras in capture order (0: each frame goes on as it comes).
    pub fn new(reorder: usize, first_seq: u64) -> Self {
        Self {
            sequencer: CameraSequencer::new(reorder),
            sender: SenderLock::default(),
            last_number: BTreeMap::new(),
            t0: None,
            latest_capture: f64::NEG_INFINITY,
            next_seq: first_seq,
            conversion: ConversionStats::default(),
            counts: FeedCounts::default(),
            field_size_mm: None,
        }
    }

    /// One datagram (`truncated`: it was longer than the buffer), from `from`, arrived at
    /// `arrived_ns`: the frame it lets go on, if any.
    pub fn take(
        &mut self,
        datagram: &[u8],
        truncated: bool,
        from: Option<Ipv4Addr>,
        arrived_ns: u64,
    ) -> Option<VisionFrame> {
        self.counts.datagrams += 1;
        if truncated {
            self.counts.oversized += 1;
            return None;
        }
        let packet =
            match league::decode_vision(datagram, league::Wrapper::Current, arrived_ns as i64) {
                Ok(p) => p,
                Err(_) => {
                    self.counts.malformed += 1;
                    return None;
                }
            };
        if packet.detection.is_none() && packet.field_size_mm.is_none() {
            self.counts.foreign += 1;
            return None;
        }
        if !self.sender.admits(from) {
            self.counts.other_sender += 1;
            return None;
        }
        if let Some(size) = packet.field_size_mm {
            self.counts.geometry += 1;
            self.field_size_mm = Some(size);
        }
        let frame = packet.detection?;
        if !plausible(&frame) {
            self.counts.implausible += 1;
            return None;
        }
        self.counts.detections_without_id += packet.detections_without_id as u64;
        if !self.sequencer.offer(frame, false) {
            self.counts.duplicates += 1;
            return None;
        }
        self.release(false)
    }

    /// The frames still held back, one at a time (the feed's end).
    pub fn flush(&mut self) -> Option<VisionFrame> {
        self.release(true)
    }

    /// The feed ends at `now_ns`: which cameras had stopped.
    pub fn finish(&mut self, now_ns: u64) {
        self.counts.finish(&self.last_number, now_ns);
    }

    fn release(&mut self, flush: bool) -> Option<VisionFrame> {
        let cam = self.sequencer.next_ready(flush)?;
        self.counts.camera(&cam, &mut self.last_number);
        if cam.t_capture < self.latest_capture {
            self.counts.late += 1;
        }
        self.latest_capture = self.latest_capture.max(cam.t_capture);
        let t0 = *self.t0.get_or_insert(cam.t_capture);
        let before = self.conversion.detections_dropped;
        let frame = to_vision_frame(&cam, self.next_seq, t0, &mut self.conversion);
        self.counts.detections_dropped += (self.conversion.detections_dropped - before) as u64;
        self.next_seq += 1;
        self.counts.frames += 1;
        Some(frame)
    }
}

/// Times a real ssl-vision sends are Unix seconds; positions are millimetres within a
/// kilometre (the EKF's arithmetic stays finite).
fn plausible(frame: &CameraFrame) -> bool {
    let time = |t: f64| t.is_finite() && t > 0.0;
    let mm = |v: f32| v.is_finite() && v.abs() <= 1000.0 * TRACKED_BOUND;
    time(frame.t_capture)
        && time(frame.t_sent)
        && frame
            .robots
            .iter()
            .all(|r| mm(r.x) && mm(r.y) && r.confidence.is_finite())
}

/// The game controller's live datagrams, as RefereeFrames.
#[derive(Debug, Default)]
pub struct RefereeFeed {
    last: Option<league::RefereeState>,
    pub counts: FeedCounts,
}

impl RefereeFeed {
    /// The last state heard.
    pub fn last(&self) -> Option<&league::RefereeState> {
        self.last.as_ref()
    }

    /// One datagram: the referee frame it is, if it is a newer message than the last.
    pub fn take(
        &mut self,
        datagram: &[u8],
        truncated: bool,
    ) -> Option<seeker_frames::RefereeFrame> {
        self.counts.datagrams += 1;
        if truncated {
            self.counts.oversized += 1;
            return None;
        }
        let Ok(state) = league::decode_referee(datagram) else {
            self.counts.malformed += 1;
            return None;
        };
        if state.packet_timestamp_us == 0 {
            // A message with no time is no game controller's.
            self.counts.foreign += 1;
            return None;
        }
        if self
            .last
            .is_some_and(|last| state.packet_timestamp_us <= last.packet_timestamp_us)
        {
            self.counts.duplicates += 1;
            return None;
        }
        self.last = Some(state);
        self.counts.frames += 1;
        Some(state.to_frame())
    }
}

/// No tracker reports a robot or a ball a kilometre away, or moving at a kilometre a second:
/// such a packet is garbage (and its millimetres would not be finite numbers).
const TRACKED_BOUND: f32 = 1000.0;

/// Whether a tracker's packet says what a tracker can: a Unix time, and every position and
/// velocity (metres) finite and within [`TRACKED_BOUND`].
fn plausible_tracked(packet: &TrackerPacket) -> bool {
    let sane = |v: f32| v.is_finite() && v.abs() <= TRACKED_BOUND;
    let sane_pair = |p: Option<(f32, f32)>| p.is_none_or(|(x, y)| sane(x) && sane(y));
    packet.timestamp.is_finite()
        && packet.timestamp > 0.0
        && packet.robots.iter().all(|r| {
            sane(r.x)
                && sane(r.y)
                && r.orientation.is_finite()
                && sane_pair(r.velocity)
                && r.angular_velocity.is_none_or(f32::is_finite)
        })
        && packet
            .ball
            .is_none_or(|b| sane(b.x) && sane(b.y) && sane(b.z) && sane_pair(b.velocity))
}

/// A tracker's live datagrams, from the one tracker followed.
pub struct TrackerFeed {
    /// The uuid or source name asked for; `None`: the first heard.
    wanted: Option<String>,
    followed: Option<String>,
    last_frame: Option<(u32, f64)>,
    /// The followed tracker's last frame number and arrival, as a camera's.
    last_heard: BTreeMap<u32, (u32, u64)>,
    pub counts: FeedCounts,
}

impl TrackerFeed {
    pub fn new(wanted: Option<String>) -> Self {
        Self {
            wanted,
            followed: None,
            last_frame: None,
            last_heard: BTreeMap::new(),
            counts: FeedCounts::default(),
        }
    }

    /// The tracker followed: its uuid, once heard.
    pub fn followed(&self) -> Option<&str> {
        self.followed.as_deref()
    }

    /// The feed ends at `now_ns`: whether the tracker had stopped.
    pub fn finish(&mut self, now_ns: u64) {
        self.counts.finish(&self.last_heard, now_ns);
    }

    /// One datagram, arrived at `arrived_ns`: the tracker packet it is, if it is the followed
    /// tracker's next frame.
    pub fn take(
        &mut self,
        datagram: &[u8],
        truncated: bool,
        arrived_ns: u64,
    ) -> Option<TrackerPacket> {
        self.counts.datagrams += 1;
        if truncated {
            self.counts.oversized += 1;
            return None;
        }
        let packet = match league::decode_tracker(datagram) {
            Ok(p) => p,
            Err(_) => {
                self.counts.malformed += 1;
                return None;
            }
        };
        if packet.uuid.is_empty() || packet.timestamp == 0.0 {
            self.counts.foreign += 1;
            return None;
        }
        let admitted = match (&self.followed, &self.wanted) {
            (Some(uuid), _) => packet.uuid == *uuid,
            (None, Some(wanted)) => packet.is_from(wanted),
            (None, None) => true,
        };
        if !admitted {
            self.counts.other_sender += 1;
            return None;
        }
        if !plausible_tracked(&packet) {
            self.counts.implausible += 1;
            return None;
        }
        self.followed.get_or_insert_with(|| packet.uuid.clone());
        if let Some((number, time)) = self.last_frame
            && (packet.frame_number <= number || packet.timestamp < time)
        {
            // A repeat, or an older frame arriving after a newer one: the newer one stands. (A
            // new frame at an unchanged time is a frame: TIGERs sends some.)
            self.counts.duplicates += 1;
            return None;
        }
        self.last_frame = Some((packet.frame_number, packet.timestamp));
        let as_camera = CameraFrame {
            camera_id: 0,
            frame_number: packet.frame_number,
            t_capture: packet.timestamp,
            t_sent: packet.timestamp,
            receive_ns: arrived_ns as i64,
            robots: Vec::new(),
            balls: Vec::new(),
        };
        self.counts.camera(&as_camera, &mut self.last_heard);
        self.counts.detections_without_id += packet.robots_unidentified as u64;
        self.counts.frames += 1;
        Some(packet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::proto;
    use crate::ssl_log::TYPE_VISION_2014;
    use prost::Message;

    #[test]
    fn the_real_logs_datagrams_give_the_logs_own_frames() {
        let records = crate::real_log::records(None);
        let file = crate::ssl_stream::read_path(std::path::Path::new(crate::real_log::PATH))
            .unwrap()
            .vision_frames()
            .0;
        // Held back as deep as the log's stream, the feed gives the same frames in its order.
        let mut feed = VisionFeed::new(crate::ssl_stream::REORDER, 0);
        let mut got = Vec::new();
        for r in records
            .iter()
            .filter(|r| r.message_type == TYPE_VISION_2014)
        {
            got.extend(feed.take(&r.body, false, None, 0));
        }
        got.extend(std::iter::from_fn(|| feed.flush()));
        assert_eq!(got.len(), file.len());
        for (a, b) in got.iter().zip(&file) {
            assert_eq!(a.cameras(), b.cameras());
            assert_eq!(a.t_frame, b.t_frame);
            assert_eq!(a.header.seq, b.header.seq);
        }
        assert_eq!(feed.field_size_mm, Some((12_040.0, 9_020.0)));
        assert_eq!(feed.counts.late, 0);
        // Not held back, every frame goes on as it comes: the same frames, some out of
        // capture order, each counted as late.
        let mut live = VisionFeed::new(0, 0);
        let mut n = 0;
        for r in records
            .iter()
            .filter(|r| r.message_type == TYPE_VISION_2014)
        {
            n += usize::from(live.take(&r.body, false, None, 0).is_some());
        }
        assert_eq!(n, file.len());
        assert!(live.flush().is_none());
        assert_eq!(live.counts.frames, file.len() as u64);
        assert!(live.counts.late > 0);
        assert_eq!(live.counts.cameras.len(), 2);
        assert_eq!(
            live.counts.cameras.values().map(|c| c.missing).sum::<u64>(),
            0
        );
    }

    fn packet(camera: u32, frame: u32, t: f64) -> Vec<u8> {
        proto::SslWrapperPacket {
            detection: Some(proto::SslDetectionFrame {
                frame_number: frame,
                t_capture: t,
                t_sent: t + 0.01,
                camera_id: camera,
                robots_blue: vec![proto::SslDetectionRobot {
                    confidence: 0.9,
                    robot_id: Some(1),
                    x: 10.0,
                    y: 20.0,
                    orientation: Some(0.1),
                    ..Default::default()
                }],
                ..Default::default()
            }),
            ..Default::default()
        }
        .encode_to_vec()
    }

    #[test]
    fn every_kind_of_bad_datagram_is_counted_and_none_is_a_frame() {
        let host = Some(Ipv4Addr::new(10, 0, 0, 1));
        let other = Some(Ipv4Addr::new(10, 0, 0, 9));
        let mut feed = VisionFeed::new(0, 0);
        let good = packet(0, 10, 100.0);
        assert!(feed.take(&good, false, host, 0).is_some());
        // A repeat, and the same camera frame from a second ssl-vision.
        assert!(feed.take(&good, false, host, 0).is_none());
        assert!(
            feed.take(&packet(0, 11, 100.016), false, other, 0)
                .is_none()
        );
        // Cut short, cut by the buffer, garbage.
        assert!(feed.take(&good[..good.len() - 3], false, host, 0).is_none());
        assert!(feed.take(&good, true, host, 0).is_none());
        assert!(feed.take(&[0xff; 40], false, host, 0).is_none());
        // A tracker's and a referee's message on the vision port.
        let tracker = proto::TrackerWrapperPacket {
            uuid: "5f1c".into(),
            source_name: Some("TIGERs".into()),
            tracked_frame: None,
        }
        .encode_to_vec();
        let referee = proto::Referee {
            packet_timestamp: 1,
            ..Default::default()
        }
        .encode_to_vec();
        assert!(feed.take(&tracker, false, host, 0).is_none());
        assert!(feed.take(&referee, false, host, 0).is_none());
        // A time no ssl-vision sends.
        assert!(feed.take(&packet(1, 1, f64::NAN), false, host, 0).is_none());
        // Skipped and reordered frame numbers.
        assert!(feed.take(&packet(0, 14, 100.064), false, host, 0).is_some());
        assert!(feed.take(&packet(0, 12, 100.032), false, host, 0).is_some());
        let c = &feed.counts;
        assert_eq!(c.datagrams, 11);
        assert_eq!(c.duplicates, 1);
        assert_eq!(c.other_sender, 1);
        assert_eq!(c.oversized, 1);
        assert_eq!(c.implausible, 1);
        assert_eq!(c.malformed + c.foreign, 4, "{c:?}");
        assert_eq!(c.frames, 3);
        assert_eq!(c.late, 1);
        assert_eq!(
            c.cameras[&0].missing, 2,
            "10 → 14 skips 11, 12, 13; 12 came late"
        );
        assert_eq!(c.cameras[&0].reordered, 1);
        let accounted = c.duplicates
            + c.other_sender
            + c.oversized
            + c.implausible
            + c.malformed
            + c.foreign
            + c.frames;
        assert_eq!(accounted, c.datagrams, "every datagram is one thing");
    }

    #[test]
    fn the_referee_feed_takes_each_newer_message_once() {
        let message = |t: u64, counter: u32| {
            proto::Referee {
                packet_timestamp: t,
                command_counter: counter,
                command: proto::referee::Command::Halt as i32,
                ..Default::default()
            }
            .encode_to_vec()
        };
        let mut feed = RefereeFeed::default();
        assert_eq!(
            feed.take(&message(10, 1), false).unwrap().command_counter,
            1
        );
        assert!(feed.take(&message(10, 1), false).is_none());
        assert!(feed.take(&message(9, 1), false).is_none());
        assert!(feed.take(&message(0, 1), false).is_none());
        assert!(feed.take(&[0xff, 0xff], false).is_none());
        assert!(feed.take(&message(11, 2), true).is_none());
        assert!(feed.take(&message(12, 2), false).is_some());
        let c = &feed.counts;
        assert_eq!((c.datagrams, c.frames, c.duplicates), (7, 2, 2));
        assert_eq!((c.foreign, c.malformed, c.oversized), (1, 1, 1));
        assert_eq!(feed.last().unwrap().packet_timestamp_us, 12);
    }

    #[test]
    fn a_tracker_feed_follows_the_tracker_asked_for() {
        let frame = |uuid: &str, name: &str, n: u32, t: f64| {
            proto::TrackerWrapperPacket {
                uuid: uuid.into(),
                source_name: Some(name.into()),
                tracked_frame: Some(proto::TrackedFrame {
                    frame_number: n,
                    timestamp: t,
                    robots: vec![proto::TrackedRobot {
                        robot_id: proto::RobotId {
                            id: Some(3),
                            team: Some(proto::Team::Yellow as i32),
                        },
                        pos: proto::Vector2 { x: 1.5, y: -0.5 },
                        orientation: 0.25,
                        ..Default::default()
                    }],
                    ..Default::default()
                }),
            }
            .encode_to_vec()
        };
        let mut feed = TrackerFeed::new(Some("ER-Force".into()));
        assert!(
            feed.take(&frame("a", "TIGERs", 1, 10.0), false, 0)
                .is_none()
        );
        let p = feed
            .take(&frame("b", "ER-Force", 1, 10.0), false, 0)
            .unwrap();
        assert_eq!(p.robots[0].robot_id, 3);
        assert_eq!(feed.followed(), Some("b"));
        assert!(
            feed.take(&frame("b", "ER-Force", 1, 10.0), false, 0)
                .is_none()
        );
        assert!(
            feed.take(&frame("b", "ER-Force", 3, 10.03), false, 1)
                .is_some()
        );
        assert!(
            feed.take(&frame("b", "ER-Force", 2, 10.02), false, 2)
                .is_none()
        );
        // Back after a second's silence: a pause; silent at the end: stopped.
        let back = frame("b", "ER-Force", 90, 11.03);
        assert!(feed.take(&back, false, 1_000_000_001).is_some());
        feed.finish(1_300_000_002);
        let c = &feed.counts;
        assert_eq!((c.other_sender, c.duplicates, c.frames), (1, 2, 3));
        assert_eq!(c.cameras[&0].missing, 87, "2, and 4 to 89");
        assert_eq!((c.cameras[&0].pauses, c.cameras[&0].stopped), (1, true));
        // Without a choice, the first heard is followed.
        let mut first = TrackerFeed::new(None);
        assert!(
            first
                .take(&frame("a", "TIGERs", 1, 10.0), false, 0)
                .is_some()
        );
        assert!(
            first
                .take(&frame("b", "ER-Force", 2, 10.1), false, 0)
                .is_none()
        );
    }
}
