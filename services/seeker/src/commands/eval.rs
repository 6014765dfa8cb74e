//! `seeker eval`: a model's error on a labelled recording, through the live inference path.

use std::path::PathBuf;

use anyhow::{Result, bail};
use serde::Serialize;

use seeker_crf::{Decoder, Recognizer, decode_model};
use seeker_experiments::breakdown::{Breakdown, Phases, breakdown};
use seeker_features::PAPER_LABELS;
use seeker_features::agent_catalog::AgentCatalog;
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
    /// The agent model's task (tag for the paper's).
    catalog: AgentCatalog,
    error_rate: f64,
    frames: usize,
    active_features: usize,
    total_features: usize,
    observation_functions: usize,
    decoder: String,
    /// confusion[truth][predicted], one row and column per slot (the paper's three robots,
    /// every agent of the recording, or a ball game's model slots: team home, away, nobody;
    /// holder nobody, then agent s at s + 1).
    confusion: Vec<Vec<u64>>,
    /// Per class: precision, recall, F1; and macro-F1 (a rare class hides behind a low error).
    scores: seeker_crf::metrics::Scores,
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
    // What the model's slots stand for: the tag game's agents, or a ball game's classes or
    // agents and nobody (whose frames may be unlabelled: those are not scored).
    let catalog = match &model {
        Recognizer::Paper(_) => AgentCatalog::Tag,
        Recognizer::Agent(m) => m.catalog(),
    };
    if catalog == AgentCatalog::Tag {
        if let Some(i) = truth.iter().position(|&l| l == LABEL_UNKNOWN) {
            bail!(
                "{}: frame {i} has no seeker label; eval needs labelled data",
                args.data.display()
            );
        }
        if let Some(i) = truth.iter().position(|&l| l == LABEL_NONE) {
            bail!(
                "{}: frame {i} is labelled none (nobody holds the role), which the {} model of \
                 the tag game cannot say; a ball game's team or holder model can \
                 (`seeker path --model agent --agent-catalog team|holder`)",
                args.data.display(),
                model.kind()
            );
        }
    } else if args.breakdown {
        bail!(
            "--breakdown is the tag game's (phases after a tag); `seeker benchmark real` breaks a \
             ball game down"
        );
    }
    // Rows of the confusion: the paper's three robots, every slot of the recording, or a
    // ball game's model slots (nobody among them).
    let widest = frames.iter().map(|f| f.agents().len()).max().unwrap_or(0);
    let labels = match (&model, catalog) {
        (Recognizer::Paper(_), _) => PAPER_LABELS,
        (_, AgentCatalog::Tag) => widest.max(1),
        (_, AgentCatalog::Team) => 3,
        (_, AgentCatalog::Holder) => (widest + 1).min(seeker_frames::MAX_AGENTS),
    };
    let slot = |label: u8| catalog.slot_of_label(label).map(usize::from);
    if let Some(i) = truth
        .iter()
        .position(|&l| l != LABEL_UNKNOWN && slot(l).is_none_or(|s| s >= labels))
    {
        bail!(
            "{}: frame {i} is labelled {}, but the {} model ({} task) weighs {labels} slots here",
            args.data.display(),
            truth[i],
            model.kind(),
            catalog
        );
    }
    let scored: Vec<usize> = (0..truth.len())
        .filter(|&i| slot(truth[i]).is_some())
        .collect();
    if scored.is_empty() {
        bail!("{}: no frame has a label", args.data.display());
    }
    let predicted = decode_model(&model, &frames, args.decoder)?;
    let mut confusion = vec![vec![0u64; labels]; labels];
    let mut wrong = 0usize;
    for &i in &scored {
        let (t, p) = (slot(truth[i]), slot(predicted[i]));
        if let (Some(t), Some(p)) = (t, p) {
            confusion[t][p.min(labels - 1)] += 1;
        }
        wrong += usize::from(truth[i] != predicted[i]);
    }
    let error = wrong as f64 / scored.len() as f64;
    let scores = seeker_crf::metrics::score(catalog, &truth, &predicted);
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
        // Every function the model's features evaluate, per agent (and pair).
        Recognizer::Agent(m) => (m.weights.len(), m.functions(widest)),
    };
    let report = Report {
        model_kind: model.kind(),
        catalog,
        error_rate: error,
        frames: scored.len(),
        active_features: model.active_features(),
        total_features,
        observation_functions,
        decoder: args.decoder.name(),
        confusion,
        scores,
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
    println!("confusion (rows: true slot, columns: predicted):");
    for row in &report.confusion {
        println!("  {row:?}");
    }
    print!("{}", report.scores.table());
    for b in &report.breakdown {
        print!("{}", b.table());
    }
    Ok(())
}
