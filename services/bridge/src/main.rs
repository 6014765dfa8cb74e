//! `bridge`: carries one frame service between this host's bus and another host's, over zenoh
//! (`seeker_net`). `bridge send --topic track` subscribes to the local TrackFrames and sends
//! them; `bridge receive --topic track` on the other host publishes them on its bus, as that
//! host's source. Frames cross as their own bytes with their stage stamps; the receiver moves
//! the sending host's stamps onto its own clock by the offset its pings measure, so every hop
//! in that host's report is on one clock, and it times the network hop itself.

mod receive;

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Delivery, Flow, Patience, RunEnd};
use seeker_frames::{Frame, TrackFrame, monotonic_ns};
use seeker_net::Link;
use seeker_protocol::settings::{BridgeSettings, Direction};
use seeker_protocol::{ServiceKind, Summary, say_summary};
use seeker_report::ledger::{ForwardLedger, Forwarded};

#[derive(Parser)]
#[command(
    name = "bridge",
    version,
    about = "Carry a frame service between hosts over zenoh"
)]
pub struct Args {
    #[command(flatten)]
    pub bus: BusArgs,
    #[command(flatten)]
    pub settings: BridgeSettings,
}

/// How long a sending bridge waits for the other host's receiver before it gives up.
const RECEIVER_WAIT: Duration = Duration::from_secs(15);
/// Pings until the first answer this often, then once a second.
pub const FIRST_PINGS: Duration = Duration::from_millis(200);
pub const PINGS: Duration = Duration::from_secs(1);

fn main() -> ExitCode {
    seeker_process::main(ServiceKind::BridgeSend.binary(), || run(Args::parse()))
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
        Direction::Receive => receive::receive::<TrackFrame>(&args, &bus, &link, patience),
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
        .map(|dir| ForwardLedger::resume(dir, args.settings.ledger_segment))
        .transpose()?;
    let input = bus.subscriber::<F>()?;
    bus.ready(None);
    let (mut sent, mut failed) = (0u64, None);
    let end = input.run(patience, |frame, _| {
        if let Err(e) = sender.send(frame) {
            failed = Some(anyhow::Error::from(e));
            return Flow::Stop;
        }
        if let Some(ledger) = &mut ledger
            && let Err(e) = ledger.append(&Forwarded::of(frame, monotonic_ns()))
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
