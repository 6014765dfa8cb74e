//! The receiving side: the other host's frames onto this host's bus, each stamp moved onto
//! this host's clock by the offset the pings measure, the network hop timed as they arrive.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};

use seeker_bus::{Bus, Delivery, Patience};
use seeker_frames::Frame;
use seeker_net::peer_clock::{shift, to_local};
use seeker_net::{Link, NetError};
use seeker_protocol::lines::NetworkSummary;
use seeker_protocol::{Summary, say_summary};
use seeker_report::{LatencyHistogram, NetworkHop};

use crate::{Args, FIRST_PINGS, PINGS};

pub fn receive<F: Frame>(args: &Args, bus: &Bus, link: &Link, patience: Patience) -> Result<()> {
    let lossless = args.bus.delivery == Delivery::Lossless;
    let input = link.receiver::<F>(lossless)?;
    let pinger = link.pinger::<F>()?;
    let output = bus.publisher::<F>()?;
    bus.ready(None);
    let mut network = LatencyHistogram::default();
    let (mut received, mut refused, mut unclocked) = (0u64, 0u64, 0u64);
    let mut last_seq = None;
    let mut last_frame = Instant::now();
    let mut next_ping = Instant::now();
    // The estimate changes only with a ping's answer: read once a ping, not once a frame.
    let mut offset = pinger.estimate().offset_ns();
    loop {
        if bus.terminated() {
            break;
        }
        if Instant::now() >= next_ping {
            pinger.ping()?;
            offset = pinger.estimate().offset_ns();
            next_ping = Instant::now() + if offset.is_some() { PINGS } else { FIRST_PINGS };
        }
        let arrival = match input.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(a)) => a,
            Ok(None) => {
                if patience
                    .give_up_after
                    .is_some_and(|limit| last_frame.elapsed() > limit && received > 0)
                {
                    bail!(
                        "no {} from the other host for {:?}",
                        F::TOPIC,
                        last_frame.elapsed()
                    );
                }
                continue;
            }
            // Hosts at different rates: every frame would be refused, so say so once.
            Err(e @ NetError::Delivery { .. }) => bail!(e),
            Err(e) => {
                refused += 1;
                tracing::warn!("{e}");
                continue;
            }
        };
        last_frame = Instant::now();
        received += 1;
        let mut frame = arrival.frame;
        match offset {
            Some(offset) if arrival.sent_ns > 0 => {
                let sent = shift(arrival.sent_ns, offset);
                network.record_ns(arrival.arrived_ns.saturating_sub(sent));
                to_local(&mut frame, offset);
            }
            _ => unclocked += 1,
        }
        let seq = frame.header().seq;
        last_seq = Some(last_seq.map_or(seq, |l: u64| l.max(seq)));
        output.send(&frame)?;
        if frame.header().end_of_stream() {
            break;
        }
    }
    // The last frames reach the next stage before this publisher goes.
    output.linger(Duration::from_secs(2));
    let clock = pinger.estimate();
    say_summary(&Summary {
        last_seq,
        network: Some(NetworkSummary {
            hop: NetworkHop {
                one_way_us: network.quantiles_us(),
                method: "one way: arrival minus the sender's send time moved onto this clock by \
                         the offset of the shortest of the last 32 ping round trips (NTP)"
                    .into(),
                round_trip_us: clock.round_trip_ns().map(|ns| ns as f64 / 1e3),
                clock_offset_us: clock.offset_ns().map(|ns| ns as f64 / 1e3),
            },
            refused,
            before_the_clock: unclocked,
        }),
        // Refused frames are this stage's malformed ones: the report counts them by service.
        ..Summary::new(received, refused, None)
    });
    Ok(())
}
