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
use std::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event as event_factory, publish_subscribe};

use seeker_frames::Frame;
use seeker_process::realtime;
use seeker_process::wake::{Pacer, Waiter, Wake, WakeInEffect};
use seeker_protocol::Ready;
use seeker_protocol::lines::{Scheduling, SourceClock};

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

mod subscriber;
pub use subscriber::{
    Flow, FrameSubscriber, LINGER, Patience, RunEnd, Watched, end_of_stage, follow,
    follow_on_thread, keep_following, watch_to_the_end,
};

mod publisher;
pub use publisher::FramePublisher;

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

fn ipc_error<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> BusError {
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
        .map_err(ipc_error("service name"))?;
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
        .map_err(ipc_error("publish-subscribe service"))?;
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
        .map_err(ipc_error("event service"))?;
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
        let node_name: NodeName = name.try_into().map_err(ipc_error("node name"))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(ipc_error("node"))?;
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
            .map_err(ipc_error("publisher"))?;
        let notifier = doorbell
            .notifier_builder()
            .default_event_id(FRAME_EVENT)
            .create()
            .map_err(ipc_error("notifier"))?;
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
            .map_err(ipc_error("subscriber"))?;
        let listener = doorbell
            .listener_builder()
            .create()
            .map_err(ipc_error("listener"))?;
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
