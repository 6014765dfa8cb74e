//! The predictive wake delivers every frame, in order, whatever the source does: a steady rate,
//! a stall and the burst after it, a change of rate, a restart on a new phase after a gap.
//! (Its latency is the benchmarks'; here only what it must never do: lose or reorder a frame.
//! The source stamps each steady frame with its deadline, so what the predictor learns does not
//! depend on how late a loaded machine wakes the source; whether a window catches its frame
//! does, and is the unit tests' (`seeker_process::wake`), on a frame that comes when told.)

use std::time::Duration;

use bytemuck::Zeroable;
use seeker_bus::{Bus, BusArgs, Delivery, Flow, FrameSubscriber, Patience, RunEnd, cleanup_run};
use seeker_frames::{FLAG_END_OF_STREAM, Header, Stage, TrackFrame, monotonic_ns};
use seeker_process::wake::{Wake, WakeArgs, sleep_until_ns};

fn args(tag: &str, wake: Wake) -> BusArgs {
    let unique = format!("skpred_{tag}_{}_", std::process::id());
    BusArgs {
        bus_prefix: unique.clone(),
        bus_root: std::env::temp_dir().join(format!("{unique}root")),
        delivery: Delivery::Realtime,
        wake: WakeArgs {
            wake,
            wake_lead_us: 1_000,
            spin_budget_us: 2_000,
            realtime_priority: None,
            no_rehearsal: false,
        },
    }
}

/// What the source does, in order.
enum Step {
    /// `frames` frames, one every `period_ms`, on absolute deadlines.
    Steady { frames: u64, period_ms: u64 },
    /// Nothing for `ms`.
    Stall { ms: u64 },
    /// `frames` frames at once (a stalled source catching up on its clock).
    Burst { frames: u64 },
    /// The publisher goes and a new one comes, `skip` sequence numbers later (its outage's
    /// frames are lost upstream of the bus), on a new phase.
    Restart { skip: u64 },
}

fn source(bus_args: BusArgs, steps: Vec<Step>) -> Vec<u64> {
    let mut sent = Vec::new();
    let mut seq = 0;
    let total: u64 = steps
        .iter()
        .map(|s| match s {
            Step::Steady { frames, .. } | Step::Burst { frames } => *frames,
            _ => 0,
        })
        .sum();
    let mut bus = Bus::open(&bus_args, "source").unwrap();
    let mut out = bus.publisher::<TrackFrame>().unwrap();
    assert!(out.wait_for_subscribers(1, Duration::from_secs(60)));
    // `deadline`: the time the frame was due, as its stamp; a burst is stamped when it goes.
    let mut publish = |out: &seeker_bus::FramePublisher<TrackFrame>, seq: u64, deadline| {
        let mut f = TrackFrame::zeroed();
        f.header = Header::new(seq, monotonic_ns(), 0);
        f.num_agents = 3;
        if sent.len() as u64 + 1 == total {
            f.header.flags |= FLAG_END_OF_STREAM;
        }
        f.stamps.mark_published(Stage::Source);
        if let Some(due) = deadline {
            f.stamps.published_ns[Stage::Source as usize] = due;
        }
        out.send(&f).unwrap();
        sent.push(seq);
    };
    for step in steps {
        match step {
            Step::Steady { frames, period_ms } => {
                let epoch = monotonic_ns() + 1_000_000;
                for k in 0..frames {
                    let due = epoch + k * period_ms * 1_000_000;
                    sleep_until_ns(due, &|| false);
                    publish(&out, seq, Some(due));
                    seq += 1;
                }
            }
            Step::Stall { ms } => std::thread::sleep(Duration::from_millis(ms)),
            Step::Burst { frames } => {
                for _ in 0..frames {
                    publish(&out, seq, None);
                    seq += 1;
                }
            }
            Step::Restart { skip } => {
                drop(out);
                drop(bus);
                std::thread::sleep(Duration::from_millis(30));
                bus = Bus::open(&bus_args, "source").unwrap();
                out = bus.publisher::<TrackFrame>().unwrap();
                seq += skip;
            }
        }
    }
    sent
}

/// Every sequence number the subscriber is handed, up to the end of stream.
fn take_to_the_end(sub: &FrameSubscriber<TrackFrame>) -> (RunEnd, Vec<u64>) {
    let mut seen = Vec::new();
    let end = sub
        .run(Patience::default(), |f, _| {
            seen.push(f.header.seq);
            if f.header.end_of_stream() {
                Flow::Stop
            } else {
                Flow::Continue
            }
        })
        .unwrap();
    (end, seen)
}

#[test]
fn predictive_delivers_every_frame_in_order_across_stall_rate_change_and_restart() {
    let a = args("all", Wake::Predictive);
    let steps = vec![
        Step::Steady {
            frames: 40,
            period_ms: 5,
        },
        Step::Stall { ms: 150 },
        Step::Burst { frames: 8 },
        Step::Steady {
            frames: 40,
            period_ms: 5,
        },
        // A new rate.
        Step::Steady {
            frames: 40,
            period_ms: 9,
        },
        Step::Restart { skip: 7 },
        Step::Steady {
            frames: 40,
            period_ms: 9,
        },
    ];
    let rx = Bus::open(&a, "subscriber").unwrap();
    let sub = rx.subscriber::<TrackFrame>().unwrap();
    assert_eq!(sub.wake(), Wake::Predictive);
    let publisher_args = a.clone();
    let source = std::thread::spawn(move || source(publisher_args, steps));
    let (end, seen) = take_to_the_end(&sub);
    let sent = source.join().unwrap();
    assert_eq!(end, RunEnd::Stopped);
    assert_eq!(seen, sent, "every frame, in order");
    let stats = sub.wake_stats();
    assert_eq!(stats.frames, sent.len() as u64);
    // The subscriber predicted between the disturbances, and learned again after them.
    assert!(stats.windows > 0, "{stats:?}");
    assert!(stats.relocks >= 1, "{stats:?}");
    drop(sub);
    drop(rx);
    cleanup_run(&a).unwrap();
}

/// Blocking and spinning subscribers see the same frames as the predictive one.
#[test]
fn every_strategy_delivers_the_same_frames() {
    for wake in [Wake::Block, Wake::Spin, Wake::Auto] {
        let a = args(&format!("{wake}"), wake);
        let rx = Bus::open(&a, "subscriber").unwrap();
        let sub = rx.subscriber::<TrackFrame>().unwrap();
        // Auto without SCHED_FIFO asked for is block.
        assert_eq!(
            sub.wake(),
            if wake == Wake::Auto {
                Wake::Block
            } else {
                wake
            }
        );
        let publisher_args = a.clone();
        let steps = vec![
            Step::Steady {
                frames: 30,
                period_ms: 3,
            },
            Step::Burst { frames: 5 },
        ];
        let source = std::thread::spawn(move || source(publisher_args, steps));
        let (end, seen) = take_to_the_end(&sub);
        assert_eq!(end, RunEnd::Stopped);
        assert_eq!(seen, source.join().unwrap(), "{wake}");
        let spun = sub.wake_stats().spin_ns > 0;
        assert_eq!(spun, wake == Wake::Spin, "{wake}");
        drop(sub);
        drop(rx);
        cleanup_run(&a).unwrap();
    }
}
