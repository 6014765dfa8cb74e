//! The wire: the fixed-size frames every Seeker stage sends, records and replays.
//!
//! One definition serves the live services (iceoryx2 shared memory, hence `#[repr(C)]`,
//! `Copy` and [`ZeroCopySend`]), the recordings (the frame's little-endian bytes, hence
//! [`Pod`]) and the offline tool. Each frame type has a stable type name and a layout version;
//! change a layout and bump its version, and old recordings are refused by name.
//!
//! A frame's way through the pipeline: [`VisionFrame`] (camera detections) → [`TrackFrame`]
//! (EKF state of up to [`MAX_AGENTS`] agents and a ball) → [`FeatureFrame`] (observation
//! functions) → [`LabelFrame`] (which agent holds the role: in tag, who is seeker). Every frame carries a [`Header`] (sequence number, capture
//! time, ground-truth label where known) and ends with a [`StageStamps`] trailer that each
//! stage stamps on receipt and on publication. Beside a dataset's TrackFrames, an
//! [`ActivityFrame`] carries every agent's activity and the agent it concerns (the truth);
//! [`ActivityFeatureFrame`] and [`ActivityLabelFrame`] the activity model's features and answers, live.
//!
//! ```
//! use seeker_frames::{Frame, FrameRate, Header, TrackFrame};
//! let rate = FrameRate::new(30.0)?; // a run's rate gives its deadline: one period
//! assert_eq!(rate.deadline_ns(), 33_333_333);
//! let mut track: TrackFrame = bytemuck::Zeroable::zeroed();
//! track.header = Header::new(7, rate.period_ns(), 0);
//! track.num_agents = 3;
//! let copy: TrackFrame = bytemuck::pod_read_unaligned(track.as_bytes()); // as a recording reads it
//! assert!(copy.validate().is_ok() && copy.header.seq == 7 && copy.agents().len() == 3);
//! # Ok::<(), String>(())
//! ```

use bytemuck::{Pod, Zeroable};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

mod activity;
mod clock;
pub mod legacy;
pub mod rate;
mod validate;

pub use activity::{
    ActivityFeatureFrame, ActivityFrame, ActivityLabelFrame, MAX_ACTIVITY_CLASSES,
    MAX_ACTIVITY_PAIRS, MAX_ACTIVITY_ROWS, MAX_LIVE_CLASSES,
};

pub use clock::monotonic_ns;
pub use rate::{FrameRate, format_hz};
pub use validate::FrameError;

/// Agent slots a [`TrackFrame`] carries, and labels a [`LabelFrame`] can weigh: 11 against 11
/// with room to spare, or a football match's 22 players.
pub const MAX_AGENTS: usize = 32;
/// Cameras one [`VisionFrame`] can carry (the simulator uses two, a real log one per frame).
pub const MAX_CAMERAS: usize = 4;
/// Robot detections per camera frame: every agent a frame can carry, in one camera.
pub const MAX_DETECTIONS: usize = MAX_AGENTS;
/// Ball detections per camera frame: ssl-vision reports every orange blob, the ball and a few
/// false ones (a shirt, a reflection); the tracker picks among them.
pub const MAX_BALL_DETECTIONS: usize = 4;
/// Observation-function values one [`FeatureFrame`] can carry.
pub const MAX_OBSERVATIONS: usize = 384;
/// The longest look-ahead of the classifier's fixed-lag decoder: 10 s at 60 Hz.
pub const MAX_LAG: usize = 600;
/// The ground-truth label where none is known (real logs).
pub const LABEL_UNKNOWN: u8 = u8::MAX;
/// The label "no agent holds the role", for a task that has it (nobody holds the ball).
pub const LABEL_NONE: u8 = u8::MAX - 1;

/// ssl-vision's team colours, as stored in [`Detection::team`] and [`TrackedAgent::team`].
pub const TEAM_BLUE: u8 = 0;
pub const TEAM_YELLOW: u8 = 1;

/// [`TrackedAgent::status`]: the slot is absent this frame (never seen, lost, or hidden from
/// a broadcast camera); an absent agent cannot hold the role.
pub const TRACK_UNTRACKED: u8 = 0;
/// [`TrackedAgent::status`]: updated by a detection in this frame.
pub const TRACK_UPDATED: u8 = 1;
/// [`TrackedAgent::status`]: predicted only (missed or gated detection).
pub const TRACK_COASTING: u8 = 2;

/// The pipeline stages, in order; indices into [`StageStamps`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// `vision-sim` or `replay`.
    Source = 0,
    Tracker = 1,
    Features = 2,
    Classifier = 3,
}

pub const NUM_STAGES: usize = 4;

impl Stage {
    pub const ALL: [Stage; NUM_STAGES] = [
        Stage::Source,
        Stage::Tracker,
        Stage::Features,
        Stage::Classifier,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Source => "source",
            Stage::Tracker => "tracker",
            Stage::Features => "features",
            Stage::Classifier => "classifier",
        }
    }
}

/// What every frame starts with.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.Header.v2")]
pub struct Header {
    /// The source's frame counter; kept by every stage, so a gap downstream is a lost frame.
    pub seq: u64,
    /// CLOCK_MONOTONIC nanoseconds when the source produced the frame (live), or simulated
    /// time since the start of the recording (offline).
    pub t_capture_ns: u64,
    /// The slot that holds the role (in tag, the seeker), [`LABEL_NONE`] or [`LABEL_UNKNOWN`].
    pub truth_label: u8,
    /// [`FLAG_END_OF_STREAM`] and future bits.
    pub flags: u8,
    pub _reserved: [u8; 6],
}

/// [`Header::flags`]: the source's last frame. Every stage passes it on and then ends, so a
/// finite run drains through the pipeline and stops with nothing lost.
pub const FLAG_END_OF_STREAM: u8 = 1;

impl Header {
    pub fn new(seq: u64, t_capture_ns: u64, truth_label: u8) -> Self {
        Self {
            seq,
            t_capture_ns,
            truth_label,
            flags: 0,
            _reserved: [0; 6],
        }
    }

    pub fn end_of_stream(&self) -> bool {
        self.flags & FLAG_END_OF_STREAM != 0
    }
}

/// CLOCK_MONOTONIC nanoseconds at which each stage received and published the frame; 0 where
/// a stage has not seen it. Per-hop latency is `received[k + 1] − published[k]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.StageStamps.v1")]
pub struct StageStamps {
    pub received_ns: [u64; NUM_STAGES],
    pub published_ns: [u64; NUM_STAGES],
}

impl StageStamps {
    pub fn mark_received(&mut self, stage: Stage) {
        self.received_ns[stage as usize] = monotonic_ns();
    }
    pub fn mark_published(&mut self, stage: Stage) {
        self.published_ns[stage as usize] = monotonic_ns();
    }
}

/// A planar pose in field coordinates: millimetres, radians, origin at the field centre.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.RobotPose.v1")]
pub struct RobotPose {
    pub x: f32,
    pub y: f32,
    pub theta: f32,
}

/// The simulator's true poses of its agents (slot i = agent i), carried alongside what the
/// cameras saw so that tracking error can be measured anywhere downstream. `valid == 0` for
/// real data.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.GroundTruth.v2")]
pub struct GroundTruth {
    pub poses: [RobotPose; MAX_AGENTS],
    /// Poses in use: `poses[..count]`.
    pub count: u32,
    pub valid: u32,
}

impl GroundTruth {
    pub const UNKNOWN: GroundTruth = GroundTruth {
        poses: [RobotPose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        }; MAX_AGENTS],
        count: 0,
        valid: 0,
    };

    /// The truth of `poses.len()` agents (at most [`MAX_AGENTS`]; the rest are dropped).
    pub fn known(poses: &[RobotPose]) -> Self {
        let mut truth = Self::UNKNOWN;
        let n = poses.len().min(MAX_AGENTS);
        truth.poses[..n].copy_from_slice(&poses[..n]);
        truth.count = n as u32;
        truth.valid = 1;
        truth
    }

    pub fn is_valid(&self) -> bool {
        self.valid != 0
    }

    /// The poses in use.
    pub fn poses(&self) -> &[RobotPose] {
        &self.poses[..(self.count as usize).min(MAX_AGENTS)]
    }
}

/// One robot as ssl-vision reports it (`SSL_DetectionRobot`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.Detection.v1")]
pub struct Detection {
    pub confidence: f32,
    /// Millimetres.
    pub x: f32,
    /// Millimetres.
    pub y: f32,
    /// Radians.
    pub orientation: f32,
    pub robot_id: u8,
    /// [`TEAM_BLUE`] or [`TEAM_YELLOW`].
    pub team: u8,
    pub _reserved: [u8; 2],
}

/// One ball as ssl-vision reports it (`SSL_DetectionBall`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.BallDetection.v1")]
pub struct BallDetection {
    pub confidence: f32,
    /// Millimetres.
    pub x: f32,
    pub y: f32,
    /// Millimetres above the floor, where the camera estimates it (0: not said).
    pub z: f32,
}

/// One camera's detection frame (`SSL_DetectionFrame`): its robots and its balls.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.CameraDetections.v3")]
pub struct CameraDetections {
    /// Vision clock, seconds: when the image was taken.
    pub t_capture: f64,
    /// Vision clock, seconds: when ssl-vision sent the detections.
    pub t_sent: f64,
    pub camera_id: u32,
    pub frame_number: u32,
    pub num_robots: u32,
    pub num_balls: u32,
    pub robots: [Detection; MAX_DETECTIONS],
    pub balls: [BallDetection; MAX_BALL_DETECTIONS],
}

impl CameraDetections {
    /// The detections present (`num_robots` clamped to capacity; [`Frame::validate`] rejects
    /// frames whose count is out of range).
    pub fn robots(&self) -> &[Detection] {
        &self.robots[..(self.num_robots as usize).min(MAX_DETECTIONS)]
    }

    /// Appends a detection; returns false (and drops it) when the frame is full.
    pub fn push(&mut self, detection: Detection) -> bool {
        let n = self.num_robots as usize;
        if n >= MAX_DETECTIONS {
            return false;
        }
        self.robots[n] = detection;
        self.num_robots += 1;
        true
    }

    /// The ball detections present (`num_balls` clamped to capacity).
    pub fn balls(&self) -> &[BallDetection] {
        &self.balls[..(self.num_balls as usize).min(MAX_BALL_DETECTIONS)]
    }

    /// Appends a ball detection; returns false (and drops it) when the frame is full.
    pub fn push_ball(&mut self, ball: BallDetection) -> bool {
        let n = self.num_balls as usize;
        if n >= MAX_BALL_DETECTIONS {
            return false;
        }
        self.balls[n] = ball;
        self.num_balls += 1;
        true
    }
}

/// What the cameras saw at one instant: the source stage's output.
///
/// The simulator puts both cameras of one 60 Hz tick into one frame; a real log, whose cameras
/// run unsynchronised, gives one frame per camera frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.VisionFrame.v4")]
pub struct VisionFrame {
    pub header: Header,
    /// Vision clock, seconds: the instant this frame stands for; the tracker reports its
    /// state at this time.
    pub t_frame: f64,
    pub num_cameras: u32,
    pub _reserved: u32,
    pub truth: GroundTruth,
    pub cameras: [CameraDetections; MAX_CAMERAS],
    pub stamps: StageStamps,
}

impl VisionFrame {
    pub fn cameras(&self) -> &[CameraDetections] {
        &self.cameras[..(self.num_cameras as usize).min(MAX_CAMERAS)]
    }

    /// Appends an empty camera block and returns it, or `None` when the frame is full.
    pub fn push_camera(&mut self) -> Option<&mut CameraDetections> {
        let n = self.num_cameras as usize;
        if n >= MAX_CAMERAS {
            return None;
        }
        self.num_cameras += 1;
        self.cameras[n] = CameraDetections::zeroed();
        Some(&mut self.cameras[n])
    }

    pub fn detection_count(&self) -> usize {
        self.cameras().iter().map(|c| c.robots().len()).sum()
    }
}

/// The tracker's estimate of one agent (a robot, a player): one slot of a [`TrackFrame`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.TrackedAgent.v1")]
pub struct TrackedAgent {
    /// Millimetres.
    pub x: f32,
    pub y: f32,
    /// Radians, in (−π, π].
    pub theta: f32,
    /// Millimetres per second.
    pub vx: f32,
    pub vy: f32,
    /// Radians per second.
    pub omega: f32,
    /// Covariance summary: √(½ trace) of the position block (mm), σθ (rad), √(½ trace) of the
    /// velocity block (mm/s).
    pub sigma_xy: f32,
    pub sigma_theta: f32,
    pub sigma_v: f32,
    /// Consecutive frames without an accepted detection.
    pub frames_unseen: u32,
    pub robot_id: u8,
    pub team: u8,
    /// [`TRACK_UNTRACKED`] (absent), [`TRACK_UPDATED`] or [`TRACK_COASTING`].
    pub status: u8,
    pub _reserved: u8,
}

impl TrackedAgent {
    /// Whether the slot holds an agent this frame (updated or coasting).
    pub fn present(&self) -> bool {
        self.status != TRACK_UNTRACKED
    }
}

/// The one object the agents play with (a ball), where the source has it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.TrackedBall.v1")]
pub struct TrackedBall {
    /// Millimetres.
    pub x: f32,
    pub y: f32,
    /// Millimetres above the field (0 where the source gives none).
    pub z: f32,
    /// Millimetres per second.
    pub vx: f32,
    pub vy: f32,
    /// √(½ trace) of the position covariance, mm (0 where the source gives none).
    pub sigma_xy: f32,
    /// [`TRACK_UNTRACKED`] (no ball this frame), [`TRACK_UPDATED`] or [`TRACK_COASTING`].
    pub status: u8,
    pub _reserved: [u8; 7],
}

/// Every agent's tracked state at one instant: the tracker's output and a training dataset's
/// row. Slot i is the same agent in every frame of a stream; `agents[..num_agents]` are in
/// use, and a slot in use may be absent in a frame (see [`TrackedAgent::present`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.TrackFrame.v3")]
pub struct TrackFrame {
    pub header: Header,
    /// Vision clock, seconds (see [`VisionFrame::t_frame`]).
    pub t_frame: f64,
    /// Slots in use, at most [`MAX_AGENTS`].
    pub num_agents: u32,
    pub _reserved: u32,
    pub agents: [TrackedAgent; MAX_AGENTS],
    pub ball: TrackedBall,
    pub truth: GroundTruth,
    pub stamps: StageStamps,
}

impl TrackFrame {
    /// The slots in use.
    pub fn agents(&self) -> &[TrackedAgent] {
        &self.agents[..(self.num_agents as usize).min(MAX_AGENTS)]
    }
}

/// The agent model's features of one frame, as bit masks: bit k of `unary[i]` says unary
/// function k fires for slot i; a change of holder from j to i scores `leave[j]` (what the old
/// holder alone says), `enter[i]` (what the new holder alone says) and `pair[j·MAX_AGENTS + i]`
/// (what the two say together); `stay[j]` the holder j staying. A hand-written catalog
/// (`seeker_features::agent`) fills unary, stay and pair; a generated space's selection
/// (`seeker_features::space`) numbers its selected functions per mask, so a model that selects
/// at most 64 of a family (32 of the pairs') fits.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
pub struct AgentMasks {
    /// Slots described: those of the TrackFrame (with a task's "nobody" slot where it has one).
    pub agents: u32,
    /// Bit i: slot i is present (an absent agent has no features and cannot hold the role).
    pub present: u32,
    pub unary: [u64; MAX_AGENTS],
    pub stay: [u64; MAX_AGENTS],
    pub enter: [u64; MAX_AGENTS],
    pub leave: [u64; MAX_AGENTS],
    pub pair: [u32; MAX_AGENTS * MAX_AGENTS],
}

impl AgentMasks {
    pub fn present(&self, i: usize) -> bool {
        i < MAX_AGENTS && self.present >> i & 1 == 1
    }
}

/// Observation-function values g(x) for one frame: the feature server's output. A paper
/// model's plan fills `values`; the agent model's fills `agent` (and no values).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.FeatureFrame.v5")]
pub struct FeatureFrame {
    pub header: Header,
    pub t_frame: f64,
    /// Nanoseconds the feature server spent computing `values` (or `agent`).
    pub compute_ns: u64,
    /// Identifies the observation plan (which functions, in which order) of the model, or the
    /// agent model's catalog.
    pub plan_id: u64,
    pub num_values: u32,
    /// Observation functions evaluated for this frame (`num_values` for a paper plan).
    pub functions: u32,
    pub values: [f64; MAX_OBSERVATIONS],
    pub agent: AgentMasks,
    pub stamps: StageStamps,
}

impl FeatureFrame {
    pub fn values(&self) -> &[f64] {
        &self.values[..(self.num_values as usize).min(MAX_OBSERVATIONS)]
    }
}

/// The classifier's answer for one frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.LabelFrame.v4")]
pub struct LabelFrame {
    pub header: Header,
    pub t_frame: f64,
    /// P(slot i holds the role | observations so far), for i < `num_labels`.
    pub marginals: [f64; MAX_AGENTS],
    /// P(no agent holds the role | …), for a task that has "none" (0 otherwise).
    pub marginal_none: f64,
    /// Nanoseconds the feature server spent on this frame (copied for the report).
    pub feature_compute_ns: u64,
    /// Observation functions the feature server computed for this frame (for the report).
    pub observation_functions: u32,
    /// Frames of look-ahead of the decoder that produced `label` (0 = causal filter); wide
    /// enough for every lag the classifier accepts ([`MAX_LAG`]).
    pub lag: u16,
    /// Labels the model weighs: `marginals[..num_labels]`.
    pub num_labels: u8,
    /// The decided label: a slot below `num_labels`, or [`LABEL_NONE`].
    pub label: u8,
    pub stamps: StageStamps,
}

impl LabelFrame {
    /// The marginals in use.
    pub fn marginals(&self) -> &[f64] {
        &self.marginals[..(self.num_labels as usize).min(MAX_AGENTS)]
    }
}

/// No team: a referee command for neither.
pub const TEAM_NONE: u8 = u8::MAX;

/// What the game controller said (the league's `Referee` message): a live league feed's third
/// channel, carried beside the frames as context for the view and the recordings.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.RefereeFrame.v1")]
pub struct RefereeFrame {
    pub header: Header,
    /// When the game controller sent it, µs since the Unix epoch.
    pub packet_timestamp_us: u64,
    /// When the current command was issued, µs since the Unix epoch.
    pub command_timestamp_us: u64,
    pub command_counter: u32,
    /// The league's `Referee.Stage` and `Referee.Command` codes.
    pub stage: i32,
    pub command: i32,
    /// The command that follows (−1: not said).
    pub next_command: i32,
    /// Where the ball is to be placed, mm (NaN: no placement).
    pub designated_x: f32,
    pub designated_y: f32,
    /// Which team the command is for: [`TEAM_BLUE`], [`TEAM_YELLOW`] or [`TEAM_NONE`].
    pub team: u8,
    /// 1: blue defends the positive half, 0: yellow does, [`TEAM_NONE`]: not said.
    pub blue_on_positive_half: u8,
    pub _reserved: [u8; 6],
    pub stamps: StageStamps,
}

/// What the recording, replay and IPC layers need to know of a frame type.
pub trait Frame: Pod + ZeroCopySend + std::fmt::Debug + 'static {
    /// Stable name across processes and files; equals the iceoryx2 type name.
    const TYPE_NAME: &'static str;
    /// Bumped on every change of layout or meaning.
    const LAYOUT_VERSION: u32;
    /// The channel (recordings) and service (IPC) this frame travels on.
    const TOPIC: &'static str;

    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
    fn stamps(&self) -> &StageStamps;
    fn stamps_mut(&mut self) -> &mut StageStamps;

    /// Checks the counts and values a reader must not trust from a file or another process.
    fn validate(&self) -> Result<(), FrameError>;

    /// How to read this type's frames of an older layout (`type_name`, `layout_version`,
    /// `size` bytes each, as a recording's schema names them), where the type still knows it:
    /// old recordings read as before.
    fn older_layout(
        _type_name: &str,
        _layout_version: u32,
        _size: usize,
    ) -> Option<fn(&[u8]) -> Self> {
        None
    }

    /// The frame's bytes as written to recordings (little-endian on every supported target).
    fn as_bytes(&self) -> &[u8] {
        bytemuck::bytes_of(self)
    }
}

macro_rules! impl_frame {
    ($ty:ty, $name:literal, $version:literal, $topic:literal, $validate:path, $older:path) => {
        impl_frame!($ty, $name, $version, $topic, $validate; fn older_layout(
            type_name: &str,
            layout_version: u32,
            size: usize,
        ) -> Option<fn(&[u8]) -> Self> {
            $older(type_name, layout_version, size)
        });
    };
    ($ty:ty, $name:literal, $version:literal, $topic:literal, $validate:path $(; $($extra:tt)*)?) => {
        impl Frame for $ty {
            const TYPE_NAME: &'static str = $name;
            const LAYOUT_VERSION: u32 = $version;
            const TOPIC: &'static str = $topic;
            fn header(&self) -> &Header {
                &self.header
            }
            fn header_mut(&mut self) -> &mut Header {
                &mut self.header
            }
            fn stamps(&self) -> &StageStamps {
                &self.stamps
            }
            fn stamps_mut(&mut self) -> &mut StageStamps {
                &mut self.stamps
            }
            fn validate(&self) -> Result<(), FrameError> {
                $validate(self)
            }
            $($($extra)*)?
        }
    };
}

impl_frame!(
    VisionFrame,
    "seeker.VisionFrame.v4",
    4,
    "vision",
    validate::vision_frame,
    legacy::vision_frame_of
);
impl_frame!(
    TrackFrame,
    "seeker.TrackFrame.v3",
    3,
    "track",
    validate::track_frame
);
impl_frame!(
    FeatureFrame,
    "seeker.FeatureFrame.v5",
    5,
    "features",
    validate::feature_frame
);
impl_frame!(
    LabelFrame,
    "seeker.LabelFrame.v4",
    4,
    "labels",
    validate::label_frame
);
impl_frame!(
    ActivityFrame,
    "seeker.ActivityFrame.v1",
    1,
    "activity",
    activity::activity_frame
);
impl_frame!(
    ActivityFeatureFrame,
    "seeker.ActivityFeatureFrame.v1",
    1,
    "activity-features",
    activity::activity_feature_frame
);
impl_frame!(
    ActivityLabelFrame,
    "seeker.ActivityLabelFrame.v1",
    1,
    "activities",
    activity::activity_label_frame
);
impl_frame!(
    RefereeFrame,
    "seeker.RefereeFrame.v1",
    1,
    "referee",
    validate::referee_frame
);

// Layout is part of the wire contract: a change here must come with a version bump.
const _: () = assert!(std::mem::size_of::<Header>() == 24);
const _: () = assert!(std::mem::size_of::<StageStamps>() == 64);
const _: () = assert!(std::mem::size_of::<CameraDetections>() == 736);
const _: () = assert!(std::mem::size_of::<VisionFrame>() == 3440);
const _: () = assert!(std::mem::size_of::<legacy::VisionFrameV3>() == 3184);
const _: () = assert!(std::mem::size_of::<TrackedAgent>() == 44);
const _: () = assert!(std::mem::size_of::<TrackedBall>() == 32);
const _: () = assert!(std::mem::size_of::<TrackFrame>() == 1936);
const _: () = assert!(std::mem::size_of::<FeatureFrame>() == 8320);
const _: () = assert!(std::mem::size_of::<LabelFrame>() == 376);
const _: () = assert!(std::mem::size_of::<AgentMasks>() == 5128);
const _: () = assert!(std::mem::size_of::<RefereeFrame>() == 136);
const _: () = assert!(std::mem::size_of::<ActivityFrame>() == 168);
const _: () = assert!(std::mem::size_of::<ActivityFeatureFrame>() == 27784);
const _: () = assert!(std::mem::size_of::<ActivityLabelFrame>() == 4280);

#[cfg(test)]
mod tests {
    use super::*;

    fn iceoryx_name<T: ZeroCopySend>() -> &'static str {
        // SAFETY: type_name only returns the literal given to the derive.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn type_names_agree_between_ipc_and_recordings() {
        assert_eq!(iceoryx_name::<VisionFrame>(), VisionFrame::TYPE_NAME);
        assert_eq!(iceoryx_name::<TrackFrame>(), TrackFrame::TYPE_NAME);
        assert_eq!(iceoryx_name::<FeatureFrame>(), FeatureFrame::TYPE_NAME);
        assert_eq!(iceoryx_name::<LabelFrame>(), LabelFrame::TYPE_NAME);
        assert_eq!(iceoryx_name::<RefereeFrame>(), RefereeFrame::TYPE_NAME);
        assert_eq!(iceoryx_name::<ActivityFrame>(), ActivityFrame::TYPE_NAME);
        assert_eq!(
            iceoryx_name::<ActivityFeatureFrame>(),
            ActivityFeatureFrame::TYPE_NAME
        );
        assert_eq!(
            iceoryx_name::<ActivityLabelFrame>(),
            ActivityLabelFrame::TYPE_NAME
        );
    }

    #[test]
    fn bytes_round_trip() {
        let mut f = TrackFrame::zeroed();
        f.header = Header::new(7, 123, 2);
        f.num_agents = 3;
        f.agents[1].x = -1234.5;
        f.agents[2].status = TRACK_COASTING;
        let bytes = f.as_bytes().to_vec();
        let back: TrackFrame = bytemuck::pod_read_unaligned(&bytes);
        assert_eq!(back, f);
        // Little-endian seq at offset 0.
        assert_eq!(&bytes[..8], &7u64.to_le_bytes());
    }

    #[test]
    fn camera_push_stops_at_capacity() {
        let mut cam = CameraDetections::zeroed();
        for _ in 0..MAX_DETECTIONS {
            assert!(cam.push(Detection::default()));
        }
        assert!(!cam.push(Detection::default()));
        assert_eq!(cam.robots().len(), MAX_DETECTIONS);
    }

    #[test]
    fn stamps_record_monotonic_time() {
        let mut s = StageStamps::default();
        s.mark_received(Stage::Tracker);
        s.mark_published(Stage::Tracker);
        assert!(s.received_ns[1] > 0);
        assert!(s.published_ns[1] >= s.received_ns[1]);
        assert_eq!(s.published_ns[0], 0);
    }
}
