//! `seeker activities`: the activity model on any recordings that carry every agent's activity
//! (a soccer dataset, or an import with `--activities`): train it by the ℓ1 path, or score one.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use seeker_crf::Decoder;
use seeker_crf::activity::ActivityModel;
use seeker_crf::agent::AgentDecoder;
use seeker_experiments::soccer::{self, activity_model};
use seeker_features::space::Field;
use seeker_frames::{ActivityFrame, TrackFrame};
use seeker_record::Recording;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Train the activity model: the ℓ1 path over the generated activity space, λ* by the live
    /// filter's macro-F1 on the hold-out recordings, then the targets' path; writes the model
    /// (JSON, its selected weights by name).
    Train(TrainArgs),
    /// Score an activity model on recordings: per class (precision, recall, F1) and, live, by
    /// relation (whether the right agent is named).
    Eval(EvalArgs),
}

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Recordings to train on, each with an activity channel.
    #[arg(long, num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// Recordings both λ* are chosen on (not trained on).
    #[arg(long, num_args = 1.., required = true)]
    holdout: Vec<PathBuf>,
    /// The most λ each path walks (λ falls by 0.8 a step from the first that keeps nothing;
    /// a path also stops after 4 steps without a better hold-out).
    #[arg(long, default_value_t = seeker_crf::activity::training::MAX_STEPS, value_parser = seeker_process::bounds::count)]
    max_steps: usize,
    /// The model file to write.
    #[arg(long)]
    out: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
pub struct EvalArgs {
    #[arg(long)]
    model: PathBuf,
    /// Labelled recordings to score on.
    #[arg(long, num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// filter (live, with targets), lag:N or viterbi (classes only).
    #[arg(long, default_value = "filter")]
    decoder: Decoder,
    #[arg(long)]
    json: bool,
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Train(a) => train(a),
        Command::Eval(a) => eval(a),
    }
}

/// A recording's tracks, activities, class names and sizes.
struct Labelled {
    frames: Vec<TrackFrame>,
    activities: Vec<ActivityFrame>,
    classes: Vec<String>,
    sizes: seeker_features::space::Sizes,
}

impl Labelled {
    fn field(&self) -> Field {
        Field {
            length_mm: self.sizes.field_length_mm,
            width_mm: self.sizes.field_width_mm,
        }
    }
}

fn read(path: &Path) -> Result<Labelled> {
    let what = path.display().to_string();
    let rec = Recording::open(path).with_context(|| format!("cannot read {what}"))?;
    if !rec.has::<ActivityFrame>() {
        bail!(
            "{what}: has no activity channel (make one with `seeker dataset --world soccer`, \
             or import labels with `seeker import … --activities FILE`)"
        );
    }
    let frames = rec.frames::<TrackFrame>()?;
    let activities = rec.frames::<ActivityFrame>()?;
    let classes: Vec<String> = rec
        .metadata
        .get("activity_classes")
        .with_context(|| format!("{what}: its metadata names no activity_classes"))?
        .split(',')
        .map(str::to_string)
        .collect();
    let sizes = seeker_experiments::agent_path::sizes_of(&rec.metadata, &frames, &what)?;
    Ok(Labelled {
        frames,
        activities,
        classes,
        sizes,
    })
}

/// The recordings, all of one vocabulary of classes.
fn read_all(paths: &[PathBuf], classes: Option<&[String]>) -> Result<Vec<Labelled>> {
    let all: Vec<Labelled> = paths.iter().map(|p| read(p)).collect::<Result<_>>()?;
    let expected = classes.map_or_else(|| all[0].classes.clone(), <[String]>::to_vec);
    for (l, path) in all.iter().zip(paths) {
        if l.classes != expected {
            bail!(
                "{}: its activity classes are {:?}, expected {:?} (one vocabulary for every recording)",
                path.display(),
                l.classes,
                expected
            );
        }
    }
    Ok(all)
}

fn pairs(all: Vec<Labelled>) -> Vec<(Vec<TrackFrame>, Vec<ActivityFrame>)> {
    all.into_iter().map(|l| (l.frames, l.activities)).collect()
}

fn train(args: TrainArgs) -> Result<()> {
    let train = read_all(&args.data, None)?;
    let classes = train[0].classes.clone();
    let holdout = read_all(&args.holdout, Some(&classes))?;
    let sizes = train[0].sizes;
    // The space's thresholds come from one recording's sizes; the others must share them.
    for (l, path) in train
        .iter()
        .zip(&args.data)
        .chain(holdout.iter().zip(&args.holdout))
    {
        if l.sizes != sizes {
            bail!(
                "{}: its sizes are {:?}, {}'s {:?}: train and choose on recordings of one field, \
                 robot size and rate (score another field with `seeker activities eval`)",
                path.display(),
                l.sizes,
                args.data[0].display(),
                sizes
            );
        }
    }
    let (train, holdout) = (pairs(train), pairs(holdout));
    // A class names a target where its labels ever do.
    let relational = activity_model::relational_of(&classes, &train);
    let bar = crate::progress::bar(2 * args.max_steps as u64, "activity path");
    let (fit, summary) = activity_model::train_on(
        sizes,
        &classes,
        &relational,
        &train,
        &holdout,
        args.max_steps,
        &mut |what, step| {
            crate::progress::activity_step(&bar, what, step);
        },
    )
    .context("training the activity model")?;
    bar.finish_and_clear();
    let file = ActivityModel::of_compiled(&fit.model, &classes, serde_json::to_value(&summary)?);
    std::fs::write(&args.out, serde_json::to_string_pretty(&file)? + "\n")
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if args.json {
        return super::print_json(&summary);
    }
    println!(
        "trained on {} agent-frames ({} relation items) in {:.0} s: λ* = {:.4} keeps {} of {} weights on {} of {} quantities; hold-out macro-F1 {:.3}, right target {:.3}; wrote {}",
        summary.agent_frames,
        summary.relation_items,
        summary.seconds,
        summary.lambda_star,
        summary.active_weights,
        summary.class_weights,
        summary.selected_quantities.len(),
        summary.row_quantities,
        summary.holdout_macro_f1,
        summary.holdout_target_accuracy,
        args.out.display()
    );
    Ok(())
}

fn eval(args: EvalArgs) -> Result<()> {
    let (file, model) = seeker_crf::file::load_activity(&args.model)?;
    let all = read_all(&args.data, Some(&file.classes))?;
    // Read on the recordings' own field, with the model's thresholds.
    let field = all[0].field();
    for (l, path) in all.iter().zip(&args.data) {
        if l.field() != field {
            bail!(
                "{}: its field is {} x {} mm, {}'s {} x {} mm: score recordings of one field at a time",
                path.display(),
                l.sizes.field_length_mm,
                l.sizes.field_width_mm,
                args.data[0].display(),
                field.length_mm,
                field.width_mm
            );
        }
    }
    let data = pairs(all);
    let decoder = match args.decoder {
        Decoder::Filter => AgentDecoder::Filter,
        Decoder::Lag(n) => AgentDecoder::Lag(n),
        Decoder::Viterbi => AgentDecoder::Viterbi,
    };
    let scores = soccer::evaluate("activity CRF", &model, &file.classes, field, &data, decoder)?;
    if args.json {
        return super::print_json(&scores);
    }
    print!("{}", scores.scores.table());
    for r in &scores.relations {
        println!(
            "{}: right target on {} of {} ({:.3})",
            r.class, r.right_target, r.support, r.accuracy
        );
    }
    Ok(())
}
