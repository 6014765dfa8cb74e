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

mod agent;
use agent::{run_agent, run_generated};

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
