//! `seeker eval`: a model's error on a labelled recording, through the live inference path.

use std::path::PathBuf;

use anyhow::{Result, bail};
use serde::Serialize;

use seeker_crf::{Decoder, Recognizer, decode_model, error_rate};
use seeker_experiments::breakdown::{Breakdown, Phases, breakdown};
use seeker_features::PAPER_LABELS;
use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN};

use super::training::{load_frames, load_model};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long)]
    model: PathBuf,
    /// A labelled recording.
    #[arg(long)]
    data: PathBuf,
    /// viterbi (offline), filter (causal, what the live classifier says) or lag:N (N frames late).
    #[arg(long, default_value = "viterbi")]
    decoder: Decoder,
    /// Also split the errors by game phase and true label, and time each tag's detection,
    /// for viterbi, filter and --decoder.
    #[arg(long)]
    breakdown: bool,
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    /// "paper" or "agent".
    model_kind: &'static str,
    error_rate: f64,
    frames: usize,
    active_features: usize,
    total_features: usize,
    observation_functions: usize,
    decoder: String,
    /// confusion[truth][predicted], one row and column per slot (the paper's three robots, or
    /// every agent of the recording).
    confusion: Vec<Vec<u64>>,
    model: String,
    data: String,
    /// With --breakdown: one per decoder (viterbi, filter, and --decoder if another).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    breakdown: Vec<Breakdown>,
}

pub fn run(args: Args) -> Result<()> {
    let model = load_model(&args.model)?;
    let frames = load_frames(&args.data)?;
    let truth: Vec<u8> = frames.iter().map(|f| f.header.truth_label).collect();
    if let Some(i) = truth.iter().position(|&l| l == LABEL_UNKNOWN) {
        bail!(
            "{}: frame {i} has no seeker label; eval needs labelled data",
            args.data.display()
        );
    }
    if let Some(i) = truth.iter().position(|&l| l == LABEL_NONE) {
        bail!(
            "{}: frame {i} is labelled none (nobody holds the role), which the {} model cannot \
             say; `seeker benchmark real` scores such labels",
            args.data.display(),
            model.kind()
        );
    }
    // The paper's model weighs three robots; the agent model every slot of the recording.
    let labels = match &model {
        Recognizer::Paper(_) => PAPER_LABELS,
        Recognizer::Agent(_) => frames
            .iter()
            .map(|f| f.agents().len())
            .max()
            .unwrap_or(0)
            .max(1),
    };
    if let Some(i) = truth.iter().position(|&l| l as usize >= labels) {
        bail!(
            "{}: frame {i} is labelled slot {}, but the {} model weighs {labels} slots here",
            args.data.display(),
            truth[i],
            model.kind()
        );
    }
    let predicted = decode_model(&model, &frames, args.decoder)?;
    let mut confusion = vec![vec![0u64; labels]; labels];
    for (&t, &p) in truth.iter().zip(&predicted) {
        confusion[t as usize][p as usize] += 1;
    }
    let mut breakdowns = Vec::new();
    if args.breakdown {
        let mut decoders = vec![Decoder::Viterbi, Decoder::Filter];
        if !decoders.contains(&args.decoder) {
            decoders.push(args.decoder);
        }
        for d in decoders {
            let labels = if d == args.decoder {
                predicted.clone()
            } else {
                decode_model(&model, &frames, d)?
            };
            breakdowns.push(breakdown(
                &d.name(),
                &truth,
                &labels,
                Phases::of_the_tag_world(),
            ));
        }
    }
    let (total_features, observation_functions) = match &model {
        Recognizer::Paper(m) => (m.weights.len(), m.plan().len()),
        // Every function of the catalog, per agent (and pair).
        Recognizer::Agent(m) => (m.weights.len(), seeker_features::agent::functions(labels)),
    };
    let report = Report {
        model_kind: model.kind(),
        error_rate: error_rate(&predicted, &truth),
        frames: frames.len(),
        active_features: model.active_features(),
        total_features,
        observation_functions,
        decoder: args.decoder.name(),
        confusion,
        model: args.model.display().to_string(),
        data: args.data.display().to_string(),
        breakdown: breakdowns,
    };
    if args.json {
        return super::print_json(&report);
    }
    println!(
        "{} ({} model): error {:.2} % on {} frames ({}); {} of {} features, {} observation functions",
        args.model.display(),
        report.model_kind,
        100.0 * report.error_rate,
        report.frames,
        report.decoder,
        report.active_features,
        report.total_features,
        report.observation_functions
    );
    println!("confusion (rows: true seeker, columns: predicted):");
    for row in &report.confusion {
        println!("  {row:?}");
    }
    for b in &report.breakdown {
        print!("{}", b.table());
    }
    Ok(())
}
