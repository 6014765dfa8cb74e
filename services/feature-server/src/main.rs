//! `feature-server`: TrackFrames in, FeatureFrames out. Computes only the observation
//! functions its model uses, and stamps the nanoseconds they took.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Patience, Relayed, RunEnd};
use seeker_crf::file;
use seeker_frames::{FeatureFrame, Stage, TrackFrame};
use seeker_stages::FeatureStage;

#[derive(Parser)]
#[command(
    name = "feature-server",
    version,
    about = "Compute a model's observation functions for every tracked frame"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    /// The model whose observation functions to compute.
    #[arg(long)]
    model: PathBuf,
    #[arg(long, default_value_t = 30.0, value_parser = seeker_service::bounds::give_up_seconds)]
    give_up_s: f64,
}

fn main() -> ExitCode {
    seeker_service::init_logging("feature-server");
    match run(Args::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("feature-server: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<ExitCode> {
    let model = file::load(&args.model)?;
    let mut stage = FeatureStage::for_model(&model);
    let bus = Bus::open(&args.bus, "feature-server")?;
    let input = bus.subscriber::<TrackFrame>()?;
    let output = bus.publisher::<FeatureFrame>()?;
    bus.ready(serde_json::json!({ "observation_functions": stage.plan().len() }));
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
    } = input.relay(patience, Stage::Features, &output, |track, out| {
        stage.process(track, out)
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
            eprintln!("feature-server: no track frame for {d:?}: upstream gone");
            ExitCode::FAILURE
        }
        RunEnd::Stopped | RunEnd::Terminated => ExitCode::SUCCESS,
    })
}
