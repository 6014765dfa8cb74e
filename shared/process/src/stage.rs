//! The one shape of a pipeline stage (tracker, feature server, classifier): a frame in, the
//! frames it decides out. The stage holds only its per-frame work; whoever runs it owns the
//! loop — waking, the rehearsal, sending, the end of stream and the summary: the live services'
//! `seeker_bus::FrameSubscriber::serve`, or the in-process twin's threads.

use seeker_frames::{Frame, Stage};

use crate::wake::WakeStats;

/// A pipeline stage's per-frame work.
pub trait PipelineStage {
    type Input: Frame;
    type Output: Frame;
    type Error: std::error::Error + Send + Sync + 'static;
    /// Which stage's stamps it writes.
    const STAGE: Stage;

    /// The frame that came, at `arrived_ns` on the monotonic clock: `emit` is called with every
    /// frame decided now (one for most stages; none while a lag fills, several when it flushes),
    /// each carrying the input's stamps with this stage's arrival and publication marked
    /// ([`stamp_arrival`], [`seeker_frames::StageStamps::mark_published`] just before `emit`).
    fn process(
        &mut self,
        input: &Self::Input,
        arrived_ns: u64,
        emit: &mut dyn FnMut(&Self::Output),
    ) -> Result<(), Self::Error>;

    /// The previous frame once more, while the stage waits for its next (in a predictive
    /// wait's window): it must change nothing it has decided or counted, and emits nothing. It
    /// brings the work's code and data back into the caches that a frame period asleep emptied:
    /// the tracker's EKF took 17 µs after a sleep and 3 µs after a rehearsal
    /// (`benches/agents.sh`'s `agent_cost paced`).
    fn rehearse(&mut self, input: &Self::Input);

    /// The stream or the run has ended: the stage writes what it keeps (the classifier's
    /// report) and returns the frames its summary line says it did.
    fn end(&mut self, run: &StageRun) -> Result<u64, Self::Error> {
        Ok(run.frames_out)
    }
}

/// What the runtime counted while it ran a stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageRun {
    /// Frames handed to [`PipelineStage::process`].
    pub frames_in: u64,
    /// Frames the stage emitted and the runtime sent.
    pub frames_out: u64,
    /// Frames dropped before the stage saw them: they failed [`Frame::validate`].
    pub malformed: u64,
    /// What waiting cost, and how the predictions did.
    pub wake: WakeStats,
    /// The sequence number of the frame that ended the stream, if one did.
    pub end_of_stream_seq: Option<u64>,
}

/// Marks `arrived_ns` as `stage`'s arrival in a copy of the input's stamps: what an output
/// carries on.
pub fn stamp_arrival(
    stamps: seeker_frames::StageStamps,
    stage: Stage,
    arrived_ns: u64,
) -> seeker_frames::StageStamps {
    let mut stamps = stamps;
    stamps.received_ns[stage as usize] = arrived_ns;
    stamps
}
