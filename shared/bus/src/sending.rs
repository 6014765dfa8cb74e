//! How a source publishes, written once for `vision-sim` and `replay`: frame k goes out at
//! `epoch + offset(k)` on the monotonic clock (absolute deadlines: no drift), or at once at
//! maximum rate. A source restarted on the run's clock skips the frames whose time passed
//! while it was down — they are what its outage lost — and always sends its last frame, which
//! ends the stream. Each frame is made before its deadline (the iterator runs ahead), and its
//! capture stamp is taken as it leaves, so the latency measures the pipeline, not the source.
//! It says its summary, then lingers until its readers took the last frames.

use std::time::Duration;

use seeker_frames::{FLAG_END_OF_STREAM, Frame, Stage, StageStamps, monotonic_ns};
use seeker_process::SendingRate;
use seeker_process::wake::WakeStats;
use seeker_protocol::lines::SourceClock;
use seeker_protocol::settings::Pace;
use seeker_protocol::{Summary, say_summary};

use crate::{Bus, BusError, FramePublisher, LINGER};

/// One frame a source may send.
#[derive(Debug, Clone, PartialEq)]
pub struct Due<F> {
    pub seq: u64,
    /// When it is due after the epoch; `None`: at once (maximum rate).
    pub offset_ns: Option<u64>,
    pub frame: F,
}

/// A source's frames, in order, each readable or not.
pub type Frames<'a, F, E> = Box<dyn Iterator<Item = Result<Due<F>, E>> + 'a>;

/// When a source's frames are due, and where a restart picks up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    epoch_ns: u64,
    /// Restarted on the run's clock: the frames due before it came back are skipped.
    resumed_at_ns: Option<u64>,
    /// Untimed (maximum rate), start at this frame: a restart's is after the last labelled.
    from_seq: u64,
}

/// A first start's frame 0 is due this long after the start: time to stamp and send it.
const FIRST_FRAME_LEAD_NS: u64 = 1_000_000;

impl Schedule {
    /// A restart's schedule on the run's clock (`epoch_ns` given) as of `now_ns`, or a first
    /// start's, whose frame 0 is due `first_offset_ns` (or a millisecond) from now.
    pub fn new(epoch_ns: Option<u64>, from_seq: u64, now_ns: u64, first_offset_ns: u64) -> Self {
        match epoch_ns {
            Some(epoch_ns) => Self {
                epoch_ns,
                resumed_at_ns: Some(now_ns),
                from_seq,
            },
            None => Self {
                epoch_ns: now_ns + first_offset_ns.max(FIRST_FRAME_LEAD_NS),
                resumed_at_ns: None,
                from_seq,
            },
        }
    }

    pub fn epoch_ns(&self) -> u64 {
        self.epoch_ns
    }

    /// Whether `due` is not sent: its time passed before a restart, or (untimed) it comes
    /// before `from_seq`.
    fn passed<F>(&self, due: &Due<F>) -> bool {
        match (due.offset_ns, self.resumed_at_ns) {
            (Some(offset), Some(now)) => self.epoch_ns + offset < now,
            (Some(_), None) => false,
            (None, _) => due.seq < self.from_seq,
        }
    }

    /// `frames` from the first this source sends on. The last frame is sent even if its time
    /// passed: it ends the stream.
    pub fn skip_passed<'a, F: 'a, E: 'a>(
        &self,
        frames: impl Iterator<Item = Result<Due<F>, E>> + 'a,
    ) -> Result<Frames<'a, F, E>, E> {
        let mut frames = frames.peekable();
        let mut skipped = None;
        while let Some(Ok(due)) = frames.peek() {
            if !self.passed(due) {
                break;
            }
            skipped = frames.next();
        }
        if let Some(Err(_)) = frames.peek() {
            let Some(Err(e)) = frames.next() else {
                unreachable!("peeked an error")
            };
            return Err(e);
        }
        Ok(match frames.peek() {
            None => Box::new(skipped.into_iter().chain(frames)),
            Some(_) => Box::new(frames),
        })
    }
}

/// What a source sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Published {
    pub sent: u64,
    pub last_seq: Option<u64>,
    pub wake: WakeStats,
}

#[derive(Debug, thiserror::Error)]
pub enum SourceError<E> {
    #[error(transparent)]
    Bus(#[from] BusError),
    /// A frame that could not be read (a corrupt log).
    #[error(transparent)]
    Frame(E),
    #[error("no subscriber on the {topic} service after {waited:?}")]
    NoSubscriber {
        topic: &'static str,
        waited: Duration,
    },
}

/// How long a source waits for its first readers.
pub const SUBSCRIBER_WAIT: Duration = Duration::from_secs(30);

/// Publishes `frames` on `out` by `schedule` once `subscribers` readers are there: says the
/// source is ready (with its clock), paces each frame to its deadline by the process's wake
/// strategy, stamps it as it leaves, marks the last one (or the one a SIGTERM catches) the end
/// of the stream, then lingers until its readers took it.
pub fn publish<F: Frame, E>(
    bus: &Bus,
    out: &FramePublisher<F>,
    subscribers: usize,
    schedule: Schedule,
    frames: impl Iterator<Item = Result<Due<F>, E>>,
) -> Result<Published, SourceError<E>> {
    await_readers(out, subscribers)?;
    let mut frames = schedule
        .skip_passed(frames)
        .map_err(SourceError::Frame)?
        .peekable();
    let first_seq = match frames.peek() {
        Some(Ok(due)) => due.seq,
        _ => 0,
    };
    let mut pacer = bus.pacer();
    bus.ready(Some(SourceClock {
        epoch_ns: schedule.epoch_ns(),
        first_seq,
    }));
    let mut published = Published {
        sent: 0,
        last_seq: None,
        wake: WakeStats::default(),
    };
    while let Some(due) = frames.next() {
        let Due {
            seq,
            offset_ns,
            mut frame,
        } = due.map_err(SourceError::Frame)?;
        // The next frame is made now, before this one's deadline.
        let last = frames.peek().is_none();
        if let Some(offset) = offset_ns {
            pacer.wait_until(schedule.epoch_ns() + offset, || bus.terminated());
        }
        // The slot first, then the frame: its capture time starts the latency.
        out.prepare();
        let header = frame.header_mut();
        header.seq = seq;
        header.t_capture_ns = monotonic_ns();
        if last || bus.terminated() {
            header.flags |= FLAG_END_OF_STREAM;
        }
        *frame.stamps_mut() = StageStamps::default();
        frame.stamps_mut().mark_published(Stage::Source);
        out.send(&frame)?;
        published.sent += 1;
        published.last_seq = Some(seq);
        if frame.header().end_of_stream() {
            break;
        }
    }
    published.wake = pacer.stats();
    // Said before the linger: a source stopped while it lingers (a reader that was killed
    // stays registered) has still said how far it got.
    say_summary(&Summary {
        last_seq: published.last_seq,
        ..Summary::new(published.sent, 0, Some(published.wake))
    });
    linger(out);
    Ok(published)
}

/// One frame of a live feed, as it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrived<F> {
    pub frame: F,
    /// When the datagram that made it arrived, monotonic ns: the frame's capture stamp, so
    /// the run's latency counts from the network.
    pub arrived_ns: u64,
    /// The feed ends with it.
    pub last: bool,
}

/// Publishes a live feed's frames as they come (nothing to pace: the network keeps time),
/// numbered from `first_seq`, once `subscribers` readers are there. Each is stamped with its
/// arrival and sent at once; the one marked `last` (or the one a SIGTERM catches) ends the
/// stream. Then it says its summary (`summary` fills in the feed's account) and lingers.
pub fn publish_live<F: Frame, E>(
    bus: &Bus,
    out: &FramePublisher<F>,
    subscribers: usize,
    first_seq: u64,
    frames: impl Iterator<Item = Result<Arrived<F>, E>>,
    summary: impl FnOnce(Summary) -> Summary,
) -> Result<Published, SourceError<E>> {
    await_readers(out, subscribers)?;
    out.prepare();
    // No clock: a restart resumes at the frame after the last labelled, not on a schedule.
    bus.ready(None);
    let mut published = Published {
        sent: 0,
        last_seq: None,
        wake: WakeStats::default(),
    };
    let mut failure = None;
    for (arrived, seq) in frames.zip(first_seq..) {
        let Arrived {
            mut frame,
            arrived_ns,
            last,
        } = match arrived {
            Ok(a) => a,
            Err(e) => {
                failure = Some(SourceError::Frame(e));
                break;
            }
        };
        let header = frame.header_mut();
        header.seq = seq;
        header.t_capture_ns = arrived_ns;
        if last || bus.terminated() {
            header.flags |= FLAG_END_OF_STREAM;
        }
        *frame.stamps_mut() = StageStamps::default();
        frame.stamps_mut().mark_published(Stage::Source);
        if let Err(e) = out.send(&frame) {
            failure = Some(e.into());
            break;
        }
        published.sent += 1;
        published.last_seq = Some(seq);
        if frame.header().end_of_stream() {
            break;
        }
        // The next frame's slot, while the feed waits for its datagram.
        out.prepare();
    }
    say_summary(&summary(Summary {
        last_seq: published.last_seq,
        ..Summary::new(published.sent, 0, None)
    }));
    if let Some(e) = failure {
        return Err(e);
    }
    linger(out);
    Ok(published)
}

/// Waits for a source's first `subscribers` readers (and lets a lossless run's connect).
fn await_readers<F: Frame, E>(
    out: &FramePublisher<F>,
    subscribers: usize,
) -> Result<(), SourceError<E>> {
    if !out.wait_for_subscribers(subscribers, SUBSCRIBER_WAIT) {
        return Err(SourceError::NoSubscriber {
            topic: F::TOPIC,
            waited: SUBSCRIBER_WAIT,
        });
    }
    out.settle();
    Ok(())
}

/// Frames still in the readers' buffers vanish with their publisher: wait until they are done.
fn linger<F: Frame>(out: &FramePublisher<F>) {
    if !out.linger(LINGER) {
        tracing::warn!(
            "the {} readers did not finish within {LINGER:?} of the end of stream",
            F::TOPIC
        );
    }
}

/// When frame `k` (captured at `t_frame_s`; the first at `t0_s`) is due after the epoch at
/// `pace`: at its capture time's offset (the source's own pace), at k periods of a rate, or at
/// once (`None`, maximum rate).
pub fn offset_ns(pace: Pace, k: u64, t_frame_s: f64, t0_s: f64) -> Option<u64> {
    match pace {
        Pace::Source => Some(((t_frame_s - t0_s).max(0.0) * 1e9) as u64),
        Pace::Rate(SendingRate::Hz(rate)) => Some((k as f64 * 1e9 / rate.hz()) as u64),
        Pace::Rate(SendingRate::Max) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_due_at_its_own_time_at_a_rate_or_at_once() {
        use seeker_frames::FrameRate;
        // Recorded 2.5 s after the first frame, the 100th: due 2.5 s in at its own pace.
        assert_eq!(offset_ns(Pace::Source, 99, 12.5, 10.0), Some(2_500_000_000));
        // A time before the first (a log's clock stepping back) is due at once, not before.
        assert_eq!(offset_ns(Pace::Source, 3, 9.0, 10.0), Some(0));
        let thirty = Pace::Rate(SendingRate::Hz(FrameRate::new(30.0).unwrap()));
        assert_eq!(offset_ns(thirty, 3, 99.0, 0.0), Some(100_000_000));
        assert_eq!(offset_ns(Pace::Rate(SendingRate::Max), 3, 1.0, 0.0), None);
    }

    fn frames(n: u64, period: Option<u64>) -> impl Iterator<Item = Result<Due<u64>, String>> {
        (0..n).map(move |seq| {
            Ok(Due {
                seq,
                offset_ns: period.map(|p| seq * p),
                frame: seq,
            })
        })
    }

    fn seqs(schedule: Schedule, n: u64, period: Option<u64>) -> Vec<u64> {
        schedule
            .skip_passed(frames(n, period))
            .unwrap()
            .map(|d| d.unwrap().seq)
            .collect()
    }

    #[test]
    fn a_first_start_sends_every_frame_from_a_millisecond_on() {
        let s = Schedule::new(None, 0, 5_000_000, 0);
        assert_eq!(s.epoch_ns(), 6_000_000);
        assert_eq!(seqs(s, 10, Some(100)), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn a_restart_on_the_clock_skips_its_outage_and_always_sends_the_last_frame() {
        // Frames every 10 ns from 1000: at 1035 frames 0–3 are past.
        let s = Schedule::new(Some(1_000), 0, 1_035, 0);
        assert_eq!(seqs(s, 10, Some(10)), (4..10).collect::<Vec<_>>());
        // Back after the clock ran out: the last frame still ends the stream.
        let late = Schedule::new(Some(1_000), 0, 9_999, 0);
        assert_eq!(seqs(late, 10, Some(10)), [9]);
        // A frame due exactly now is sent.
        let on_time = Schedule::new(Some(1_000), 0, 1_030, 0);
        assert_eq!(seqs(on_time, 5, Some(10))[0], 3);
    }

    #[test]
    fn untimed_a_restart_starts_after_the_last_frame_labelled() {
        let s = Schedule::new(Some(1_000), 6, 99_999, 0);
        assert_eq!(seqs(s, 10, None), (6..10).collect::<Vec<_>>());
        assert_eq!(seqs(s, 4, None), [3], "past the end: the last still goes");
    }

    #[test]
    fn a_bad_frame_among_the_skipped_is_an_error() {
        let s = Schedule::new(Some(0), 0, 1_000, 0);
        let bad = (0..5u64).map(|seq| {
            if seq == 2 {
                Err("corrupt".to_string())
            } else {
                Ok(Due {
                    seq,
                    offset_ns: Some(seq),
                    frame: seq,
                })
            }
        });
        assert_eq!(s.skip_passed(bad).err(), Some("corrupt".to_string()));
    }
}
