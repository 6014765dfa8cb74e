//! `seeker train`: one fit at one λ.

use std::path::PathBuf;

use anyhow::{Result, bail};
use serde::Serialize;

use seeker_crf::{Likelihood, Regularizer, file};
use seeker_experiments::training::{FitSettings, Trained, TrainingSet, train_at};

use super::training::{FeatureSet, ObjectiveArg, Optimizer};

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Reg {
    None,
    L2,
    L1,
}

#[derive(clap::Args)]
pub struct Args {
    /// Labelled recordings (from `seeker dataset`), one or more: each is its own game, and no
    /// training sequence crosses from one into the next.
    #[arg(long, alias = "train", num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// What training maximizes: the CRF's joint likelihood (right for Viterbi) or the causal
    /// filter's (right for the live classifier).
    #[arg(long, value_enum, default_value = "joint")]
    objective: ObjectiveArg,
    /// The penalty: none, ℓ2 (λ‖w‖²) or ℓ1 (λ‖w‖₁), on standardized features.
    #[arg(long, value_enum)]
    reg: Reg,
    /// λ (required for l1 and l2). `seeker train` prints λ_max, above which ℓ1 keeps no feature.
    #[arg(long)]
    lambda: Option<f64>,
    /// The ℓ1 optimizer (none and ℓ2 use L-BFGS).
    #[arg(long, value_enum, default_value = "pcg")]
    optimizer: Optimizer,
    #[arg(long, value_enum, default_value = "full")]
    feature_set: FeatureSet,
    /// The catalog of observation functions.
    #[arg(long, value_enum, default_value = "paper")]
    catalog: super::training::CatalogArg,
    /// Frames per training sequence (the recording is cut into chains this long).
    #[arg(long, default_value_t = 1000, value_parser = seeker_process::bounds::count)]
    sequence_length: usize,
    /// Stop when the objective falls by less than this fraction over 10 iterations.
    #[arg(long, default_value_t = 1e-5, value_parser = seeker_process::bounds::fraction)]
    relative_decrease: f64,
    #[arg(long, default_value_t = 5000, value_parser = seeker_process::bounds::count)]
    max_iterations: usize,
    /// The model file to write.
    #[arg(long)]
    out: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    objective_kind: &'static str,
    recordings: usize,
    frames: usize,
    regularizer: &'static str,
    lambda: f64,
    lambda_max: f64,
    optimizer: &'static str,
    iterations: usize,
    evaluations: usize,
    objective: f64,
    nll: f64,
    seconds: f64,
    stop: seeker_crf::optim::StopReason,
    active_features: usize,
    total_features: usize,
    observation_functions: usize,
    /// Viterbi's error on the training data.
    training_error_rate: f64,
    /// The causal filter's.
    training_filter_error_rate: f64,
}

pub fn run(args: Args) -> Result<()> {
    let regularizer = match (args.reg, args.lambda) {
        (Reg::None, None) => Regularizer::None,
        (Reg::None, Some(_)) => bail!("--lambda has no meaning with --reg none"),
        (_, None) => bail!("--reg l1 and --reg l2 need --lambda"),
        (_, Some(l)) if !(l.is_finite() && l >= 0.0) => {
            bail!("--lambda must be a finite number ≥ 0, found {l}")
        }
        (Reg::L2, Some(lambda)) => Regularizer::L2 { lambda },
        (Reg::L1, Some(lambda)) => Regularizer::L1 { lambda },
    };
    if args.sequence_length == 0 {
        bail!("--sequence-length must be at least 1 frame");
    }
    let data = TrainingSet::load(
        &args.data,
        super::training::layout(args.feature_set, args.catalog)?,
    )?;
    let likelihood: Likelihood = args.objective.into();
    let settings = FitSettings {
        likelihood,
        regularizer,
        group_lambda: None,
        optimizer: args.optimizer.into(),
        sequence_length: args.sequence_length,
        relative_decrease: args.relative_decrease,
        max_iterations: args.max_iterations,
    };
    eprintln!(
        "training the {likelihood} likelihood on {} frames ({} recording(s))",
        data.table.frames,
        data.table.recordings.len(),
    );
    let note = format!(
        "seeker train --objective {likelihood} --reg {} --feature-set {} on {} recording(s)",
        regularizer.name(),
        data.space.layout.name(),
        data.table.recordings.len()
    );
    let Trained {
        model,
        fit: f,
        lambda_max: top,
        training_error_rate,
        training_filter_error_rate,
        ..
    } = train_at(&data, &settings, note);
    file::save(&model, &args.out)?;
    let report = Report {
        objective_kind: likelihood.name(),
        recordings: data.table.recordings.len(),
        frames: data.table.frames,
        regularizer: regularizer.name(),
        lambda: regularizer.lambda(),
        lambda_max: top,
        optimizer: f.optimizer,
        iterations: f.iterations,
        evaluations: f.evaluations,
        objective: f.objective,
        nll: f.nll,
        seconds: f.seconds,
        stop: f.stop,
        active_features: model.active_features(),
        total_features: data.space.num_features(),
        observation_functions: model.plan().len(),
        training_error_rate,
        training_filter_error_rate,
    };
    if args.json {
        return super::print_json(&report);
    }
    println!(
        "wrote {}: {} likelihood, {} λ = {} (λ_max {:.4}) by {} in {} iterations ({} evaluations, {:.2} s, stopped by {:?})",
        args.out.display(),
        report.objective_kind,
        report.regularizer,
        report.lambda,
        report.lambda_max,
        report.optimizer,
        report.iterations,
        report.evaluations,
        report.seconds,
        report.stop
    );
    println!(
        "objective {:.4} (−log-likelihood {:.4}); {} of {} features active, {} observation functions to compute; training error {:.2} % (Viterbi), {:.2} % (filter)",
        report.objective,
        report.nll,
        report.active_features,
        report.total_features,
        report.observation_functions,
        100.0 * report.training_error_rate,
        100.0 * report.training_filter_error_rate
    );
    Ok(())
}
