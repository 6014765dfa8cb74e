//! A league feed off the network as the pipeline's source (`ssl-receive`): ssl-vision's camera
//! frames (the EKF tracks them) or one league tracker's frames (in place of the EKF), each
//! made the moment its datagram arrives, with the game controller's messages beside. Every
//! datagram is counted by what it was (`seeker_league::live`); the sockets are `seeker_feed`'s.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use seeker_feed::{Arrival, MAX_DATAGRAM, Receiver};
use seeker_frames::{
    FLAG_END_OF_STREAM, Frame, GroundTruth, Header, LABEL_UNKNOWN, RefereeFrame, Stage,
    StageStamps, TEAM_NONE, TrackFrame, VisionFrame, monotonic_ns,
};
use seeker_league::live::{FeedCounts, RefereeFeed, TrackerFeed, VisionFeed};
use seeker_tracker::Slots;

use crate::TrackedFeedStage;

/// How often a wait for a datagram looks up for the run's end.
pub const POLL: Duration = Duration::from_millis(20);
/// After its end, how long the feed waits for one more frame to carry the end of stream.
pub const END_WAIT: Duration = Duration::from_millis(500);
/// With nothing heard this long from the start, the feed is not there.
pub const FIRST_WAIT: Duration = Duration::from_secs(30);

/// A feed's per-datagram work: the frame a datagram makes, if any, and the frame that ends it.
pub trait LeagueFeed {
    type Out: Frame;
    fn take(&mut self, datagram: &[u8], arrival: &Arrival) -> Option<Self::Out>;
    /// A frame still held back, or the frame that ends a feed which has nothing more to say.
    fn last(&mut self) -> Option<Self::Out>;
    fn finish(&mut self, now_ns: u64);
    fn counts(&self) -> &FeedCounts;
    /// The sender it followed, where it chose one.
    fn followed(&self) -> Option<String>;
}

/// ssl-vision's camera frames, in order across cameras (`reorder` frames held back).
pub struct VisionLeague {
    feed: VisionFeed,
    /// The time of the last frame passed on: an end with nothing held back is an empty frame
    /// at that time (the EKF coasts through it).
    last_t_frame: Option<f64>,
    sender: Option<std::net::Ipv4Addr>,
}

impl VisionLeague {
    pub fn new(reorder: usize) -> Self {
        Self {
            feed: VisionFeed::new(reorder, 0),
            last_t_frame: None,
            sender: None,
        }
    }
}

impl LeagueFeed for VisionLeague {
    type Out = VisionFrame;
    fn take(&mut self, datagram: &[u8], a: &Arrival) -> Option<VisionFrame> {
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
        empty.truth = GroundTruth::UNKNOWN;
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

/// One league tracker's frames (`source`: its name, or the first heard), as TrackFrames of
/// `robots` blue slots.
pub struct TrackerLeague {
    feed: TrackerFeed,
    stage: TrackedFeedStage,
    /// The last frame passed on: a tracker feed ends with it again (its slots stay as wide).
    previous: Option<TrackFrame>,
}

impl TrackerLeague {
    pub fn new(source: Option<String>, robots: usize) -> Self {
        Self {
            feed: TrackerFeed::new(source),
            stage: TrackedFeedStage::new(Slots::team(seeker_frames::TEAM_BLUE, robots)),
            previous: None,
        }
    }
}

impl LeagueFeed for TrackerLeague {
    type Out = TrackFrame;
    fn take(&mut self, datagram: &[u8], a: &Arrival) -> Option<TrackFrame> {
        let packet = self.feed.take(datagram, a.truncated, a.arrived_ns)?;
        // Numbered and stamped as it leaves (the bus's live publisher).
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

/// The game controller's messages, received beside the feed's frames and handed on as they
/// come as RefereeFrames (numbered from 0, stamped by their arrival) to `publish`.
pub struct RefereeStream<P: FnMut(&RefereeFrame)> {
    receiver: Receiver,
    pub feed: RefereeFeed,
    publish: P,
    seq: u64,
    buf: Vec<u8>,
}

impl<P: FnMut(&RefereeFrame)> RefereeStream<P> {
    pub fn new(receiver: Receiver, publish: P) -> Self {
        Self {
            receiver,
            feed: RefereeFeed::default(),
            publish,
            seq: 0,
            buf: vec![0; MAX_DATAGRAM],
        }
    }

    fn take(&mut self) {
        let Ok(Some(arrival)) = self.receiver.recv(&mut self.buf) else {
            return;
        };
        if let Some(frame) = self.feed.take(&self.buf[..arrival.len], arrival.truncated) {
            self.hand_on(frame, arrival.arrived_ns, false);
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
        self.hand_on(last, monotonic_ns(), true);
    }

    fn hand_on(&mut self, mut frame: RefereeFrame, arrived_ns: u64, last: bool) {
        frame.header = Header::new(self.seq, arrived_ns, LABEL_UNKNOWN);
        if last {
            frame.header.flags |= FLAG_END_OF_STREAM;
        }
        frame.stamps = StageStamps::default();
        frame.stamps.mark_published(Stage::Source);
        (self.publish)(&frame);
        self.seq += 1;
    }
}

/// A referee stream of any sink, as [`Arrivals`] drives it.
trait Referee {
    fn receiver(&self) -> &Receiver;
    fn take(&mut self);
    fn end(&mut self);
}

impl<P: FnMut(&RefereeFrame)> Referee for RefereeStream<P> {
    fn receiver(&self) -> &Receiver {
        &self.receiver
    }
    fn take(&mut self) {
        RefereeStream::take(self);
    }
    fn end(&mut self) {
        RefereeStream::end(self);
    }
}

/// A feed that never came.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoFeed(String);

/// A frame as it came off the socket: stamped with its datagram's arrival (monotonic ns), and
/// whether the feed ends with it.
#[derive(Debug, Clone, Copy)]
pub struct Arrived<F> {
    pub frame: F,
    pub arrived_ns: u64,
    pub last: bool,
}

/// The frames of a feed as they come off the socket, until its end: `seconds` after its first
/// frame (0: no end of its own), or once `ended` says the run is over.
pub struct Arrivals<'a, F: LeagueFeed> {
    receiver: &'a RefCell<Receiver>,
    feed: &'a RefCell<F>,
    /// The game controller's messages beside, where the feed takes them.
    referee: Option<&'a RefCell<dyn Referee + 'a>>,
    ended: &'a dyn Fn() -> bool,
    buf: Vec<u8>,
    started: Instant,
    first_frame: Option<Instant>,
    seconds: f64,
    /// The end came (its time, or the run's): the next frame is the last.
    ending: Option<Instant>,
    done: bool,
}

impl<'a, F: LeagueFeed> Arrivals<'a, F> {
    /// The frames borrow the socket and the feed as they come, so that the run's account can
    /// read them once the last is out.
    pub fn new<P: FnMut(&RefereeFrame) + 'a>(
        receiver: &'a RefCell<Receiver>,
        feed: &'a RefCell<F>,
        referee: Option<&'a RefCell<RefereeStream<P>>>,
        seconds: f64,
        ended: &'a dyn Fn() -> bool,
    ) -> Self {
        Self {
            receiver,
            feed,
            referee: referee.map(|r| r as &RefCell<dyn Referee>),
            ended,
            buf: vec![0; MAX_DATAGRAM],
            started: Instant::now(),
            first_frame: None,
            seconds,
            ending: None,
            done: false,
        }
    }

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
        out_of_time || (self.ended)()
    }
}

impl<F: LeagueFeed> Iterator for Arrivals<'_, F> {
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
                let ready = seeker_feed::wait_readable(&[&receiver, referee.receiver()], POLL)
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
