//! `vision-sim`: the tag world seen by the two cameras, one VisionFrame per tick, paced on
//! absolute deadlines of the monotonic clock (frame k at epoch + k·period: no drift), or as
//! fast as the pipeline takes them. A restarted vision-sim given the same epoch resumes on the
//! same clock: the frames of its outage are the ones lost.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Parser;

use seeker_bus::{Bus, BusArgs};
use seeker_frames::{FLAG_END_OF_STREAM, Stage, VisionFrame, monotonic_ns};
use seeker_service::Rate;
use seeker_stages::{SourceConfig, SourceKind, VisionSource};

#[derive(Parser)]
#[command(
    name = "vision-sim",
    version,
    about = "Publish the simulated tag world's camera frames"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    /// sim: ideal robots, perfect cameras; vision: real dynamics, calibrated cameras.
    #[arg(long, default_value = "vision", value_parser = ["sim", "vision"])]
    world: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Frames to publish, the last marked end-of-stream; 0 publishes until SIGTERM.
    #[arg(long, default_value_t = 0)]
    frames: u64,
    /// Frames per second, or "max".
    #[arg(long, default_value = "60")]
    rate: Rate,
    /// CLOCK_MONOTONIC nanoseconds of frame 0 (the supervisor passes it to a restart).
    #[arg(long)]
    epoch_ns: Option<u64>,
    /// Subscribers to wait for before the first frame.
    #[arg(long, default_value_t = 1)]
    wait_subscribers: usize,
}

fn main() -> ExitCode {
    seeker_service::init_logging("vision-sim");
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vision-sim: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    let kind: SourceKind = args.world.parse().map_err(anyhow::Error::msg)?;
    let bus = Bus::open(&args.bus, "vision-sim")?;
    let out = bus.publisher::<VisionFrame>()?;
    let mut source =
        VisionSource::new(&SourceConfig::new(kind), args.seed).context("world configuration")?;
    if !out.wait_for_subscribers(args.wait_subscribers, Duration::from_secs(30)) {
        bail!("no subscriber on the vision service after 30 s");
    }
    out.settle();
    let period = args.rate.period().map(|p| p.as_nanos() as u64);
    let epoch = args
        .epoch_ns
        .unwrap_or_else(|| monotonic_ns() + period.unwrap_or(0));
    // Resume on the clock: the frames whose time has passed are skipped (simulated, not sent).
    let mut first = match (args.epoch_ns, period) {
        (Some(e), Some(p)) => (monotonic_ns().saturating_sub(e)).div_ceil(p),
        _ => 0,
    };
    // Restarted after its clock ran out: the last frame is still sent, for it ends the stream.
    if args.frames > 0 {
        first = first.min(args.frames - 1);
    }
    for _ in 0..first {
        source.next_frame(None);
    }
    let mut pacer = bus.pacer();
    bus.ready(serde_json::json!({ "epoch_ns": epoch, "first_seq": first }));
    let mut published = 0u64;
    let mut k = first;
    // Each frame is simulated ahead, while the source waits for its deadline: the camera's
    // frame exists at the deadline, and the latency (from its capture stamp) measures the
    // pipeline, not the simulator.
    let mut next = source.next_frame(None).0;
    loop {
        if let Some(p) = period {
            pacer.wait_until(epoch + k * p, || bus.terminated());
        }
        // The slot first, then the frame: its capture time starts the latency.
        out.prepare();
        let last = (args.frames > 0 && k + 1 >= args.frames) || bus.terminated();
        let mut frame = next;
        frame.header.t_capture_ns = monotonic_ns();
        if last {
            frame.header.flags |= FLAG_END_OF_STREAM;
        }
        frame.stamps.mark_published(Stage::Source);
        out.send(&frame)?;
        published += 1;
        if last {
            break;
        }
        k += 1;
        next = source.next_frame(None).0;
    }
    seeker_service::summary(&serde_json::json!({
        "frames_published": published,
        "last_seq": k,
        "wake": pacer.stats(),
    }));
    Ok(())
}
