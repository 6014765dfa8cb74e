//! The in-process twin of the live pipeline: the same four per-frame stages on four threads,
//! joined by crossbeam channels instead of shared memory. The baseline that isolates what the
//! process boundary costs, and a determinism check: fed the same frames, it labels them as the
//! four processes do, frame for frame. Its threads wait by the same wake strategies as the
//! processes ([`seeker_process::wake`]), and under `--realtime` take the same priorities.

use std::collections::BTreeMap;
use std::time::Instant;

use crossbeam_channel::{Receiver, Sender, bounded};

use seeker_crf::Recognizer;
use seeker_frames::{
    FLAG_END_OF_STREAM, FeatureFrame, Frame, FrameRate, LabelFrame, Stage, StageStamps, TrackFrame,
    VisionFrame, monotonic_ns,
};
use seeker_process::SendingRate;
use seeker_process::realtime::RealtimeStatus;
use seeker_process::stage::PipelineStage;
use seeker_process::wake::{Pacer, Waiter, Wake, WakeArgs, WakeInEffect, WakeStats};
use seeker_report::ClassifierSummary;

use crate::{ClassifierError, ClassifierStage, FeatureStage};
use seeker_frontend::{SourceConfig, SourceKind, TrackerStage, VisionSource};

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
    /// Each thread's wake strategy in effect, its waiting, and its scheduling.
    pub wake: BTreeMap<String, (Wake, WakeStats, RealtimeStatus)>,
}

/// How the twin's threads wait: one strategy for all, and a real-time base priority (the
/// classifier's; each thread upstream one higher, as in the processes' plan).
#[derive(Debug, Clone, Default)]
pub struct TwinLatency {
    pub wake: WakeArgs,
    pub realtime_priority: Option<u8>,
}

impl TwinLatency {
    /// What the thread `rank` places upstream of the classifier asks for (call on that thread).
    fn enter(&self, thread: &str, rank: u8) -> WakeInEffect {
        let args = WakeArgs {
            realtime_priority: self.realtime_priority.map(|p| p + rank),
            ..self.wake.clone()
        };
        args.enter(thread)
    }
}

type ThreadWake = (String, (Wake, WakeStats, RealtimeStatus));

fn report(thread: &str, latency: &WakeInEffect, stats: WakeStats) -> ThreadWake {
    (
        thread.to_string(),
        (latency.wake, stats, latency.realtime.clone()),
    )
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
    rate: SendingRate,
    tx: Sender<F>,
    pacer: &mut Pacer,
    mut next: impl FnMut(u64) -> F,
) -> u64 {
    let start = monotonic_ns() + 1_000_000;
    for k in 0..frames {
        if let Some(p) = rate.period() {
            pacer.wait_until(start + k * p.as_nanos() as u64, || false);
        }
        let mut frame = next(k);
        stamp_source(&mut frame, k, k + 1 == frames);
        if tx.send(frame).is_err() {
            return k;
        }
    }
    frames
}

/// Takes the next frame, waiting by `waiter`'s strategy; `None` once the sender is gone.
fn receive<I>(rx: &Receiver<I>, waiter: &mut Waiter) -> Option<I> {
    if waiter.anticipate(|| {}, || !rx.is_empty(), || false)
        && let Ok(frame) = rx.try_recv()
    {
        return Some(frame);
    }
    rx.recv().ok()
}

fn observe<I: Frame>(waiter: &mut Waiter, frame: &I) {
    let published = frame.stamps().published_ns.iter().max().copied();
    waiter.observe(frame.header().seq, published.unwrap_or(0));
}

/// One stage's thread, as the live runtime runs a stage: each frame to
/// [`PipelineStage::process`], what it emits to `send`, until the end of stream or a `send`
/// whose receiver is gone.
fn serve<S: PipelineStage>(
    stage: &mut S,
    rx: Receiver<S::Input>,
    mut waiter: Waiter,
    mut send: impl FnMut(&S::Output) -> bool,
) -> Result<WakeStats, S::Error> {
    while let Some(frame) = receive(&rx, &mut waiter) {
        let mut open = true;
        stage.process(&frame, monotonic_ns(), &mut |out| open &= send(out))?;
        if !open || frame.header().end_of_stream() {
            break;
        }
        observe(&mut waiter, &frame);
    }
    Ok(waiter.stats())
}

/// Runs the twin to the end of its source. `tracker` turns vision frames into tracks (unused
/// for a track source); `rate` paces the source (or not, at max: then every thread blocks).
pub fn run(
    source: TwinSource,
    mut tracker: TrackerStage,
    model: &Recognizer,
    lag: usize,
    rate: SendingRate,
    frame_rate: FrameRate,
    latency: &TwinLatency,
) -> Result<TwinRun, ClassifierError> {
    let mut latency = latency.clone();
    if rate == SendingRate::Max && latency.wake.wake == Wake::Predictive {
        latency.wake.wake = Wake::Block;
    }
    let latency = &latency;
    let mut classifier = ClassifierStage::new(model, lag, frame_rate)?;
    let mut features = FeatureStage::for_model(model);
    let began = Instant::now();
    let (track_tx, track_rx) = bounded::<TrackFrame>(DEPTH);
    let (feature_tx, feature_rx) = bounded::<FeatureFrame>(DEPTH);
    let mut labels = Vec::new();
    let mut failure = None;
    let mut wake = BTreeMap::new();
    let published = std::thread::scope(|s| {
        let source = s.spawn(move || {
            let has_tracker = !matches!(source, TwinSource::Tracks(_));
            let me = latency.enter("source", if has_tracker { 3 } else { 2 });
            let mut pacer = Pacer::new(&me);
            let (sent, tracker_wake) = match source {
                TwinSource::Tracks(frames) => (
                    feed(frames.len() as u64, rate, track_tx, &mut pacer, |k| {
                        frames[k as usize]
                    }),
                    None,
                ),
                vision_source => {
                    let (vision_tx, vision_rx) = bounded::<VisionFrame>(DEPTH);
                    let tracker = &mut tracker;
                    std::thread::scope(|inner| {
                        let tracking = inner.spawn(move || {
                            let me = latency.enter("tracker", 2);
                            let Ok(stats) = serve(tracker, vision_rx, Waiter::new(&me), |t| {
                                track_tx.send(*t).is_ok()
                            });
                            report("tracker", &me, stats)
                        });
                        let sent = match vision_source {
                            TwinSource::Live { kind, seed, frames } => {
                                let mut world = VisionSource::new(&SourceConfig::new(kind), seed)
                                    .expect("default configurations are valid");
                                feed(frames, rate, vision_tx, &mut pacer, |_| {
                                    world.next_frame(Some(monotonic_ns())).0
                                })
                            }
                            TwinSource::Vision(frames) => {
                                feed(frames.len() as u64, rate, vision_tx, &mut pacer, |k| {
                                    frames[k as usize]
                                })
                            }
                            TwinSource::Tracks(_) => unreachable!("handled above"),
                        };
                        let tracked = tracking.join().expect("the tracker thread does not panic");
                        (sent, Some(tracked))
                    })
                }
            };
            let source = report("source", &me, pacer.stats());
            (sent, source, tracker_wake)
        });
        let featuring = s.spawn(move || {
            let me = latency.enter("features", 1);
            let Ok(stats) = serve(&mut features, track_rx, Waiter::new(&me), |f| {
                feature_tx.send(*f).is_ok()
            });
            report("features", &me, stats)
        });
        let classifying = s.spawn(|| {
            let me = latency.enter("classifier", 0);
            let waiter = Waiter::new(&me);
            let stats = serve(&mut classifier, feature_rx, waiter, |label| {
                labels.push(*label);
                true
            })
            .unwrap_or_else(|e| {
                failure = Some(e);
                WakeStats::default()
            });
            report("classifier", &me, stats)
        });
        let classified = classifying
            .join()
            .expect("the classifier thread does not panic");
        let featured = featuring
            .join()
            .expect("the features thread does not panic");
        let (sent, source, tracked) = source.join().expect("the source thread does not panic");
        wake.extend([classified, featured, source].into_iter().chain(tracked));
        sent
    });
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(TwinRun {
        summary: classifier.stats.summary(),
        frames_published: published,
        labels,
        wall_seconds: began.elapsed().as_secs_f64(),
        wake,
    })
}

/// The tracker a twin uses for a source: the truth for the sim world, the EKF otherwise.
pub fn tracker_for(kind: SourceKind) -> TrackerStage {
    TrackerStage::for_source(&SourceConfig::new(kind))
}
