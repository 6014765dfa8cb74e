//! `ssl-receive`: a league feed off the network, published in place of the processes it stands
//! for. `--feed vision` joins ssl-vision's group and publishes each camera frame as a
//! VisionFrame (the EKF tracks it); `--feed tracker` follows one league tracker and publishes
//! its frames as TrackFrames (in place of the EKF). Every datagram is counted by what it was
//! (`seeker_vision::feed`); each frame goes out the moment its datagram arrives, stamped with
//! that arrival, so the run's latency starts at the network.

use std::cell::RefCell;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Parser;

use seeker_bus::FramePublisher;
use seeker_bus::source::{Arrived, publish_live};
use seeker_bus::{Bus, BusArgs};
use seeker_feed::{Endpoint, MAX_DATAGRAM, Receiver};
use seeker_frames::{
    FLAG_END_OF_STREAM, Frame, Header, LABEL_UNKNOWN, RefereeFrame, Stage, StageStamps, TEAM_NONE,
    TrackFrame, VisionFrame, monotonic_ns,
};
use seeker_frontend::TrackedFeedStage;
use seeker_protocol::settings::{FeedKind, SslReceiveSettings};
use seeker_protocol::{ServiceKind, Summary};
use seeker_report::FeedReport;
use seeker_tracker::Slots;
use seeker_vision::feed::{FeedCounts, RefereeFeed, TrackerFeed, VisionFeed};

const KIND: ServiceKind = ServiceKind::SslReceive;

/// How often a wait for a datagram looks up for a SIGTERM or the feed's end.
const POLL: Duration = Duration::from_millis(20);
/// After its end, how long the feed waits for one more frame to carry the end of stream.
const END_WAIT: Duration = Duration::from_millis(500);
/// With nothing heard this long from the start, the feed is not there.
const FIRST_WAIT: Duration = Duration::from_secs(30);

#[derive(Parser)]
#[command(
    name = "ssl-receive",
    version,
    about = "Publish a live league feed (ssl-vision or a tracker) into the pipeline"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: SslReceiveSettings,
}

fn main() -> ExitCode {
    seeker_service::main(KIND.binary(), || run(Args::parse()))
}

/// A feed's per-datagram work: the frame a datagram makes, if any, and the frame that ends it.
trait Feed {
    type Out: Frame;
    fn take(&mut self, datagram: &[u8], arrival: &seeker_feed::Arrival) -> Option<Self::Out>;
    /// A frame still held back, or the frame that ends a feed which has nothing more to say.
    fn last(&mut self) -> Option<Self::Out>;
    fn finish(&mut self, now_ns: u64);
    fn counts(&self) -> &FeedCounts;
    fn followed(&self) -> Option<String>;
}

struct Vision {
    feed: VisionFeed,
    /// The time of the last frame passed on: an end with nothing held back is an empty frame
    /// at that time (the EKF coasts through it).
    last_t_frame: Option<f64>,
    sender: Option<std::net::Ipv4Addr>,
}

impl Feed for Vision {
    type Out = VisionFrame;
    fn take(&mut self, datagram: &[u8], a: &seeker_feed::Arrival) -> Option<VisionFrame> {
        let from = a.from.map(|f| *f.ip());
        let frame = self.feed.take(datagram, a.truncated, from, a.arrived_ns)?;
        self.sender = self.sender.or(from);
        self.last_t_frame = Some(frame.t_frame);
        Some(frame)
    }
    fn last(&mut self) -> Option<VisionFrame> {
        if let Some(f) = self.feed.flush() {
            return Some(f);
        }
        let t = self.last_t_frame?;
        let mut empty: VisionFrame = bytemuck::Zeroable::zeroed();
        empty.t_frame = t;
        empty.truth = seeker_frames::GroundTruth::UNKNOWN;
        Some(empty)
    }
    fn finish(&mut self, now_ns: u64) {
        self.feed.finish(now_ns);
    }
    fn counts(&self) -> &FeedCounts {
        &self.feed.counts
    }
    fn followed(&self) -> Option<String> {
        self.sender.map(|ip| ip.to_string())
    }
}

struct Tracker {
    feed: TrackerFeed,
    stage: TrackedFeedStage,
    /// The last frame passed on: a tracker feed ends with it again (its slots stay as wide).
    previous: Option<TrackFrame>,
}

impl Feed for Tracker {
    type Out = TrackFrame;
    fn take(&mut self, datagram: &[u8], a: &seeker_feed::Arrival) -> Option<TrackFrame> {
        let packet = self.feed.take(datagram, a.truncated, a.arrived_ns)?;
        // Numbered and stamped as it leaves (`publish_live`).
        let frame = self.stage.process(&packet, 0);
        self.previous = Some(frame);
        Some(frame)
    }
    fn last(&mut self) -> Option<TrackFrame> {
        self.previous
    }
    fn finish(&mut self, now_ns: u64) {
        self.feed.finish(now_ns);
    }
    fn counts(&self) -> &FeedCounts {
        &self.feed.counts
    }
    fn followed(&self) -> Option<String> {
        self.feed.followed().map(str::to_string)
    }
}

/// The game controller's messages: received beside the feed's frames and published as they
/// come, as RefereeFrames.
struct Referee {
    receiver: Receiver,
    feed: RefereeFeed,
    out: FramePublisher<RefereeFrame>,
    seq: u64,
    buf: Vec<u8>,
}

impl Referee {
    fn take(&mut self) {
        let Ok(Some(arrival)) = self.receiver.recv(&mut self.buf) else {
            return;
        };
        if let Some(frame) = self.feed.take(&self.buf[..arrival.len], arrival.truncated) {
            self.publish(frame, arrival.arrived_ns, false);
        }
    }

    /// Ends the referee's stream with the last state heard (or a state saying nothing).
    fn end(&mut self) {
        let last = match self.feed.last() {
            Some(state) => state.to_frame(),
            None => {
                let mut nothing: RefereeFrame = bytemuck::Zeroable::zeroed();
                (nothing.team, nothing.blue_on_positive_half) = (TEAM_NONE, TEAM_NONE);
                (nothing.designated_x, nothing.designated_y) = (f32::NAN, f32::NAN);
                nothing.next_command = -1;
                nothing
            }
        };
        self.publish(last, monotonic_ns(), true);
    }

    fn publish(&mut self, mut frame: RefereeFrame, arrived_ns: u64, last: bool) {
        frame.header = Header::new(self.seq, arrived_ns, LABEL_UNKNOWN);
        if last {
            frame.header.flags |= FLAG_END_OF_STREAM;
        }
        frame.stamps = StageStamps::default();
        frame.stamps.mark_published(Stage::Source);
        if let Err(e) = self.out.send(&frame) {
            tracing::warn!("cannot publish a referee frame: {e}");
        }
        self.seq += 1;
    }
}

/// A feed that never came.
#[derive(Debug)]
struct NoFeed(String);

impl std::fmt::Display for NoFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NoFeed {}

/// The frames of a feed as they come off the socket, until its end.
struct Arrivals<'a, F: Feed> {
    receiver: &'a RefCell<Receiver>,
    feed: &'a RefCell<F>,
    /// The game controller's messages beside, where the feed takes them.
    referee: Option<&'a RefCell<Referee>>,
    bus: &'a Bus,
    buf: Vec<u8>,
    started: Instant,
    first_frame: Option<Instant>,
    seconds: f64,
    /// The end came (its time, or a SIGTERM): the next frame is the last.
    ending: Option<Instant>,
    done: bool,
}

impl<F: Feed> Arrivals<'_, F> {
    /// The referee's stream ends before the feed's last frame, so that a recording of both
    /// has both ends when the run's end reaches it.
    fn end_referee(&self) {
        if let Some(referee) = self.referee {
            referee.borrow_mut().end();
        }
    }

    fn end_due(&self) -> bool {
        let out_of_time = self.seconds > 0.0
            && self
                .first_frame
                .is_some_and(|t| t.elapsed().as_secs_f64() >= self.seconds);
        out_of_time || self.bus.terminated()
    }
}

impl<F: Feed> Iterator for Arrivals<'_, F> {
    type Item = Result<Arrived<F::Out>, NoFeed>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        loop {
            if self.ending.is_none() && self.end_due() {
                self.ending = Some(Instant::now());
            }
            if let Some(since) = self.ending
                && since.elapsed() >= END_WAIT
            {
                // Nothing more came: the feed ends on what it held back, or its last frame.
                self.done = true;
                self.end_referee();
                let mut feed = self.feed.borrow_mut();
                feed.finish(monotonic_ns());
                return feed.last().map(|frame| {
                    Ok(Arrived {
                        frame,
                        arrived_ns: monotonic_ns(),
                        last: true,
                    })
                });
            }
            if self.first_frame.is_none() && self.started.elapsed() > FIRST_WAIT {
                self.done = true;
                let receiver = self.receiver.borrow();
                let e = receiver.endpoint();
                return Some(Err(NoFeed(format!(
                    "no {} frame from {}{} in {FIRST_WAIT:?}: is the sender running, and on this interface?",
                    F::Out::TOPIC,
                    e.group,
                    e.interface
                        .as_deref()
                        .map(|i| format!(" on {i}"))
                        .unwrap_or_default()
                ))));
            }
            let mut receiver = self.receiver.borrow_mut();
            if let Some(referee) = self.referee {
                let mut referee = referee.borrow_mut();
                let ready = seeker_feed::wait_readable(&[&receiver, &referee.receiver], POLL)
                    .unwrap_or_else(|_| vec![true, false]);
                if ready[1] {
                    referee.take();
                }
                if !ready[0] {
                    continue;
                }
            }
            let arrival = match receiver.recv(&mut self.buf) {
                Ok(Some(a)) => a,
                Ok(None) => continue,
                Err(e) => {
                    // A network that went away (the interface down) is waited out, not fatal.
                    tracing::warn!("receiving from {}: {e}", receiver.endpoint().group);
                    std::thread::sleep(POLL);
                    continue;
                }
            };
            drop(receiver);
            let mut feed = self.feed.borrow_mut();
            let Some(frame) = feed.take(&self.buf[..arrival.len], &arrival) else {
                continue;
            };
            self.first_frame.get_or_insert_with(Instant::now);
            let last = self.ending.is_some();
            if last {
                self.done = true;
                feed.finish(monotonic_ns());
                self.end_referee();
            }
            return Some(Ok(Arrived {
                frame,
                arrived_ns: arrival.arrived_ns,
                last,
            }));
        }
    }
}

fn serve<F: Feed>(
    bus: &Bus,
    receiver: Receiver,
    referee: Option<Receiver>,
    feed: F,
    settings: &SslReceiveSettings,
) -> Result<()> {
    let out = bus.publisher::<F::Out>()?;
    let referee = match referee {
        Some(receiver) => Some(RefCell::new(Referee {
            receiver,
            feed: RefereeFeed::default(),
            out: bus.publisher::<RefereeFrame>()?,
            seq: 0,
            buf: vec![0; MAX_DATAGRAM],
        })),
        None => None,
    };
    // The frames borrow the feed and the socket as they come; the summary reads their account
    // once the last is out.
    let (receiver, feed) = (RefCell::new(receiver), RefCell::new(feed));
    let frames = Arrivals {
        referee: referee.as_ref(),
        buf: vec![0; MAX_DATAGRAM],
        receiver: &receiver,
        feed: &feed,
        bus,
        started: Instant::now(),
        first_frame: None,
        seconds: settings.seconds,
        ending: None,
        done: false,
    };
    let account = |summary: Summary| {
        let (receiver, feed) = (receiver.borrow(), feed.borrow());
        Summary {
            feed: Some(Box::new(FeedReport {
                feed: settings.feed.name().to_string(),
                group: settings.group.to_string(),
                interface: settings.interface.clone(),
                followed: feed.followed(),
                socket_drops: u64::from(receiver.dropped()),
                kernel_stamps: receiver.kernel_stamps(),
                counts: feed.counts().clone(),
                referee: referee.as_ref().map(|r| r.borrow().feed.counts.clone()),
            })),
            ..summary
        }
    };
    let published = publish_live(
        bus,
        &out,
        settings.wait_subscribers,
        settings.from_seq,
        frames,
        account,
    );
    published?;
    Ok(())
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    if !(settings.seconds >= 0.0 && settings.seconds.is_finite()) {
        bail!("--seconds must be 0 or more, found {}", settings.seconds);
    }
    // The game controller's group is joined first: once the feed's group is joined, no
    // message of either is missed.
    let referee = settings
        .referee
        .map(|group| Receiver::join(&Endpoint::new(group, settings.interface.clone()), POLL))
        .transpose()?;
    let endpoint = Endpoint::new(settings.group, settings.interface.clone());
    let receiver = Receiver::join(&endpoint, POLL)?;
    let bus = Bus::open(&args.bus, KIND.binary())?;
    match settings.feed {
        FeedKind::Vision => {
            let feed = Vision {
                feed: VisionFeed::new(settings.reorder, 0),
                last_t_frame: None,
                sender: None,
            };
            serve(&bus, receiver, referee, feed, &settings)
        }
        FeedKind::Tracker => {
            let feed = Tracker {
                feed: TrackerFeed::new(settings.tracker_source.clone()),
                stage: TrackedFeedStage::new(Slots::team(
                    seeker_frames::TEAM_BLUE,
                    settings.robots,
                )),
                previous: None,
            };
            serve(&bus, receiver, referee, feed, &settings)
        }
    }
}
