//! `bridge`: carries one frame service between this host's bus and another host's, over zenoh
//! (`seeker_net`). `bridge send --topic track` subscribes to the local TrackFrames and sends
//! them; `bridge receive --topic track` on the other host publishes them on its bus, as that
//! host's source. Frames cross as their own bytes with their stage stamps; the receiver moves
//! the sending host's stamps onto its own clock by the offset its pings measure, so every hop
//! in that host's report is on one clock, and it times the network hop itself.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Delivery, Flow, Patience, RunEnd};
use seeker_frames::{Frame, NUM_STAGES, Stage, TrackFrame, monotonic_ns};
use seeker_net::clock::shift;
use seeker_net::{Link, NetError};
use seeker_protocol::lines::NetworkSummary;
use seeker_protocol::settings::{BridgeSettings, Direction};
use seeker_protocol::{ServiceKind, Summary, say_summary};
use seeker_report::ledger::{ForwardLedger, Forwarded};
use seeker_report::{NetworkHop, Recorder};

#[derive(Parser)]
#[command(
    name = "bridge",
    version,
    about = "Carry a frame service between hosts over zenoh"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: BridgeSettings,
}

/// How long a sending bridge waits for the other host's receiver before it gives up.
const RECEIVER_WAIT: Duration = Duration::from_secs(15);
/// Pings until the first answer this often, then once a second.
const FIRST_PINGS: Duration = Duration::from_millis(200);
const PINGS: Duration = Duration::from_secs(1);

fn main() -> ExitCode {
    seeker_service::main(ServiceKind::BridgeSend.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    // The bus first: it asks for this process's real-time priority, and zenoh's threads,
    // started by the link, inherit it (below a spinning stage's they would wait for a CPU).
    let name = match args.settings.direction {
        Direction::Send => "bridge-send",
        Direction::Receive => "bridge-receive",
    };
    let bus = Bus::open(&args.bus, name)?;
    let link = Link::open(&args.settings.net)?;
    let patience = Patience::giving_up_after(args.settings.upstream.give_up_after());
    match args.settings.direction {
        Direction::Send => send::<TrackFrame>(&args, &bus, &link, patience),
        Direction::Receive => receive::<TrackFrame>(&args, &bus, &link, patience),
    }
}

fn send<F: Frame>(args: &Args, bus: &Bus, link: &Link, patience: Patience) -> Result<()> {
    let lossless = args.bus.delivery == Delivery::Lossless;
    let sender = link.sender::<F>(lossless)?;
    let _answering = link.answer_pings::<F>()?;
    // The source starts when this is ready: not before the other host can take its frames.
    if !sender.wait_for_receiver(RECEIVER_WAIT)? {
        bail!(
            "no host took {} frames of run {:?} within {RECEIVER_WAIT:?}: is its bridge receiving \
             (--source bridge:track) and reachable at --net-connect?",
            F::TOPIC,
            args.settings.net.net_run
        );
    }
    let mut ledger = args
        .settings
        .ledger
        .as_deref()
        .map(ForwardLedger::resume)
        .transpose()?;
    let input = bus.subscriber::<F>()?;
    bus.ready(None);
    let (mut sent, mut failed) = (0u64, None);
    let end = input.run(patience, |frame, _| {
        if let Err(e) = sender.send(frame) {
            failed = Some(anyhow::Error::from(e));
            return Flow::Stop;
        }
        let published = |stage: Stage| frame.stamps().published_ns[stage as usize];
        let record = Forwarded {
            seq: frame.header().seq,
            source_ns: published(Stage::Source),
            tracker_ns: published(Stage::Tracker),
            sent_ns: monotonic_ns(),
        };
        if let Some(ledger) = &mut ledger
            && let Err(e) = ledger.append(&record)
        {
            failed = Some(e.into());
            return Flow::Stop;
        }
        sent += 1;
        if frame.header().end_of_stream() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })?;
    if let Some(e) = failed {
        bail!("sending a {}: {e:#}", F::TYPE_NAME);
    }
    if let RunEnd::UpstreamSilent(d) = end {
        tracing::warn!("no {} for {d:?}", F::TOPIC);
    }
    say_summary(&Summary::new(
        sent,
        input.malformed(),
        Some(input.wake_stats()),
    ));
    Ok(())
}

/// Moves every stamp the other host made onto this host's clock (it runs `offset_ns` ahead).
fn to_local<F: Frame>(frame: &mut F, offset_ns: i64) {
    let move_ns = |t: &mut u64| {
        if *t > 0 {
            *t = shift(*t, offset_ns);
        }
    };
    move_ns(&mut frame.header_mut().t_capture_ns);
    let stamps = frame.stamps_mut();
    for k in 0..NUM_STAGES {
        move_ns(&mut stamps.received_ns[k]);
        move_ns(&mut stamps.published_ns[k]);
    }
}

fn receive<F: Frame>(args: &Args, bus: &Bus, link: &Link, patience: Patience) -> Result<()> {
    let lossless = args.bus.delivery == Delivery::Lossless;
    let input = link.receiver::<F>(lossless)?;
    let pinger = link.pinger::<F>()?;
    let output = bus.publisher::<F>()?;
    bus.ready(None);
    let mut network = Recorder::default();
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
        ..Summary::new(received, 0, None)
    });
    Ok(())
}
