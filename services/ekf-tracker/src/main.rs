//! `ekf-tracker`: VisionFrames in, TrackFrames out — the EKF (or, for the sim world's perfect
//! cameras, the truth they report).

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Patience, Relayed, RunEnd};
use seeker_frames::{Stage, TrackFrame, VisionFrame};
use seeker_stages::{DEFAULT_SLOTS, TrackerStage};
use seeker_tracker::{TrackerConfig, parse_field_mm};

#[derive(Parser)]
#[command(
    name = "ekf-tracker",
    version,
    about = "Track the robots the cameras see"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    /// ekf: the tracker; truth: take the perfect cameras' detections as the state (sim world).
    #[arg(long, default_value = "ekf", value_parser = ["ekf", "truth"])]
    tracker: String,
    /// Tune for a real SSL log on a field LENGTHxWIDTH mm (e.g. 12040x9020).
    #[arg(long)]
    ssl_field: Option<String>,
    /// Give up after this many seconds without a frame.
    #[arg(long, default_value_t = 30.0, value_parser = seeker_service::bounds::give_up_seconds)]
    give_up_s: f64,
}

fn main() -> ExitCode {
    seeker_service::init_logging("ekf-tracker");
    match run(Args::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ekf-tracker: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<ExitCode> {
    let config = match &args.ssl_field {
        Some(size) => {
            let Some((l, w)) = parse_field_mm(size) else {
                bail!("--ssl-field expects LENGTHxWIDTH in mm (both in (0, 1e6]), found {size:?}");
            };
            TrackerConfig::for_ssl_log(l, w)
        }
        None => TrackerConfig::default(),
    };
    let mut stage = match args.tracker.as_str() {
        "truth" => TrackerStage::truth(DEFAULT_SLOTS),
        _ => TrackerStage::ekf(config, DEFAULT_SLOTS),
    };
    let bus = Bus::open(&args.bus, "ekf-tracker")?;
    let input = bus.subscriber::<VisionFrame>()?;
    let output = bus.publisher::<TrackFrame>()?;
    bus.ready(serde_json::json!({}));
    let patience = Patience {
        give_up_after: Some(Duration::from_secs_f64(args.give_up_s)),
        ..Patience::default()
    };
    let Relayed {
        end,
        frames,
        malformed,
        wake,
        send_failure,
    } = input.relay(patience, Stage::Tracker, &output, |vision, track| {
        *track = stage.process(vision)
    })?;
    seeker_service::summary(&serde_json::json!({
        "frames": frames,
        "malformed": malformed,
        "wake": wake,
    }));
    if let Some(e) = send_failure {
        return Err(e.into());
    }
    if end == RunEnd::Stopped && !output.linger(Duration::from_secs(10)) {
        tracing::warn!("downstream did not finish within 10 s of the end of stream");
    }
    Ok(match end {
        RunEnd::UpstreamSilent(d) => {
            eprintln!("ekf-tracker: no vision frame for {d:?}: upstream gone");
            ExitCode::FAILURE
        }
        RunEnd::Stopped | RunEnd::Terminated => ExitCode::SUCCESS,
    })
}
