//! `seeker path`: the ℓ1 regularization path with hold-out selection (and, with `--l2`, ℓ2
//! over the same λ grid).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use seeker_crf::path::{L2Step, Path, PathOptions, l1_path, l2_grid};
use seeker_crf::{Decoder, Objective, TrainingInfo, decode_potentials, error_rate, file};
use seeker_features::ObservationTable;

use super::training::{FeatureSet, Optimizer, TrainingData, load_frames, table};

#[derive(clap::Args)]
pub struct Args {
    /// The labelled training recording.
    #[arg(long)]
    train: PathBuf,
    /// The labelled hold-out recording (picks λ*).
    #[arg(long)]
    holdout: PathBuf,
    /// Directory for path.json and best.model (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Most λ values to try (stops earlier once 95 % of the live features are active).
    #[arg(long, default_value_t = 150, value_parser = seeker_service::bounds::count)]
    steps: usize,
    /// λₖ₊₁ = ratio · λₖ.
    #[arg(long, default_value_t = 0.9)]
    ratio: f64,
    #[arg(long, value_enum, default_value = "pcg")]
    optimizer: Optimizer,
    #[arg(long, value_enum, default_value = "full")]
    feature_set: FeatureSet,
    #[arg(long, default_value_t = 1000, value_parser = seeker_service::bounds::count)]
    sequence_length: usize,
    /// Fit every feature at every λ (no sequential strong rule).
    #[arg(long)]
    no_strong_rule: bool,
    /// Also fit ℓ2 over the same λ grid (the paper's comparison); writes best-l2.model.
    #[arg(long)]
    l2: bool,
    /// Stop a fit when the objective falls by less than this fraction over 10 iterations.
    #[arg(long, default_value_t = 1e-5, value_parser = seeker_service::bounds::fraction)]
    relative_decrease: f64,
    /// Print path.json's summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct DataRef {
    path: String,
    sha256: String,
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
    options: PathOptions,
    /// The λ grid, reused for ℓ2.
    grid: Vec<f64>,
    best_lambda: f64,
    best_active: usize,
    best_holdout_error: f64,
    path: &'a Path,
    l2: Option<L2Result>,
}

pub fn run(args: Args) -> Result<()> {
    if !(args.ratio > 0.0 && args.ratio < 1.0) {
        bail!("--ratio must lie in (0, 1), found {}", args.ratio);
    }
    if args.steps == 0 {
        bail!("--steps must be at least 1");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let train = TrainingData::load(&args.train, args.feature_set.into())?;
    let holdout_frames = load_frames(&args.holdout)?;
    let holdout_table: ObservationTable = table(&train.space, &holdout_frames, &args.holdout)?;
    let holdout_sha = file::sha256_file(&args.holdout)?;
    let objective = train.objective(args.sequence_length);
    // The hold-out set is decoded as one sequence, standardized as the training data.
    let holdout = Objective::new(
        &train.space,
        &holdout_table,
        &train.standardization,
        holdout_table.frames,
    );
    let holdout_error = |w: &[f64]| {
        let (u, p) = holdout.potentials(w, 0..holdout_table.frames);
        error_rate(
            &decode_potentials(&u, &p, Decoder::Viterbi),
            &holdout_table.labels,
        )
    };
    let free = train.live();
    let mut opts = PathOptions::new(train.table.frames);
    opts.max_steps = args.steps;
    opts.ratio = args.ratio;
    opts.optimizer = args.optimizer.into();
    opts.strong_rule = !args.no_strong_rule;
    opts.termination.relative_decrease = args.relative_decrease;

    let bar = crate::progress::bar(args.steps as u64, "ℓ1 path");
    let path = l1_path(&objective, &holdout_error, &free, &opts, &mut |s| {
        bar.set_position(s.step as u64 + 1);
        bar.set_message(format!(
            "ℓ1 λ {:.4} active {} hold-out {:.2} %",
            s.lambda,
            s.active,
            100.0 * s.holdout_error
        ));
    });
    bar.finish_and_clear();
    let grid: Vec<f64> = path.steps.iter().map(|s| s.lambda).collect();
    let best = &path.steps[path.best];
    let n = train.space.num_features();
    let info = |reg: &str,
                lambda: f64,
                iterations: usize,
                evaluations: usize,
                objective: f64,
                seconds: f64,
                note: String| TrainingInfo {
        regularizer: reg.to_string(),
        lambda,
        optimizer: if reg == "l1" {
            opts.optimizer.name().to_string()
        } else {
            "lbfgs".to_string()
        },
        iterations,
        evaluations,
        objective,
        seconds,
        data_sha256: vec![train.sha256.clone(), holdout_sha.clone()],
        frames: train.table.frames,
        sequence_length: args.sequence_length,
        note,
    };
    let model = train.model(
        best.dense_weights(n),
        info(
            "l1",
            best.lambda,
            best.iterations,
            best.evaluations,
            best.objective,
            best.seconds,
            format!(
                "seeker path: step {} of {} (λ*)",
                best.step,
                path.steps.len()
            ),
        ),
    );
    file::save(&model, &args.out.join("best.model"))?;

    let l2 = if args.l2 {
        let bar = crate::progress::bar(grid.len() as u64, "ℓ2 grid");
        let mut done = 0;
        let (steps, best_l2, weights) = l2_grid(
            &objective,
            &holdout_error,
            &free,
            &grid,
            &opts.termination,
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
        let b = &steps[best_l2];
        let model = train.model(
            weights,
            info(
                "l2",
                b.lambda,
                b.iterations,
                b.evaluations,
                b.objective,
                b.seconds,
                format!("seeker path --l2: grid point {best_l2}"),
            ),
        );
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
            path: args.train.display().to_string(),
            sha256: train.sha256.clone(),
            frames: train.table.frames,
        },
        holdout: DataRef {
            path: args.holdout.display().to_string(),
            sha256: holdout_sha,
            frames: holdout_table.frames,
        },
        feature_set: train.space.layout.name(),
        total_features: n,
        options: opts,
        grid,
        best_lambda: best.lambda,
        best_active: best.active,
        best_holdout_error: best.holdout_error,
        path: &path,
        l2,
    };
    let json_path = args.out.join("path.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&out)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let evaluations: usize = path.steps.iter().map(|s| s.evaluations).sum();
    let iterations: usize = path.steps.iter().map(|s| s.iterations).sum();
    if args.json {
        return super::print_json(&serde_json::json!({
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
        "{} λ values from λ₀ = {:.4} in {:.1} s ({} iterations, {} evaluations); λ* = {:.4} (step {}): {} of {} features, hold-out error {:.2} %",
        path.steps.len(),
        path.lambda_max,
        path.seconds,
        iterations,
        evaluations,
        best.lambda,
        best.step,
        best.active,
        n,
        100.0 * best.holdout_error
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
