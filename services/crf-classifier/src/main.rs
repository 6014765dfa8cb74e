//! `crf-classifier`: FeatureFrames in, LabelFrames out, by the causal filter (or a fixed
//! lag). Keeps the run's latency histograms, deadline misses, lost frames and online error,
//! and writes them as JSON when it ends (`--report`). With `--ledger` every label is also
//! appended to a file as it leaves: a restarted classifier resumes its statistics from it, and
//! the supervisor reports from it however the run ended. An activity model's classifier
//! publishes ActivityLabelFrames (every agent's marginals, class and target) and keeps the
//! same ledger and report.

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Patience};
use seeker_crf::file::{self, LiveModel};
use seeker_frames::{ActivityFeatureFrame, ActivityLabelFrame, FeatureFrame, LabelFrame};
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::ClassifierSettings;
use seeker_stages::{ActivityClassifierStage, ClassifierStage};

const KIND: ServiceKind = ServiceKind::Classifier;

#[derive(Parser)]
#[command(
    name = "crf-classifier",
    version,
    about = "Label every frame with the seeker, live"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: ClassifierSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let lag = seeker_crf::decode::live_lag(&settings.decoder).map_err(anyhow::Error::msg)?;
    let patience = Patience::giving_up_after(settings.upstream.give_up_after());
    let model = match file::load_live(&settings.model)? {
        LiveModel::Recognizer(model) => model,
        LiveModel::Activity(model) => {
            anyhow::ensure!(
                lag == 0,
                "an activity model runs live by the causal filter only (decoder {:?})",
                settings.decoder
            );
            let mut stage = ActivityClassifierStage::new(&model, settings.frame_rate)?;
            if let Some(path) = &settings.ledger {
                let earlier = stage.keep_ledger(path, settings.ledger_segment)?;
                if earlier > 0 {
                    tracing::info!("resuming after {earlier} answers");
                }
            }
            if let Some(path) = &settings.report {
                stage.report_to(path);
            }
            let bus = Bus::open(&args.bus, KIND.binary())?;
            let input = bus.subscriber::<ActivityFeatureFrame>()?;
            let output = bus.publisher::<ActivityLabelFrame>()?;
            bus.ready(None);
            input.serve(patience, &mut stage, &output)?;
            return Ok(());
        }
    };
    let mut stage = ClassifierStage::new(&model, lag, settings.frame_rate)?;
    if let Some(path) = &settings.ledger {
        let earlier = stage.keep_ledger(path, settings.ledger_segment)?;
        if earlier > 0 {
            tracing::info!("resuming after {earlier} labels");
        }
    }
    if let Some(path) = &settings.report {
        stage.report_to(path, &settings.decoder);
    }
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let input = bus.subscriber::<FeatureFrame>()?;
    let output = bus.publisher::<LabelFrame>()?;
    bus.ready(None);
    input.serve(patience, &mut stage, &output)?;
    Ok(())
}
