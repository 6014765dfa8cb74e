//! The only crate that knows iceoryx2: frames between processes over shared memory.
//!
//! - [`service_settings`] is the one place every service's settings are declared; every
//!   process opens services through it, so their requirements always agree.
//! - A [`Bus`] is one process's node in one run: the run's prefix and root directory isolate it
//!   from any other pipeline on the machine, and [`cleanup_run`] removes what it leaves.
//! - [`FramePublisher`] sends a frame and rings the service's doorbell (an event);
//!   [`FrameSubscriber::run`] hands over every frame in order, and reports a silent or dead
//!   upstream instead of waiting forever. How it waits is the process's wake strategy
//!   ([`seeker_process::wake`]): block on the doorbell in a WaitSet, or sleep until just before
//!   the next frame is due and spin, falling back to the WaitSet.
//!
//! Delivery is either [`Delivery::Realtime`] (a full subscriber buffer drops its oldest frame:
//! never hold up the camera) or [`Delivery::Lossless`] (the publisher waits: replay at maximum
//! rate without losing a frame).
//!
//! Three frames through shared memory, in one process (a run's services each open their own
//! [`Bus`] with the run's prefix):
//!
//! ```
//! use clap::Parser;
//! use seeker_bus::{Bus, BusArgs, Flow, Patience};
//! use seeker_frames::{FLAG_END_OF_STREAM, Header, TrackFrame};
//! #[derive(Parser)]
//! struct Run {
//!     #[command(flatten)]
//!     bus: BusArgs,
//! }
//! let root = std::env::temp_dir().join(format!("seeker-doc-bus-{}", std::process::id()));
//! let prefix = format!("seeker_doc_{}_", std::process::id());
//! let args = Run::parse_from(["run", "--bus-prefix", &prefix, "--bus-root", root.to_str().unwrap()]).bus;
//! let bus = Bus::open(&args, "doc")?;
//! let (input, output) = (bus.subscriber::<TrackFrame>()?, bus.publisher::<TrackFrame>()?);
//! for seq in 0..3 {
//!     let mut frame: TrackFrame = bytemuck::Zeroable::zeroed();
//!     frame.header = Header::new(seq, 1_000 * seq, 0);
//!     if seq == 2 {
//!         frame.header.flags |= FLAG_END_OF_STREAM;
//!     }
//!     output.send(&frame)?;
//! }
//! let mut seen = Vec::new();
//! input.run(Patience::giving_up_after(std::time::Duration::from_secs(10)), |frame, _arrived_ns| {
//!     seen.push(frame.header.seq);
//!     if frame.header.end_of_stream() { Flow::Stop } else { Flow::Continue }
//! })?;
//! assert_eq!(seen, [0, 1, 2]);
//! drop((input, output, bus));
//! seeker_bus::cleanup_run(&args)?;
//! assert!(seeker_bus::leftover_files(&args).is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod sending;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event as event_factory, publish_subscribe};
use iceoryx2::waitset::WaitSetRunResult;

use seeker_frames::Frame;
use seeker_process::realtime;
use seeker_process::stage::{PipelineStage, StageRun};
use seeker_process::wake::{Pacer, Waiter, Wake, WakeInEffect, WakeStats};
use seeker_protocol::lines::{Scheduling, SourceClock};
use seeker_protocol::{Ready, Summary, say_summary};

/// How many frames a subscriber buffers: at 60 Hz, 16 covers a quarter-second stall.
pub const REALTIME_BUFFER: usize = 16;
/// Larger buffers at maximum rate amortize the wake-ups.
pub const LOSSLESS_BUFFER: usize = 256;
/// A recorder's buffer in live runs: a stage that comes back from a stall sends its backlog
/// (its own 16 and the frame that arrived meanwhile) in one burst, and a recording must keep
/// every frame the pipeline produced.
pub const RECORDER_BUFFER: usize = 4 * REALTIME_BUFFER;
/// A restarted publisher may overlap its dead predecessor until that one is cleaned up.
pub const MAX_PUBLISHERS: usize = 2;
/// The next stage, a recorder, a viewer, and room for the restart of each (a dead
/// subscriber keeps its place until it is cleaned up).
pub const MAX_SUBSCRIBERS: usize = 6;
/// How long a lossless publisher keeps resending a frame no subscriber took.
const LOSSLESS_PATIENCE: Duration = Duration::from_secs(5);
/// A subscriber looks at its buffer at least this often, doorbell or not.
const SAFETY_NET: Duration = Duration::from_millis(100);
/// The doorbell's event ids.
const FRAME_EVENT: EventId = EventId::new(0);
const NOTIFIER_CREATED: EventId = EventId::new(5);
const NOTIFIER_DROPPED: EventId = EventId::new(6);
const NOTIFIER_DEAD: EventId = EventId::new(7);

/// A run's bus and how frames are delivered on it are part of the supervisor's contract with
/// its services: defined there, with the environment that carries them.
pub use seeker_protocol::{BusArgs, Delivery};

#[derive(Debug, thiserror::Error)]
pub enum BusError {
    #[error("iceoryx2 {what}: {detail}")]
    Ipc { what: &'static str, detail: String },
    #[error("bus prefix {0:?} is not a valid file name prefix")]
    BadPrefix(String),
    #[error("bus root {0:?} is not a valid absolute path")]
    BadRoot(PathBuf),
    #[error("no {topic} frame for {silent:?}: upstream gone")]
    UpstreamGone {
        topic: &'static str,
        silent: Duration,
    },
    /// The stage's own work failed (its message unchanged).
    #[error(transparent)]
    Stage(Box<dyn std::error::Error + Send + Sync>),
}

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> BusError {
    move |e| BusError::Ipc {
        what,
        detail: format!("{e:?}"),
    }
}

/// The iceoryx2 configuration of a run: its prefix and root directory, nothing read from disk.
pub fn config(args: &BusArgs) -> Result<Config, BusError> {
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(args.bus_prefix.as_bytes())
        .map_err(|_| BusError::BadPrefix(args.bus_prefix.clone()))?;
    let root = args.bus_root.to_string_lossy();
    let root = if root.ends_with('/') {
        root.to_string()
    } else {
        format!("{root}/")
    };
    let path = iceoryx2::prelude::Path::new(root.as_bytes())
        .map_err(|_| BusError::BadRoot(args.bus_root.clone()))?;
    cfg.global.set_root_path(&path);
    Ok(cfg)
}

type PubSub<F> = publish_subscribe::PortFactory<ipc::Service, F, ()>;
type Doorbell = event_factory::PortFactory<ipc::Service>;

/// The one declaration of every frame service's settings.
pub fn service_settings<F: Frame>(
    node: &Node<ipc::Service>,
    delivery: Delivery,
) -> Result<(PubSub<F>, Doorbell), BusError> {
    let name: ServiceName = format!("seeker/{}", F::TOPIC)
        .as_str()
        .try_into()
        .map_err(ipc("service name"))?;
    let buffer = match delivery {
        Delivery::Realtime => RECORDER_BUFFER,
        Delivery::Lossless => LOSSLESS_BUFFER,
    };
    let pubsub = node
        .service_builder(&name)
        .publish_subscribe::<F>()
        .subscriber_max_buffer_size(buffer)
        .history_size(0)
        .enable_safe_overflow(delivery == Delivery::Realtime)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(ipc("publish-subscribe service"))?;
    let doorbell = node
        .service_builder(&name)
        .event()
        .max_notifiers(MAX_PUBLISHERS)
        .max_listeners(MAX_SUBSCRIBERS)
        .event_id_max_value(8)
        .notifier_created_event(NOTIFIER_CREATED)
        .notifier_dropped_event(NOTIFIER_DROPPED)
        .notifier_dead_event(NOTIFIER_DEAD)
        .open_or_create()
        .map_err(ipc("event service"))?;
    Ok((pubsub, doorbell))
}

/// One process's place on a run's bus.
pub struct Bus {
    node: Node<ipc::Service>,
    delivery: Delivery,
    latency: std::cell::RefCell<WakeInEffect>,
    terminated: std::cell::Cell<bool>,
}

impl Bus {
    /// Joins the run. `name` identifies the process in iceoryx2's node list. Termination
    /// signals are left to [`FrameSubscriber::run`] and [`Bus::terminated`]. The process's
    /// real-time priority, if it has one, is asked for here, before its ports exist, so that
    /// the wake strategy can depend on what was granted ([`WakeArgs::enter`]).
    pub fn open(args: &BusArgs, name: &str) -> Result<Self, BusError> {
        set_log_level_from_env_or(LogLevel::Error);
        let latency = args.wake.enter(name);
        let cfg = config(args)?;
        let node_name: NodeName = name.try_into().map_err(ipc("node name"))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(ipc("node"))?;
        Ok(Self {
            node,
            delivery: args.delivery,
            latency: std::cell::RefCell::new(latency),
            terminated: std::cell::Cell::new(false),
        })
    }

    pub fn delivery(&self) -> Delivery {
        self.delivery
    }

    /// The wake strategy in effect and what the scheduler granted.
    pub fn latency(&self) -> WakeInEffect {
        self.latency.borrow().clone()
    }

    /// A source's wait for its deadlines, by the process's wake strategy.
    pub fn pacer(&self) -> Pacer {
        Pacer::new(&self.latency.borrow())
    }

    /// Tells the supervisor the process is ready, once its ports are open and its setup done:
    /// locks its memory if it runs under SCHED_FIFO, and says the wake strategy in effect and
    /// the scheduling it got, with a source's `clock`.
    pub fn ready(&self, clock: Option<SourceClock>) {
        let mut latency = self.latency.borrow_mut();
        realtime::lock_memory(&mut latency.realtime);
        seeker_protocol::say_ready(&Ready {
            scheduling: Some(Scheduling {
                wake: latency.wake,
                realtime: latency.realtime.clone(),
            }),
            clock,
        });
    }

    pub fn publisher<F: Frame>(&self) -> Result<FramePublisher<F>, BusError> {
        let (service, doorbell) = service_settings::<F>(&self.node, self.delivery)?;
        let strategy = match self.delivery {
            Delivery::Realtime => BackpressureStrategy::DiscardData,
            Delivery::Lossless => BackpressureStrategy::RetryUntilDelivered,
        };
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(2)
            .backpressure_strategy(strategy)
            .create()
            .map_err(ipc("publisher"))?;
        let notifier = doorbell
            .notifier_builder()
            .default_event_id(FRAME_EVENT)
            .create()
            .map_err(ipc("notifier"))?;
        Ok(FramePublisher {
            spare: std::cell::Cell::new(None),
            delivery: self.delivery,
            service,
            publisher,
            notifier,
        })
    }

    pub fn subscriber<F: Frame>(&self) -> Result<FrameSubscriber<F>, BusError> {
        self.subscriber_buffered(REALTIME_BUFFER)
    }

    /// A recorder's subscriber: a deeper buffer in live runs ([`RECORDER_BUFFER`]).
    pub fn recording_subscriber<F: Frame>(&self) -> Result<FrameSubscriber<F>, BusError> {
        self.subscriber_buffered(RECORDER_BUFFER)
    }

    /// A subscriber buffering `realtime` frames in live runs ([`LOSSLESS_BUFFER`] in lossless).
    fn subscriber_buffered<F: Frame>(
        &self,
        realtime: usize,
    ) -> Result<FrameSubscriber<F>, BusError> {
        let (service, doorbell) = service_settings::<F>(&self.node, self.delivery)?;
        let buffer = match self.delivery {
            Delivery::Realtime => realtime,
            Delivery::Lossless => LOSSLESS_BUFFER,
        };
        let subscriber = service
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(ipc("subscriber"))?;
        let listener = doorbell
            .listener_builder()
            .create()
            .map_err(ipc("listener"))?;
        let mut latency = self.latency.borrow().clone();
        // At maximum rate there is no phase to learn: frames come as fast as they are taken.
        if self.delivery == Delivery::Lossless && latency.wake == Wake::Predictive {
            latency.wake = Wake::Block;
        }
        Ok(FrameSubscriber {
            service,
            subscriber,
            listener,
            malformed: std::cell::Cell::new(0),
            waiter: std::cell::RefCell::new(Waiter::new(&latency)),
            rehearse: latency.rehearse,
        })
    }

    /// Whether SIGINT or SIGTERM has arrived (for loops that do not wait on a subscriber).
    /// Reads the flag iceoryx2's handler sets, without a system call (`Node::wait` sleeps).
    pub fn terminated(&self) -> bool {
        if !self.terminated.get()
            && iceoryx2_bb_posix::signal::SignalHandler::termination_requested()
        {
            self.terminated.set(true);
        }
        self.terminated.get()
    }
}

type Spare<F> =
    iceoryx2::sample_mut_uninit::SampleMutUninit<ipc::Service, std::mem::MaybeUninit<F>, ()>;

/// Sends frames of one type.
pub struct FramePublisher<F: Frame> {
    /// Dropped before the publisher it was loaned from.
    spare: std::cell::Cell<Option<Spare<F>>>,
    delivery: Delivery,
    service: PubSub<F>,
    publisher: Publisher<ipc::Service, F, ()>,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
}

impl<F: Frame> FramePublisher<F> {
    /// Copies `frame` into shared memory, sends it and rings the doorbell. Returns how many
    /// subscribers received it.
    ///
    /// Lossless delivery waits while a subscriber's buffer is full — but iceoryx2 drops the
    /// frame instead if that subscriber has not yet connected its end (it does on its next
    /// look at the buffer), to spare the publisher a deadlock. A frame that reached no
    /// subscriber at all is therefore sent again until one takes it.
    pub fn send(&self, frame: &F) -> Result<usize, BusError> {
        let mut waited = Duration::ZERO;
        loop {
            let sample = match self.spare.take() {
                Some(sample) => sample,
                None => self.publisher.loan_uninit().map_err(ipc("loan"))?,
            };
            let receivers = sample.write_payload(*frame).send().map_err(ipc("send"))?;
            self.notifier.notify().map_err(ipc("notify"))?;
            let subscribers = self.subscribers();
            if receivers >= subscribers || receivers > 0 || self.delivery == Delivery::Realtime {
                if receivers < subscribers {
                    tracing::debug!(
                        "{} frame {} reached {receivers} of {subscribers} subscribers",
                        F::TOPIC,
                        frame.header().seq
                    );
                }
                return Ok(receivers);
            }
            if waited > LOSSLESS_PATIENCE {
                tracing::warn!(
                    "{} frame {} reached none of {subscribers} subscribers for {waited:?}",
                    F::TOPIC,
                    frame.header().seq
                );
                return Ok(receivers);
            }
            std::thread::sleep(Duration::from_millis(1));
            waited += Duration::from_millis(1);
        }
    }

    /// Gets the next frame's slot ready while the process waits for that frame: loans it and
    /// writes it once, so that the send after the frame finds its shared memory in this core's
    /// cache. At 60 Hz a cold loan and write cost 7–17 µs, every hop.
    pub fn prepare(&self) {
        let mut spare = self.spare.take();
        if spare.is_none() {
            spare = self.publisher.loan_uninit().ok();
        }
        if let Some(sample) = &mut spare {
            let slot: *mut std::mem::MaybeUninit<F> = sample.payload_mut();
            // SAFETY: the slot is this process's loaned, writable shared memory of exactly one F;
            // zero bytes are a valid F (Pod), and the send overwrites them.
            unsafe { std::ptr::write_bytes(slot, 0, 1) };
        }
        self.spare.set(spare);
    }

    /// Lossless runs: after the readers are there, give them a look at their buffers (which
    /// connects their end) before the first frame, so that none is dropped at the start.
    pub fn settle(&self) {
        if self.delivery == Delivery::Lossless {
            std::thread::sleep(2 * SAFETY_NET);
        }
    }

    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// After the end of stream: waits until every subscriber has gone (each leaves once it has
    /// taken the end-of-stream frame), because frames still in their buffers vanish with the
    /// publisher. False if some are still there after `timeout`.
    pub fn linger(&self, timeout: Duration) -> bool {
        let start = Instant::now();
        while self.subscribers() > 0 {
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }

    /// Waits (sleeping, not spinning) until at least `n` subscribers are connected, so that a
    /// source loses nothing at start-up. False on timeout.
    pub fn wait_for_subscribers(&self, n: usize, timeout: Duration) -> bool {
        let start = Instant::now();
        while self.subscribers() < n {
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }
}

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
    service: PubSub<F>,
    subscriber: Subscriber<ipc::Service, F, ()>,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
    malformed: std::cell::Cell<u64>,
    waiter: std::cell::RefCell<Waiter>,
    rehearse: bool,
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
            .map_err(ipc("waitset"))?;
        // The deadline doubles as a safety net: whatever happened to a doorbell, the buffer is
        // looked at again within it.
        let guard = waitset
            .attach_deadline(&self.listener, SAFETY_NET.min(patience.warn_after))
            .map_err(ipc("waitset attachment"))?;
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
                        *failure = Some(ipc("receive")(e));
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
                    *failure = Some(ipc("has_samples")(e));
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
                    .map_err(ipc("wait"))?;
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

/// Removes what a run left behind: its root directory and its shared-memory files (which all
/// start with the run's prefix). Call only after every process of the run has exited.
pub fn cleanup_run(args: &BusArgs) -> std::io::Result<usize> {
    let mut removed = 0;
    if args.bus_root.exists() {
        removed += count_files(&args.bus_root);
        std::fs::remove_dir_all(&args.bus_root)?;
    }
    removed += remove_prefixed(Path::new("/dev/shm"), &args.bus_prefix)?;
    Ok(removed)
}

/// The run's files still present (shared memory and bookkeeping): what a clean shutdown leaves
/// is none.
pub fn leftover_files(args: &BusArgs) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        for e in entries.flatten() {
            if e.file_name()
                .to_string_lossy()
                .starts_with(&args.bus_prefix)
            {
                out.push(e.path());
            }
        }
    }
    if args.bus_root.exists() {
        out.push(args.bus_root.clone());
    }
    out
}

fn count_files(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| {
                    if e.path().is_dir() {
                        count_files(&e.path())
                    } else {
                        1
                    }
                })
                .sum()
        })
        .unwrap_or(0)
}

fn remove_prefixed(dir: &Path, prefix: &str) -> std::io::Result<usize> {
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(0);
    };
    for e in entries.flatten() {
        if e.file_name().to_string_lossy().starts_with(prefix) {
            std::fs::remove_file(e.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}
