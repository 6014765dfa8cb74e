//! The only crate that knows zenoh: frames between hosts.
//!
//! A frame crosses as its own fixed-size bytes under the key
//! `seeker/<run>/<topic>/<type name>` (the type name carries the layout version), with the
//! sending bridge's publication time (its CLOCK_MONOTONIC, 8 bytes) and its delivery (a byte:
//! live or lossless; both hosts of a run must agree) as the attachment. A
//! receiver takes every type name of its topic, so a frame of another layout version is an
//! error naming both, not silence. Live runs drop frames zenoh cannot send (and a receiver
//! keeps only the newest it has not taken); lossless runs block the sender instead. The clocks
//! of the two hosts are related by pings ([`clock`]): the receiving side asks, the sending side
//! answers.
//!
//! ```
//! use seeker_net::{ClockEstimate, Exchange};
//! // The other host's clock runs 5 ms ahead; two pings, the quicker one's estimate is kept.
//! let mut clock = ClockEstimate::new(32);
//! clock.add(Exchange { sent: 0, received: 5_000_300, replied: 5_000_400, back: 700 }); // 300 µs wait there…
//! clock.add(Exchange { sent: 1_000_000, received: 6_000_100, replied: 6_000_150, back: 1_000_250 });
//! assert_eq!(clock.round_trip_ns(), Some(200));
//! assert_eq!(clock.offset_ns(), Some(5_000_000));
//! assert_eq!(clock.to_local(7_000_000), Some(2_000_000)); // a frame stamped there, on this clock
//! ```

pub mod peer_clock;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use zenoh::Wait;
use zenoh::handlers::{FifoChannel, FifoChannelHandler, RingChannel, RingChannelHandler};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;

use seeker_frames::{Frame, FrameError, FrameRate, monotonic_ns};

pub use peer_clock::{ClockEstimate, Exchange};

/// How many frames a live receiver keeps that it has not taken (as a bus subscriber does).
pub const LIVE_BUFFER: usize = 16;
/// A lossless receiver's queue; when it is full zenoh holds the sender back.
pub const LOSSLESS_BUFFER: usize = 256;
/// How long a live frame may wait for room in zenoh's queue before it is dropped, µs: one
/// period at the simulator's rate (a session does not know its run's).
fn drop_after_us() -> u64 {
    FrameRate::SIMULATOR.period_ns() / 1000
}
/// Exchanges the clock estimate keeps (a ping a second: the last half minute).
const CLOCK_EXCHANGES: usize = 32;

/// Where this host meets the others: part of the supervisor's contract with the bridges.
pub use seeker_protocol::settings::{Doors, DoorsError, NetArgs};

mod peek;
pub use peek::{PeekPlan, PeekReport, peek};

#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error("zenoh {what}: {detail}")]
    Zenoh { what: &'static str, detail: String },
    #[error("a {found} arrived on {topic:?}; this side reads {expected}")]
    Foreign {
        topic: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error("a {expected} of {found} bytes arrived; it has {size}")]
    Size {
        expected: &'static str,
        size: usize,
        found: usize,
    },
    #[error("a malformed {expected} arrived: {source}")]
    Malformed {
        expected: &'static str,
        source: FrameError,
    },
    #[error(
        "the other host sends {sender} frames and this one takes them {receiver}: both hosts \
         of a run need the same --rate (a rate in Hz: live; max: lossless)"
    )]
    Delivery {
        sender: &'static str,
        receiver: &'static str,
    },
    #[error("run name {0:?}: expected letters, digits, '-' or '_'")]
    BadRun(String),
    #[error(transparent)]
    Doors(#[from] DoorsError),
    #[error("{what}, {path}: {detail} (make a run's certificates with deploy/make-certs.sh)")]
    Certificate {
        what: &'static str,
        path: String,
        detail: String,
    },
}

fn zenoh_err<E: std::fmt::Display>(what: &'static str) -> impl FnOnce(E) -> NetError {
    move |e| NetError::Zenoh {
        what,
        detail: e.to_string(),
    }
}

/// How a session meets the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// A host of the run: listens, keeps reconnecting, routes between its own sessions.
    Peer,
    /// A visitor ([`peek`]): connects once, and fails if it cannot.
    Client { join_within: Duration },
}

fn insert(config: &mut zenoh::Config, key: &str, value: &str) -> Result<(), NetError> {
    config
        .insert_json5(key, value)
        .map_err(zenoh_err("configuration"))
}

/// The run's name, the endpoints and their doors, as zenoh's configuration.
fn session_config(args: &NetArgs, mode: Mode) -> Result<zenoh::Config, NetError> {
    if args.net_run.is_empty()
        || !args
            .net_run
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(NetError::BadRun(args.net_run.clone()));
    }
    let doors = args.doors()?;
    let mut config = zenoh::Config::default();
    let list = |v: &[String]| {
        let quoted: Vec<String> = v.iter().map(|e| format!("{e:?}")).collect();
        format!("[{}]", quoted.join(","))
    };
    let (mode_name, timeout_ms, exit_on_failure) = match mode {
        // Keep trying a host that is not up yet, or whose link went down.
        Mode::Peer => ("peer", -1, false),
        Mode::Client { join_within } => ("client", join_within.as_millis() as i64, true),
    };
    let settings = [
        ("mode", format!("{mode_name:?}")),
        ("scouting/multicast/enabled", "false".to_string()),
        ("listen/endpoints", list(&args.net_listen)),
        ("connect/endpoints", list(&args.net_connect)),
        ("connect/timeout_ms", timeout_ms.to_string()),
        ("connect/exit_on_failure", exit_on_failure.to_string()),
        // A live frame may wait up to one frame period for room before it is dropped
        // (zenoh's default, 1 ms, dropped frames whenever this 2-core machine stalled).
        (
            "transport/link/tx/queue/congestion_control/drop/wait_before_drop",
            drop_after_us().to_string(),
        ),
    ];
    for (key, value) in settings {
        insert(&mut config, key, &value)?;
    }
    match doors {
        Doors::Tls {
            ca,
            certificate,
            key,
        } => {
            let mut tls = Vec::new();
            for (what, path, keys) in [
                (
                    "the certificate authority (--net-tls-ca)",
                    &ca,
                    &["root_ca_certificate"][..],
                ),
                (
                    "this host's certificate (--net-tls-certificate)",
                    &certificate,
                    &["listen_certificate", "connect_certificate"][..],
                ),
                (
                    "this host's key (--net-tls-key)",
                    &key,
                    &["listen_private_key", "connect_private_key"][..],
                ),
            ] {
                // zenoh would say only that a file is missing: name it, and what it is for.
                if let Err(e) = std::fs::File::open(path) {
                    return Err(NetError::Certificate {
                        what,
                        path: path.display().to_string(),
                        detail: e.to_string(),
                    });
                }
                let path = path.to_str().ok_or_else(|| NetError::Certificate {
                    what,
                    path: path.display().to_string(),
                    detail: "not UTF-8".into(),
                })?;
                tls.extend(keys.iter().map(|k| format!("{k}: {path:?}")));
            }
            // Both ends prove themselves, and a listener's name is checked against its address.
            tls.push("enable_mtls: true".into());
            tls.push("verify_name_on_connect: true".into());
            insert(
                &mut config,
                "transport/link/tls",
                &format!("{{ {} }}", tls.join(", ")),
            )?;
        }
        Doors::Plain => tracing::warn!(
            "plain TCP on {:?}: any host that reaches these endpoints can publish into run \
             {:?} and read it",
            args.net_listen
                .iter()
                .chain(&args.net_connect)
                .collect::<Vec<_>>(),
            args.net_run
        ),
        Doors::None => {}
    }
    Ok(config)
}

/// This host's session with the others.
pub struct Link {
    session: zenoh::Session,
    run: String,
}

impl Link {
    /// Opens a peer session listening and connecting where `args` say, with the doors they
    /// name (TLS with both ends authenticated, or plain TCP chosen explicitly), and an access
    /// list that lets only the run's key expressions through, either way. Multicast scouting
    /// is off, so a run reaches only the hosts it names.
    pub fn open(args: &NetArgs) -> Result<Self, NetError> {
        let mut config = session_config(args, Mode::Peer)?;
        let run_keys = format!("seeker/{}/**", args.net_run);
        let access = format!(
            r#"{{
                enabled: true,
                default_permission: "deny",
                rules: [{{
                    id: "the-run",
                    key_exprs: [{run_keys:?}],
                    messages: ["put", "delete", "declare_subscriber"],
                    flows: ["egress", "ingress"],
                    permission: "allow",
                }}],
                subjects: [{{ id: "every-peer" }}],
                policies: [{{ rules: ["the-run"], subjects: ["every-peer"] }}],
            }}"#
        );
        insert(&mut config, "access_control", &access)?;
        let session = zenoh::open(config).wait().map_err(zenoh_err("session"))?;
        Ok(Self {
            session,
            run: args.net_run.clone(),
        })
    }

    fn key(&self, topic: &str, leaf: &str) -> String {
        format!("seeker/{}/{topic}/{leaf}", self.run)
    }

    /// Sends frames of type `F`; `lossless` blocks when zenoh cannot send at once.
    pub fn sender<F: Frame>(&self, lossless: bool) -> Result<FrameSender<F>, NetError> {
        let key = self.key(F::TOPIC, F::TYPE_NAME);
        // Live frames go out at once; lossless ones may share a batch with the next (a write
        // per frame would cap the rate the bridge can carry).
        let declare = |congestion, express| {
            self.session
                .declare_publisher(key.clone())
                .congestion_control(congestion)
                .express(express)
                .wait()
                .map_err(zenoh_err("publisher"))
        };
        let congestion = if lossless {
            CongestionControl::Block
        } else {
            CongestionControl::Drop
        };
        Ok(FrameSender {
            lossless,
            publisher: declare(congestion, !lossless)?,
            // The end of the stream must arrive even in a live run; and it goes out at once,
            // taking the batch before it (a lossless run's last ~30 frames) along, before the
            // bridge closes its session. Batched, that tail was lost when the session closed.
            last: declare(CongestionControl::Block, true)?,
            _frame: std::marker::PhantomData,
        })
    }

    /// Receives frames of `F`'s topic, keeping [`LIVE_BUFFER`] (or, `lossless`,
    /// [`LOSSLESS_BUFFER`] and holding the sender back).
    pub fn receiver<F: Frame>(&self, lossless: bool) -> Result<FrameReceiver<F>, NetError> {
        let key = self.key(F::TOPIC, "*");
        let builder = self.session.declare_subscriber(key);
        let queue = if lossless {
            Queue::Fifo(
                builder
                    .with(FifoChannel::new(LOSSLESS_BUFFER))
                    .wait()
                    .map_err(zenoh_err("subscriber"))?,
            )
        } else {
            Queue::Ring(
                builder
                    .with(RingChannel::new(LIVE_BUFFER))
                    .wait()
                    .map_err(zenoh_err("subscriber"))?,
            )
        };
        Ok(FrameReceiver {
            lossless,
            queue,
            _frame: std::marker::PhantomData,
        })
    }

    /// Answers the clock pings about `F`'s topic (the sending side of a bridge).
    pub fn answer_pings<F: Frame>(&self) -> Result<Pinged, NetError> {
        let pong = self
            .session
            .declare_publisher(self.key(F::TOPIC, "clock/pong"))
            .express(true)
            .wait()
            .map_err(zenoh_err("pong publisher"))?;
        let subscriber = self
            .session
            .declare_subscriber(self.key(F::TOPIC, "clock/ping"))
            .callback(move |sample| {
                let received = monotonic_ns();
                let Some(sent) = u64_at(&sample.payload().to_bytes(), 0) else {
                    return;
                };
                let mut reply = Vec::with_capacity(24);
                reply.extend_from_slice(&sent.to_le_bytes());
                reply.extend_from_slice(&received.to_le_bytes());
                reply.extend_from_slice(&monotonic_ns().to_le_bytes());
                let _ = pong.put(reply).wait();
            })
            .wait()
            .map_err(zenoh_err("ping subscriber"))?;
        Ok(Pinged {
            _subscriber: subscriber,
        })
    }

    /// Asks the sending side of `F`'s topic for its clock (the receiving side of a bridge):
    /// call [`Pinger::ping`] now and then, read [`Pinger::estimate`].
    pub fn pinger<F: Frame>(&self) -> Result<Pinger, NetError> {
        let estimate = Arc::new(Mutex::new(ClockEstimate::new(CLOCK_EXCHANGES)));
        let filled = estimate.clone();
        let subscriber = self
            .session
            .declare_subscriber(self.key(F::TOPIC, "clock/pong"))
            .callback(move |sample| {
                let back = monotonic_ns();
                let bytes = sample.payload().to_bytes();
                if let (Some(sent), Some(received), Some(replied)) =
                    (u64_at(&bytes, 0), u64_at(&bytes, 8), u64_at(&bytes, 16))
                {
                    filled
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .add(Exchange {
                            sent,
                            received,
                            replied,
                            back,
                        });
                }
            })
            .wait()
            .map_err(zenoh_err("pong subscriber"))?;
        let ping = self
            .session
            .declare_publisher(self.key(F::TOPIC, "clock/ping"))
            .express(true)
            .wait()
            .map_err(zenoh_err("ping publisher"))?;
        Ok(Pinger {
            ping,
            estimate,
            _subscriber: subscriber,
        })
    }
}

/// A frame's attachment: the send time, then the delivery (1 lossless, 0 live).
fn attachment(sent_ns: u64, lossless: bool) -> Vec<u8> {
    let mut bytes = sent_ns.to_le_bytes().to_vec();
    bytes.push(u8::from(lossless));
    bytes
}

fn delivery(lossless: bool) -> &'static str {
    if lossless { "lossless" } else { "live" }
}

fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    bytes
        .get(at..at + 8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
}

/// Sends one frame type to the other hosts.
pub struct FrameSender<F: Frame> {
    lossless: bool,
    publisher: zenoh::pubsub::Publisher<'static>,
    last: zenoh::pubsub::Publisher<'static>,
    _frame: std::marker::PhantomData<F>,
}

impl<F: Frame> FrameSender<F> {
    /// Waits until a receiver on another host is subscribed (frames sent before would be
    /// lost); false after `timeout`.
    pub fn wait_for_receiver(&self, timeout: Duration) -> Result<bool, NetError> {
        let until = std::time::Instant::now() + timeout;
        loop {
            let status = self
                .publisher
                .matching_status()
                .wait()
                .map_err(zenoh_err("matching status"))?;
            if status.matching() {
                return Ok(true);
            }
            if std::time::Instant::now() > until {
                return Ok(false);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends `frame` with this host's time of sending; the end of the stream always waits
    /// until it is sent.
    pub fn send(&self, frame: &F) -> Result<(), NetError> {
        let publisher = if frame.header().end_of_stream() {
            &self.last
        } else {
            &self.publisher
        };
        publisher
            .put(frame.as_bytes().to_vec())
            .attachment(attachment(monotonic_ns(), self.lossless))
            .wait()
            .map_err(zenoh_err("put"))
    }
}

enum Queue {
    Ring(zenoh::pubsub::Subscriber<RingChannelHandler<Sample>>),
    Fifo(zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>),
}

/// A frame from another host.
#[derive(Debug, Clone, Copy)]
pub struct Arrival<F> {
    pub frame: F,
    /// The sending bridge's clock when it sent the frame (0 if it did not say).
    pub sent_ns: u64,
    /// This host's clock when the frame was taken from the queue.
    pub arrived_ns: u64,
}

/// Receives one frame type from the other hosts.
pub struct FrameReceiver<F: Frame> {
    lossless: bool,
    queue: Queue,
    _frame: std::marker::PhantomData<F>,
}

impl<F: Frame> FrameReceiver<F> {
    /// The next frame, waiting up to `timeout`; `Ok(None)` when none came. A frame of another
    /// type or version, of the wrong size, or that fails [`Frame::validate`] is an error (the
    /// caller counts it and goes on).
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<Arrival<F>>, NetError> {
        let sample = match &self.queue {
            Queue::Ring(q) => q.recv_timeout(timeout),
            Queue::Fifo(q) => q.recv_timeout(timeout),
        }
        .map_err(zenoh_err("receive"))?;
        let Some(sample) = sample else {
            return Ok(None);
        };
        let arrived_ns = monotonic_ns();
        let found = sample.key_expr().as_str().rsplit('/').next().unwrap_or("");
        if found != F::TYPE_NAME {
            return Err(NetError::Foreign {
                topic: F::TOPIC,
                expected: F::TYPE_NAME,
                found: found.to_string(),
            });
        }
        let bytes = sample.payload().to_bytes();
        if bytes.len() != std::mem::size_of::<F>() {
            return Err(NetError::Size {
                expected: F::TYPE_NAME,
                size: std::mem::size_of::<F>(),
                found: bytes.len(),
            });
        }
        let frame: F = bytemuck::pod_read_unaligned(&bytes);
        frame.validate().map_err(|source| NetError::Malformed {
            expected: F::TYPE_NAME,
            source,
        })?;
        let attached = sample
            .attachment()
            .map(|a| a.to_bytes())
            .unwrap_or_default();
        if let Some(&lossless) = attached.get(8)
            && (lossless != 0) != self.lossless
        {
            return Err(NetError::Delivery {
                sender: delivery(lossless != 0),
                receiver: delivery(self.lossless),
            });
        }
        let sent_ns = u64_at(&attached, 0).unwrap_or(0);
        Ok(Some(Arrival {
            frame,
            sent_ns,
            arrived_ns,
        }))
    }
}

/// Answers pings while it lives.
pub struct Pinged {
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

/// Asks the other host's clock.
pub struct Pinger {
    ping: zenoh::pubsub::Publisher<'static>,
    estimate: Arc<Mutex<ClockEstimate>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl Pinger {
    pub fn ping(&self) -> Result<(), NetError> {
        self.ping
            .put(monotonic_ns().to_le_bytes().to_vec())
            .wait()
            .map_err(zenoh_err("ping"))
    }

    /// The other host's clock as estimated so far.
    pub fn estimate(&self) -> ClockEstimate {
        self.estimate
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::{Header, TrackFrame};

    /// A generous deadline on what takes milliseconds on a quiet machine.
    const PATIENCE: Duration = Duration::from_secs(60);

    fn pair(port: u16) -> (Link, Link) {
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let args = |listen: bool| NetArgs {
            net_listen: if listen {
                vec![endpoint.clone()]
            } else {
                vec![]
            },
            net_connect: if listen {
                vec![]
            } else {
                vec![endpoint.clone()]
            },
            net_run: "unit".into(),
            net_plain: true,
            ..NetArgs::default()
        };
        let b = Link::open(&args(true)).unwrap();
        let a = Link::open(&args(false)).unwrap();
        (a, b)
    }

    fn track(seq: u64) -> TrackFrame {
        let mut f: TrackFrame = bytemuck::Zeroable::zeroed();
        f.header = Header::new(seq, 1_000 + seq, 0);
        f.num_agents = 3;
        f
    }

    /// Whatever arrives from the other host is checked: another layout version, the wrong
    /// size and a malformed frame are each refused by name, and a good frame after them still
    /// arrives whole, with the sender's time.
    #[test]
    fn bad_frames_from_the_wire_are_refused_by_name_and_good_ones_arrive() {
        let (a, b) = pair(17_447);
        let receiver = b.receiver::<TrackFrame>(true).unwrap();
        let sender = a.sender::<TrackFrame>(true).unwrap();
        assert!(sender.wait_for_receiver(PATIENCE).unwrap());
        let raw = |leaf: &str, bytes: Vec<u8>| {
            a.session.put(a.key("track", leaf), bytes).wait().unwrap();
        };
        raw("seeker.TrackFrame.v1", track(0).as_bytes().to_vec());
        raw(TrackFrame::TYPE_NAME, vec![0u8; 100]);
        let mut bad = track(1);
        bad.num_agents = 3;
        bad.agents[0].x = f32::NAN;
        raw(TrackFrame::TYPE_NAME, bad.as_bytes().to_vec());
        let before = monotonic_ns();
        sender.send(&track(2)).unwrap();
        let next = || {
            receiver
                .recv_timeout(PATIENCE)
                .map(|a| a.expect("a frame within 10 s"))
        };
        let e = next().unwrap_err().to_string();
        assert!(
            e.contains("seeker.TrackFrame.v1") && e.contains(TrackFrame::TYPE_NAME),
            "{e}"
        );
        let e = next().unwrap_err().to_string();
        assert!(
            e.contains("100 bytes") && e.contains(&std::mem::size_of::<TrackFrame>().to_string()),
            "{e}"
        );
        let e = next().unwrap_err().to_string();
        assert!(e.contains("malformed"), "{e}");
        let good = next().unwrap();
        assert_eq!(good.frame.as_bytes(), track(2).as_bytes());
        assert!(good.sent_ns >= before && good.arrived_ns >= good.sent_ns);
    }

    /// A live sender and a lossless receiver (hosts started at different rates) would drop
    /// frames in a run that promised none: the receiver refuses, naming both.
    #[test]
    fn hosts_at_different_rates_are_refused_by_name() {
        let (a, b) = pair(17_448);
        let receiver = b.receiver::<TrackFrame>(true).unwrap();
        let sender = a.sender::<TrackFrame>(false).unwrap();
        assert!(sender.wait_for_receiver(PATIENCE).unwrap());
        sender.send(&track(0)).unwrap();
        let e = receiver.recv_timeout(PATIENCE).unwrap_err().to_string();
        assert!(
            e.contains("sends live") && e.contains("them lossless") && e.contains("--rate"),
            "{e}"
        );
    }

    #[test]
    fn a_run_name_outside_the_key_alphabet_is_refused() {
        for bad in ["", "a/b", "lab 1", "*"] {
            let e = Link::open(&NetArgs {
                net_listen: vec![],
                net_connect: vec![],
                net_run: bad.into(),
                ..NetArgs::default()
            })
            .err()
            .expect("refused")
            .to_string();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }
}
