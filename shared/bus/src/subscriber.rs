//! Receiving: the subscriber, the loop every live stage runs in (serve), and following a topic.

use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use seeker_frames::Frame;
use seeker_process::stage::{PipelineStage, StageRun};
use seeker_process::wake::{Waiter, Wake, WakeStats};
use seeker_protocol::{Summary, say_summary};

use crate::{Bus, BusArgs, BusError, FramePublisher, NOTIFIER_DEAD, PubSub, SAFETY_NET, ipc_error};

/// What the subscriber's callback wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

impl Flow {
    /// On to the stream's end: stop at the frame that ends it.
    pub fn until_the_end(header: &seeker_frames::Header) -> Self {
        if header.end_of_stream() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// Why [`FrameSubscriber::run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// The callback asked to stop (end of stream).
    Stopped,
    /// SIGINT or SIGTERM.
    Terminated,
    /// No frame for longer than the give-up time.
    UpstreamSilent(Duration),
}

/// How long a stage's publisher waits, after the end of stream, for downstream to take what
/// it sent (frames still buffered vanish with their publisher).
pub const LINGER: Duration = Duration::from_secs(10);

/// The end of a stage that publishes what it reads from `upstream`: after an end of stream its
/// publisher lingers until downstream took every frame; an upstream that fell silent is an
/// error (a killed source is restarted, a dead one ends the run); a signal ends it cleanly.
pub fn end_of_stage<O: Frame>(
    upstream: &'static str,
    end: RunEnd,
    output: &FramePublisher<O>,
) -> Result<(), BusError> {
    match end {
        RunEnd::Stopped => {
            if !output.linger(LINGER) {
                tracing::warn!("downstream did not finish within {LINGER:?} of the end of stream");
            }
            Ok(())
        }
        RunEnd::Terminated => Ok(()),
        RunEnd::UpstreamSilent(silent) => Err(BusError::UpstreamGone {
            topic: upstream,
            silent,
        }),
    }
}

/// How patient a subscriber is with its upstream.
#[derive(Debug, Clone, Copy)]
pub struct Patience {
    /// After this long without a frame, say so (once per silence).
    pub warn_after: Duration,
    /// After this long without a frame, give up (`None`: never).
    pub give_up_after: Option<Duration>,
}

impl Patience {
    /// The default warning, giving up after `give_up_after` without a frame.
    pub fn giving_up_after(give_up_after: Duration) -> Self {
        Self {
            give_up_after: Some(give_up_after),
            ..Self::default()
        }
    }
}

impl Default for Patience {
    fn default() -> Self {
        Self {
            warn_after: Duration::from_millis(500),
            give_up_after: Some(Duration::from_secs(30)),
        }
    }
}

/// Receives frames of one type.
pub struct FrameSubscriber<F: Frame> {
    pub(super) service: PubSub<F>,
    pub(super) subscriber: Subscriber<ipc::Service, F, ()>,
    pub(super) listener: iceoryx2::port::listener::Listener<ipc::Service>,
    pub(super) malformed: std::cell::Cell<u64>,
    pub(super) waiter: std::cell::RefCell<Waiter>,
    pub(super) rehearse: bool,
}

impl<F: Frame> FrameSubscriber<F> {
    /// Whether the stage behind this subscriber rehearses in its predictive wait's window
    /// (`--no-rehearsal` says not).
    pub fn rehearses(&self) -> bool {
        self.rehearse
    }

    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// Frames dropped so far because they failed [`Frame::validate`].
    pub fn malformed(&self) -> u64 {
        self.malformed.get()
    }

    /// What waiting has cost so far, and how the predictions did.
    pub fn wake_stats(&self) -> WakeStats {
        self.waiter.borrow().stats()
    }

    /// The wake strategy this subscriber waits with.
    pub fn wake(&self) -> Wake {
        self.waiter.borrow().wake()
    }

    /// Waits for frames and hands each to `on_frame` (with its arrival time on the monotonic
    /// clock), in order, until it says stop, a termination signal arrives, or the upstream
    /// stays silent past `patience`. Frames that fail [`Frame::validate`] are dropped with a
    /// warning: shared memory is input too. Before each blocking wait the wake strategy may
    /// sleep and spin for the frame it expects; the frames are taken the same way either way.
    pub fn run(
        &self,
        patience: Patience,
        on_frame: impl FnMut(&F, u64) -> Flow,
    ) -> Result<RunEnd, BusError> {
        self.run_prepared(patience, || {}, on_frame)
    }

    /// [`Self::run`], with `prepare` called in each predictive wait's window, between waking
    /// and spinning: the work the frame will need that can be done before it comes (a
    /// publisher's [`FramePublisher::prepare`]).
    pub fn run_prepared(
        &self,
        patience: Patience,
        mut prepare: impl FnMut(),
        mut on_frame: impl FnMut(&F, u64) -> Flow,
    ) -> Result<RunEnd, BusError> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(ipc_error("waitset"))?;
        // The deadline doubles as a safety net: whatever happened to a doorbell, the buffer is
        // looked at again within it.
        let guard = waitset
            .attach_deadline(&self.listener, SAFETY_NET.min(patience.warn_after))
            .map_err(ipc_error("waitset attachment"))?;
        let mut waiter = self.waiter.borrow_mut();
        let terminated = iceoryx2_bb_posix::signal::SignalHandler::termination_requested;
        let mut last_frame = Instant::now();
        let mut seen_any = false;
        let mut warned = false;
        let mut stop = false;
        let mut failure: Option<BusError> = None;
        // Takes every waiting frame, re-arms the doorbell, and looks again: iceoryx2 0.10 can
        // lose a wake-up when a notification lands while the listener resets (its state stays
        // "notified" with nothing to read, and later notifications are swallowed). Re-arming
        // after the frames and checking for more before sleeping closes that window. Frames
        // taken by spinning leave the doorbell rung and are not re-armed: a rung doorbell makes
        // the upstream's next ring a memory write instead of a system call (about 20 µs at
        // 60 Hz). The first blocking wait after a spin returns at once and re-arms it.
        let mut pump = |stop: &mut bool,
                        failure: &mut Option<BusError>,
                        last_frame: &mut Instant,
                        waiter: &mut Waiter,
                        rearm: bool| loop {
            loop {
                match self.subscriber.receive() {
                    Ok(Some(sample)) => {
                        let now = seeker_frames::monotonic_ns();
                        *last_frame = Instant::now();
                        let frame: &F = &sample;
                        if let Err(e) = frame.validate() {
                            tracing::warn!("dropped a malformed {}: {e}", F::TYPE_NAME);
                            self.malformed.set(self.malformed.get() + 1);
                            continue;
                        }
                        let flow = on_frame(frame, now);
                        // The upstream's publication (the latest stamp) is what the source's
                        // clock sets; this process's own arrival includes its own lateness.
                        let published = frame.stamps().published_ns.iter().max().copied();
                        waiter.observe(frame.header().seq, published.unwrap_or(0));
                        if flow == Flow::Stop {
                            *stop = true;
                            return;
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        *failure = Some(ipc_error("receive")(e));
                        return;
                    }
                }
            }
            if !rearm {
                return;
            }
            let _ = self.listener.try_wait(|activation| {
                if activation.id == NOTIFIER_DEAD {
                    tracing::warn!("the {} publisher died", F::TOPIC);
                }
            });
            match self.subscriber.has_samples() {
                Ok(true) => continue,
                Ok(false) => return,
                Err(e) => {
                    *failure = Some(ipc_error("has_samples")(e));
                    return;
                }
            }
        };
        // Frames may already wait in the buffer from before the first doorbell.
        pump(&mut stop, &mut failure, &mut last_frame, &mut waiter, true);
        while !stop && failure.is_none() {
            if terminated() {
                return Ok(RunEnd::Terminated);
            }
            let before = last_frame;
            let ready = || self.subscriber.has_samples().unwrap_or(true);
            if waiter.anticipate(&mut prepare, ready, terminated) {
                pump(&mut stop, &mut failure, &mut last_frame, &mut waiter, false);
            } else if waiter.wake() != Wake::Spin {
                let result = waitset
                    .wait_and_process_once(|id| {
                        if id.has_event_from(&guard) || id.has_missed_deadline(&guard) {
                            pump(&mut stop, &mut failure, &mut last_frame, &mut waiter, true);
                        }
                        if stop {
                            CallbackProgression::Stop
                        } else {
                            CallbackProgression::Continue
                        }
                    })
                    .map_err(ipc_error("wait"))?;
                match result {
                    WaitSetRunResult::TerminationRequest => return Ok(RunEnd::Terminated),
                    // Any signal interrupts the wait: SIGSTOP/SIGCONT of a stalled stage, say.
                    // Only a termination request ends the run.
                    WaitSetRunResult::Interrupt if terminated() => {
                        return Ok(RunEnd::Terminated);
                    }
                    _ => {}
                }
            }
            if last_frame != before {
                seen_any = true;
                warned = false;
            }
            if !warned && last_frame.elapsed() >= patience.warn_after {
                warned = true;
                // Before the first frame, silence is the pipeline starting up.
                if seen_any {
                    tracing::warn!(
                        "no {} frame for {:?}; {} publisher(s) connected",
                        F::TOPIC,
                        last_frame.elapsed(),
                        self.publishers()
                    );
                } else {
                    tracing::debug!("waiting for the first {} frame", F::TOPIC);
                }
            }
            if let Some(limit) = patience.give_up_after
                && last_frame.elapsed() > limit
            {
                return Ok(RunEnd::UpstreamSilent(last_frame.elapsed()));
            }
        }
        match failure {
            Some(e) => Err(e),
            None => Ok(RunEnd::Stopped),
        }
    }

    /// The loop of a live stage, the one every stage runs: each frame to
    /// [`PipelineStage::process`], what it emits sent on `output`; in each predictive wait's
    /// window the output's next sample prepared and the previous frame rehearsed
    /// ([`PipelineStage::rehearse`], unless `--no-rehearsal`). At the end of stream, a
    /// termination, a silent upstream or a failure, [`PipelineStage::end`] is told what was
    /// counted, the summary line says it, and the stage ends as [`end_of_stage`] says (a failure
    /// first).
    pub fn serve<S: PipelineStage<Input = F>>(
        &self,
        patience: Patience,
        stage: &mut S,
        output: &FramePublisher<S::Output>,
    ) -> Result<(), BusError> {
        let (mut frames_in, mut frames_out) = (0, 0);
        let mut end_of_stream_seq = None;
        let mut failure: Option<BusError> = None;
        // The rehearsal (in the wait) and the frame's pass share the stage, one at a time; the
        // rehearsal replays the frame before, kept after its output has left.
        let stage = std::cell::RefCell::new(stage);
        let previous: std::cell::RefCell<Option<Box<F>>> = std::cell::RefCell::new(None);
        let end = self.run_prepared(
            patience,
            || {
                output.prepare();
                if let Some(frame) = previous.borrow().as_deref()
                    && self.rehearse
                {
                    stage.borrow_mut().rehearse(frame);
                }
            },
            |frame, arrived| {
                frames_in += 1;
                let mut send_failure = None;
                let processed = stage
                    .borrow_mut()
                    .process(frame, arrived, &mut |out| match output.send(out) {
                        Ok(_) => frames_out += 1,
                        Err(e) => send_failure = Some(e),
                    });
                if let Err(e) = processed {
                    failure = Some(BusError::Stage(Box::new(e)));
                    return Flow::Stop;
                }
                if let Some(e) = send_failure {
                    failure = Some(e);
                    return Flow::Stop;
                }
                // Off the frame's path: its outputs have left.
                let mut kept = previous.borrow_mut();
                **kept.get_or_insert_with(|| Box::new(*frame)) = *frame;
                if frame.header().end_of_stream() {
                    end_of_stream_seq = Some(frame.header().seq);
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            },
        )?;
        let run = StageRun {
            frames_in,
            frames_out,
            malformed: self.malformed(),
            wake: self.wake_stats(),
            end_of_stream_seq,
        };
        let said = stage
            .into_inner()
            .end(&run)
            .map_err(|e| BusError::Stage(Box::new(e)))?;
        say_summary(&Summary::new(said, run.malformed, Some(run.wake)));
        if let Some(e) = failure {
            return Err(e);
        }
        end_of_stage(F::TOPIC, end, output)
    }
}

/// Follows one frame service on the calling thread, on a node of its own named `name` (iceoryx2
/// ports stay on the thread that made them): subscribes (with a recorder's deeper buffer if
/// `recording`), tells `ready` whether it could, then hands every frame to `on_frame` as
/// [`FrameSubscriber::run`] does. `None` when it could not subscribe.
pub fn follow<F: Frame>(
    args: &BusArgs,
    name: &str,
    recording: bool,
    patience: Patience,
    ready: impl FnOnce(Result<(), String>),
    on_frame: impl FnMut(&F, u64) -> Flow,
) -> Option<Result<RunEnd, BusError>> {
    let subscription = Bus::open(args, name).and_then(|bus| {
        let subscriber = if recording {
            bus.recording_subscriber::<F>()?
        } else {
            bus.subscriber::<F>()?
        };
        Ok((subscriber, bus))
    });
    let (input, _bus) = match subscription {
        Ok(s) => s,
        Err(e) => {
            ready(Err(e.to_string()));
            return None;
        }
    };
    ready(Ok(()));
    Some(input.run(patience, on_frame))
}

/// [`follow`] on a thread of its own (a process that follows several services: the viewer, the
/// recorder). Returns once the thread has subscribed, with its handle, which gives how the
/// stream ended; or why it could not subscribe.
pub fn follow_on_thread<F: Frame + Send>(
    args: &BusArgs,
    name: String,
    recording: bool,
    patience: Patience,
    on_frame: impl FnMut(&F, u64) -> Flow + Send + 'static,
) -> Result<std::thread::JoinHandle<Option<Result<RunEnd, BusError>>>, String> {
    let (ready, subscribed) = std::sync::mpsc::sync_channel(1);
    let args = args.clone();
    let thread = std::thread::spawn(move || {
        follow::<F>(
            &args,
            &name,
            recording,
            patience,
            |r| {
                let _ = ready.send(r);
            },
            on_frame,
        )
    });
    match subscribed.recv() {
        Ok(Ok(())) => Ok(thread),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(format!(
            "the thread following {} ended before it subscribed",
            F::TOPIC
        )),
    }
}

/// A thread following `F` for a process that watches several streams (the viewer), named
/// `<process>-<topic>`, handing each frame to `keep`: to its stream's end (`to_the_end`), or for
/// as long as the process runs (a stream that marks no end of its own).
pub fn keep_following<F: Frame + Send>(
    args: &BusArgs,
    process: &str,
    patience: Patience,
    to_the_end: bool,
    mut keep: impl FnMut(&F) + Send + 'static,
) -> Result<std::thread::JoinHandle<Option<Result<RunEnd, BusError>>>, String> {
    let name = format!("{process}-{}", F::TOPIC);
    follow_on_thread::<F>(args, name, false, patience, move |frame, _| {
        keep(frame);
        match to_the_end {
            true => Flow::until_the_end(frame.header()),
            false => Flow::Continue,
        }
    })
    .map_err(|e| format!("cannot subscribe to {}: {e}", F::TOPIC))
}

/// How a watched stream went: how it ended, its malformed frames, and the wake-ups.
#[derive(Debug, Clone, Copy)]
pub struct Watched {
    pub end: RunEnd,
    pub malformed: u64,
    pub wake: WakeStats,
}

/// Subscribes to `F`, says it is ready (`say_ready`, once subscribed), and hands each frame to
/// `show` to the stream's end.
pub fn watch_to_the_end<F: Frame>(
    bus: &Bus,
    patience: Patience,
    say_ready: impl FnOnce(),
    mut show: impl FnMut(&F),
) -> Result<Watched, BusError> {
    let input = bus.subscriber::<F>()?;
    say_ready();
    let end = input.run(patience, |frame, _| {
        show(frame);
        Flow::until_the_end(frame.header())
    })?;
    Ok(Watched {
        end,
        malformed: input.malformed(),
        wake: input.wake_stats(),
    })
}
