//! `crf-classifier`: FeatureFrames in, LabelFrames out, by the causal filter (or a fixed
//! lag). Keeps the run's latency histograms, deadline misses, lost frames and online error,
//! and writes them as JSON when it ends (`--report`). With `--ledger` every label is also
//! appended to a file as it leaves: a restarted classifier resumes its statistics from it, and
//! the supervisor reports from it however the run ended.

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use seeker_bus::{Bus, BusArgs, Flow, Patience};
use seeker_crf::file;
use seeker_frames::{FeatureFrame, Frame, LabelFrame};
use seeker_protocol::settings::ClassifierSettings;
use seeker_protocol::{ServiceKind, Summary, say_summary};
use seeker_report::ClassifierReport;
use seeker_report::ledger::LedgerWriter;
use seeker_stages::ClassifierStage;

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
    seeker_service::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let lag = seeker_crf::decode::live_lag(&settings.decoder).map_err(anyhow::Error::msg)?;
    let model = file::load(&settings.model)?;
    let mut stage = ClassifierStage::new(&model, lag, settings.frame_rate)?;
    let mut ledger = match &settings.ledger {
        Some(path) => {
            let (writer, earlier) =
                LedgerWriter::resume(path, settings.ledger_segment, |l| stage.resume_after(l))?;
            if earlier > 0 {
                tracing::info!("resuming after {earlier} labels");
            }
            Some(writer)
        }
        None => None,
    };
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let input = bus.subscriber::<FeatureFrame>()?;
    let output = bus.publisher::<LabelFrame>()?;
    bus.ready(None);
    let mut failure: Option<anyhow::Error> = None;
    let mut eos = None;
    let patience = Patience::giving_up_after(settings.upstream.give_up_after());
    // The wait's rehearsal (`seeker_bus::Pass`) and the frame's pass share the stage, one at a
    // time; the rehearsal replays the frame before, kept after its label has left.
    let stage = std::cell::RefCell::new(stage);
    let previous: std::cell::RefCell<Option<Box<FeatureFrame>>> = std::cell::RefCell::new(None);
    let end = input.run_prepared(
        patience,
        || {
            output.prepare();
            if let Some(frame) = previous.borrow().as_deref()
                && input.rehearses()
            {
                stage.borrow_mut().rehearse(frame);
            }
        },
        |frame, arrived| {
            let mut stage = stage.borrow_mut();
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
            // Off the label's path: it has been sent.
            let mut kept = previous.borrow_mut();
            **kept.get_or_insert_with(|| Box::new(*frame)) = *frame;
            if frame.header.end_of_stream() {
                eos = Some(frame.header.seq);
                Flow::Stop
            } else {
                Flow::Continue
            }
        },
    )?;
    let stage = stage.into_inner();
    let stats = stage.stats.summary();
    if let Some(path) = &settings.report {
        let report = ClassifierReport {
            stats: stats.clone(),
            end_of_stream_seq: eos,
            malformed: input.malformed(),
            repeated: stage.repeated,
            wake: input.wake_stats(),
            decoder: settings.decoder.clone(),
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    say_summary(&Summary::new(
        stats.frames_classified,
        input.malformed(),
        Some(input.wake_stats()),
    ));
    if let Some(e) = failure {
        return Err(e);
    }
    seeker_bus::end_of_stage(FeatureFrame::TOPIC, end, &output)?;
    Ok(())
}
