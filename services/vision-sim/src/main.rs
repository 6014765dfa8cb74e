//! `vision-sim`: the tag world seen by the two cameras, one VisionFrame per tick, paced on
//! absolute deadlines of the monotonic clock, or as fast as the pipeline takes them
//! (`seeker_bus::sending`). A restarted vision-sim given the run's epoch resumes on the same
//! clock: the frames of its outage are the ones lost (simulated, never sent).

use std::convert::Infallible;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use seeker_bus::sending::{Due, Schedule, publish};
use seeker_bus::{Bus, BusArgs};
use seeker_frames::{FrameRate, VisionFrame, monotonic_ns};
use seeker_frontend::{SourceConfig, SourceKind, VisionSource};
use seeker_process::SendingRate;
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::SimSettings;

const KIND: ServiceKind = ServiceKind::VisionSim;

#[derive(Parser)]
#[command(
    name = "vision-sim",
    version,
    about = "Publish the simulated tag world's camera frames"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: SimSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let kind: SourceKind = settings.world.parse().map_err(anyhow::Error::msg)?;
    // At maximum rate the frames still hold the simulator's time.
    let frame_rate = match settings.rate {
        SendingRate::Hz(rate) => rate,
        SendingRate::Max => FrameRate::SIMULATOR,
    };
    let config = SourceConfig::at(kind, frame_rate).with_robots(settings.robots);
    let mut world = VisionSource::new(&config, settings.seed).context("world configuration")?;
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let out = bus.publisher::<VisionFrame>()?;
    let period = settings.rate.period().map(|p| p.as_nanos() as u64);
    let schedule = Schedule::new(
        settings.start.epoch_ns,
        0,
        monotonic_ns(),
        period.unwrap_or(0),
    );
    let frames = (0..)
        .take_while(|&k| settings.frames == 0 || k < settings.frames)
        .map(|seq| {
            Ok::<_, Infallible>(Due {
                seq,
                offset_ns: period.map(|p| seq * p),
                frame: world.next_frame(None).0,
            })
        });
    publish(
        &bus,
        &out,
        settings.start.wait_subscribers,
        schedule,
        frames,
    )?;
    Ok(())
}
