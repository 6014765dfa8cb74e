//! The feature server's stage: [`TrackFrame`] in, [`FeatureFrame`] out, for either kind of
//! model ([`Recognizer`]): the paper's observation functions, or the agent model's.

use seeker_crf::Recognizer;
use seeker_features::agent_catalog::CatalogExtractor;
use seeker_features::{FeatureExtractor, ObservationPlan, PAPER_ROBOTS};
use seeker_frames::{FeatureFrame, Stage, TrackFrame};
use seeker_process::stage::{PipelineStage, stamp_arrival};

/// Computes a model's observation functions, and only those.
#[derive(Debug, Clone)]
pub struct FeatureStage {
    kind: Features,
    /// The frame it fills and sends, and the one a rehearsal fills: boxed, a FeatureFrame is
    /// kilobytes.
    out: Box<FeatureFrame>,
    scratch: Box<FeatureFrame>,
}

#[derive(Debug, Clone)]
enum Features {
    Paper {
        /// Boxed, as the agent's is: the plan's history is kilobytes, the agent's state
        /// hundreds of bytes.
        extractor: Box<FeatureExtractor>,
        /// The most slots a frame has had: the paper's model weighs the first three, and a
        /// wider stream is said once, when it first widens.
        widest: usize,
    },
    Agent(CatalogExtractor),
}

impl FeatureStage {
    /// The paper model's plan.
    pub fn new(plan: ObservationPlan) -> Self {
        Self::of(Features::Paper {
            extractor: Box::new(FeatureExtractor::new(plan)),
            widest: PAPER_ROBOTS,
        })
    }

    fn of(kind: Features) -> Self {
        Self {
            kind,
            out: Box::new(bytemuck::Zeroable::zeroed()),
            scratch: Box::new(bytemuck::Zeroable::zeroed()),
        }
    }

    pub fn for_model(model: &Recognizer) -> Self {
        match model {
            Recognizer::Paper(m) => Self::new(m.plan()),
            Recognizer::Agent(m) => Self::of(Features::Agent(m.extractor())),
        }
    }

    /// The paper model's plan (`None` for the agent model, which computes its whole catalog).
    pub fn plan(&self) -> Option<&ObservationPlan> {
        match &self.kind {
            Features::Paper { extractor, .. } => Some(extractor.plan()),
            Features::Agent(_) => None,
        }
    }

    /// The feature server's per-frame function: `out` gets the values (or the agent masks),
    /// the frame's header and stamps, and the nanoseconds they took. A gap in the frames needs
    /// no care: velocities and stillness divide by the frames' time difference.
    pub fn compute(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) {
        self.kind.compute(frame, out);
    }
}

impl Features {
    fn compute(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) {
        match self {
            Features::Paper { extractor, widest } => {
                let agents = frame.agents().len();
                if agents > *widest {
                    *widest = agents;
                    tracing::warn!(
                        "frames carry {agents} agents; the paper's model weighs the first \
                         {PAPER_ROBOTS} slots only (labels name slots 0..{PAPER_ROBOTS})"
                    );
                }
                extractor.process(frame, out);
            }
            Features::Agent(extractor) => {
                extractor.process_frame(frame, out);
            }
        }
    }
}

impl PipelineStage for FeatureStage {
    type Input = TrackFrame;
    type Output = FeatureFrame;
    type Error = std::convert::Infallible;
    const STAGE: Stage = Stage::Features;

    fn process(
        &mut self,
        frame: &TrackFrame,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&FeatureFrame),
    ) -> Result<(), Self::Error> {
        self.kind.compute(frame, &mut self.out);
        self.out.stamps = stamp_arrival(frame.stamps, Stage::Features, arrived_ns);
        self.out.stamps.mark_published(Stage::Features);
        emit(&self.out);
        Ok(())
    }

    /// [`Self::compute`] by a copy of the extractor into the scratch frame: the state is small,
    /// so the copy reads all of it and the pass runs all of its code, and changes nothing.
    fn rehearse(&mut self, frame: &TrackFrame) {
        self.kind.clone().compute(frame, &mut self.scratch);
        std::hint::black_box(&self.scratch);
    }
}
