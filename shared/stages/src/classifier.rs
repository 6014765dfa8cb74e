//! The classifier's stage: [`FeatureFrame`] in, [`LabelFrame`] out, for either kind of model
//! ([`Recognizer`]): the paper's three labels, or the agent model over the frame's slots. It
//! counts every label as it leaves ([`ClassifierStats`]), appends it to a ledger if it keeps
//! one, and writes its report at the end.

use std::path::{Path, PathBuf};

use seeker_crf::agent::{self, AgentModel};
use seeker_crf::chain::{self, MAX_LABELS};
use seeker_crf::{ModelError, Recognizer, Scorer};
use seeker_features::PAPER_LABELS;
use seeker_features::agent_catalog::AgentCatalog;
use seeker_frames::{
    FLAG_END_OF_STREAM, FeatureFrame, FrameRate, Header, LabelFrame, MAX_AGENTS, Stage,
    StageStamps, TrackFrame, monotonic_ns,
};
use seeker_process::stage::{PipelineStage, StageRun, stamp_arrival};
use seeker_report::ledger::{LedgerError, LedgerWriter};
use seeker_report::{ClassifierReport, ClassifierStats};

use crate::FeatureStage;

/// Why the classifier stopped.
#[derive(Debug, thiserror::Error)]
pub enum ClassifierError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Ledger(#[from] LedgerError),
    #[error(transparent)]
    Activity(#[from] seeker_crf::activity::LiveActivityError),
    #[error("cannot write the report {path}: {source}")]
    Report {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Turns a feature frame into one frame's potentials over `labels` labels, flat as
/// [`chain`] takes them (`pair[i·labels + j]`, from label i to label j).
#[derive(Debug, Clone)]
enum Potentials {
    Paper(Scorer),
    Agent {
        /// Boxed: a selection's model is far larger than the paper's scorer.
        model: Box<AgentModel>,
        /// exp of its transition potentials, for its filter.
        transitions: agent::Transitions,
    },
}

impl Potentials {
    /// The labels a frame needs: the paper's three, or the frame's slots.
    fn labels(&self, frame: &FeatureFrame) -> usize {
        match self {
            Potentials::Paper(_) => PAPER_LABELS,
            Potentials::Agent { .. } => (frame.agent.agents as usize).clamp(1, MAX_AGENTS),
        }
    }

    fn check_frame(&self, frame: &FeatureFrame) -> Result<(), ModelError> {
        match self {
            Potentials::Paper(scorer) => scorer.check_frame(frame),
            Potentials::Agent { model, .. } => {
                // check() has made sure the model's fingerprint is one of this build's catalogs.
                if frame.plan_id != model.catalog_fingerprint {
                    return Err(match AgentCatalog::of_fingerprint(frame.plan_id) {
                        Some(found) => ModelError::OtherAgentCatalog {
                            found,
                            model: model.catalog(),
                        },
                        None => ModelError::NotAgentFeatures {
                            found: frame.plan_id,
                            values: frame.num_values as usize,
                        },
                    });
                }
                Ok(())
            }
        }
    }

    /// Writes the potentials over `labels` (≥ [`Self::labels`]) labels; with `exp_pairs`,
    /// `pair` gets exp(pair potentials) (the agent filter's input).
    fn compute(
        &self,
        frame: &FeatureFrame,
        labels: usize,
        exp_pairs: bool,
        unary: &mut [f64],
        pair: &mut [f64],
    ) -> Result<(), ModelError> {
        match self {
            Potentials::Paper(scorer) => {
                let (u, p) = scorer.potentials(frame.values())?;
                unary[..PAPER_LABELS].copy_from_slice(&u);
                pair[..PAPER_LABELS * PAPER_LABELS].copy_from_slice(bytemuck::cast_slice(&p));
            }
            Potentials::Agent { model, transitions } if exp_pairs => {
                agent::frame_unary(model.block_weights(), &frame.agent, labels, unary);
                transitions.frame(&frame.agent, labels, pair);
            }
            Potentials::Agent { model, .. } => {
                agent::frame_potentials(model.block_weights(), &frame.agent, labels, unary, pair);
            }
        }
        Ok(())
    }
}

/// How the classifier decides.
#[derive(Debug, Clone)]
enum Decider {
    Filter(chain::Filter),
    /// The agent model's filter, in probability space (no exp per pair).
    AgentFilter(agent::AgentFilter),
    /// The smoother, and the headers and stamps of the frames still waiting for their label.
    Lag {
        smoother: chain::FixedLag,
        pending: Vec<(Header, StageStamps, f64, u64, u32)>,
        seen: usize,
    },
}

impl Decider {
    fn labels(&self) -> usize {
        match self {
            Decider::Filter(f) => f.labels(),
            Decider::AgentFilter(f) => f.labels(),
            Decider::Lag { smoother, .. } => smoother.labels(),
        }
    }

    fn widen(&mut self, labels: usize) {
        match self {
            Decider::Filter(f) => f.widen(labels),
            Decider::AgentFilter(f) => f.widen(labels),
            Decider::Lag { smoother, .. } => smoother.widen(labels),
        }
    }
}

/// Turns feature frames into labels: the potentials, then the causal filter or the fixed-lag
/// smoother; and the run's accounting as labels leave. Allocation-free per frame.
pub struct ClassifierStage {
    potentials: Potentials,
    /// What the model's slots stand for: a label frame names agents (or classes) and none.
    catalog: AgentCatalog,
    decider: Decider,
    lag: usize,
    unary: [f64; MAX_LABELS],
    pair: Vec<f64>,
    /// The newest frame taken in: a frame at or before it (a restarted source sending again
    /// what was already labelled) is dropped and counted in `repeated`.
    newest_seq: Option<u64>,
    pub repeated: u64,
    pub stats: ClassifierStats,
    /// Where every label is appended as it leaves, and the append that failed.
    ledger: Option<LedgerWriter>,
    /// Where its report goes at the end, and the decoder the report names (`filter`, `lag:N`).
    report: Option<PathBuf>,
    decoder: String,
}

impl ClassifierStage {
    /// `lag` 0 is the causal filter; n > 0 labels each frame n frames later. Its statistics
    /// count a label later than one period of `rate` after its capture as a deadline miss.
    pub fn new(model: &Recognizer, lag: usize, rate: FrameRate) -> Result<Self, ModelError> {
        let (potentials, labels) = match model {
            Recognizer::Paper(m) => (Potentials::Paper(m.scorer(&m.plan())?), PAPER_LABELS),
            Recognizer::Agent(m) => {
                m.check()?;
                let transitions = agent::Transitions::new(m.block_weights());
                // Widened to the stream's slots as frames come.
                (
                    Potentials::Agent {
                        model: Box::new(m.clone()),
                        transitions,
                    },
                    1,
                )
            }
        };
        let decider = if lag == 0 {
            match &potentials {
                Potentials::Paper(_) => Decider::Filter(chain::Filter::new(labels)),
                Potentials::Agent { transitions, .. } => {
                    Decider::AgentFilter(agent::AgentFilter::new(labels, transitions))
                }
            }
        } else {
            Decider::Lag {
                smoother: chain::FixedLag::new(labels, lag),
                pending: vec![(Header::new(0, 0, 0), StageStamps::default(), 0.0, 0, 0); lag + 1],
                seen: 0,
            }
        };
        let catalog = match model {
            Recognizer::Paper(_) => AgentCatalog::Tag,
            Recognizer::Agent(m) => m.catalog(),
        };
        Ok(Self {
            potentials,
            catalog,
            decider,
            lag,
            unary: [0.0; MAX_LABELS],
            pair: vec![0.0; MAX_LABELS * MAX_LABELS],
            newest_seq: None,
            repeated: 0,
            stats: ClassifierStats::new(rate),
            ledger: None,
            report: None,
            decoder: String::new(),
        })
    }

    /// Appends every label to the ledger at `dir` as it leaves (`per_segment` labels to a
    /// segment), after resuming after the labels already there: a restarted classifier goes on
    /// counting where its killed incarnation stopped. Returns how many labels were there.
    pub fn keep_ledger(&mut self, dir: &Path, per_segment: u64) -> Result<usize, LedgerError> {
        let (writer, earlier) = LedgerWriter::resume(dir, per_segment, |l| self.resume_after(l))?;
        self.ledger = Some(writer);
        Ok(earlier)
    }

    /// Writes the run's report ([`ClassifierReport`]) to `path` when it ends, naming the
    /// decoder as the run's settings did (`filter`, `lag:N`).
    pub fn report_to(&mut self, path: &Path, decoder: &str) {
        self.report = Some(path.to_path_buf());
        self.decoder = decoder.to_string();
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

    /// The per-frame work on `frame` once more, while waiting for the next: the potentials
    /// into the stage's own scratch (the next frame's pass writes them before it reads them)
    /// and a step of a copy of the decider, so the model's weights and the code are in the
    /// caches when the frame comes, and a read of the histograms' buckets the next label's
    /// counting will likely write. What the stage has decided and counted is untouched (its
    /// statistics are not copied: a copy of their histograms would crowd out the rest).
    fn rehearse_on(&mut self, frame: &FeatureFrame) {
        self.stats.touch();
        let l = self.decider.labels();
        if self.potentials.check_frame(frame).is_err() || self.potentials.labels(frame) > l {
            return;
        }
        let exp_pairs = matches!(self.decider, Decider::AgentFilter(_));
        let (unary, pair) = (&mut self.unary[..l], &mut self.pair[..l * l]);
        if self
            .potentials
            .compute(frame, l, exp_pairs, unary, pair)
            .is_err()
        {
            return;
        }
        let (unary, pair) = (&self.unary[..l], &self.pair[..l * l]);
        match self.decider.clone() {
            Decider::Filter(mut filter) => {
                std::hint::black_box(filter.step(unary, pair));
            }
            Decider::AgentFilter(mut filter) => {
                if let Potentials::Agent { model, .. } = &self.potentials {
                    std::hint::black_box(filter.step(unary, pair, |out| {
                        agent::frame_pairs(model.block_weights(), &frame.agent, l, out)
                    }));
                }
            }
            Decider::Lag { mut smoother, .. } => {
                let mut m = [0.0; MAX_LABELS];
                std::hint::black_box(smoother.step(unary, pair, &mut m[..l]));
            }
        }
    }
}

impl PipelineStage for ClassifierStage {
    type Input = FeatureFrame;
    type Output = LabelFrame;
    type Error = ClassifierError;
    const STAGE: Stage = Stage::Classifier;

    /// The classifier's per-frame function. `frame` arrived at `arrived_ns`; `emit` is called
    /// with every label decided now (none while a lag fills), stamped, counted and in the
    /// ledger just before it leaves. At the end of stream the lag's window is flushed.
    fn process(
        &mut self,
        frame: &FeatureFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&LabelFrame),
    ) -> Result<(), ClassifierError> {
        let Some(mut ledger) = self.ledger.take() else {
            return Ok(self.decide(frame, arrived_ns, emit)?);
        };
        let mut failure = None;
        // The ledger first: a kill between the two then leaves a label the ledger counts and no
        // reader got (as a label still in a reader's buffer does), never a label a reader got
        // and the report counts lost.
        let decided = self.decide(frame, arrived_ns, &mut |label| {
            if let Err(e) = ledger.append(label) {
                failure = Some(e);
            }
            emit(label);
        });
        self.ledger = Some(ledger);
        decided?;
        match failure {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }

    fn rehearse(&mut self, frame: &FeatureFrame) {
        self.rehearse_on(frame);
    }

    fn end(&mut self, run: &StageRun) -> Result<u64, ClassifierError> {
        write_report(
            self.report.as_deref(),
            &self.stats,
            run,
            self.repeated,
            &self.decoder,
        )
    }
}

/// Writes a classifier's report ([`ClassifierReport`]) to `path`, where it has one; returns the
/// frames its summary line says it classified.
pub(crate) fn write_report(
    path: Option<&Path>,
    stats: &ClassifierStats,
    run: &StageRun,
    repeated: u64,
    decoder: &str,
) -> Result<u64, ClassifierError> {
    let stats = stats.summary();
    let said = stats.frames_classified;
    if let Some(path) = path {
        let report = ClassifierReport {
            stats,
            end_of_stream_seq: run.end_of_stream_seq,
            malformed: run.malformed,
            repeated,
            wake: run.wake,
            decoder: decoder.to_string(),
        };
        let json = serde_json::to_string_pretty(&report).expect("a report serializes");
        std::fs::write(path, json).map_err(|source| ClassifierError::Report {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(said)
}

impl ClassifierStage {
    /// The classifier's per-frame work, [`PipelineStage::process`] without the ledger.
    fn decide(
        &mut self,
        frame: &FeatureFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&LabelFrame),
    ) -> Result<(), ModelError> {
        self.potentials.check_frame(frame)?;
        if self.newest_seq.is_some_and(|n| frame.header.seq <= n) {
            self.repeated += 1;
            return Ok(());
        }
        self.newest_seq = Some(frame.header.seq);
        let stamps = stamp_arrival(frame.stamps, Stage::Classifier, arrived_ns);
        // A stream's slots only grow (the tracker gives a newcomer the next slot): a frame
        // narrower than the decider has its missing slots absent.
        let needed = self.potentials.labels(frame);
        if needed > self.decider.labels() {
            self.decider.widen(needed);
        }
        let l = self.decider.labels();
        let exp_pairs = matches!(self.decider, Decider::AgentFilter(_));
        self.potentials.compute(
            frame,
            l,
            exp_pairs,
            &mut self.unary[..l],
            &mut self.pair[..l * l],
        )?;
        let (unary, pair) = (&self.unary[..l], &self.pair[..l * l]);
        let end = frame.header.end_of_stream();
        let lag = self.lag as u16;
        let functions = frame.functions;
        let catalog = self.catalog;
        let filtered = match &mut self.decider {
            Decider::Filter(filter) => Some(filter.step(unary, pair)),
            Decider::AgentFilter(filter) => {
                let Potentials::Agent { model, .. } = &self.potentials else {
                    unreachable!("the agent filter runs the agent model");
                };
                Some(filter.step(unary, pair, |out| {
                    agent::frame_pairs(model.block_weights(), &frame.agent, l, out)
                }))
            }
            Decider::Lag { .. } => None,
        };
        if let Some(belief) = filtered {
            let label = make_label(
                catalog,
                frame.header,
                stamps,
                frame.t_frame,
                frame.compute_ns,
                belief,
                0,
                functions,
            );
            publish(&mut self.stats, label, emit);
            return Ok(());
        }
        match &mut self.decider {
            Decider::Filter(_) | Decider::AgentFilter(_) => {}
            Decider::Lag {
                smoother,
                pending,
                seen,
            } => {
                let ring = pending.len();
                pending[*seen % ring] = (
                    frame.header,
                    stamps,
                    frame.t_frame,
                    frame.compute_ns,
                    functions,
                );
                *seen += 1;
                let mut m = [0.0; MAX_LABELS];
                let decided = smoother.step(unary, pair, &mut m[..l]);
                // At the end the window is flushed too: its last label closes the stream.
                let owed = if end { smoother.flush() } else { Vec::new() };
                if decided {
                    let index = *seen - 1 - smoother.lag();
                    let closes = end && owed.is_empty();
                    emit_pending(
                        &mut self.stats,
                        catalog,
                        pending,
                        index,
                        &m[..l],
                        lag,
                        closes,
                        emit,
                    );
                }
                if end {
                    let count = owed.len() / l;
                    let first = *seen - count;
                    for (k, m) in owed.chunks(l).enumerate() {
                        emit_pending(
                            &mut self.stats,
                            catalog,
                            pending,
                            first + k,
                            m,
                            lag,
                            k + 1 == count,
                            emit,
                        );
                    }
                }
            }
        }
        Ok(())
    }
}

/// Publishes the label of the pending frame `index`; only the last label out carries the end
/// of the stream.
#[allow(clippy::too_many_arguments)]
fn emit_pending(
    stats: &mut ClassifierStats,
    catalog: AgentCatalog,
    pending: &[(Header, StageStamps, f64, u64, u32)],
    index: usize,
    marginals: &[f64],
    lag: u16,
    end_of_stream: bool,
    emit: &mut dyn FnMut(&LabelFrame),
) {
    let (mut header, stamps, t, ns, functions) = pending[index % pending.len()];
    header.flags &= !FLAG_END_OF_STREAM;
    if end_of_stream {
        header.flags |= FLAG_END_OF_STREAM;
    }
    let label = make_label(catalog, header, stamps, t, ns, marginals, lag, functions);
    publish(stats, label, emit);
}

#[allow(clippy::too_many_arguments)]
fn make_label(
    catalog: AgentCatalog,
    header: Header,
    stamps: StageStamps,
    t_frame: f64,
    compute_ns: u64,
    marginals: &[f64],
    lag: u16,
    observation_functions: u32,
) -> LabelFrame {
    let mut label: LabelFrame = bytemuck::Zeroable::zeroed();
    label.header = header;
    label.t_frame = t_frame;
    // A ball game's slots are its agents (or classes) and nobody: none's apart, the label
    // an agent, a class or none.
    let (labels, none) = catalog.write_marginals(marginals, &mut label.marginals);
    label.num_labels = labels as u8;
    label.marginal_none = none;
    label.feature_compute_ns = compute_ns;
    label.label = catalog.label_of_slot(agent::argmax(marginals));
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

/// Labels recorded tracks offline, frame by frame through the feature server's and the
/// classifier's own functions (what the live pipeline would have published, without its
/// stamps); the last track is taken as the end of the stream, so a lag's window is flushed.
pub fn label_tracks(
    model: &Recognizer,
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
        features.compute(&track, &mut out);
        // Offline there is no run to time: the stamps would mix this clock with the recording's.
        classifier.decide(&out, 0, &mut |label| {
            labels.push(LabelFrame {
                stamps: StageStamps::default(),
                ..*label
            })
        })?;
    }
    Ok(labels)
}
