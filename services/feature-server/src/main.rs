//! `feature-server`: TrackFrames in, FeatureFrames out. Computes only the observation
//! functions its model uses, and stamps the nanoseconds they took. For an activity model,
//! ActivityFeatureFrames: the quantities it selected, of every agent and pair.

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Patience};
use seeker_crf::file::{self, LiveModel};
use seeker_frames::{ActivityFeatureFrame, FeatureFrame, TrackFrame};
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::FeatureSettings;
use seeker_stages::{ActivityFeatureStage, FeatureStage, Field};

const KIND: ServiceKind = ServiceKind::Features;

#[derive(Parser)]
#[command(
    name = "feature-server",
    version,
    about = "Compute a model's observation functions for every tracked frame"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: FeatureSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    // The model and its settings first: a bad request fails before the bus is touched.
    let model = file::load_live(&args.settings.model)?;
    if let (LiveModel::Recognizer(_), Some(field)) = (&model, args.settings.field_mm) {
        anyhow::bail!(
            "--field-mm {field} is read by activity models only; {} is not one",
            args.settings.model.display()
        );
    }
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let input = bus.subscriber::<TrackFrame>()?;
    let patience = Patience::giving_up_after(args.settings.upstream.give_up_after());
    match model {
        LiveModel::Recognizer(model) => {
            let mut stage = FeatureStage::for_model(&model);
            let output = bus.publisher::<FeatureFrame>()?;
            match stage.plan() {
                Some(plan) => tracing::info!("paper model: {} observation functions", plan.len()),
                None => tracing::info!("agent model: its whole catalog, for every agent and pair"),
            }
            bus.ready(None);
            input.serve(patience, &mut stage, &output)?;
        }
        LiveModel::Activity(model) => {
            let field = args
                .settings
                .field_mm
                .map(|f| Field::new(f.length_mm, f.width_mm))
                .transpose()?;
            let mut stage = ActivityFeatureStage::new(&model, field)?;
            let output = bus.publisher::<ActivityFeatureFrame>()?;
            let (rows, pairs) = stage.selected();
            tracing::info!(
                "activity model: {rows} quantities per agent and {pairs} per pair of agents"
            );
            bus.ready(None);
            input.serve(patience, &mut stage, &output)?;
        }
    }
    Ok(())
}
