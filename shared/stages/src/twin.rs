//! The in-process twin of the live pipeline: the same four per-frame stages on four threads,
//! joined by crossbeam channels instead of shared memory. The baseline that isolates what the
//! process boundary costs, and a determinism check: fed the same frames, it labels them as the
//! four processes do, frame for frame.

use std::time::Instant;

use crossbeam_channel::{Receiver, Sender, bounded};

use seeker_crf::{CrfModel, ModelError};
use seeker_frames::{
    FLAG_END_OF_STREAM, FeatureFrame, Frame, LabelFrame, Stage, StageStamps, TrackFrame,
    VisionFrame, monotonic_ns,
};
use seeker_report::ClassifierSummary;
use seeker_service::{Rate, sleep_until};

use crate::{ClassifierStage, FeatureStage, SourceConfig, SourceKind, TrackerStage, VisionSource};

/// What feeds the twin.
pub enum TwinSource {
    /// `frames` ticks of the tag world.
    Live {
        kind: SourceKind,
        seed: u64,
        frames: u64,
    },
    /// Recorded VisionFrames, through the tracker.
    Vision(Vec<VisionFrame>),
    /// Recorded TrackFrames (no tracker).
    Tracks(Vec<TrackFrame>),
}

/// What a twin run returns.
pub struct TwinRun {
    pub summary: ClassifierSummary,
    pub frames_published: u64,
    /// Every label, in order.
    pub labels: Vec<LabelFrame>,
    pub wall_seconds: f64,
}

/// Channel depth between stages. A full channel makes its sender wait: nothing is dropped.
const DEPTH: usize = 16;

/// Marks a frame as the source publishes it.
fn stamp_source<F: Frame>(frame: &mut F, seq: u64, last: bool) {
    let header = frame.header_mut();
    header.seq = seq;
    header.t_capture_ns = monotonic_ns();
    if last {
        header.flags |= FLAG_END_OF_STREAM;
    }
    *frame.stamps_mut() = StageStamps::default();
    frame.stamps_mut().mark_published(Stage::Source);
}

/// Sends `frames` (made on demand by `next`) paced by `rate`; returns how many were sent.
fn feed<F: Frame + Send>(
    frames: u64,
    rate: Rate,
    tx: Sender<F>,
    mut next: impl FnMut(u64) -> F,
) -> u64 {
    let start = monotonic_ns() + 1_000_000;
    for k in 0..frames {
        if let Some(p) = rate.period() {
            sleep_until(start + k * p.as_nanos() as u64);
        }
        let mut frame = next(k);
        stamp_source(&mut frame, k, k + 1 == frames);
        if tx.send(frame).is_err() {
            return k;
        }
    }
    frames
}

/// One stage's thread: receive, mark, process, mark, send, until the end of stream.
fn stage<I: Frame + Send, O: Frame + Send>(
    rx: Receiver<I>,
    tx: Sender<O>,
    stage: Stage,
    mut process: impl FnMut(&I) -> O,
) {
    while let Ok(mut frame) = rx.recv() {
        frame.stamps_mut().received_ns[stage as usize] = monotonic_ns();
        let mut out = process(&frame);
        out.stamps_mut().mark_published(stage);
        if tx.send(out).is_err() || frame.header().end_of_stream() {
            break;
        }
    }
}

/// Runs the twin to the end of its source. `tracker` turns vision frames into tracks (unused
/// for a track source); `rate` paces the source (or not, at max).
pub fn run(
    source: TwinSource,
    mut tracker: TrackerStage,
    model: &CrfModel,
    lag: usize,
    rate: Rate,
) -> Result<TwinRun, ModelError> {
    let mut classifier = ClassifierStage::new(model, lag)?;
    let mut features = FeatureStage::for_model(model);
    let began = Instant::now();
    let (track_tx, track_rx) = bounded::<TrackFrame>(DEPTH);
    let (feature_tx, feature_rx) = bounded::<FeatureFrame>(DEPTH);
    let mut labels = Vec::new();
    let mut failure = None;
    let published = std::thread::scope(|s| {
        let source = s.spawn(move || match source {
            TwinSource::Tracks(frames) => {
                feed(frames.len() as u64, rate, track_tx, |k| frames[k as usize])
            }
            vision_source => {
                let (vision_tx, vision_rx) = bounded::<VisionFrame>(DEPTH);
                let tracker = &mut tracker;
                std::thread::scope(|inner| {
                    inner.spawn(move || {
                        stage(vision_rx, track_tx, Stage::Tracker, |f| tracker.process(f))
                    });
                    match vision_source {
                        TwinSource::Live { kind, seed, frames } => {
                            let mut world = VisionSource::new(&SourceConfig::new(kind), seed)
                                .expect("default configurations are valid");
                            feed(frames, rate, vision_tx, |_| {
                                world.next_frame(Some(monotonic_ns())).0
                            })
                        }
                        TwinSource::Vision(frames) => {
                            feed(frames.len() as u64, rate, vision_tx, |k| frames[k as usize])
                        }
                        TwinSource::Tracks(_) => unreachable!("handled above"),
                    }
                })
            }
        });
        s.spawn(move || {
            let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
            stage(track_rx, feature_tx, Stage::Features, |f| {
                features.process(f, &mut out);
                out
            })
        });
        while let Ok(frame) = feature_rx.recv() {
            let arrived = monotonic_ns();
            if let Err(e) = classifier.process(&frame, arrived, &mut |label| labels.push(*label)) {
                failure = Some(e);
                break;
            }
            if frame.header.end_of_stream() {
                break;
            }
        }
        drop(feature_rx);
        source.join().expect("the source thread does not panic")
    });
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(TwinRun {
        summary: classifier.stats.summary(),
        frames_published: published,
        labels,
        wall_seconds: began.elapsed().as_secs_f64(),
    })
}

/// The tracker a twin uses for a source: the truth for the sim world, the EKF otherwise.
pub fn tracker_for(kind: SourceKind) -> TrackerStage {
    TrackerStage::for_source(kind, SourceConfig::new(kind).tracker)
}
