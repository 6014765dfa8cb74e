//! The activity model's two stages: [`ActivityFeatureStage`] (the feature server: TrackFrame
//! in, [`ActivityFeatureFrame`] out) and [`ActivityClassifierStage`] (the classifier:
//! [`ActivityFeatureFrame`] in, every agent's [`ActivityLabelFrame`] out). The classifier
//! accounts for each frame as the paper's does, by a [`LabelFrame`](seeker_frames::LabelFrame) summary in its ledger and
//! statistics (latency, deadline misses, lost frames): [`ActivityLabelFrame::summary`].

use std::path::{Path, PathBuf};

use seeker_crf::activity::{
    ActivityDecider, ActivityFeatures, ActivityRecognizer, CompiledActivity, LiveActivityError,
};
use seeker_features::space::Field;
use seeker_frames::{
    ActivityFeatureFrame, ActivityLabelFrame, FrameRate, Stage, TrackFrame, monotonic_ns,
};
use seeker_process::stage::{PipelineStage, StageRun, stamp_arrival};
use seeker_report::ClassifierStats;
use seeker_report::ledger::{LedgerError, LedgerWriter};

use crate::classifier::{ClassifierError, write_report};

/// The feature server's stage for an activity model.
#[derive(Debug, Clone)]
pub struct ActivityFeatureStage {
    features: ActivityFeatures,
    /// Boxed: the frame is 27 kB.
    out: Box<ActivityFeatureFrame>,
    scratch: Box<ActivityFeatureFrame>,
}

impl ActivityFeatureStage {
    /// Measures on `field`, or on the field the model was trained on.
    pub fn new(model: &CompiledActivity, field: Option<Field>) -> Result<Self, LiveActivityError> {
        let features = ActivityFeatures::new(model)?;
        Ok(Self {
            features: match field {
                Some(field) => features.on_field(field),
                None => features,
            },
            out: Box::new(bytemuck::Zeroable::zeroed()),
            scratch: Box::new(bytemuck::Zeroable::zeroed()),
        })
    }

    /// The quantities it measures per agent and per ordered pair.
    pub fn selected(&self) -> (usize, usize) {
        self.features.selected()
    }
}

impl PipelineStage for ActivityFeatureStage {
    type Input = TrackFrame;
    type Output = ActivityFeatureFrame;
    type Error = std::convert::Infallible;
    const STAGE: Stage = Stage::Features;

    fn process(
        &mut self,
        frame: &TrackFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&ActivityFeatureFrame),
    ) -> Result<(), Self::Error> {
        let start = monotonic_ns();
        self.features.measure(frame, &mut self.out);
        self.out.compute_ns = monotonic_ns().saturating_sub(start);
        self.out.stamps = stamp_arrival(frame.stamps, Stage::Features, arrived_ns);
        self.out.stamps.mark_published(Stage::Features);
        emit(&self.out);
        Ok(())
    }

    /// A copy of the measurer on the previous frame: its memory is the pairs' shares and the
    /// generated space's, kilobytes, so the copy warms what the frame will read.
    fn rehearse(&mut self, frame: &TrackFrame) {
        self.features.clone().measure(frame, &mut self.scratch);
        std::hint::black_box(&self.scratch);
    }
}

/// The classifier's stage for an activity model: every agent's filter and target, counted as
/// each frame's answers leave.
pub struct ActivityClassifierStage {
    decider: ActivityDecider,
    out: Box<ActivityLabelFrame>,
    /// The newest frame taken in: a repeat (a restarted source) is dropped and counted.
    newest_seq: Option<u64>,
    pub repeated: u64,
    pub stats: ClassifierStats,
    ledger: Option<LedgerWriter>,
    report: Option<PathBuf>,
}

impl ActivityClassifierStage {
    /// Its statistics count an answer later than one period of `rate` after its capture as a
    /// deadline miss.
    pub fn new(model: &CompiledActivity, rate: FrameRate) -> Result<Self, LiveActivityError> {
        Ok(Self {
            decider: ActivityDecider::new(model)?,
            out: Box::new(bytemuck::Zeroable::zeroed()),
            newest_seq: None,
            repeated: 0,
            stats: ClassifierStats::new(rate),
            ledger: None,
            report: None,
        })
    }

    /// As [`crate::ClassifierStage::keep_ledger`]: a restarted classifier goes on counting
    /// where its killed incarnation stopped.
    pub fn keep_ledger(&mut self, dir: &Path, per_segment: u64) -> Result<usize, LedgerError> {
        let (writer, earlier) = LedgerWriter::resume(dir, per_segment, |l| {
            self.stats.record(l);
            self.newest_seq = Some(
                self.newest_seq
                    .map_or(l.header.seq, |n| n.max(l.header.seq)),
            );
        })?;
        self.ledger = Some(writer);
        Ok(earlier)
    }

    pub fn report_to(&mut self, path: &Path) {
        self.report = Some(path.to_path_buf());
    }
}

impl PipelineStage for ActivityClassifierStage {
    type Input = ActivityFeatureFrame;
    type Output = ActivityLabelFrame;
    type Error = ClassifierError;
    const STAGE: Stage = Stage::Classifier;

    fn process(
        &mut self,
        frame: &ActivityFeatureFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&ActivityLabelFrame),
    ) -> Result<(), ClassifierError> {
        self.decider.check(frame)?;
        if self.newest_seq.is_some_and(|n| frame.header.seq <= n) {
            self.repeated += 1;
            return Ok(());
        }
        self.newest_seq = Some(frame.header.seq);
        self.decider.decide(frame, &mut self.out)?;
        self.out.stamps = stamp_arrival(frame.stamps, Stage::Classifier, arrived_ns);
        self.out.stamps.published_ns[Stage::Classifier as usize] = monotonic_ns();
        let summary = self.out.summary();
        self.stats.record(&summary);
        // The ledger first, as the paper's classifier does: a kill between the two leaves an
        // answer counted that no reader got, never one a reader got and the report lost.
        if let Some(ledger) = &mut self.ledger {
            ledger.append(&summary)?;
        }
        emit(&self.out);
        Ok(())
    }

    fn rehearse(&mut self, frame: &ActivityFeatureFrame) {
        self.stats.touch();
        let mut decider = self.decider.clone();
        let mut scratch = *self.out;
        if decider.decide(frame, &mut scratch).is_ok() {
            std::hint::black_box(&scratch);
        }
    }

    fn end(&mut self, run: &StageRun) -> Result<u64, ClassifierError> {
        write_report(
            self.report.as_deref(),
            &self.stats,
            run,
            self.repeated,
            "filter",
        )
    }
}

/// Labels recorded tracks offline through the two stages' own functions
/// ([`ActivityRecognizer`]): what the live pipeline would have published, without its stamps.
pub fn label_activities(
    model: &CompiledActivity,
    field: Field,
    tracks: &[TrackFrame],
) -> Result<Vec<ActivityLabelFrame>, LiveActivityError> {
    let mut recognizer = ActivityRecognizer::new(model)?.on_field(field);
    Ok(tracks.iter().map(|t| *recognizer.label(t)).collect())
}
