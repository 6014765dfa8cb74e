//! Frames across the bus, run isolation, silence, cleanup (one process, two nodes).

use std::time::Duration;

use bytemuck::Zeroable;
use seeker_bus::{Bus, BusArgs, Delivery, Flow, Patience, RunEnd, cleanup_run, leftover_files};
use seeker_frames::{Header, TrackFrame};

/// How long a test waits for a reader, a writer or a frame that comes within milliseconds on a
/// quiet machine: a loaded one only takes longer.
const PATIENCE: Duration = Duration::from_secs(60);

fn args(tag: &str, delivery: Delivery) -> BusArgs {
    let unique = format!("sktest_{tag}_{}_", std::process::id());
    BusArgs {
        bus_prefix: unique.clone(),
        bus_root: std::env::temp_dir().join(format!("{unique}root")),
        delivery,
        wake: Default::default(),
    }
}

fn frame(seq: u64) -> TrackFrame {
    let mut f = TrackFrame::zeroed();
    f.header = Header::new(seq, seq * 10, (seq % 3) as u8);
    f.num_agents = 3;
    f
}

#[test]
fn frames_arrive_in_order_and_the_run_cleans_up_after_itself() {
    for delivery in [Delivery::Realtime, Delivery::Lossless] {
        let a = args(&format!("order{delivery:?}"), delivery);
        {
            let tx = Bus::open(&a, "tx").unwrap();
            let rx = Bus::open(&a, "rx").unwrap();
            let sub = rx.subscriber::<TrackFrame>().unwrap();
            let publisher = tx.publisher::<TrackFrame>().unwrap();
            assert!(publisher.wait_for_subscribers(1, PATIENCE));
            for seq in 0..10 {
                assert_eq!(publisher.send(&frame(seq)).unwrap(), 1);
            }
            let mut seen = Vec::new();
            let end = sub
                .run(Patience::default(), |f, arrived| {
                    assert!(arrived > 0);
                    seen.push(f.header.seq);
                    if seen.len() == 10 {
                        Flow::Stop
                    } else {
                        Flow::Continue
                    }
                })
                .unwrap();
            assert_eq!(end, RunEnd::Stopped);
            assert_eq!(seen, (0..10).collect::<Vec<_>>());
        }
        assert!(
            !leftover_files(&a).is_empty(),
            "a run leaves files until cleaned"
        );
        cleanup_run(&a).unwrap();
        assert_eq!(leftover_files(&a), Vec::<std::path::PathBuf>::new());
    }
}

#[test]
fn two_runs_never_see_each_others_frames() {
    let (a, b) = (
        args("iso_a", Delivery::Realtime),
        args("iso_b", Delivery::Realtime),
    );
    {
        let tx_a = Bus::open(&a, "tx").unwrap();
        let rx_b = Bus::open(&b, "rx").unwrap();
        let sub_b = rx_b.subscriber::<TrackFrame>().unwrap();
        let pub_a = tx_a.publisher::<TrackFrame>().unwrap();
        assert_eq!(pub_a.subscribers(), 0, "run A sees no subscriber of run B");
        pub_a.send(&frame(1)).unwrap();
        let patience = Patience {
            warn_after: Duration::from_millis(50),
            give_up_after: Some(Duration::from_millis(300)),
        };
        let end = sub_b
            .run(patience, |_, _| panic!("run B received run A's frame"))
            .unwrap();
        assert!(matches!(end, RunEnd::UpstreamSilent(_)), "{end:?}");
    }
    cleanup_run(&a).unwrap();
    cleanup_run(&b).unwrap();
}

#[test]
fn a_realtime_subscriber_that_falls_behind_loses_the_oldest_frames() {
    let a = args("overflow", Delivery::Realtime);
    {
        let tx = Bus::open(&a, "tx").unwrap();
        let rx = Bus::open(&a, "rx").unwrap();
        let sub = rx.subscriber::<TrackFrame>().unwrap();
        let publisher = tx.publisher::<TrackFrame>().unwrap();
        for seq in 0..100 {
            publisher.send(&frame(seq)).unwrap();
        }
        let mut seen = Vec::new();
        sub.run(
            Patience {
                warn_after: Duration::from_millis(50),
                give_up_after: Some(Duration::from_millis(200)),
            },
            |f, _| {
                seen.push(f.header.seq);
                Flow::Continue
            },
        )
        .unwrap();
        assert_eq!(seen.len(), seeker_bus::REALTIME_BUFFER);
        assert_eq!(*seen.last().unwrap(), 99, "the newest survive");
    }
    cleanup_run(&a).unwrap();
}

#[test]
fn frames_still_buffered_vanish_with_their_publisher_unless_it_lingers() {
    let a = args("linger", Delivery::Lossless);
    {
        // Without lingering: the reader finds nothing once the publisher has gone.
        let rx = Bus::open(&a, "rx").unwrap();
        let sub = rx.subscriber::<TrackFrame>().unwrap();
        {
            let tx = Bus::open(&a, "tx").unwrap();
            let publisher = tx.publisher::<TrackFrame>().unwrap();
            for seq in 0..100 {
                publisher.send(&frame(seq)).unwrap();
            }
        }
        let quick = Patience {
            warn_after: Duration::from_millis(50),
            give_up_after: Some(Duration::from_millis(200)),
        };
        let mut n = 0;
        sub.run(quick, |_, _| {
            n += 1;
            Flow::Continue
        })
        .unwrap();
        assert_eq!(n, 0);
    }
    {
        // Lingering: the publisher stays until its reader took the end of stream and left.
        let tx = Bus::open(&a, "tx2").unwrap();
        let publisher = tx.publisher::<TrackFrame>().unwrap();
        let reader_args = a.clone();
        let reader = std::thread::spawn(move || {
            let rx = Bus::open(&reader_args, "rx2").unwrap();
            let sub = rx.subscriber::<TrackFrame>().unwrap();
            let mut n = 0;
            sub.run(Patience::default(), |f, _| {
                n += 1;
                if f.header.end_of_stream() {
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            })
            .unwrap();
            n
        });
        assert!(publisher.wait_for_subscribers(1, PATIENCE));
        for seq in 0..100 {
            let mut f = frame(seq);
            if seq == 99 {
                f.header.flags |= seeker_frames::FLAG_END_OF_STREAM;
            }
            publisher.send(&f).unwrap();
        }
        assert!(publisher.linger(PATIENCE));
        drop(publisher);
        assert_eq!(reader.join().unwrap(), 100);
    }
    cleanup_run(&a).unwrap();
}

#[test]
fn lossless_delivery_never_drops_a_frame_at_full_speed() {
    let a = args("lossless", Delivery::Lossless);
    {
        let tx = Bus::open(&a, "tx").unwrap();
        let publisher = tx.publisher::<TrackFrame>().unwrap();
        let reader_args = a.clone();
        let reader = std::thread::spawn(move || {
            let rx = Bus::open(&reader_args, "rx").unwrap();
            let sub = rx.subscriber::<TrackFrame>().unwrap();
            let mut next = 0;
            sub.run(
                Patience {
                    warn_after: Duration::from_millis(500),
                    give_up_after: Some(PATIENCE),
                },
                |f, _| {
                    assert_eq!(f.header.seq, next, "a frame went missing");
                    next += 1;
                    if f.header.end_of_stream() {
                        Flow::Stop
                    } else {
                        Flow::Continue
                    }
                },
            )
            .unwrap();
            next
        });
        assert!(publisher.wait_for_subscribers(1, PATIENCE));
        let n = 20_000;
        for seq in 0..n {
            let mut f = frame(seq);
            if seq == n - 1 {
                f.header.flags |= seeker_frames::FLAG_END_OF_STREAM;
            }
            publisher.send(&f).unwrap();
        }
        assert!(publisher.linger(PATIENCE));
        assert_eq!(reader.join().unwrap(), n);
    }
    cleanup_run(&a).unwrap();
}

#[test]
fn a_lossless_chain_of_stages_carries_every_frame() {
    use seeker_frames::VisionFrame;
    let a = args("chain", Delivery::Lossless);
    {
        let n = 3000u64;
        let mid_args = a.clone();
        let middle = std::thread::spawn(move || {
            let bus = Bus::open(&mid_args, "middle").unwrap();
            let input = bus.subscriber::<VisionFrame>().unwrap();
            let output = bus.publisher::<TrackFrame>().unwrap();
            let mut k = 0u64;
            input
                .run(
                    Patience {
                        warn_after: Duration::from_millis(500),
                        give_up_after: Some(PATIENCE),
                    },
                    |f, _| {
                        let mut t = frame(f.header.seq);
                        t.header.flags = f.header.flags;
                        output.send(&t).unwrap();
                        k += 1;
                        if f.header.end_of_stream() {
                            Flow::Stop
                        } else {
                            Flow::Continue
                        }
                    },
                )
                .unwrap();
            output.linger(PATIENCE);
            k
        });
        let end_args = a.clone();
        let end = std::thread::spawn(move || {
            let bus = Bus::open(&end_args, "end").unwrap();
            let input = bus.subscriber::<TrackFrame>().unwrap();
            let mut k = 0u64;
            let r = input.run(
                Patience {
                    warn_after: Duration::from_millis(500),
                    give_up_after: Some(PATIENCE),
                },
                |f, _| {
                    assert_eq!(f.header.seq, k);
                    k += 1;
                    if f.header.end_of_stream() {
                        Flow::Stop
                    } else {
                        Flow::Continue
                    }
                },
            );
            (k, r)
        });
        let bus = Bus::open(&a, "source").unwrap();
        let out = bus.publisher::<VisionFrame>().unwrap();
        assert!(out.wait_for_subscribers(1, PATIENCE));
        std::thread::sleep(Duration::from_millis(200));
        for seq in 0..n {
            let mut f: VisionFrame = bytemuck::Zeroable::zeroed();
            f.header = Header::new(seq, 0, 0);
            if seq + 1 == n {
                f.header.flags |= seeker_frames::FLAG_END_OF_STREAM;
            }
            out.send(&f).unwrap();
        }
        out.linger(PATIENCE);
        assert_eq!(middle.join().unwrap(), n);
        let (k, r) = end.join().unwrap();
        assert_eq!((k, r.unwrap()), (n, RunEnd::Stopped));
    }
    cleanup_run(&a).unwrap();
}
