//! A real log as a stream of camera frames, in capture-time order, in bounded memory: what
//! `replay` publishes and `seeker info` summarises from a 1 GB match log without holding it.
//!
//! Two things make a log's records unlike the frames the tracker wants, and both are local:
//! types 2 and 4 repeat each camera frame within milliseconds (a short window of recent frame
//! numbers per camera finds the repeat), and the cameras run unsynchronised, so their frames
//! interleave slightly out of capture order (a heap of the next [`REORDER`] frames puts them
//! back). `tests` check the stream gives exactly the frames the whole-log reader does.
//!
//! The whole-log reader ([`read_path`], [`SslLog`]) is the stream collected, with the log's
//! summary and the conversion of its camera frames to [`VisionFrame`]s.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, HashMap, VecDeque};

use seeker_frames::{
    CameraDetections, Detection, GroundTruth, Header, LABEL_UNKNOWN, MAX_BALL_DETECTIONS,
    MAX_DETECTIONS, StageStamps, TEAM_YELLOW, VisionFrame,
};

use crate::messages::CameraFrame;
use crate::ssl_log::{Records, SslLogError, TYPE_VISION_2010, decode_vision_record, open};

/// Frames held back to put the cameras' frames in capture order.
pub const REORDER: usize = 64;
/// Recent frame numbers remembered per camera to drop the type-2/type-4 repeats.
const RECENT: usize = 32;

/// A frame waiting in the reorder heap, ordered by capture time, then camera; `legacy`: it came
/// in the 2010 wrapper, which the 2014 one's copy of the same frame replaces.
struct Waiting(CameraFrame, bool);

impl PartialEq for Waiting {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}
impl Eq for Waiting {}
impl PartialOrd for Waiting {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Waiting {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0
            .t_capture
            .total_cmp(&other.0.t_capture)
            .then(self.0.camera_id.cmp(&other.0.camera_id))
            .then(self.0.frame_number.cmp(&other.0.frame_number))
    }
}

/// What the stream has counted so far.
#[derive(Debug, Clone, Default)]
pub struct StreamCounts {
    pub records_by_type: BTreeMap<i32, usize>,
    pub duplicates: usize,
    pub detections_without_id: usize,
    pub wrappers_without_detection: usize,
    /// From the last geometry message read.
    pub field_size_mm: Option<(f64, f64)>,
}

/// Drops the repeats of a camera frame already seen: a log's type-2 and type-4 records, a
/// duplicated datagram. Remembers the last [`RECENT`] frame numbers per camera.
#[derive(Debug, Default)]
pub struct RepeatFilter {
    recent: HashMap<u32, VecDeque<u32>>,
}

impl RepeatFilter {
    /// Whether camera `camera_id`'s frame `frame_number` was seen already; remembers it if not.
    pub fn is_repeat(&mut self, camera_id: u32, frame_number: u32) -> bool {
        let recent = self.recent.entry(camera_id).or_default();
        if recent.contains(&frame_number) {
            return true;
        }
        if recent.len() == RECENT {
            recent.pop_front();
        }
        recent.push_back(frame_number);
        false
    }
}

/// Puts camera frames in capture order, holding back at most `depth` of them, and drops the
/// repeats: what a log's stream ([`CameraFrames`], 64 deep) and a live feed (0 deep: every
/// frame goes on at once) both do to ssl-vision's frames.
pub struct CameraSequencer {
    repeats: RepeatFilter,
    heap: BinaryHeap<Reverse<Waiting>>,
    depth: usize,
    pub duplicates: usize,
}

impl CameraSequencer {
    pub fn new(depth: usize) -> Self {
        Self {
            repeats: RepeatFilter::default(),
            heap: BinaryHeap::new(),
            depth,
            duplicates: 0,
        }
    }

    /// Frames waiting to go on.
    pub fn waiting(&self) -> usize {
        self.heap.len()
    }

    /// Takes a frame to sequence; false (and counted) when it repeats one already taken. A
    /// log records each frame twice, in the legacy wrapper and in the current one (what
    /// ssl-vision sends live, `t_sent` 0.1 ms apart): the current one's copy stands, where it
    /// comes while the legacy copy still waits.
    pub fn offer(&mut self, frame: CameraFrame, legacy: bool) -> bool {
        if self.repeats.is_repeat(frame.camera_id, frame.frame_number) {
            self.duplicates += 1;
            if !legacy {
                let key = (frame.camera_id, frame.frame_number);
                let before = self.heap.len();
                self.heap.retain(|Reverse(Waiting(f, old))| {
                    !(*old && (f.camera_id, f.frame_number) == key)
                });
                if self.heap.len() < before {
                    self.heap.push(Reverse(Waiting(frame, false)));
                }
            }
            return false;
        }
        self.heap.push(Reverse(Waiting(frame, legacy)));
        true
    }

    /// The earliest captured frame, once more than `depth` wait, or (`flush`) while any do.
    pub fn next_ready(&mut self, flush: bool) -> Option<CameraFrame> {
        if self.heap.len() > self.depth || (flush && !self.heap.is_empty()) {
            self.heap.pop().map(|Reverse(Waiting(f, _))| f)
        } else {
            None
        }
    }

    /// Lets go of every waiting frame (a stream's end, a source's error).
    pub fn clear(&mut self) {
        self.heap.clear();
    }
}

/// The camera frames of a log, deduplicated, in capture-time order.
pub struct CameraFrames<R: std::io::Read> {
    records: Records<R>,
    sequencer: CameraSequencer,
    pub counts: StreamCounts,
    ended: bool,
}

impl<R: std::io::Read> CameraFrames<R> {
    pub fn new(reader: R) -> Result<Self, SslLogError> {
        Ok(Self {
            records: Records::new(reader)?,
            sequencer: CameraSequencer::new(REORDER),
            counts: StreamCounts::default(),
            ended: false,
        })
    }

    /// Reads records until the sequencer holds more than it keeps back, or the log ends.
    fn fill(&mut self) -> Result<(), SslLogError> {
        while !self.ended && self.sequencer.waiting() <= REORDER {
            let Some(record) = self.records.next() else {
                self.ended = true;
                break;
            };
            let record = record?;
            *self
                .counts
                .records_by_type
                .entry(record.message_type)
                .or_default() += 1;
            let Some(wrapper) =
                decode_vision_record(&record, &mut self.counts.detections_without_id)?
            else {
                continue;
            };
            if let Some(size) = wrapper.field_size {
                self.counts.field_size_mm = Some(size);
            }
            let Some(frame) = wrapper.detection else {
                self.counts.wrappers_without_detection += 1;
                continue;
            };
            let legacy = record.message_type == TYPE_VISION_2010;
            if !self.sequencer.offer(frame, legacy) {
                self.counts.duplicates += 1;
            }
        }
        Ok(())
    }
}

impl<R: std::io::Read> Iterator for CameraFrames<R> {
    type Item = Result<CameraFrame, SslLogError>;
    fn next(&mut self) -> Option<Self::Item> {
        if let Err(e) = self.fill() {
            self.ended = true;
            self.sequencer.clear();
            return Some(Err(e));
        }
        self.sequencer.next_ready(self.ended).map(Ok)
    }
}

/// Camera frames turned into [`VisionFrame`]s as [`SslLog::vision_frames`](crate::SslLog)
/// numbers them: `seq` from 0, capture time since the first frame, no label.
pub struct VisionFrames<R: std::io::Read> {
    pub frames: CameraFrames<R>,
    pub conversion: ConversionStats,
    next_seq: u64,
    t0: Option<f64>,
}

impl<R: std::io::Read> VisionFrames<R> {
    pub fn new(reader: R) -> Result<Self, SslLogError> {
        Ok(Self {
            frames: CameraFrames::new(reader)?,
            conversion: ConversionStats::default(),
            next_seq: 0,
            t0: None,
        })
    }
}

/// One camera frame as a [`VisionFrame`] numbered `seq`, its time taken from `t0`.
pub fn to_vision_frame(
    cam: &CameraFrame,
    seq: u64,
    t0: f64,
    stats: &mut ConversionStats,
) -> VisionFrame {
    let mut frame: VisionFrame = bytemuck::Zeroable::zeroed();
    let t_ns = ((cam.t_capture - t0) * 1e9).round().max(0.0) as u64;
    frame.header = Header::new(seq, t_ns, LABEL_UNKNOWN);
    frame.t_frame = cam.t_capture;
    frame.truth = GroundTruth::UNKNOWN;
    frame.stamps = StageStamps::default();
    let block = frame.push_camera().expect("an empty frame has room");
    fill_camera(block, cam, stats);
    frame
}

impl<R: std::io::Read> Iterator for VisionFrames<R> {
    type Item = Result<VisionFrame, SslLogError>;
    fn next(&mut self) -> Option<Self::Item> {
        let cam = match self.frames.next()? {
            Ok(c) => c,
            Err(e) => return Some(Err(e)),
        };
        let t0 = *self.t0.get_or_insert(cam.t_capture);
        let frame = to_vision_frame(&cam, self.next_seq, t0, &mut self.conversion);
        self.next_seq += 1;
        Some(Ok(frame))
    }
}

/// Capture spacings are binned at 1 µs up to 100 ms for their median: constant memory per
/// camera whatever the log's length.
const SPACING_BINS: usize = 100_000;

/// One camera's running figures.
struct CameraAcc {
    frames: usize,
    first: u32,
    last: u32,
    previous: Option<(u32, f64)>,
    spacing: Vec<u32>,
    spacings: u64,
}

/// Builds a [`LogSummary`] frame by frame (each camera's frames in their order).
#[derive(Default)]
pub struct SummaryBuilder {
    cameras: BTreeMap<u32, CameraAcc>,
    robots: BTreeMap<(u8, u8), (usize, std::collections::BTreeSet<u32>)>,
    frames: usize,
    detections: usize,
    latency: f64,
    t_min: f64,
    t_max: f64,
}

impl SummaryBuilder {
    pub fn new() -> Self {
        Self {
            t_min: f64::INFINITY,
            t_max: f64::NEG_INFINITY,
            ..Self::default()
        }
    }

    pub fn add(&mut self, f: &CameraFrame) {
        self.frames += 1;
        self.detections += f.robots.len();
        self.latency += f.t_sent - f.t_capture;
        self.t_min = self.t_min.min(f.t_capture);
        self.t_max = self.t_max.max(f.t_capture);
        let cam = self.cameras.entry(f.camera_id).or_insert(CameraAcc {
            frames: 0,
            first: f.frame_number,
            last: f.frame_number,
            previous: None,
            spacing: vec![0; SPACING_BINS],
            spacings: 0,
        });
        cam.frames += 1;
        cam.first = cam.first.min(f.frame_number);
        cam.last = cam.last.max(f.frame_number);
        if let Some((n, t)) = cam.previous
            && f.frame_number == n.wrapping_add(1)
        {
            let bin = ((f.t_capture - t) * 1e6).round();
            if (0.0..SPACING_BINS as f64).contains(&bin) {
                cam.spacing[bin as usize] += 1;
                cam.spacings += 1;
            }
        }
        cam.previous = Some((f.frame_number, f.t_capture));
        for r in &f.robots {
            let entry = self.robots.entry((r.team, r.robot_id)).or_default();
            entry.0 += 1;
            entry.1.insert(f.camera_id);
        }
    }

    pub fn finish(self, counts: &StreamCounts) -> LogSummary {
        let cameras = self
            .cameras
            .into_iter()
            .map(|(camera_id, c)| {
                // The upper median, as a sort and index at len / 2 gives.
                let mut seen = 0u64;
                let median = c
                    .spacing
                    .iter()
                    .position(|&n| {
                        seen += u64::from(n);
                        seen > c.spacings / 2
                    })
                    .map_or(f64::NAN, |bin| bin as f64 * 1e-6);
                let span = u64::from(c.last - c.first) + 1;
                CameraSummary {
                    camera_id,
                    frames: c.frames,
                    first_frame_number: c.first,
                    last_frame_number: c.last,
                    missing_frame_numbers: span.saturating_sub(c.frames as u64),
                    median_period_s: median,
                    rate_hz: 1.0 / median,
                }
            })
            .collect();
        let n = self.frames.max(1) as f64;
        LogSummary {
            records_by_type: counts.records_by_type.clone(),
            camera_frames: self.frames,
            duplicates_dropped: counts.duplicates,
            duration_s: if self.t_max >= self.t_min {
                self.t_max - self.t_min
            } else {
                0.0
            },
            cameras,
            robots: self
                .robots
                .into_iter()
                .map(|((team, robot_id), (detections, cams))| RobotSummary {
                    team: team_name(team),
                    robot_id,
                    detections,
                    cameras: cams.into_iter().collect(),
                })
                .collect(),
            mean_robots_per_camera_frame: self.detections as f64 / n,
            mean_latency_s: self.latency / n,
            field_size_mm: counts.field_size_mm,
        }
    }
}

/// A decoded log.
#[derive(Debug, Clone, Default)]
pub struct SslLog {
    /// Camera frames, deduplicated, in capture-time order (as [`CameraFrames`] reads them).
    pub frames: Vec<CameraFrame>,
    /// Records by message type.
    pub records_by_type: BTreeMap<i32, usize>,
    /// Vision records dropped as repeats of a (camera, frame number) already read.
    pub duplicates: usize,
    /// Robot detections without a robot id (they cannot be tracked).
    pub detections_without_id: usize,
    /// Detection frames with no detection message inside (geometry-only wrappers).
    pub wrappers_without_detection: usize,
    /// Field length and width from the last geometry message, mm.
    pub field_size_mm: Option<(f64, f64)>,
}

/// Decodes a whole log file, plain or gzipped, reading it as a stream.
pub fn read_path(path: &std::path::Path) -> Result<SslLog, SslLogError> {
    let stream = open(path).map_err(|e| SslLogError::Open {
        path: path.display().to_string(),
        detail: e.to_string(),
    })?;
    read(stream)
}

/// Decodes a whole log held in memory.
pub fn parse(bytes: &[u8]) -> Result<SslLog, SslLogError> {
    read(bytes)
}

/// Decodes a whole log from a stream (the records are read one at a time; the camera frames
/// are kept).
pub fn read(reader: impl std::io::Read) -> Result<SslLog, SslLogError> {
    let mut stream = CameraFrames::new(reader)?;
    let frames = stream.by_ref().collect::<Result<Vec<_>, _>>()?;
    let counts = stream.counts;
    Ok(SslLog {
        frames,
        records_by_type: counts.records_by_type,
        duplicates: counts.duplicates,
        detections_without_id: counts.detections_without_id,
        wrappers_without_detection: counts.wrappers_without_detection,
        field_size_mm: counts.field_size_mm,
    })
}

/// How the log's camera frames became [`VisionFrame`]s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ConversionStats {
    /// Detections beyond a frame's capacity, dropped lowest confidence first.
    pub detections_dropped: usize,
    /// Ball detections beyond a frame's capacity, dropped lowest confidence first.
    pub ball_detections_dropped: usize,
}

impl SslLog {
    /// One [`VisionFrame`] per camera frame, in capture-time order (the cameras run
    /// unsynchronised, and the tracker must see time move forward). `seq` counts from 0;
    /// `t_capture_ns` is the capture time since the first frame; the label is unknown.
    pub fn vision_frames(&self) -> (Vec<VisionFrame>, ConversionStats) {
        let mut order: Vec<&CameraFrame> = self.frames.iter().collect();
        order.sort_by(|a, b| {
            a.t_capture
                .total_cmp(&b.t_capture)
                .then(a.camera_id.cmp(&b.camera_id))
        });
        let t0 = order.first().map_or(0.0, |f| f.t_capture);
        let mut stats = ConversionStats::default();
        let frames = order
            .iter()
            .enumerate()
            .map(|(seq, cam)| to_vision_frame(cam, seq as u64, t0, &mut stats))
            .collect();
        (frames, stats)
    }

    /// Capture-time span of the log, seconds.
    pub fn duration_s(&self) -> f64 {
        let (lo, hi) = self
            .frames
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), f| {
                (lo.min(f.t_capture), hi.max(f.t_capture))
            });
        if hi >= lo { hi - lo } else { 0.0 }
    }
}

pub(crate) fn fill_camera(
    block: &mut CameraDetections,
    cam: &CameraFrame,
    stats: &mut ConversionStats,
) {
    block.camera_id = cam.camera_id;
    block.frame_number = cam.frame_number;
    block.t_capture = cam.t_capture;
    block.t_sent = cam.t_sent;
    let robots = most_confident(&cam.robots, MAX_DETECTIONS, |r| r.confidence);
    stats.detections_dropped += cam.robots.len() - robots.len();
    for r in robots {
        block.push(Detection {
            confidence: r.confidence,
            x: r.x,
            y: r.y,
            orientation: r.orientation,
            robot_id: r.robot_id,
            team: r.team,
            _reserved: [0; 2],
        });
    }
    let balls = most_confident(&cam.balls, MAX_BALL_DETECTIONS, |b| b.confidence);
    stats.ball_detections_dropped += cam.balls.len() - balls.len();
    for ball in balls {
        block.push_ball(ball);
    }
}

/// At most `capacity` of `detections`: all of them in their order where they fit, else the
/// most confident.
fn most_confident<T: Clone>(
    detections: &[T],
    capacity: usize,
    confidence: impl Fn(&T) -> f32,
) -> Vec<T> {
    let mut kept = detections.to_vec();
    if kept.len() > capacity {
        kept.sort_by(|a, b| confidence(b).total_cmp(&confidence(a)));
        kept.truncate(capacity);
    }
    kept
}

/// One camera as seen in a log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CameraSummary {
    pub camera_id: u32,
    pub frames: usize,
    pub first_frame_number: u32,
    pub last_frame_number: u32,
    /// Frame numbers between the first and last that never arrived.
    pub missing_frame_numbers: u64,
    /// Median t_capture spacing, seconds, and the rate it implies.
    pub median_period_s: f64,
    pub rate_hz: f64,
}

/// One robot id as seen in a log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobotSummary {
    pub team: &'static str,
    pub robot_id: u8,
    pub detections: usize,
    pub cameras: Vec<u32>,
}

/// What `seeker info` prints about a real log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LogSummary {
    pub records_by_type: BTreeMap<i32, usize>,
    pub camera_frames: usize,
    pub duplicates_dropped: usize,
    pub duration_s: f64,
    pub cameras: Vec<CameraSummary>,
    pub robots: Vec<RobotSummary>,
    pub mean_robots_per_camera_frame: f64,
    pub mean_latency_s: f64,
    pub field_size_mm: Option<(f64, f64)>,
}

pub fn team_name(team: u8) -> &'static str {
    if team == TEAM_YELLOW {
        "yellow"
    } else {
        "blue"
    }
}

impl SslLog {
    pub fn summary(&self) -> LogSummary {
        let mut builder = SummaryBuilder::new();
        for f in &self.frames {
            builder.add(f);
        }
        builder.finish(&StreamCounts {
            records_by_type: self.records_by_type.clone(),
            duplicates: self.duplicates,
            detections_without_id: self.detections_without_id,
            wrappers_without_detection: self.wrappers_without_detection,
            field_size_mm: self.field_size_mm,
        })
    }
}
