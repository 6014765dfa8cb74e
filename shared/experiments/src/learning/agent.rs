//! The agent model's points on the curve: its error, and the model selected on a validation game.

use super::*;

/// The error of `decoder` over `games`, each labelled from its own start.
pub fn agent_error(model: &AgentModel, games: &[Vec<TrackFrame>], decoder: AgentDecoder) -> f64 {
    // Over the frames whose label is known (a ball game's come and go; a tag game's are all).
    let (mut wrong, mut frames) = (0usize, 0usize);
    for game in games {
        for (predicted, f) in model.decode(game, decoder).iter().zip(game) {
            if f.header.truth_label != seeker_frames::LABEL_UNKNOWN {
                frames += 1;
                wrong += usize::from(*predicted != f.header.truth_label);
            }
        }
    }
    wrong as f64 / frames.max(1) as f64
}

/// An agent model chosen along [`AGENT_L2_GRID`].
pub struct SelectedAgent {
    pub model: AgentModel,
    pub lambda: f64,
    pub holdout_error: f64,
    pub frames: usize,
    pub evaluations: usize,
    pub select: AgentDecoder,
}

/// ℓ2 fits of the agent model on `train` along [`AGENT_L2_GRID`] (strong to weak, each from
/// the last), λ* by the error on `holdout` of the decoder the likelihood trains for.
#[allow(clippy::too_many_arguments)]
pub fn select_agent_model(
    catalog: AgentCatalog,
    train: &[&[TrackFrame]],
    holdout: &[Vec<TrackFrame>],
    likelihood: Likelihood,
    sequence_length: usize,
    relative_decrease: f64,
    note: &str,
    progress: &mut dyn Progress,
) -> Result<SelectedAgent> {
    let data = AgentData::for_catalog(catalog, train, sequence_length)?;
    Ok(select_agent_on(
        catalog,
        &data,
        &|model, decoder| agent_error(model, holdout, decoder),
        likelihood,
        sequence_length,
        relative_decrease,
        note,
        progress,
    ))
}

/// [`select_agent_model`] on labelled features however made: `holdout_error` scores a
/// candidate with the decoder the likelihood trains for.
#[allow(clippy::too_many_arguments)]
pub fn select_agent_on(
    catalog: AgentCatalog,
    data: &AgentData,
    holdout_error: &dyn Fn(&AgentModel, AgentDecoder) -> f64,
    likelihood: Likelihood,
    sequence_length: usize,
    relative_decrease: f64,
    note: &str,
    progress: &mut dyn Progress,
) -> SelectedAgent {
    let select = match likelihood {
        Likelihood::Joint => AgentDecoder::Viterbi,
        Likelihood::Filter => AgentDecoder::Filter,
    };
    let mut termination = Termination::for_frames(data.frames());
    termination.relative_decrease = relative_decrease;
    let scale = data.frames() as f64 / 36_000.0;
    let mut start = vec![0.0; WEIGHTS];
    let mut best: Option<(f64, f64, AgentModel)> = None;
    let mut evaluations = 0;
    for &per in AGENT_L2_GRID.iter().rev() {
        let lambda = per * scale;
        let (model, fit) = fit_agent_at(
            catalog,
            data,
            likelihood,
            Regularizer::L2 { lambda },
            &start,
            &termination,
            sequence_length,
            note,
        );
        evaluations += fit.evaluations;
        let error = holdout_error(&model, select);
        progress.step(&format!("λ {lambda:.3} · hold-out {:.2} %", 100.0 * error));
        if best.as_ref().is_none_or(|(e, _, _)| error < *e) {
            best = Some((error, lambda, model));
        }
        start = fit.weights;
    }
    let (holdout_error, lambda, model) = best.expect("the grid is not empty");
    SelectedAgent {
        model,
        lambda,
        holdout_error,
        frames: data.frames(),
        evaluations,
        select,
    }
}

/// One fit of the agent model under `regularizer` from `start` (by OWL-QN for ℓ1, L-BFGS
/// otherwise): a point of [`select_agent_on`]'s grid, and Python's `CRF(model="agent").fit`.
#[allow(clippy::too_many_arguments)]
pub fn fit_agent_at(
    catalog: AgentCatalog,
    data: &AgentData,
    likelihood: Likelihood,
    regularizer: Regularizer,
    start: &[f64],
    termination: &Termination,
    sequence_length: usize,
    note: &str,
) -> (AgentModel, seeker_crf::Fit) {
    let objective = AgentObjective { data, likelihood };
    let fit = seeker_crf::fit(
        &objective,
        regularizer,
        L1Optimizer::Owlqn,
        start,
        &[true; WEIGHTS],
        termination,
    );
    let model = AgentModel::of_catalog(
        catalog,
        fit.weights.clone(),
        TrainingInfo {
            regularizer: regularizer.name().into(),
            lambda: regularizer.lambda(),
            optimizer: fit.optimizer.into(),
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            objective: fit.objective,
            seconds: fit.seconds,
            data_sha256: Vec::new(),
            frames: data.frames(),
            sequence_length,
            note: note.into(),
            likelihood: likelihood.name().into(),
        },
    );
    (model, fit)
}

/// One agent-model point: [`select_agent_model`], tested live, lagged and offline.
#[allow(clippy::too_many_arguments)]
pub(super) fn agent_point(
    kind: SourceKind,
    likelihood: Likelihood,
    minutes: u64,
    train: &Recordings,
    holdout: &Recordings,
    tests: &Recordings,
    opts: &CurveOptions,
    progress: &mut dyn Progress,
) -> Result<(Point, AgentModel)> {
    let began = Instant::now();
    let games: Vec<&[TrackFrame]> = train.frames.iter().map(Vec::as_slice).collect();
    let selected = select_agent_model(
        AgentCatalog::Tag,
        &games,
        &holdout.frames,
        likelihood,
        opts.sequence_length,
        opts.relative_decrease,
        &format!(
            "learning curve: {} games of {}",
            train.frames.len(),
            kind.name()
        ),
        progress,
    )?;
    let model = selected.model;
    let point = Point {
        model: Model::Agent.name().to_string(),
        source: kind.name().to_string(),
        likelihood,
        minutes: minutes as f64,
        games: train.frames.len(),
        frames: selected.frames,
        select_by: match selected.select {
            AgentDecoder::Viterbi => "viterbi".into(),
            _ => "filter".into(),
        },
        lambda: selected.lambda,
        path_steps: AGENT_L2_GRID.len(),
        active_features: model.weights.iter().filter(|w| **w != 0.0).count(),
        observation_functions: WEIGHTS,
        holdout_error: selected.holdout_error,
        live: agent_error(&model, &tests.frames, AgentDecoder::Filter),
        lagged: agent_error(&model, &tests.frames, AgentDecoder::Lag(opts.lag)),
        offline: agent_error(&model, &tests.frames, AgentDecoder::Viterbi),
        seconds: began.elapsed().as_secs_f64(),
        evaluations: selected.evaluations,
    };
    Ok((point, model))
}
