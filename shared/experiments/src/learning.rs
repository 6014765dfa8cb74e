//! The learning curve: live and offline test error against the minutes of training game, for
//! both likelihoods (joint, filter) on both sources (sim, vision), and for both models: the
//! paper's parametrization (a weight per label per function) and the agent model (one weight
//! vector tied across agents, [`seeker_crf::agent`]). Every paper point is an ℓ1 path with λ*
//! chosen on hold-out data by the decoder its likelihood trains for; every agent point an ℓ2
//! grid chosen the same way. Both are tested on games no training saw.
//!
//! The training games are nested: the 30-minute set is the 10-minute set and two more games,
//! so the curve measures data and not a reshuffle of it.

mod figure;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use seeker_crf::agent::{AgentData, AgentDecoder, AgentModel, AgentObjective, WEIGHTS};
use seeker_crf::optim::Termination;
use seeker_crf::path::PathOptions;
use seeker_crf::{
    CrfModel, Decoder, L1Optimizer, Likelihood, Regularizer, TrainingInfo, decode, error_rate, file,
};
use seeker_features::Layout;
use seeker_features::agent_catalog::AgentCatalog;
use seeker_frames::TrackFrame;
use seeker_frontend::{SourceConfig, SourceKind, dataset};

use crate::Progress;
use crate::training::{
    Holdout, Penalty, Recordings, Setup, TrainingSet, default_selection, select_on_path,
};

mod agent;
use agent::agent_point;
pub use agent::{SelectedAgent, agent_error, fit_agent_at, select_agent_model, select_agent_on};

/// Seconds per game.
pub const GAME_SECONDS: u64 = 600;

/// Which parametrization a point trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// The paper's: a weight per label (robot) per observation function.
    Paper,
    /// Tied weights over features relative to each agent ([`seeker_crf::agent`]).
    Agent,
}

impl std::str::FromStr for Model {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(Model::Paper),
            "agent" => Ok(Model::Agent),
            other => Err(format!("expected paper or agent, found {other:?}")),
        }
    }
}

impl Model {
    pub fn name(self) -> &'static str {
        match self {
            Model::Paper => "paper",
            Model::Agent => "agent",
        }
    }
}

fn paper_only() -> Vec<Model> {
    vec![Model::Paper]
}

fn paper_name() -> String {
    Model::Paper.name().to_string()
}

/// The agent model's ℓ2 grid, per 36,000 training frames (λ grows with the data, as the
/// likelihood does).
pub const AGENT_L2_GRID: [f64; 5] = [0.01, 0.1, 1.0, 10.0, 100.0];

/// The curve's settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurveOptions {
    /// The parametrizations to train at every point.
    #[serde(default = "paper_only")]
    pub models: Vec<Model>,
    /// Minutes of training game at each point (multiples of the game length).
    pub minutes: Vec<u64>,
    pub sources: Vec<SourceKind>,
    pub likelihoods: Vec<Likelihood>,
    /// Seconds per game (the paper's datasets are 600).
    pub game_seconds: u64,
    /// Games of hold-out data and of test data.
    pub holdout_games: usize,
    pub test_games: usize,
    /// The path: λₖ₊₁ = ratio · λₖ, at most `steps`, stopping `patience` steps after the best.
    pub ratio: f64,
    pub steps: usize,
    pub patience: usize,
    /// A fit along the path stops when the objective falls by less than this fraction over
    /// 10 iterations (looser than a single fit's 1e-5: 18 games per fit are the cost).
    pub relative_decrease: f64,
    pub sequence_length: usize,
    /// The fixed lag reported beside the filter (frames).
    pub lag: usize,
}

impl CurveOptions {
    /// The committed curve: 10, 30, 60 and 180 minutes.
    pub fn full() -> Self {
        Self {
            models: vec![Model::Paper, Model::Agent],
            minutes: vec![10, 30, 60, 180],
            sources: vec![SourceKind::Sim, SourceKind::Vision],
            likelihoods: Likelihood::ALL.to_vec(),
            game_seconds: GAME_SECONDS,
            holdout_games: 1,
            test_games: 3,
            ratio: 0.7,
            steps: 40,
            patience: 4,
            relative_decrease: 1e-4,
            sequence_length: 1000,
            lag: 30,
        }
    }

    /// The smoke test: one-minute games, a short path.
    pub fn quick() -> Self {
        Self {
            minutes: vec![1, 2],
            game_seconds: 60,
            test_games: 1,
            steps: 12,
            patience: 3,
            ..Self::full()
        }
    }
}

/// The seeds: training games count up from these, hold-out and test games are their own.
pub(crate) fn seeds(kind: SourceKind) -> (u64, u64, u64) {
    match kind {
        SourceKind::Sim => (110_000, 120_000, 900_103),
        SourceKind::Vision => (210_000, 220_000, 900_203),
    }
}

/// One point of the curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Point {
    /// "paper" or "agent".
    #[serde(default = "paper_name")]
    pub model: String,
    pub source: String,
    pub likelihood: Likelihood,
    pub minutes: f64,
    pub games: usize,
    pub frames: usize,
    pub select_by: String,
    pub lambda: f64,
    pub path_steps: usize,
    pub active_features: usize,
    pub observation_functions: usize,
    pub holdout_error: f64,
    /// Test error of the causal filter: what the live classifier says.
    pub live: f64,
    /// At the fixed lag.
    pub lagged: f64,
    /// Viterbi over each test game.
    pub offline: f64,
    /// Wall time of the path, and its objective evaluations.
    pub seconds: f64,
    pub evaluations: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Curve {
    pub options: CurveOptions,
    pub points: Vec<Point>,
    pub seconds: f64,
}

/// `count` games from `first_seed` on, made in memory; each is identified by its seed.
pub(crate) fn games(
    kind: SourceKind,
    first_seed: u64,
    count: usize,
    game_seconds: u64,
) -> Result<Recordings> {
    let cfg = SourceConfig::new(kind);
    let mut out = Recordings {
        frames: Vec::new(),
        names: Vec::new(),
        ids: Vec::new(),
    };
    for seed in first_seed..first_seed + count as u64 {
        let (frames, _) =
            dataset::generate(&cfg, seed, cfg.frames_in(game_seconds as f64)).context("dataset")?;
        let id = format!("{} seed {seed} {game_seconds} s", kind.name());
        out.frames.push(frames);
        out.names.push(id.clone());
        out.ids.push(id);
    }
    Ok(out)
}

/// The first `count` of `games`.
fn first(games: &Recordings, count: usize) -> Recordings {
    Recordings {
        frames: games.frames[..count].to_vec(),
        names: games.names[..count].to_vec(),
        ids: games.ids[..count].to_vec(),
    }
}

fn test_errors(model: &CrfModel, tests: &[Vec<TrackFrame>], lag: usize) -> Result<[f64; 3]> {
    let mut out = [0.0; 3];
    let frames: usize = tests.iter().map(Vec::len).sum();
    for (k, decoder) in [Decoder::Filter, Decoder::Lag(lag), Decoder::Viterbi]
        .into_iter()
        .enumerate()
    {
        let mut wrong = 0.0;
        for game in tests {
            let truth: Vec<u8> = game.iter().map(|f| f.header.truth_label).collect();
            wrong += error_rate(&decode(model, game, decoder)?, &truth) * game.len() as f64;
        }
        out[k] = wrong / frames as f64;
    }
    Ok(out)
}

/// Runs the curve, writing `<out>/learning-curve.{json,md,png,svg}` and each point's model
/// under `<out>/learning-curve-models/`.
pub fn learning_curve(
    opts: &CurveOptions,
    out: &Path,
    progress: &mut dyn Progress,
) -> Result<Curve> {
    let began = Instant::now();
    if let Some(m) = opts
        .minutes
        .iter()
        .find(|&&m| m == 0 || (m * 60) % opts.game_seconds != 0)
    {
        bail!(
            "the learning curve trains on whole {} s games: expected minutes that are a multiple of {}, found {m}",
            opts.game_seconds,
            opts.game_seconds as f64 / 60.0
        );
    }
    let models = out.join("learning-curve-models");
    std::fs::create_dir_all(&models)
        .with_context(|| format!("cannot create {}", models.display()))?;
    let mut points = Vec::new();
    for &kind in &opts.sources {
        let (train_seed, holdout_seed, test_seed) = seeds(kind);
        let most = opts
            .minutes
            .iter()
            .map(|&m| (m * 60 / opts.game_seconds) as usize)
            .max()
            .unwrap_or(1);
        progress.phase(&format!("{}: games", kind.name()), 3);
        let train_games = games(kind, train_seed, most, opts.game_seconds)?;
        progress.step("training games");
        let holdout_games = games(kind, holdout_seed, opts.holdout_games, opts.game_seconds)?;
        progress.step("hold-out games");
        let test_games = games(kind, test_seed, opts.test_games, opts.game_seconds)?;
        progress.step("test games");
        for &minutes in &opts.minutes {
            let count = (minutes * 60 / opts.game_seconds) as usize;
            if opts.models.contains(&Model::Agent) {
                for &likelihood in &opts.likelihoods {
                    progress.phase(
                        &format!(
                            "{} · {minutes} min · {likelihood} · agent model",
                            kind.name()
                        ),
                        AGENT_L2_GRID.len() as u64,
                    );
                    let (point, model) = agent_point(
                        kind,
                        likelihood,
                        minutes,
                        &first(&train_games, count),
                        &holdout_games,
                        &test_games,
                        opts,
                        progress,
                    )?;
                    let path = models.join(format!(
                        "{}-{minutes}min-{likelihood}-agent.json",
                        kind.name()
                    ));
                    std::fs::write(&path, serde_json::to_string_pretty(&model)?)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    points.push(point);
                }
            }
            if !opts.models.contains(&Model::Paper) {
                continue;
            }
            let train = TrainingSet::new(Layout::Full, &first(&train_games, count))?;
            let holdout = Holdout::new(&train, &holdout_games)?;
            for &likelihood in &opts.likelihoods {
                let mut path = PathOptions::new(train.table.frames);
                path.max_steps = opts.steps;
                path.ratio = opts.ratio;
                path.patience = Some(opts.patience);
                path.termination.relative_decrease = opts.relative_decrease;
                let setup = Setup {
                    penalty: Penalty::L1,
                    likelihood,
                    select_by: default_selection(likelihood),
                    criterion: seeker_crf::metrics::Criterion::Error,
                    sequence_length: opts.sequence_length,
                    path,
                };
                progress.phase(
                    &format!("{} · {minutes} min · {likelihood}", kind.name()),
                    opts.steps as u64,
                );
                let selected =
                    select_on_path(&train, &holdout, &setup, "learning curve", &mut |s| {
                        progress.step(&format!(
                            "λ {:.3} · {} active · hold-out {:.2} %",
                            s.lambda,
                            s.active,
                            100.0 * s.holdout_error
                        ));
                    })?;
                let [live, lagged, offline] =
                    test_errors(&selected.model, &test_games.frames, opts.lag)?;
                let best = selected.best();
                file::save(
                    &selected.model,
                    &models.join(format!("{}-{minutes}min-{likelihood}.model", kind.name())),
                )?;
                points.push(Point {
                    model: paper_name(),
                    source: kind.name().to_string(),
                    likelihood,
                    minutes: minutes as f64,
                    games: count,
                    frames: train.table.frames,
                    select_by: setup.select_by.name(),
                    lambda: best.lambda,
                    path_steps: selected.path.steps.len(),
                    active_features: best.active,
                    observation_functions: selected.model.used_observations().len(),
                    holdout_error: best.holdout_error,
                    live,
                    lagged,
                    offline,
                    seconds: selected.path.seconds,
                    evaluations: selected.path.steps.iter().map(|s| s.evaluations).sum(),
                });
            }
        }
    }
    let curve = Curve {
        options: opts.clone(),
        points,
        seconds: began.elapsed().as_secs_f64(),
    };
    write(&curve, out)?;
    Ok(curve)
}

/// Writes the table and figure again from a curve's JSON (`<out>/learning-curve.json`).
pub fn redraw(out: &Path) -> Result<Curve> {
    let loaded: Curve = crate::read_json(out, "learning-curve", "a learning curve")?;
    write(&loaded, out)?;
    Ok(loaded)
}

fn write(curve: &Curve, out: &Path) -> Result<()> {
    crate::write_result(
        out,
        "learning-curve",
        curve,
        markdown(curve),
        figure::learning_curve,
    )
}

/// The curve as a markdown table, one row per point.
pub fn markdown(curve: &Curve) -> String {
    let o = &curve.options;
    let mut s = format!(
        "# Learning curve\n\nTest error (% of frames) against minutes of training game. A *paper* row is the paper's parametrization (a weight per robot per function); an *agent* row the agent model (one weight vector over features relative to each robot, tied across robots: {} weights), fitted along an ℓ2 grid of λ = {:?} per 36,000 frames and chosen like the paper's. Each paper row is an ℓ1 path \
         (λₖ₊₁ = {} λₖ, stopped {} steps after the best, each fit to a relative decrease of {:e}) with λ* chosen on {} hold-out game(s) by the decoder \
         the likelihood trains for; the test set is {} game(s) of {} s no training saw. \
         *Live* is the causal filter, what the live classifier says; *lag {}* answers {} frames late; \
         *offline* is Viterbi over each whole game. Made by `seeker learning-curve --out results` in {:.0} s.\n\n",
        seeker_crf::agent::WEIGHTS,
        AGENT_L2_GRID,
        o.ratio,
        o.patience,
        o.relative_decrease,
        o.holdout_games,
        o.test_games,
        o.game_seconds,
        o.lag,
        o.lag,
        curve.seconds
    );
    s.push_str(&format!(
        "| model | source | likelihood | minutes | frames | λ* | features | functions | live | lag {} | offline | path s |\n",
        o.lag
    ));
    s.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    let mut by_source: BTreeMap<(&str, &str), Vec<&Point>> = BTreeMap::new();
    for p in &curve.points {
        by_source
            .entry((&p.source, p.model.as_str()))
            .or_default()
            .push(p);
    }
    for points in by_source.values() {
        let mut points = points.clone();
        points.sort_by(|a, b| {
            (a.likelihood.name(), a.minutes)
                .partial_cmp(&(b.likelihood.name(), b.minutes))
                .expect("finite minutes")
        });
        for p in points {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.2} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0} |\n",
                p.model,
                p.source,
                p.likelihood,
                p.minutes,
                p.frames,
                p.lambda,
                p.active_features,
                p.observation_functions,
                100.0 * p.live,
                100.0 * p.lagged,
                100.0 * p.offline,
                p.seconds
            ));
        }
    }
    s
}
