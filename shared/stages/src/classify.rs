//! The feature server's and the classifier's per-frame functions.

use seeker_crf::inference::{Filter, FixedLag, L, Unary};
use seeker_crf::{CrfModel, ModelError, Scorer};
use seeker_features::{FeatureExtractor, ObservationPlan, PAPER_ROBOTS};
use seeker_frames::{
    FLAG_END_OF_STREAM, FeatureFrame, FrameRate, Header, LabelFrame, Stage, StageStamps,
    TrackFrame, monotonic_ns,
};
use seeker_report::ClassifierStats;

/// Computes a model's observation functions, and only those.
#[derive(Debug, Clone)]
pub struct FeatureStage {
    extractor: FeatureExtractor,
    /// The most slots a frame has had: the paper's model weighs the first three, and a wider
    /// stream is said once, when it first widens.
    widest: usize,
}

impl FeatureStage {
    pub fn new(plan: ObservationPlan) -> Self {
        Self {
            extractor: FeatureExtractor::new(plan),
            widest: PAPER_ROBOTS,
        }
    }

    pub fn for_model(model: &CrfModel) -> Self {
        Self::new(model.plan())
    }

    pub fn plan(&self) -> &ObservationPlan {
        self.extractor.plan()
    }

    /// The feature server's per-frame function: `out` gets the values, the frame's header and
    /// stamps, and the nanoseconds the values took. A gap in the frames needs no care: the
    /// velocities divide by the frames' time difference.
    pub fn process(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) {
        let agents = frame.agents().len();
        if agents > self.widest {
            self.widest = agents;
            tracing::warn!(
                "frames carry {agents} agents; the paper's model weighs the first {PAPER_ROBOTS} \
                 slots only (labels name slots 0..{PAPER_ROBOTS})"
            );
        }
        self.extractor.process(frame, out);
    }
}

/// How the classifier decides.
#[derive(Debug, Clone)]
enum Decider {
    Filter(Filter),
    /// The smoother, and the headers and stamps of the frames still waiting for their label.
    Lag {
        smoother: FixedLag,
        pending: Vec<(Header, StageStamps, f64, u64)>,
        seen: usize,
    },
}

/// Turns feature frames into labels: the scorer, then the causal filter or the fixed-lag
/// smoother; and the run's accounting as labels leave.
#[derive(Debug, Clone)]
pub struct ClassifierStage {
    scorer: Scorer,
    decider: Decider,
    lag: usize,
    /// The newest frame taken in: a frame at or before it (a restarted source sending again
    /// what was already labelled) is dropped and counted in `repeated`.
    newest_seq: Option<u64>,
    pub repeated: u64,
    pub stats: ClassifierStats,
}

impl ClassifierStage {
    /// `lag` 0 is the causal filter; n > 0 labels each frame n frames later. Its statistics
    /// count a label later than one period of `rate` after its capture as a deadline miss.
    pub fn new(model: &CrfModel, lag: usize, rate: FrameRate) -> Result<Self, ModelError> {
        let scorer = model.scorer(&model.plan())?;
        let decider = if lag == 0 {
            Decider::Filter(Filter::new())
        } else {
            Decider::Lag {
                smoother: FixedLag::new(lag),
                pending: vec![(Header::new(0, 0, 0), StageStamps::default(), 0.0, 0); lag + 1],
                seen: 0,
            }
        };
        Ok(Self {
            scorer,
            decider,
            lag,
            newest_seq: None,
            repeated: 0,
            stats: ClassifierStats::new(rate),
        })
    }

    /// Continues a run after a restart, one label published before at a time: its
    /// statistics count, and no frame at or before it is labelled again.
    pub fn resume_after(&mut self, earlier: &LabelFrame) {
        self.stats.record(earlier);
        self.newest_seq = Some(
            self.newest_seq
                .map_or(earlier.header.seq, |n| n.max(earlier.header.seq)),
        );
    }

    pub fn lag(&self) -> usize {
        self.lag
    }

    /// The classifier's per-frame function. `frame` arrived at `arrived_ns`; `emit` is called
    /// with every label decided now (none while a lag fills), stamped and counted just before
    /// it leaves. At the end of stream the lag's window is flushed.
    pub fn process(
        &mut self,
        frame: &FeatureFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&LabelFrame),
    ) -> Result<(), ModelError> {
        self.scorer.check_frame(frame)?;
        if self.newest_seq.is_some_and(|n| frame.header.seq <= n) {
            self.repeated += 1;
            return Ok(());
        }
        self.newest_seq = Some(frame.header.seq);
        let mut stamps = frame.stamps;
        stamps.received_ns[Stage::Classifier as usize] = arrived_ns;
        let (unary, pair) = self.scorer.potentials(frame.values())?;
        let end = frame.header.end_of_stream();
        let lag = self.lag as u16;
        let functions = frame.num_values;
        match &mut self.decider {
            Decider::Filter(filter) => {
                let belief = filter.step(&unary, &pair);
                let label = make_label(
                    frame.header,
                    stamps,
                    frame.t_frame,
                    frame.compute_ns,
                    belief,
                    0,
                    functions,
                );
                publish(&mut self.stats, label, emit);
            }
            Decider::Lag {
                smoother,
                pending,
                seen,
            } => {
                let ring = pending.len();
                pending[*seen % ring] = (frame.header, stamps, frame.t_frame, frame.compute_ns);
                *seen += 1;
                let mut out: Vec<(usize, Unary)> = Vec::new();
                if let Some(m) = smoother.step(&unary, &pair) {
                    out.push((*seen - 1 - smoother.lag(), m));
                }
                if end {
                    let owed = smoother.flush();
                    let first = *seen - owed.len();
                    out.extend(owed.into_iter().enumerate().map(|(k, m)| (first + k, m)));
                }
                let last = out.len();
                for (k, (index, m)) in out.into_iter().enumerate() {
                    let (mut header, stamps, t, ns) = pending[index % ring];
                    // Only the last label out carries the end of the stream.
                    header.flags &= !FLAG_END_OF_STREAM;
                    if end && k + 1 == last {
                        header.flags |= FLAG_END_OF_STREAM;
                    }
                    let label = make_label(header, stamps, t, ns, m, lag, functions);
                    publish(&mut self.stats, label, emit);
                }
            }
        }
        Ok(())
    }
}

/// Labels recorded tracks offline, frame by frame through the feature server's and the
/// classifier's own functions (what the live pipeline would have published, without its
/// stamps); the last track is taken as the end of the stream, so a lag's window is flushed.
pub fn label_tracks(
    model: &CrfModel,
    lag: usize,
    tracks: &[TrackFrame],
) -> Result<Vec<LabelFrame>, ModelError> {
    let mut features = FeatureStage::for_model(model);
    // Offline there is no deadline: the stamps are not kept.
    let mut classifier = ClassifierStage::new(model, lag, FrameRate::SIMULATOR)?;
    let mut out = <FeatureFrame as bytemuck::Zeroable>::zeroed();
    let mut labels = Vec::with_capacity(tracks.len());
    for (i, track) in tracks.iter().enumerate() {
        let mut track = *track;
        if i + 1 == tracks.len() {
            track.header.flags |= FLAG_END_OF_STREAM;
        }
        features.process(&track, &mut out);
        // Offline there is no run to time: the stamps would mix this clock with the recording's.
        classifier.process(&out, 0, &mut |label| {
            labels.push(LabelFrame {
                stamps: StageStamps::default(),
                ..*label
            })
        })?;
    }
    Ok(labels)
}

fn make_label(
    header: Header,
    stamps: StageStamps,
    t_frame: f64,
    compute_ns: u64,
    marginals: Unary,
    lag: u16,
    observation_functions: u32,
) -> LabelFrame {
    let mut label: LabelFrame = bytemuck::Zeroable::zeroed();
    label.header = header;
    label.t_frame = t_frame;
    label.marginals[..marginals.len()].copy_from_slice(&marginals);
    label.num_labels = marginals.len() as u8;
    label.feature_compute_ns = compute_ns;
    label.label = argmax(&marginals);
    label.lag = lag;
    label.observation_functions = observation_functions;
    label.stamps = stamps;
    label
}

fn publish(stats: &mut ClassifierStats, mut label: LabelFrame, emit: &mut dyn FnMut(&LabelFrame)) {
    label.stamps.published_ns[Stage::Classifier as usize] = monotonic_ns();
    stats.record(&label);
    emit(&label);
}

fn argmax(m: &Unary) -> u8 {
    let mut best = 0;
    for j in 1..L {
        if m[j] > m[best] {
            best = j;
        }
    }
    best as u8
}
