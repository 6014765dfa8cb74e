//! The agent model from Python: one fit at one λ (catalog or candidate space), and its ℓ1 path.

use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::PyBytes;

use seeker_crf::agent::{AgentData, WEIGHTS};
use seeker_crf::optim::Termination;
use seeker_crf::{Regularizer, file};
use seeker_experiments::learning::fit_agent_at;
use seeker_features::agent_catalog::AgentCatalog;
use seeker_frames::TrackFrame;

use crate::{
    chain_error, check_fit_numbers, decoder_of, likelihood_of, optimizer_of, recordings_of,
    value_error,
};

/// One fit of the agent model (one weight vector tied across agents, any team size) at one
/// λ, for the task `catalog` ("tag", "team" or "holder"). `penalty`: "l2" (what `seeker path
/// --model agent` fits along its grid), "l1" or "none".
#[pyfunction]
#[pyo3(signature = (sequences, catalog, penalty, lam, objective, sequence_length, relative_decrease, max_iterations))]
#[allow(clippy::too_many_arguments)]
pub(super) fn fit_agent<'py>(
    py: Python<'py>,
    sequences: Vec<PyBackedBytes>,
    catalog: &str,
    penalty: &str,
    lam: f64,
    objective: &str,
    sequence_length: usize,
    relative_decrease: f64,
    max_iterations: usize,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    check_fit_numbers(lam, sequence_length, relative_decrease)?;
    let catalog: AgentCatalog = catalog
        .parse()
        .map_err(|e| value_error(format!("unknown agent catalog: {e}")))?;
    let regularizer = match penalty {
        "none" => Regularizer::None,
        "l1" => Regularizer::L1 { lambda: lam },
        "l2" => Regularizer::L2 { lambda: lam },
        _ => {
            return Err(value_error(format!(
                "unknown penalty {penalty:?} for the agent model: expected \"l2\", \"l1\" or \"none\" (group-ℓ1 is the paper model's)"
            )));
        }
    };
    let likelihood = likelihood_of(objective)?;
    let recordings = recordings_of(&sequences, "fit")?;
    let trained = py.detach(|| {
        let games: Vec<&[TrackFrame]> = recordings.frames.iter().map(Vec::as_slice).collect();
        let data = AgentData::for_catalog(catalog, &games, sequence_length)?;
        let termination = Termination {
            relative_decrease,
            max_iterations,
            ..Termination::for_frames(data.frames())
        };
        let note = format!(
            "seeker.CRF.fit (Python) --model agent --agent-catalog {catalog} --objective {likelihood} --reg {penalty} on {} sequence(s)",
            games.len()
        );
        anyhow::Ok(fit_agent_at(
            catalog,
            &data,
            likelihood,
            regularizer,
            &vec![0.0; WEIGHTS],
            &termination,
            sequence_length,
            &note,
        ))
    });
    let (model, fit) = trained.map_err(chain_error)?;
    let report = serde_json::json!({
        "iterations": fit.iterations,
        "evaluations": fit.evaluations,
        "objective": fit.objective,
        "nll": fit.nll,
        "seconds": fit.seconds,
        "stop": fit.stop,
    });
    Ok((
        PyBytes::new(py, &file::to_bytes(&model)),
        report.to_string(),
    ))
}

/// A recording's sizes from its metadata (a JSON object, as `seeker.read` gives it), as
/// `seeker path --model agent` reads them.
fn sizes_of_metadata(
    metadata: &str,
    frames: &[TrackFrame],
    what: &str,
) -> PyResult<seeker_features::space::Sizes> {
    let metadata: seeker_record::Metadata = serde_json::from_str(metadata).map_err(|e| {
        value_error(format!(
            "{what}: the metadata must be a JSON object of strings: {e}"
        ))
    })?;
    seeker_experiments::agent_path::sizes_of(&metadata, frames, what).map_err(chain_error)
}

/// One ℓ1 fit of the agent model over the candidates generated from the training data's
/// sizes (`metadata`, the first sequence's) at λ: the model of what it selects.
#[pyfunction]
#[pyo3(signature = (sequences, metadata, catalog, lam, objective, sequence_length, relative_decrease, max_iterations))]
#[allow(clippy::too_many_arguments)]
pub(super) fn fit_agent_space<'py>(
    py: Python<'py>,
    sequences: Vec<PyBackedBytes>,
    metadata: &str,
    catalog: &str,
    lam: f64,
    objective: &str,
    sequence_length: usize,
    relative_decrease: f64,
    max_iterations: usize,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    check_fit_numbers(lam, sequence_length, relative_decrease)?;
    if lam <= 0.0 {
        return Err(value_error(
            "ℓ1 over a generated space needs λ > 0 (a finite C): it selects by it",
        ));
    }
    let task: AgentCatalog = catalog
        .parse()
        .map_err(|e| value_error(format!("unknown agent catalog: {e}")))?;
    let likelihood = likelihood_of(objective)?;
    let recordings = recordings_of(&sequences, "fit")?;
    let sizes = sizes_of_metadata(metadata, &recordings.frames[0], "fit")?;
    let trained = py.detach(|| {
        let games: Vec<&[TrackFrame]> = recordings.frames.iter().map(Vec::as_slice).collect();
        let spec = seeker_features::space::SpaceSpec::of_data(task, sizes, &games)?;
        let space = seeker_features::space::CandidateSpace::new(spec)?;
        let data = seeker_crf::space::SpaceData::new(space, &games, sequence_length)?;
        let termination = Termination {
            relative_decrease,
            max_iterations,
            ..Termination::for_frames(data.frames())
        };
        let note = format!(
            "seeker.CRF.fit (Python) --model agent --space generated --agent-catalog {task} --objective {likelihood} --reg l1 on {} sequence(s)",
            games.len()
        );
        let (mut model, fit) = seeker_experiments::agent_path::fit_space_at(
            &data,
            likelihood,
            lam,
            &termination,
            &note,
        )?;
        model.training.sequence_length = sequence_length;
        anyhow::Ok((model, fit, data.space.len()))
    });
    let (model, fit, candidates) = trained.map_err(chain_error)?;
    let report = serde_json::json!({
        "iterations": fit.iterations,
        "evaluations": fit.evaluations,
        "objective": fit.objective,
        "nll": fit.nll,
        "seconds": fit.seconds,
        "stop": fit.stop,
        "candidates": candidates,
    });
    Ok((
        PyBytes::new(py, &file::to_bytes(&model)),
        report.to_string(),
    ))
}

/// The agent model's ℓ1 path over a generated space (`seeker path --model agent`): λ* by the
/// hold-out's error or macro-F1. Returns λ*'s model and the path as JSON.
#[pyfunction]
#[pyo3(signature = (train, metadata, holdout, catalog, penalty, objective, select_by, sequence_length, max_steps, ratio, patience, optimizer))]
#[allow(clippy::too_many_arguments)]
pub(super) fn agent_path<'py>(
    py: Python<'py>,
    train: Vec<PyBackedBytes>,
    metadata: &str,
    holdout: Vec<PyBackedBytes>,
    catalog: &str,
    penalty: &str,
    objective: &str,
    select_by: Option<&str>,
    sequence_length: usize,
    max_steps: usize,
    ratio: f64,
    patience: Option<usize>,
    optimizer: &str,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    use seeker_experiments::agent_path::{
        AgentDecoderName, AgentPathSetup, AgentPenalty, Selector, prepare, walk,
    };
    let task: AgentCatalog = catalog
        .parse()
        .map_err(|e| value_error(format!("unknown agent catalog: {e}")))?;
    let penalty = match penalty {
        "l1" => AgentPenalty::L1,
        "group_l1" => AgentPenalty::GroupL1,
        "cost_group_l1" => AgentPenalty::CostGroupL1,
        "cost_l1" => AgentPenalty::CostL1,
        _ => {
            return Err(value_error(format!(
                "unknown path penalty {penalty:?}: expected \"l1\", \"group_l1\", \"cost_group_l1\" or \"cost_l1\""
            )));
        }
    };
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(value_error(format!(
            "ratio must be in (0, 1), found {ratio}"
        )));
    }
    if max_steps == 0 || sequence_length == 0 {
        return Err(value_error(
            "max_steps and sequence_length must be at least 1",
        ));
    }
    let likelihood = likelihood_of(objective)?;
    let default = Selector::default_for(task, likelihood);
    let select = match select_by {
        None => default,
        Some(spec) => {
            let (criterion, decoder) = match spec.split_once(':') {
                Some(("macro-f1", d)) => (seeker_crf::metrics::Criterion::MacroF1, Some(d)),
                Some(("error", d)) => (seeker_crf::metrics::Criterion::Error, Some(d)),
                _ if spec == "macro-f1" => (seeker_crf::metrics::Criterion::MacroF1, None),
                _ if spec == "error" => (seeker_crf::metrics::Criterion::Error, None),
                _ => (seeker_crf::metrics::Criterion::Error, Some(spec)),
            };
            let decoder = match decoder.map(decoder_of).transpose()? {
                None => default.decoder,
                Some(seeker_crf::Decoder::Filter) => AgentDecoderName::Filter,
                Some(seeker_crf::Decoder::Viterbi) => AgentDecoderName::Viterbi,
                Some(seeker_crf::Decoder::Lag(n)) => AgentDecoderName::Lag(n),
            };
            Selector { criterion, decoder }
        }
    };
    let optimizer = optimizer_of(optimizer)?;
    let train = recordings_of(&train, "path training data")?;
    let holdout = recordings_of(&holdout, "path hold-out data")?;
    let sizes = sizes_of_metadata(metadata, &train.frames[0], "path training data")?;
    let walked = py.detach(|| {
        let games: Vec<&[TrackFrame]> = train.frames.iter().map(Vec::as_slice).collect();
        let held: Vec<&[TrackFrame]> = holdout.frames.iter().map(Vec::as_slice).collect();
        let (data, held) = prepare(task, sizes, &games, &held, sequence_length)?;
        let mut setup = AgentPathSetup::new(task, data.frames());
        setup.likelihood = likelihood;
        setup.penalty = penalty;
        setup.select = select;
        setup.sequence_length = sequence_length;
        setup.path.max_steps = max_steps;
        setup.path.ratio = ratio;
        setup.path.patience = patience;
        setup.path.optimizer = optimizer;
        let walked = walk(
            &data,
            &held,
            &setup,
            "seeker.path (Python) --model agent",
            &mut |_, _| {},
        )?;
        anyhow::Ok((walked, data.space.names()))
    });
    let (walked, names) = walked.map_err(chain_error)?;
    let json = serde_json::json!({
        "lambda_max": walked.path.lambda_max,
        "live_features": walked.live,
        "features": walked.candidates,
        "names": names,
        "best": walked.best,
        "seconds": walked.seconds,
        "select_by": select.name(),
        "steps": walked.path.steps,
        "holdout": walked.holdout,
    });
    Ok((
        PyBytes::new(py, &file::to_bytes(&walked.model)),
        json.to_string(),
    ))
}
