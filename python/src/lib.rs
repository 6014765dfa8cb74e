//! `seeker._seeker`: the extension module under the Python package `seeker`. Every function is
//! a thin call into the workspace's crates, the same calls the CLI makes; frames cross as the
//! bytes of [`TrackFrame`] records (numpy views them in place), models as the bytes of a model
//! file. The Python side (`python/seeker/`) gives them sklearn's shape.
//!
//! Errors: bad input is a `ValueError`, a file that cannot be read an `OSError`, each with the
//! message the CLI prints. Inputs are checked before any crate sees them, so no panic crosses.

use std::collections::BTreeMap;
use std::mem::{offset_of, size_of};
use std::path::PathBuf;

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::{PyBytes, PyDict};

use seeker_crf::path::PathOptions;
use seeker_crf::{Decoder, L1Optimizer, Likelihood, Recognizer, Regularizer, file};
use seeker_experiments::training::{
    FitSettings, Holdout, Penalty, Recordings, Setup, TrainingSet, select_on_path, train_at,
};
use seeker_features::{AllObservations, Layout, PAPER_LABELS};
use seeker_frames::{
    LABEL_NONE, LABEL_UNKNOWN, MAX_AGENTS, TRACK_UNTRACKED, TrackFrame, TrackedAgent, TrackedBall,
};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

mod agent;
use agent::{agent_path, fit_agent, fit_agent_space};

mod input;
use input::{import_tracks, read};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An anyhow error with its causes, as the CLI prints it.
fn chain_error(e: anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// The frames of `raw`, checked: whole records, and every count within its array.
fn frames_of(raw: &[u8], what: &str) -> PyResult<Vec<TrackFrame>> {
    let size = size_of::<TrackFrame>();
    if raw.is_empty() {
        return Err(value_error(format!("{what}: no frames")));
    }
    if !raw.len().is_multiple_of(size) {
        return Err(value_error(format!(
            "{what}: {} bytes is not a whole number of {size}-byte TrackFrame records",
            raw.len()
        )));
    }
    let frames: Vec<TrackFrame> = bytemuck::pod_collect_to_vec(raw);
    for (i, f) in frames.iter().enumerate() {
        if f.num_agents as usize > MAX_AGENTS {
            return Err(value_error(format!(
                "{what}: frame {i} has {} agents, at most {MAX_AGENTS} fit a TrackFrame",
                f.num_agents
            )));
        }
        if !f.t_frame.is_finite() {
            return Err(value_error(format!(
                "{what}: frame {i}'s time is {}, expected a finite number of seconds",
                f.t_frame
            )));
        }
    }
    Ok(frames)
}

fn frames_bytes<'py>(py: Python<'py>, frames: &[TrackFrame]) -> Bound<'py, PyBytes> {
    PyBytes::new(py, bytemuck::cast_slice(frames))
}

fn layout_of(catalog: &str) -> PyResult<Layout> {
    catalog.parse().map_err(value_error)
}

fn decoder_of(decoder: &str) -> PyResult<Decoder> {
    decoder.parse().map_err(value_error)
}

fn likelihood_of(objective: &str) -> PyResult<Likelihood> {
    objective.parse().map_err(value_error)
}

fn optimizer_of(optimizer: &str) -> PyResult<L1Optimizer> {
    optimizer
        .parse()
        .map_err(|e: String| value_error(format!("unknown optimizer: {e}")))
}

fn model_of(model: &[u8]) -> PyResult<Recognizer> {
    let model = file::from_bytes(model, "the model").map_err(value_error)?;
    model.check().map_err(value_error)?;
    Ok(model)
}

/// Sequences given from Python: each its own recording, so no training chain crosses from one
/// into the next (sklearn-crfsuite's list of sequences, or `lengths`).
fn recordings_of(sequences: &[PyBackedBytes], what: &str) -> PyResult<Recordings> {
    if sequences.is_empty() {
        return Err(value_error(format!("{what}: no sequences given")));
    }
    let mut out = Recordings {
        frames: Vec::new(),
        names: Vec::new(),
        ids: Vec::new(),
    };
    for (k, raw) in sequences.iter().enumerate() {
        let name = format!("{what}: sequence {k}");
        out.frames.push(frames_of(raw, &name)?);
        out.ids.push(file::sha256_bytes(raw));
        out.names.push(name);
    }
    Ok(out)
}

/// Where a TrackFrame's fields lie, for numpy views over its records.
#[pyfunction]
fn layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("frame_bytes", size_of::<TrackFrame>())?;
    d.set_item("max_agents", MAX_AGENTS)?;
    d.set_item("label_none", LABEL_NONE)?;
    d.set_item("label_unknown", LABEL_UNKNOWN)?;
    d.set_item("untracked", TRACK_UNTRACKED)?;
    d.set_item("seq", offset_of!(TrackFrame, header.seq))?;
    d.set_item("truth_label", offset_of!(TrackFrame, header.truth_label))?;
    d.set_item("t_frame", offset_of!(TrackFrame, t_frame))?;
    d.set_item("num_agents", offset_of!(TrackFrame, num_agents))?;
    d.set_item("agents", offset_of!(TrackFrame, agents))?;
    d.set_item("agent_bytes", size_of::<TrackedAgent>())?;
    // x, y, theta, vx, vy, omega, sigma_xy, sigma_theta, sigma_v: nine f32s in a row.
    d.set_item("agent_x", offset_of!(TrackedAgent, x))?;
    d.set_item("agent_sigma_v", offset_of!(TrackedAgent, sigma_v))?;
    d.set_item(
        "agent_frames_unseen",
        offset_of!(TrackedAgent, frames_unseen),
    )?;
    d.set_item("agent_robot_id", offset_of!(TrackedAgent, robot_id))?;
    d.set_item("agent_team", offset_of!(TrackedAgent, team))?;
    d.set_item("agent_status", offset_of!(TrackedAgent, status))?;
    d.set_item("ball", offset_of!(TrackFrame, ball))?;
    // x, y, z, vx, vy, sigma_xy: six f32s in a row.
    d.set_item("ball_x", offset_of!(TrackedBall, x))?;
    d.set_item("ball_sigma_xy", offset_of!(TrackedBall, sigma_xy))?;
    d.set_item("ball_status", offset_of!(TrackedBall, status))?;
    Ok(d)
}

fn check_robots(robots: usize) -> PyResult<()> {
    seeker_protocol::settings::robots(&robots.to_string())
        .map(drop)
        .map_err(|e| value_error(format!("robots: {e}")))
}

/// A simulated game, as `seeker dataset` makes it.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    source: &str,
    seed: u64,
    seconds: f64,
    robots: usize,
) -> PyResult<(Bound<'py, PyBytes>, BTreeMap<String, String>)> {
    let kind = match source {
        "sim" => SourceKind::Sim,
        "vision" => SourceKind::Vision,
        _ => {
            return Err(value_error(format!(
                "unknown source {source:?}: expected \"sim\" or \"vision\""
            )));
        }
    };
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 86_400.0) {
        return Err(value_error(format!(
            "seconds must be a number of seconds in (0, 86400], found {seconds}"
        )));
    }
    seeker_protocol::settings::robots(&robots.to_string())
        .map_err(|e| value_error(format!("robots: {e}")))?;
    let cfg = SourceConfig::new(kind).with_robots(robots);
    let n = cfg.frames_in(seconds);
    let (frames, _) = py
        .detach(|| dataset::generate(&cfg, seed, n))
        .map_err(|e| value_error(format!("invalid source configuration: {e}")))?;
    Ok((frames_bytes(py, &frames), dataset::metadata(&cfg, seed, n)))
}

/// A recording as Python receives it: its TrackFrames' bytes, its ActivityFrames', its metadata.
type ActivityRecording<'py> = (
    Bound<'py, PyBytes>,
    Bound<'py, PyBytes>,
    BTreeMap<String, String>,
);

/// A simulated robot-soccer game, as `seeker dataset --world soccer` makes it: its TrackFrames'
/// bytes (the true states for source "sim", the tracker's for "vision"), its ActivityFrames'
/// (every robot's activity and target), and its metadata.
#[pyfunction]
fn simulate_soccer<'py>(
    py: Python<'py>,
    division: &str,
    source: &str,
    seed: u64,
    seconds: f64,
) -> PyResult<ActivityRecording<'py>> {
    let kind: SourceKind = source.parse().map_err(value_error)?;
    use seeker_frontend::dataset::soccer;
    let cfg = match division {
        "b" => seeker_soccerworld::SoccerConfig::division_b(),
        "a" => seeker_soccerworld::SoccerConfig::division_a(),
        _ => {
            return Err(value_error(format!(
                "unknown division {division:?}: expected \"b\" (6 against 6) or \"a\" (11 against 11)"
            )));
        }
    };
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 86_400.0) {
        return Err(value_error(format!(
            "seconds must be a number of seconds in (0, 86400], found {seconds}"
        )));
    }
    let n = (seconds * cfg.rate_hz).round() as u64;
    let (tracks, activities) = py
        .detach(|| {
            let mut tracks = Vec::with_capacity(n as usize);
            let mut activities = Vec::with_capacity(n as usize);
            soccer::generate_into(&cfg, kind, seed, n, |_, t, a| {
                tracks.push(*t);
                activities.push(*a);
                Ok::<(), std::convert::Infallible>(())
            })
            .map(|_| (tracks, activities))
        })
        .map_err(|e| value_error(format!("invalid soccer configuration: {e}")))?;
    Ok((
        frames_bytes(py, &tracks),
        PyBytes::new(py, bytemuck::cast_slice(&activities)),
        soccer::metadata(&cfg, kind, seed, n),
    ))
}

/// Where an ActivityFrame's fields lie, for numpy views over its records.
#[pyfunction]
fn activity_layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use seeker_frames::ActivityFrame;
    let d = PyDict::new(py);
    d.set_item("frame_bytes", size_of::<ActivityFrame>())?;
    d.set_item("num_agents", offset_of!(ActivityFrame, num_agents))?;
    d.set_item("activity", offset_of!(ActivityFrame, activity))?;
    d.set_item("target", offset_of!(ActivityFrame, target))?;
    Ok(d)
}

/// Every observation function of `catalog` but the constants, per frame: the feature server's
/// values. Returns the values (f64, frame-major) and the functions' names.
#[pyfunction]
fn features<'py>(
    py: Python<'py>,
    frames: &[u8],
    catalog: &str,
) -> PyResult<(Bound<'py, PyBytes>, Vec<String>)> {
    let frames = frames_of(frames, "features")?;
    let mut all = AllObservations::new(layout_of(catalog)?).map_err(value_error)?;
    let names = all.names().to_vec();
    let values: Vec<f64> = py.detach(|| {
        let mut out = Vec::with_capacity(frames.len() * names.len());
        for f in &frames {
            out.extend_from_slice(all.values(f));
        }
        out
    });
    Ok((PyBytes::new(py, bytemuck::cast_slice(&values)), names))
}

/// λ, the chain length and the stopping rule of a fit, checked.
fn check_fit_numbers(lam: f64, sequence_length: usize, relative_decrease: f64) -> PyResult<()> {
    if !(lam.is_finite() && lam >= 0.0) {
        return Err(value_error(format!(
            "λ must be a finite number ≥ 0, found {lam}"
        )));
    }
    if sequence_length == 0 {
        return Err(value_error("sequence_length must be at least 1 frame"));
    }
    if !(relative_decrease.is_finite() && (0.0..1.0).contains(&relative_decrease)) {
        return Err(value_error(format!(
            "relative_decrease must be a fraction in [0, 1), found {relative_decrease}"
        )));
    }
    Ok(())
}

/// One fit at one λ (`seeker train`). `penalty`: "none", "l1", "l2" or "group_l1".
#[pyfunction]
#[pyo3(signature = (sequences, catalog, penalty, lam, objective, optimizer, sequence_length, relative_decrease, max_iterations))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    sequences: Vec<PyBackedBytes>,
    catalog: &str,
    penalty: &str,
    lam: f64,
    objective: &str,
    optimizer: &str,
    sequence_length: usize,
    relative_decrease: f64,
    max_iterations: usize,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    check_fit_numbers(lam, sequence_length, relative_decrease)?;
    let (regularizer, group_lambda) = match penalty {
        "none" => (Regularizer::None, None),
        "l1" => (Regularizer::L1 { lambda: lam }, None),
        "l2" => (Regularizer::L2 { lambda: lam }, None),
        "group_l1" => (Regularizer::None, Some(lam)),
        _ => {
            return Err(value_error(format!(
                "unknown penalty {penalty:?}: expected \"l1\", \"l2\", \"group_l1\" or \"none\""
            )));
        }
    };
    let settings = FitSettings {
        likelihood: likelihood_of(objective)?,
        regularizer,
        group_lambda,
        optimizer: optimizer_of(optimizer)?,
        sequence_length,
        relative_decrease,
        max_iterations,
    };
    let layout = layout_of(catalog)?;
    let recordings = recordings_of(&sequences, "fit")?;
    let trained = py.detach(|| {
        let data = TrainingSet::new(layout, &recordings)?;
        let note = format!(
            "seeker.CRF.fit (Python) --objective {} --reg {penalty} --feature-set {} on {} sequence(s)",
            settings.likelihood,
            layout.name(),
            recordings.frames.len()
        );
        anyhow::Ok(train_at(&data, &settings, note))
    });
    let trained = trained.map_err(chain_error)?;
    let report = serde_json::json!({
        "lambda_max": trained.lambda_max,
        "iterations": trained.fit.iterations,
        "evaluations": trained.fit.evaluations,
        "objective": trained.fit.objective,
        "nll": trained.fit.nll,
        "seconds": trained.fit.seconds,
        "stop": trained.fit.stop,
        "sequences": trained.sequences,
        "training_error_rate": trained.training_error_rate,
        "training_filter_error_rate": trained.training_filter_error_rate,
    });
    Ok((
        PyBytes::new(py, &file::to_bytes(&trained.model)),
        report.to_string(),
    ))
}

/// The labels a model gives a sequence, through the live path (`seeker eval`'s decode).
#[pyfunction]
fn decode<'py>(
    py: Python<'py>,
    model: &[u8],
    frames: &[u8],
    decoder: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let model = model_of(model)?;
    let frames = frames_of(frames, "decode")?;
    let decoder = decoder_of(decoder)?;
    let labels = py
        .detach(|| seeker_crf::decode_model(&model, &frames, decoder))
        .map_err(value_error)?;
    Ok(PyBytes::new(py, &labels))
}

/// Each frame's label probabilities (f64, frames × slots, frame-major), as `decoder` sees the
/// sequence: the paper model's 3 labels, or the agent model's slots (a slot absent from a
/// frame, or past the frame's, has probability 0). Returns the values and the slots.
#[pyfunction]
fn marginals<'py>(
    py: Python<'py>,
    model: &[u8],
    frames: &[u8],
    decoder: &str,
) -> PyResult<(Bound<'py, PyBytes>, usize)> {
    let model = model_of(model)?;
    let frames = frames_of(frames, "marginals")?;
    let decoder = decoder_of(decoder)?;
    let (values, width) = match &model {
        Recognizer::Paper(m) => {
            let rows = py
                .detach(|| seeker_crf::marginals(m, &frames, decoder))
                .map_err(value_error)?;
            (bytemuck::cast_slice::<_, f64>(&rows).to_vec(), PAPER_LABELS)
        }
        Recognizer::Agent(m) => {
            let rows = py.detach(|| m.marginals(&frames, decoder.into()));
            let width = rows.iter().map(Vec::len).max().unwrap_or(0);
            let mut values = vec![0.0; rows.len() * width];
            for (t, row) in rows.iter().enumerate() {
                values[t * width..t * width + row.len()].copy_from_slice(row);
            }
            (values, width)
        }
    };
    Ok((PyBytes::new(py, bytemuck::cast_slice(&values)), width))
}

/// The warm-started regularization path on `train`, λ* by hold-out error on `holdout`
/// (`seeker path`). Returns λ*'s model and the path as JSON.
#[pyfunction]
#[pyo3(signature = (train, holdout, catalog, penalty, objective, select_by, sequence_length, max_steps, ratio, target_active, patience, optimizer))]
#[allow(clippy::too_many_arguments)]
fn path<'py>(
    py: Python<'py>,
    train: Vec<PyBackedBytes>,
    holdout: Vec<PyBackedBytes>,
    catalog: &str,
    penalty: &str,
    objective: &str,
    select_by: Option<&str>,
    sequence_length: usize,
    max_steps: usize,
    ratio: f64,
    target_active: f64,
    patience: Option<usize>,
    optimizer: &str,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    let penalty = match penalty {
        "l1" => Penalty::L1,
        "group_l1" => Penalty::GroupL1,
        "cost_group_l1" => Penalty::CostGroupL1,
        _ => {
            return Err(value_error(format!(
                "unknown path penalty {penalty:?}: expected \"l1\", \"group_l1\" or \"cost_group_l1\""
            )));
        }
    };
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(value_error(format!(
            "ratio must be in (0, 1), found {ratio}"
        )));
    }
    if !(target_active > 0.0 && target_active <= 1.0) {
        return Err(value_error(format!(
            "target_active must be in (0, 1], found {target_active}"
        )));
    }
    if max_steps == 0 || sequence_length == 0 {
        return Err(value_error(
            "max_steps and sequence_length must be at least 1",
        ));
    }
    let likelihood = likelihood_of(objective)?;
    let select_by = match select_by {
        Some(d) => decoder_of(d)?,
        None => seeker_experiments::training::default_selection(likelihood),
    };
    let layout = layout_of(catalog)?;
    let optimizer = optimizer_of(optimizer)?;
    let train = recordings_of(&train, "path training data")?;
    let holdout = recordings_of(&holdout, "path hold-out data")?;
    let selected = py.detach(|| {
        let data = TrainingSet::new(layout, &train)?;
        let held = Holdout::new(&data, &holdout)?;
        let setup = Setup {
            penalty,
            likelihood,
            select_by,
            criterion: seeker_crf::metrics::Criterion::Error,
            sequence_length,
            path: PathOptions {
                max_steps,
                ratio,
                target_active,
                optimizer,
                patience,
                ..PathOptions::new(data.table.frames)
            },
        };
        select_on_path(&data, &held, &setup, "seeker.path (Python)", &mut |_| {})
    });
    let selected = selected.map_err(chain_error)?;
    let json = serde_json::to_string(&selected.path).map_err(value_error)?;
    Ok((PyBytes::new(py, &file::to_bytes(&selected.model)), json))
}

/// Writes a model file (`seeker train --out`'s format), checked first.
#[pyfunction]
fn save(model: &[u8], path: PathBuf) -> PyResult<()> {
    let model = model_of(model)?;
    file::save(&model, &path).map_err(|e| PyOSError::new_err(e.to_string()))
}

/// A model file's bytes, checked against this build's catalog.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyBytes>> {
    let model = file::load(&path).map_err(|e| match e {
        file::ModelFileError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => value_error(e),
    })?;
    model.check().map_err(value_error)?;
    Ok(PyBytes::new(py, &file::to_bytes(&model)))
}

/// What a model is: kind, catalog, weights, the names of its features, how it was trained.
#[pyfunction]
fn describe(model: &[u8]) -> PyResult<String> {
    let model = model_of(model)?;
    let json = match &model {
        Recognizer::Paper(m) => {
            let space = m.space();
            serde_json::json!({
                "kind": model.kind(),
                "catalog": m.layout.name(),
                "weights": m.weights,
                "feature_names": (0..space.num_features()).map(|j| space.feature_name(j)).collect::<Vec<_>>(),
                "active_features": m.active_features(),
                "observation_functions": m.plan().len(),
                "training": m.training,
            })
        }
        Recognizer::Agent(m) => serde_json::json!({
            "kind": model.kind(),
            "catalog": m.catalog().to_string(),
            "space": if m.selection.is_some() { "generated" } else { "catalog" },
            "weights": m.weights,
            "names": (0..m.weights.len()).map(|k| m.weight_name(k)).collect::<Vec<_>>(),
            "active_features": model.active_features(),
            "training": model.training(),
        }),
    };
    Ok(json.to_string())
}

#[pymodule]
fn _seeker(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(layout, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_soccer, m)?)?;
    m.add_function(wrap_pyfunction!(activity_layout, m)?)?;
    m.add_function(wrap_pyfunction!(import_tracks, m)?)?;
    m.add_function(wrap_pyfunction!(features, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(fit_agent, m)?)?;
    m.add_function(wrap_pyfunction!(fit_agent_space, m)?)?;
    m.add_function(wrap_pyfunction!(agent_path, m)?)?;
    m.add_function(wrap_pyfunction!(decode, m)?)?;
    m.add_function(wrap_pyfunction!(marginals, m)?)?;
    m.add_function(wrap_pyfunction!(path, m)?)?;
    m.add_function(wrap_pyfunction!(save, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    Ok(())
}
