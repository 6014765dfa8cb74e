//! Datasets: the source and tracker stages chained in one process, with what they measured.

use serde::Serialize;

use seeker_frames::{MAX_AGENTS, TRACK_UNTRACKED, TrackFrame, VisionFrame};
use seeker_tagworld::{ConfigError, Snapshot};

use crate::{SourceConfig, TrackerStage, VisionSource};

pub mod soccer;

/// Detections further than this from the truth are the camera model's outliers (displaced
/// 100–500 mm); the raw-detection RMSE is quoted without them, as the tracker's gate is.
pub const OUTLIER_MM: f64 = 50.0;

/// How well the tracker followed the truth.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TrackingReport {
    /// Tracked position against the truth at the frame's time, mm.
    pub position_rmse_mm: f64,
    /// Raw detections (outliers excluded) against the truth at their capture time, mm.
    pub raw_rmse_mm: f64,
    /// `position_rmse_mm / raw_rmse_mm`: below 1 when tracking beats the raw detections.
    pub rmse_ratio: f64,
    /// Raw detections including outliers, mm.
    pub raw_rmse_with_outliers_mm: f64,
    pub velocity_rmse_mm_s: f64,
    pub mean_nis: f64,
    pub gate_accept_rate: f64,
    pub detections: u64,
    pub gated: u64,
    pub invalid: u64,
    pub resets: u64,
    /// Robot-frames with no usable track.
    pub untracked_robot_frames: u64,
}

/// What a generated dataset holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetSummary {
    pub source: String,
    pub seed: u64,
    pub frames: u64,
    pub seconds: f64,
    pub tags: u64,
    pub tags_per_minute: f64,
    /// Frames with each robot as seeker, by slot.
    pub label_counts: Vec<u64>,
    /// `None` for the `sim` source (no tracker).
    pub tracking: Option<TrackingReport>,
}

#[derive(Debug, Default)]
struct Accumulator {
    pos_sq: f64,
    pos_n: u64,
    vel_sq: f64,
    raw_sq: f64,
    raw_n: u64,
    raw_all_sq: f64,
    raw_all_n: u64,
    untracked: u64,
}

impl Accumulator {
    fn add_detections(&mut self, vision: &VisionFrame, truth: &Snapshot) {
        for cam in vision.cameras() {
            let dt = cam.t_capture - truth.t;
            for d in cam.robots() {
                let Some(r) = truth.robots.get(d.robot_id as usize) else {
                    continue;
                };
                let at = r.pos + r.vel * dt;
                let e2 = (d.x as f64 - at.x).powi(2) + (d.y as f64 - at.y).powi(2);
                self.raw_all_sq += e2;
                self.raw_all_n += 1;
                if e2.sqrt() < OUTLIER_MM {
                    self.raw_sq += e2;
                    self.raw_n += 1;
                }
            }
        }
    }

    fn add_track(&mut self, track: &TrackFrame, truth: &Snapshot) {
        for (r, t) in track.agents().iter().zip(&truth.robots) {
            if r.status == TRACK_UNTRACKED {
                self.untracked += 1;
                continue;
            }
            self.pos_sq += (r.x as f64 - t.pos.x).powi(2) + (r.y as f64 - t.pos.y).powi(2);
            self.vel_sq += (r.vx as f64 - t.vel.x).powi(2) + (r.vy as f64 - t.vel.y).powi(2);
            self.pos_n += 1;
        }
    }
}

/// What a dataset's recording says of itself: `seeker dataset` writes it, and Python's
/// `seeker.simulate` returns it.
pub fn metadata(
    cfg: &SourceConfig,
    seed: u64,
    frames: u64,
) -> std::collections::BTreeMap<String, String> {
    std::collections::BTreeMap::from([
        ("kind".to_string(), "dataset".to_string()),
        ("source".to_string(), cfg.kind.name().to_string()),
        ("seed".to_string(), seed.to_string()),
        ("robots".to_string(), cfg.world.robots.to_string()),
        ("frames".to_string(), frames.to_string()),
        ("rate_hz".to_string(), cfg.world.rate_hz.to_string()),
        (
            "config".to_string(),
            serde_json::to_string(cfg).expect("a source configuration serializes"),
        ),
        (
            "seeker_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ])
}

/// Runs `cfg`'s source and tracker for `frames` ticks from `seed`: the labelled
/// [`TrackFrame`]s of a training dataset, and what was measured on the way.
pub fn generate(
    cfg: &SourceConfig,
    seed: u64,
    frames: u64,
) -> Result<(Vec<TrackFrame>, DatasetSummary), ConfigError> {
    let mut out = Vec::with_capacity(frames as usize);
    let summary = generate_into(cfg, seed, frames, |_, track| {
        out.push(*track);
        Ok::<(), std::convert::Infallible>(())
    })
    .map_err(|e| match e {
        GenerateError::Config(c) => c,
        GenerateError::Sink(never) => match never {},
    })?;
    Ok((out, summary))
}

/// Why [`generate_into`] (or the soccer world's) stopped: the world's configuration `C`, or
/// the sink's error `E`.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError<E, C = ConfigError> {
    #[error(transparent)]
    Config(#[from] C),
    #[error(transparent)]
    Sink(E),
}

/// Like [`generate`], but hands each frame pair to `sink` as it is made (to write a recording
/// without holding it in memory, or to report progress); a sink error stops the run.
pub fn generate_into<E>(
    cfg: &SourceConfig,
    seed: u64,
    frames: u64,
    mut sink: impl FnMut(&VisionFrame, &TrackFrame) -> Result<(), E>,
) -> Result<DatasetSummary, GenerateError<E>> {
    let mut source = VisionSource::new(cfg, seed)?;
    let mut tracker = TrackerStage::for_source(cfg);
    let mut acc = Accumulator::default();
    let mut label_counts = vec![0u64; cfg.world.robots];
    for _ in 0..frames {
        let (vision, truth) = source.next_frame(None);
        let track = tracker.track(&vision);
        acc.add_detections(&vision, truth);
        acc.add_track(&track, truth);
        label_counts[truth.seeker] += 1;
        sink(&vision, &track).map_err(GenerateError::Sink)?;
    }

    let seconds = frames as f64 * cfg.world.dt();
    let tags = source.world().tags();
    let tracking = tracker.stats().map(|s| {
        let position_rmse_mm = (acc.pos_sq / acc.pos_n as f64).sqrt();
        let raw_rmse_mm = (acc.raw_sq / acc.raw_n as f64).sqrt();
        TrackingReport {
            position_rmse_mm,
            raw_rmse_mm,
            rmse_ratio: position_rmse_mm / raw_rmse_mm,
            raw_rmse_with_outliers_mm: (acc.raw_all_sq / acc.raw_all_n as f64).sqrt(),
            velocity_rmse_mm_s: (acc.vel_sq / acc.pos_n as f64).sqrt(),
            mean_nis: s.mean_nis(),
            gate_accept_rate: s.gate_accept_rate(),
            detections: s.detections,
            gated: s.gated,
            invalid: s.invalid,
            resets: s.resets,
            untracked_robot_frames: acc.untracked,
        }
    });
    Ok(DatasetSummary {
        source: cfg.kind.name().to_string(),
        seed,
        frames,
        seconds,
        tags,
        tags_per_minute: tags as f64 / (seconds / 60.0),
        label_counts,
        tracking,
    })
}

/// What a recording of [`TrackFrame`]s holds: labels, tags, track health and, where the
/// truth is known, tracking error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackSummary {
    pub frames: u64,
    /// Span of the frames' vision-clock times, seconds.
    pub seconds: f64,
    /// Frames with each slot (or class) as the label, as many as the widest frame has slots;
    /// with the label none (nobody holds the role); and with no label.
    pub label_counts: Vec<u64>,
    pub none: u64,
    pub unlabelled: u64,
    /// Changes of label between consecutive frames labelled with a slot or class.
    pub tags: u64,
    pub tags_per_minute: f64,
    /// Robot-frames by track status: updated, coasting, untracked.
    pub updated: u64,
    pub coasting: u64,
    pub untracked: u64,
    /// Frames whose `seq` does not follow the previous frame's.
    pub seq_gaps: u64,
    /// Tracked position against the truth carried in the frames, where it is.
    pub position_rmse_mm: Option<f64>,
}

pub fn summarize_tracks(frames: &[TrackFrame]) -> TrackSummary {
    use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN, TRACK_COASTING, TRACK_UPDATED};
    let mut s = TrackSummary {
        frames: frames.len() as u64,
        seconds: match (frames.first(), frames.last()) {
            (Some(a), Some(b)) => b.t_frame - a.t_frame,
            _ => 0.0,
        },
        label_counts: vec![
            0;
            frames
                .iter()
                .map(|f| f.num_agents as usize)
                .max()
                .unwrap_or(0)
                .min(MAX_AGENTS)
        ],
        none: 0,
        unlabelled: 0,
        tags: 0,
        tags_per_minute: 0.0,
        updated: 0,
        coasting: 0,
        untracked: 0,
        seq_gaps: 0,
        position_rmse_mm: None,
    };
    let (mut sq, mut n) = (0.0, 0u64);
    let mut previous: Option<&TrackFrame> = None;
    for f in frames {
        let label = f.header.truth_label;
        match s.label_counts.get_mut(label as usize) {
            Some(c) => *c += 1,
            None if label == LABEL_NONE => s.none += 1,
            None => s.unlabelled += 1,
        }
        if let Some(p) = previous {
            let (a, b) = (p.header.truth_label, label);
            let held = |l: u8| l != LABEL_UNKNOWN && l != LABEL_NONE;
            if held(a) && held(b) && a != b {
                s.tags += 1;
            }
            if f.header.seq != p.header.seq + 1 {
                s.seq_gaps += 1;
            }
        }
        for (i, r) in f.agents().iter().enumerate() {
            match r.status {
                TRACK_UPDATED => s.updated += 1,
                TRACK_COASTING => s.coasting += 1,
                _ => s.untracked += 1,
            }
            let truth = f.truth.poses().get(i).filter(|_| f.truth.is_valid());
            if let Some(t) = truth
                && r.status != TRACK_UNTRACKED
            {
                sq += (r.x as f64 - t.x as f64).powi(2) + (r.y as f64 - t.y as f64).powi(2);
                n += 1;
            }
        }
        previous = Some(f);
    }
    if s.seconds > 0.0 {
        s.tags_per_minute = s.tags as f64 / (s.seconds / 60.0);
    }
    if n > 0 {
        s.position_rmse_mm = Some((sq / n as f64).sqrt());
    }
    s
}
