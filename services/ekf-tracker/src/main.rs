//! `ekf-tracker`: VisionFrames in, TrackFrames out — the EKF (or, for the sim world's perfect
//! cameras, the truth they report; for the soccer world, the EKF and the ball filter).

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Patience};
use seeker_frames::TEAM_BLUE;
use seeker_frames::{TrackFrame, VisionFrame};
use seeker_frontend::soccer_source::soccer_tracker;
use seeker_frontend::{SourceConfig, SourceKind, TrackerStage};
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::TrackerSettings;
use seeker_soccerworld::SoccerConfig;
use seeker_tracker::Slots;

const KIND: ServiceKind = ServiceKind::Tracker;

#[derive(Parser)]
#[command(
    name = "ekf-tracker",
    version,
    about = "Track the robots the cameras see"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: TrackerSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let slots = Slots::team(TEAM_BLUE, settings.robots);
    let mut stage = match (settings.tracker.as_str(), settings.ssl_field) {
        ("truth", _) => TrackerStage::truth(slots),
        ("soccer", _) => {
            let game = SoccerConfig::for_robots(settings.robots).with_context(|| {
                format!(
                    "--tracker soccer: the soccer world fields 12 robots (division B) or 22 (division A), not {}",
                    settings.robots
                )
            })?;
            soccer_tracker(&game)
        }
        (_, Some(field)) => TrackerStage::for_ssl(field.length_mm, field.width_mm, settings.robots),
        // The simulated game's field, which grows with its robots.
        (_, None) => TrackerStage::ekf(
            SourceConfig::new(SourceKind::Vision)
                .with_robots(settings.robots)
                .tracker,
            slots,
        ),
    };
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let input = bus.subscriber::<VisionFrame>()?;
    let output = bus.publisher::<TrackFrame>()?;
    bus.ready(None);
    let patience = Patience::giving_up_after(settings.upstream.give_up_after());
    input.serve(patience, &mut stage, &output)?;
    Ok(())
}
