//! `seeker path`: the ℓ1 regularization path with hold-out selection (and, with `--l2`, ℓ2
//! over the same λ grid).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use seeker_crf::path::{L2Step, Path, PathOptions};
use seeker_crf::{Decoder, Likelihood, file};
use seeker_experiments::learning::{AGENT_L2_GRID, select_agent_model};
use seeker_experiments::training::{
    Holdout, Setup, TrainingSet, default_selection, l2_on_grid, load_frames, select_on_path,
};
use seeker_features::agent_catalog::AgentCatalog;

use super::training::{FeatureSet, ObjectiveArg, Optimizer};

/// The parametrization to train.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// The paper's: one weight vector per label, three robots; the ℓ1 path picks its features.
    Paper,
    /// The agent model: weights tied across agents, any team size; the ℓ1 path over a space
    /// of candidates generated from the recordings' sizes (or the hand-written catalog's ℓ2
    /// grid, `--space catalog`).
    Agent,
}

/// Where the agent model's features come from.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SpaceArg {
    /// Thousands of candidates built by rules from the recordings' sizes; the path selects.
    Generated,
    /// Today's hand-written catalog of 36 bits, ℓ2 over a fixed grid (no selection).
    Catalog,
}

#[derive(clap::Args)]
pub struct Args {
    /// Which model: the paper's parametrization or the agent model; both walk the ℓ1 path.
    #[arg(long, value_enum, default_value = "paper")]
    model: ModelArg,
    /// The agent model's candidates: generated from the recordings' sizes (the ℓ1 path picks
    /// among them), or today's hand-written catalog (ℓ2 over a fixed grid).
    #[arg(long, value_enum, default_value = "generated")]
    space: SpaceArg,
    /// The agent model's task: tag (the tag game's "it"), or a ball game's team in
    /// possession (team: home, away, none) or ball holder (holder: an agent or none), from an
    /// import's labels (README, "Bring your own tracks").
    #[arg(long, default_value = "tag", value_parser = parse_agent_catalog)]
    agent_catalog: AgentCatalog,
    /// The labelled training recordings, one or more.
    #[arg(long, num_args = 1.., required = true)]
    train: Vec<PathBuf>,
    /// The labelled hold-out recordings (pick λ*), one or more.
    #[arg(long, num_args = 1.., required = true)]
    holdout: Vec<PathBuf>,
    /// Directory for path.json and best.model (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// What training maximizes: the CRF's joint likelihood or the causal filter's. By default
    /// the paper model's joint (the paper's) and the agent model's filter (what the live
    /// classifier runs).
    #[arg(long, value_enum)]
    objective: Option<ObjectiveArg>,
    /// The penalty: l1 (every weight alike, the paper's), group-l1 (one group per observation
    /// function; the agent model's: per quantity) or cost-group-l1 (each group weighed by its
    /// measured cost); cost-l1 (each candidate weighed by its quantity's measured cost: the
    /// generated agent space's); l2 over the ℓ1 path's λ (the generated agent space's only: it selects
    /// nothing).
    #[arg(long, value_enum, default_value = "l1")]
    penalty: super::training::PenaltyArg,
    /// What picks λ* on the hold-out: a decoder's error (viterbi, filter, lag:N), or macro-f1
    /// (of the decoder the objective trains for) or macro-f1:DECODER. By default the error of
    /// the decoder the objective trains for (viterbi for joint, filter for filter); for a ball
    /// game's agent model (team, holder), its macro-F1, since one class holds most frames.
    #[arg(long)]
    select_by: Option<super::training::SelectBy>,
    /// Most λ values to try (stops earlier once 95 % of the live features are active);
    /// default 150 for the paper's model, 100 for the agent model's.
    #[arg(long, value_parser = seeker_process::bounds::count)]
    steps: Option<usize>,
    /// λₖ₊₁ = ratio · λₖ.
    #[arg(long, default_value_t = 0.9)]
    ratio: f64,
    /// Stop once this many λ values in a row have not bettered the best hold-out figure
    /// (default: walk on, for the paper's model; 8, for the agent model's).
    #[arg(long, value_parser = seeker_process::bounds::count)]
    patience: Option<usize>,
    /// The ℓ1 optimizer (default pcg for the paper's model, proxqn for the agent model's).
    #[arg(long, value_enum)]
    optimizer: Option<Optimizer>,
    #[arg(long, value_enum, default_value = "full")]
    feature_set: FeatureSet,
    /// The catalog of observation functions.
    #[arg(long, value_enum, default_value = "paper")]
    catalog: super::training::CatalogArg,
    #[arg(long, default_value_t = 1000, value_parser = seeker_process::bounds::count)]
    sequence_length: usize,
    /// Fit every feature at every λ (no sequential strong rule).
    #[arg(long)]
    no_strong_rule: bool,
    /// Also fit ℓ2 over the same λ grid (the paper's comparison); writes best-l2.model.
    #[arg(long)]
    l2: bool,
    /// Stop a fit when the objective falls by less than this fraction over 10 iterations
    /// (default 1e-5 for the paper's model, 1e-4 for the agent model's).
    #[arg(long, value_parser = seeker_process::bounds::fraction)]
    relative_decrease: Option<f64>,
    /// Print path.json's summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct DataRef {
    paths: Vec<String>,
    sha256: Vec<String>,
    frames: usize,
}

#[derive(Serialize)]
struct L2Result {
    steps: Vec<L2Step>,
    best: usize,
}

#[derive(Serialize)]
struct PathFile<'a> {
    train: DataRef,
    holdout: DataRef,
    feature_set: &'static str,
    total_features: usize,
    objective: Likelihood,
    penalty: &'static str,
    select_by: String,
    options: PathOptions,
    /// The λ grid, reused for ℓ2.
    grid: Vec<f64>,
    best_lambda: f64,
    best_active: usize,
    best_holdout_error: f64,
    path: &'a Path,
    l2: Option<L2Result>,
}

fn parse_agent_catalog(s: &str) -> Result<AgentCatalog, String> {
    s.parse()
}

pub fn run(args: Args) -> Result<()> {
    if args.model == ModelArg::Paper && args.agent_catalog != AgentCatalog::Tag {
        anyhow::bail!(
            "--agent-catalog {} is the agent model's (--model agent); the paper's model is the \
             tag game's",
            args.agent_catalog
        );
    }
    if args.model == ModelArg::Agent {
        use super::training::PenaltyArg;
        use clap::ValueEnum as _;
        if args.space == SpaceArg::Catalog
            && !matches!(args.penalty, PenaltyArg::L1 | PenaltyArg::L2)
        {
            bail!(
                "--space catalog fits the hand-written catalog by ℓ2 over its grid; --penalty {} \
                 is the generated space's (--space generated)",
                args.penalty
                    .to_possible_value()
                    .map_or_else(String::new, |v| v.get_name().to_owned())
            );
        }
        return match args.space {
            SpaceArg::Generated => run_generated(&args),
            SpaceArg::Catalog => run_agent(&args),
        };
    }
    if args.penalty == super::training::PenaltyArg::L2 {
        bail!(
            "--penalty l2 is the generated agent space's; the paper's model fits ℓ2 over its \
             ℓ1 path's λ with --l2"
        );
    }
    if args.penalty == super::training::PenaltyArg::CostL1 {
        bail!(
            "--penalty cost-l1 is the generated agent space's (--model agent); the paper's model \
             weighs cost by group: --penalty cost-group-l1"
        );
    }
    let steps = args.steps.unwrap_or(150);
    if !(args.ratio > 0.0 && args.ratio < 1.0) {
        bail!("--ratio must lie in (0, 1), found {}", args.ratio);
    }
    if steps == 0 {
        bail!("--steps must be at least 1");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let train = TrainingSet::load(
        &args.train,
        super::training::layout(args.feature_set, args.catalog)?,
    )?;
    let holdout = Holdout::load(&train, &args.holdout)?;
    let likelihood: Likelihood = args.objective.unwrap_or(ObjectiveArg::Joint).into();
    let mut opts = PathOptions::new(train.table.frames);
    opts.max_steps = steps;
    opts.ratio = args.ratio;
    opts.optimizer = args.optimizer.unwrap_or(Optimizer::Pcg).into();
    opts.strong_rule = !args.no_strong_rule;
    opts.patience = args.patience;
    opts.termination.relative_decrease = args.relative_decrease.unwrap_or(1e-5);
    let select = args.select_by.unwrap_or(super::training::SelectBy {
        criterion: seeker_crf::metrics::Criterion::Error,
        decoder: None,
    });
    let setup = Setup {
        penalty: args.penalty.into(),
        likelihood,
        select_by: select.decoder.unwrap_or(default_selection(likelihood)),
        criterion: select.criterion,
        sequence_length: args.sequence_length,
        path: opts,
    };

    let bar = crate::progress::bar(steps as u64, "path");
    let selected = select_on_path(&train, &holdout, &setup, "seeker path", &mut |s| {
        bar.set_position(s.step as u64 + 1);
        bar.set_message(format!(
            "{} λ {:.4} active {} hold-out {:.2} %",
            setup.penalty.name(),
            s.lambda,
            s.active,
            100.0 * s.holdout_error
        ));
    })?;
    bar.finish_and_clear();
    file::save(&selected.model, &args.out.join("best.model"))?;
    let path = &selected.path;
    let best = selected.best();
    let grid: Vec<f64> = path.steps.iter().map(|s| s.lambda).collect();
    let n = train.space.num_features();

    let l2 = if args.l2 {
        let bar = crate::progress::bar(grid.len() as u64, "ℓ2 grid");
        let mut done = 0;
        let (steps, best_l2, model) = l2_on_grid(
            &train,
            &holdout,
            &setup,
            &grid,
            &train.live(),
            "seeker path --l2",
            &mut |s| {
                done += 1;
                bar.set_position(done);
                bar.set_message(format!(
                    "ℓ2 λ {:.4} hold-out {:.2} %",
                    s.lambda,
                    100.0 * s.holdout_error
                ));
            },
        );
        bar.finish_and_clear();
        file::save(&model, &args.out.join("best-l2.model"))?;
        Some(L2Result {
            steps,
            best: best_l2,
        })
    } else {
        None
    };

    let out = PathFile {
        train: DataRef {
            paths: args.train.iter().map(|p| p.display().to_string()).collect(),
            sha256: train.sha256.clone(),
            frames: train.table.frames,
        },
        holdout: DataRef {
            paths: args
                .holdout
                .iter()
                .map(|p| p.display().to_string())
                .collect(),
            sha256: holdout.sha256.clone(),
            frames: holdout.frames(),
        },
        feature_set: train.space.layout.name(),
        total_features: n,
        objective: likelihood,
        penalty: setup.penalty.name(),
        select_by: setup.criterion.on(&setup.select_by.name()),
        options: setup.path,
        grid,
        best_lambda: best.lambda,
        best_active: best.active,
        best_holdout_error: best.holdout_error,
        path,
        l2,
    };
    let json_path = args.out.join("path.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&out)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let evaluations: usize = path.steps.iter().map(|s| s.evaluations).sum();
    let iterations: usize = path.steps.iter().map(|s| s.iterations).sum();
    if args.json {
        return super::print_json(&serde_json::json!({
            "objective": likelihood.name(),
            "select_by": setup.criterion.on(&setup.select_by.name()),
            "steps": path.steps.len(),
            "lambda_max": path.lambda_max,
            "best_step": best.step,
            "best_lambda": best.lambda,
            "best_active": best.active,
            "best_holdout_error": best.holdout_error,
            "total_features": n,
            "max_active": path.steps.iter().map(|s| s.active).max(),
            "seconds": path.seconds,
            "iterations": iterations,
            "evaluations": evaluations,
            "l2_best_holdout_error": out.l2.as_ref().map(|l| l.steps[l.best].holdout_error),
        }));
    }
    println!(
        "{} λ values from λ₀ = {:.4} in {:.1} s ({} iterations, {} evaluations); λ* = {:.4} (step {}): {} of {} features, hold-out error {:.2} % (selected by {}, {} likelihood)",
        path.steps.len(),
        path.lambda_max,
        path.seconds,
        iterations,
        evaluations,
        best.lambda,
        best.step,
        best.active,
        n,
        100.0 * best.holdout_error,
        setup.criterion.on(&setup.select_by.name()),
        likelihood
    );
    if let Some(l2) = &out.l2 {
        let b = &l2.steps[l2.best];
        println!(
            "ℓ2 over the grid: best λ = {:.4}, hold-out error {:.2} %",
            b.lambda,
            100.0 * b.holdout_error
        );
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

#[derive(Serialize)]
struct AgentPathFile {
    model: &'static str,
    catalog: AgentCatalog,
    train: DataRef,
    holdout: DataRef,
    objective: Likelihood,
    select_by: &'static str,
    /// λ per 36,000 training frames (scaled by the frames trained on).
    grid_per_36000_frames: Vec<f64>,
    best_lambda: f64,
    best_holdout_error: f64,
    weights: usize,
    evaluations: usize,
}

/// The agent model's λ selection: ℓ2 fits along [`AGENT_L2_GRID`], λ* by the hold-out error
/// of the decoder the likelihood trains for; writes best.model and path.json.
fn run_agent(args: &Args) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let load = |paths: &[PathBuf]| -> Result<(Vec<Vec<seeker_frames::TrackFrame>>, DataRef)> {
        let mut games = Vec::new();
        let mut sha256 = Vec::new();
        for p in paths {
            games.push(load_frames(p)?);
            sha256.push(
                file::sha256_file(p).with_context(|| format!("cannot read {}", p.display()))?,
            );
        }
        let frames = games.iter().map(Vec::len).sum();
        let paths = paths.iter().map(|p| p.display().to_string()).collect();
        Ok((
            games,
            DataRef {
                paths,
                sha256,
                frames,
            },
        ))
    };
    let (train, train_ref) = load(&args.train)?;
    let (holdout, holdout_ref) = load(&args.holdout)?;
    let likelihood: Likelihood = args.objective.unwrap_or(ObjectiveArg::Filter).into();
    let games: Vec<&[seeker_frames::TrackFrame]> = train.iter().map(Vec::as_slice).collect();
    let mut bars = super::reproduce::Bars::default();
    seeker_experiments::Progress::phase(
        &mut bars,
        "agent model: ℓ2 grid",
        AGENT_L2_GRID.len() as u64,
    );
    let selected = select_agent_model(
        args.agent_catalog,
        &games,
        &holdout,
        likelihood,
        args.sequence_length,
        args.relative_decrease.unwrap_or(1e-5),
        &format!(
            "seeker path --model agent --agent-catalog {} --objective {likelihood} on {} recording(s)",
            args.agent_catalog,
            train.len()
        ),
        &mut bars,
    )?;
    bars.finish();
    let mut model = selected.model;
    model.training.data_sha256 = train_ref.sha256.clone();
    file::save(&model, &args.out.join("best.model"))?;
    let summary = AgentPathFile {
        model: "agent",
        catalog: args.agent_catalog,
        train: train_ref,
        holdout: holdout_ref,
        objective: likelihood,
        select_by: match likelihood {
            Likelihood::Joint => "viterbi",
            Likelihood::Filter => "filter",
        },
        grid_per_36000_frames: AGENT_L2_GRID.to_vec(),
        best_lambda: selected.lambda,
        best_holdout_error: selected.holdout_error,
        weights: model.weights.len(),
        evaluations: selected.evaluations,
    };
    let text = serde_json::to_string_pretty(&summary)?;
    std::fs::write(args.out.join("path.json"), text.clone() + "\n")
        .with_context(|| format!("cannot write {}", args.out.join("path.json").display()))?;
    if args.json {
        println!("{text}");
    } else {
        eprintln!(
            "agent model: λ* = {:.3}, hold-out error {:.2} % ({}); wrote {}",
            selected.lambda,
            100.0 * selected.holdout_error,
            summary.select_by,
            args.out.join("best.model").display()
        );
    }
    Ok(())
}

/// Labelled recordings with their metadata and identities.
struct Loaded {
    frames: Vec<Vec<seeker_frames::TrackFrame>>,
    metadata: Vec<seeker_record::Metadata>,
    data: DataRef,
}

fn load_recordings(paths: &[PathBuf]) -> Result<Loaded> {
    let mut frames = Vec::new();
    let mut metadata = Vec::new();
    let mut sha256 = Vec::new();
    for p in paths {
        let recording = seeker_record::Recording::open(p)?;
        let f = recording.frames::<seeker_frames::TrackFrame>()?;
        if f.is_empty() {
            bail!("{}: the recording holds no TrackFrames", p.display());
        }
        frames.push(f);
        metadata.push(recording.metadata);
        sha256.push(file::sha256_file(p).with_context(|| format!("cannot read {}", p.display()))?);
    }
    let count = frames.iter().map(Vec::len).sum();
    Ok(Loaded {
        frames,
        metadata,
        data: DataRef {
            paths: paths.iter().map(|p| p.display().to_string()).collect(),
            sha256,
            frames: count,
        },
    })
}

#[derive(Serialize)]
struct GeneratedPathFile<'a> {
    model: &'static str,
    space: &'static str,
    task: AgentCatalog,
    spec: seeker_features::space::SpaceSpec,
    train: &'a DataRef,
    holdout: &'a DataRef,
    objective: Likelihood,
    penalty: &'static str,
    select_by: String,
    options: PathOptions,
    candidates: usize,
    live_candidates: usize,
    lambda_max: f64,
    best_step: usize,
    best_lambda: f64,
    best_active: usize,
    best_holdout: &'a seeker_experiments::agent_path::HoldoutStep,
    /// The selected candidates, by family, with their weights.
    selected: Vec<(String, f64)>,
    seconds: f64,
    iterations: usize,
    evaluations: usize,
    holdout_steps: &'a [seeker_experiments::agent_path::HoldoutStep],
    path: &'a Path,
    l2: Option<&'a [L2Step]>,
}

/// The agent model over a generated space: the ℓ1 path (or group-ℓ1, cost-group-ℓ1, ℓ2),
/// λ* on the hold-out; writes best.model and path.json.
fn run_generated(args: &Args) -> Result<()> {
    use seeker_experiments::agent_path::{
        AgentDecoderName, AgentPathSetup, Selector, sizes_of, walk,
    };
    if !(args.ratio > 0.0 && args.ratio < 1.0) {
        bail!("--ratio must lie in (0, 1), found {}", args.ratio);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let train = load_recordings(&args.train)?;
    let holdout = load_recordings(&args.holdout)?;
    let task = args.agent_catalog;
    let sizes = sizes_of(&train.metadata[0], &train.frames[0], &train.data.paths[0])?;
    for (k, m) in train.metadata.iter().enumerate().skip(1) {
        let other = sizes_of(m, &train.frames[k], &train.data.paths[k])?;
        if other != sizes {
            tracing::warn!(
                "{} gives other sizes ({other:?}) than {} ({sizes:?}): the space takes the first's",
                train.data.paths[k],
                train.data.paths[0]
            );
        }
    }
    let games: Vec<&[seeker_frames::TrackFrame]> = train.frames.iter().map(Vec::as_slice).collect();
    let held: Vec<&[seeker_frames::TrackFrame]> =
        holdout.frames.iter().map(Vec::as_slice).collect();
    let (train_data, holdout_data) =
        seeker_experiments::agent_path::prepare(task, sizes, &games, &held, args.sequence_length)?;
    let likelihood: Likelihood = args.objective.unwrap_or(ObjectiveArg::Filter).into();
    let mut setup = AgentPathSetup::new(task, train_data.frames());
    setup.likelihood = likelihood;
    setup.penalty = args.penalty.into();
    setup.sequence_length = args.sequence_length;
    let default = Selector::default_for(task, likelihood);
    setup.select = match args.select_by {
        None => default,
        Some(s) => Selector {
            criterion: s.criterion,
            decoder: match s.decoder {
                None => default.decoder,
                Some(Decoder::Filter) => AgentDecoderName::Filter,
                Some(Decoder::Viterbi) => AgentDecoderName::Viterbi,
                Some(Decoder::Lag(n)) => AgentDecoderName::Lag(n),
            },
        },
    };
    setup.path.max_steps = args.steps.unwrap_or(100);
    setup.path.ratio = args.ratio;
    if let Some(o) = args.optimizer {
        setup.path.optimizer = o.into();
    }
    setup.path.strong_rule = !args.no_strong_rule;
    if args.patience.is_some() {
        setup.path.patience = args.patience;
    }
    if let Some(r) = args.relative_decrease {
        setup.path.termination.relative_decrease = r;
    }
    eprintln!(
        "agent model: {} candidates generated for the {task} task ({} live on {} frames)",
        train_data.space.len(),
        train_data.live().iter().filter(|l| **l).count(),
        train_data.frames()
    );
    let bar = crate::progress::bar(setup.path.max_steps as u64, "agent path");
    let walked = walk(
        &train_data,
        &holdout_data,
        &setup,
        &format!(
            "seeker path --model agent --agent-catalog {task} --objective {likelihood} --penalty {} --select-by {} on {} recording(s)",
            setup.penalty.name(),
            setup.select.name(),
            args.train.len()
        ),
        &mut |s, h| {
            bar.set_position(s.step as u64 + 1);
            bar.set_message(format!(
                "{} λ {:.4} active {} ({} quantities) hold-out error {:.2} % macro-F1 {:.3}",
                setup.penalty.name(),
                s.lambda,
                s.active,
                h.quantities,
                100.0 * h.scores.error_rate,
                h.scores.macro_f1
            ));
        },
    )?;
    bar.finish_and_clear();
    let mut model = walked.model.clone();
    model.training.data_sha256 = train
        .data
        .sha256
        .iter()
        .chain(&holdout.data.sha256)
        .cloned()
        .collect();
    file::save(&model, &args.out.join("best.model"))?;
    let best = walked.best_step();
    let best_holdout = walked
        .holdout
        .get(walked.best)
        .context("the path scored no step on the hold-out")?;
    let selected: Vec<(String, f64)> = model
        .selection
        .as_ref()
        .map(|s| {
            s.names()
                .into_iter()
                .zip(model.weights.iter().copied())
                .collect()
        })
        .unwrap_or_default();
    let out = GeneratedPathFile {
        model: "agent",
        space: "generated",
        task,
        spec: walked.spec,
        train: &train.data,
        holdout: &holdout.data,
        objective: likelihood,
        penalty: setup.penalty.name(),
        select_by: setup.select.name(),
        options: setup.path,
        candidates: walked.candidates,
        live_candidates: walked.live,
        lambda_max: walked.path.lambda_max,
        best_step: walked.best,
        best_lambda: model.training.lambda,
        best_active: model.active_features(),
        best_holdout,
        selected,
        seconds: walked.seconds,
        iterations: walked.path.steps.iter().map(|s| s.iterations).sum(),
        evaluations: walked.path.steps.iter().map(|s| s.evaluations).sum(),
        holdout_steps: &walked.holdout,
        path: &walked.path,
        l2: walked.l2.as_deref(),
    };
    let json_path = args.out.join("path.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&out)? + "\n")
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    if args.json {
        return super::print_json(&serde_json::json!({
            "model": "agent",
            "space": "generated",
            "catalog": task.name(),
            "task": task.name(),
            "candidates": out.candidates,
            "live_candidates": out.live_candidates,
            "penalty": out.penalty,
            "likelihood": likelihood.name(),
            "steps": walked.path.steps.len(),
            "lambda_max": walked.path.lambda_max,
            "best_step": walked.best,
            "best_lambda": out.best_lambda,
            "best_active": out.best_active,
            "best_quantities": best_holdout.quantities,
            "best_error_rate": best_holdout.scores.error_rate,
            // The selecting decoder's error, as the catalog's path and the paper's name it.
            "best_holdout_error": best_holdout.scores.error_rate,
            "best_macro_f1": best_holdout.scores.macro_f1,
            "select_by": out.select_by,
            "seconds": out.seconds,
            "iterations": out.iterations,
            "evaluations": out.evaluations,
        }));
    }
    println!(
        "{} λ values from λ₀ = {:.4} in {:.1} s ({} iterations, {} evaluations); λ* = {:.4} (step {}): {} of {} candidates ({} quantities), hold-out error {:.2} %, macro-F1 {:.3} ({}, {likelihood} likelihood)",
        walked.path.steps.len(),
        walked.path.lambda_max,
        walked.seconds,
        out.iterations,
        out.evaluations,
        best.lambda,
        walked.best,
        out.best_active,
        out.candidates,
        best_holdout.quantities,
        100.0 * best_holdout.scores.error_rate,
        best_holdout.scores.macro_f1,
        out.select_by
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
