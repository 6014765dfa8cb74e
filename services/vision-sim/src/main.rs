//! `vision-sim`: the tag world seen by the two cameras, one VisionFrame per tick (or, with
//! `--world soccer`, the robot-soccer game's true tracks, one TrackFrame per tick; with
//! `--world soccer-vision`, its cameras' frames, robots and ball), paced on
//! absolute deadlines of the monotonic clock, or as fast as the pipeline takes them
//! (`seeker_bus::sending`). A restarted vision-sim given the run's epoch resumes on the same
//! clock: the frames of its outage are the ones lost (simulated, never sent).

use std::convert::Infallible;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use seeker_bus::sending::{Due, Schedule, publish};
use seeker_bus::{Bus, BusArgs, FramePublisher};
use seeker_frames::{
    ActivityFrame, FLAG_END_OF_STREAM, Frame, FrameRate, TrackFrame, VisionFrame, monotonic_ns,
};
use seeker_frontend::{SoccerSource, SourceConfig, SourceKind, VisionSource};
use seeker_process::SendingRate;
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::SimSettings;
use seeker_soccerworld::SoccerConfig;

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
    // At maximum rate the frames still hold the simulator's time.
    let frame_rate = match settings.rate {
        SendingRate::Hz(rate) => rate,
        SendingRate::Max => FrameRate::SIMULATOR,
    };
    match settings.world.as_str() {
        "soccer" => return run_soccer(&args.bus, &settings, frame_rate, SourceKind::Sim),
        "soccer-vision" => return run_soccer(&args.bus, &settings, frame_rate, SourceKind::Vision),
        _ => {}
    }
    let kind: SourceKind = settings.world.parse().map_err(anyhow::Error::msg)?;
    let config = SourceConfig::at(kind, frame_rate).with_robots(settings.robots);
    let mut world = VisionSource::new(&config, settings.seed).context("world configuration")?;
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let out = bus.publisher::<VisionFrame>()?;
    paced(&bus, &out, &settings, || world.next_frame(None).0)
}

/// The robot-soccer game: its robots' and ball's true states as TrackFrames (`sim`), or what
/// its cameras saw as VisionFrames for the tracker (`vision`).
fn run_soccer(
    bus: &BusArgs,
    settings: &SimSettings,
    frame_rate: FrameRate,
    kind: SourceKind,
) -> Result<()> {
    let mut config = SoccerConfig::for_robots(settings.robots).with_context(|| {
        format!(
            "the soccer world fields 12 robots (division B) or 22 (division A), not {}",
            settings.robots
        )
    })?;
    config.rate_hz = frame_rate.hz();
    let mut world =
        SoccerSource::of_kind(config, kind, settings.seed).context("soccer configuration")?;
    let bus = Bus::open(bus, KIND.binary())?;
    // Every robot's true activity beside its frames, for the view and the recorder: published
    // as its frame is made, a little before the frame it goes with (it is no stage's input, and
    // the view finds it by sequence number). Its last frame, or the one a SIGTERM catches, ends
    // its stream as the frames' does.
    let truth = bus.publisher::<ActivityFrame>()?;
    let (on_bus, frames_in_run) = (&bus, settings.frames);
    let mut next = move || {
        let mut frames = world.next_frames(None);
        let seq = frames.activity.header.seq;
        if seq + 1 == frames_in_run || on_bus.terminated() {
            frames.activity.header.flags |= FLAG_END_OF_STREAM;
        }
        if let Err(e) = truth.send(&frames.activity) {
            tracing::warn!(
                "cannot publish the truth of frame {}: {e}",
                frames.activity.header.seq
            );
        }
        frames
    };
    match kind {
        SourceKind::Sim => {
            let out = bus.publisher::<TrackFrame>()?;
            paced(&bus, &out, settings, || next().track)
        }
        SourceKind::Vision => {
            let out = bus.publisher::<VisionFrame>()?;
            paced(&bus, &out, settings, || {
                next()
                    .vision
                    .expect("the vision source shows its cameras' frames")
            })
        }
    }
}

/// Publishes `next`'s frames on the run's schedule: `settings.frames` of them (0: until
/// SIGTERM), each on its deadline, or as fast as the readers take them.
fn paced<F: Frame>(
    bus: &Bus,
    out: &FramePublisher<F>,
    settings: &SimSettings,
    mut next: impl FnMut() -> F,
) -> Result<()> {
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
                frame: next(),
            })
        });
    publish(bus, out, settings.start.wait_subscribers, schedule, frames)?;
    Ok(())
}
