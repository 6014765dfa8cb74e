//! The agent model's paths: ℓ2 on a hand-written catalog, or ℓ1 over a generated candidate space.

use super::*;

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
pub(super) fn run_agent(args: &Args) -> Result<()> {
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
    let mut bars = crate::commands::reproduce::Bars::default();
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
pub(super) fn run_generated(args: &Args) -> Result<()> {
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
        return crate::commands::print_json(&serde_json::json!({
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
