//! `crf-classifier`: FeatureFrames in, LabelFrames out, by the causal filter (or a fixed
//! lag). Keeps the run's latency histograms, deadline misses, lost frames and online error,
//! and writes them as JSON when it ends. With `--ledger` every label is also appended to a
//! file as it leaves: a restarted classifier resumes its statistics from it, and the
//! supervisor reports from it however the run ended.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Flow, Patience, RunEnd};
use seeker_crf::file;
use seeker_frames::{FeatureFrame, LabelFrame};
use seeker_report::ledger::LedgerWriter;
use seeker_stages::ClassifierStage;

#[derive(Parser)]
#[command(
    name = "crf-classifier",
    version,
    about = "Label every frame with the seeker, live"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[arg(long)]
    model: PathBuf,
    /// filter (causal) or lag:N (each frame labelled N frames later, from N frames more).
    #[arg(long, default_value = "filter")]
    decoder: String,
    /// Where to write the JSON report when the run ends.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Append every label to this ledger, and resume the statistics of the labels already in
    /// it (a restart).
    #[arg(long)]
    ledger: Option<PathBuf>,
    #[arg(long, default_value_t = 30.0, value_parser = seeker_service::bounds::give_up_seconds)]
    give_up_s: f64,
}

fn main() -> ExitCode {
    seeker_service::init_logging("crf-classifier");
    match run(Args::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("crf-classifier: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<ExitCode> {
    let lag = seeker_crf::decode::live_lag(&args.decoder).map_err(anyhow::Error::msg)?;
    let model = file::load(&args.model)?;
    let mut stage = ClassifierStage::new(&model, lag)?;
    let mut ledger = match &args.ledger {
        Some(path) => {
            let (writer, earlier) = LedgerWriter::resume(path, |l| stage.resume_after(l))?;
            if earlier > 0 {
                tracing::info!("resuming after {earlier} labels");
            }
            Some(writer)
        }
        None => None,
    };
    let bus = Bus::open(&args.bus, "crf-classifier")?;
    let input = bus.subscriber::<FeatureFrame>()?;
    let output = bus.publisher::<LabelFrame>()?;
    bus.ready(serde_json::json!({}));
    let mut failure: Option<anyhow::Error> = None;
    let mut eos = None;
    let patience = Patience {
        give_up_after: Some(Duration::from_secs_f64(args.give_up_s)),
        ..Patience::default()
    };
    let end = input.run_prepared(
        patience,
        || output.prepare(),
        |frame, arrived| {
            let mut send_failure: Option<anyhow::Error> = None;
            let processed = stage.process(frame, arrived, &mut |label| {
                // The ledger first: a kill between the two then leaves a label the ledger
                // counts and no reader got (as a label still in a reader's buffer does), never
                // a label a reader got and the report counts lost.
                if let Some(l) = &mut ledger
                    && let Err(e) = l.append(label)
                {
                    send_failure = Some(e.into());
                }
                if let Err(e) = output.send(label) {
                    send_failure = Some(e.into());
                }
            });
            if let Err(e) = processed {
                failure = Some(e.into());
                return Flow::Stop;
            }
            if let Some(e) = send_failure {
                failure = Some(e);
                return Flow::Stop;
            }
            if frame.header.end_of_stream() {
                eos = Some(frame.header.seq);
                Flow::Stop
            } else {
                Flow::Continue
            }
        },
    )?;
    let mut summary = serde_json::to_value(stage.stats.summary())?;
    summary["end_of_stream_seq"] = serde_json::json!(eos);
    summary["malformed"] = serde_json::json!(input.malformed());
    summary["repeated"] = serde_json::json!(stage.repeated);
    summary["wake"] = serde_json::json!(input.wake_stats());
    summary["decoder"] = serde_json::json!(args.decoder);
    if let Some(path) = &args.report {
        std::fs::write(path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    seeker_service::summary(&summary);
    if let Some(e) = failure {
        return Err(e);
    }
    if end == RunEnd::Stopped && !output.linger(Duration::from_secs(10)) {
        tracing::warn!("downstream did not finish within 10 s of the end of stream");
    }
    Ok(match end {
        RunEnd::UpstreamSilent(d) => {
            eprintln!("crf-classifier: no feature frame for {d:?}: upstream gone");
            ExitCode::FAILURE
        }
        RunEnd::Stopped | RunEnd::Terminated => ExitCode::SUCCESS,
    })
}
