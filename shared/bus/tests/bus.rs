//! Frames across the bus, run isolation, silence, cleanup (one process, two nodes).

use std::time::Duration;

use bytemuck::Zeroable;
use seeker_bus::{Bus, BusArgs, Delivery, Flow, Patience, RunEnd, cleanup_run, leftover_files};
use seeker_frames::{Header, TrackFrame};

fn args(tag: &str, delivery: Delivery) -> BusArgs {
    let unique = format!("sktest_{tag}_{}_", std::process::id());
    BusArgs {
        bus_prefix: unique.clone(),
        bus_root: std::env::temp_dir().join(format!("{unique}root")),
        delivery,
    }
}

fn frame(seq: u64) -> TrackFrame {
    let mut f = TrackFrame::zeroed();
    f.header = Header::new(seq, seq * 10, (seq % 3) as u8);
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
            assert!(publisher.wait_for_subscribers(1, Duration::from_secs(2)));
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
