//! Across team sizes: the agent model's live error on tag games of N robots, trained on games
//! of that N, on the paper's three robots, and on a mix of sizes. One model file labels games
//! of any N, so each trained model is tested on every size.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use seeker_crf::Likelihood;
use seeker_crf::agent::AgentDecoder;
use seeker_frames::TrackFrame;
use seeker_frontend::{SourceConfig, SourceKind, dataset};

use crate::Progress;
use crate::learning::{agent_error, select_agent_model};

/// The experiment's settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TeamsOptions {
    /// Team sizes tested (and trained on).
    pub sizes: Vec<usize>,
    /// Minutes of training game per model.
    pub minutes: Vec<u64>,
    pub game_seconds: u64,
    pub test_games: usize,
    pub source: SourceKind,
    pub likelihood: Likelihood,
    pub sequence_length: usize,
    pub relative_decrease: f64,
}

impl TeamsOptions {
    /// The committed table: 3, 6, 11 and 22 robots, 30 and 60 minutes, on `vision`.
    pub fn full() -> Self {
        Self {
            sizes: vec![3, 6, 11, 22],
            minutes: vec![30, 60],
            game_seconds: 600,
            test_games: 2,
            source: SourceKind::Vision,
            likelihood: Likelihood::Filter,
            sequence_length: 1000,
            relative_decrease: 1e-4,
        }
    }

    /// The smoke test: one-minute games, two sizes.
    pub fn quick() -> Self {
        Self {
            sizes: vec![3, 6],
            minutes: vec![2],
            game_seconds: 60,
            test_games: 1,
            ..Self::full()
        }
    }
}

/// What a model was trained on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainedOn {
    /// Games of one size.
    Size(usize),
    /// Games cycling through every size of the table.
    Mixed,
}

impl TrainedOn {
    fn name(&self) -> String {
        match self {
            TrainedOn::Size(n) => format!("{n} robots"),
            TrainedOn::Mixed => "mixed sizes".into(),
        }
    }
}

/// One trained model, tested on every size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TeamsRow {
    pub trained_on: TrainedOn,
    pub minutes: u64,
    pub frames: usize,
    pub lambda: f64,
    /// Live (filter) test error on games of each size, in `sizes` order.
    pub live: Vec<f64>,
    pub seconds: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Teams {
    pub options: TeamsOptions,
    pub rows: Vec<TeamsRow>,
    pub seconds: f64,
}

/// Seeds: the games of a size count up from their own base, so no two sizes share a game
/// (and the 3-robot games are not the learning curve's).
fn seed(role: u64, robots: usize, k: usize) -> u64 {
    500_000 + role * 100_000 + robots as u64 * 1_000 + k as u64
}

fn game(opts: &TeamsOptions, robots: usize, seed: u64) -> Result<Vec<TrackFrame>> {
    let cfg = SourceConfig::new(opts.source).with_robots(robots);
    Ok(
        dataset::generate(&cfg, seed, cfg.frames_in(opts.game_seconds as f64))
            .context("dataset")?
            .0,
    )
}

/// The sizes of the training games of `trained_on`, `count` of them.
fn training_sizes(trained_on: &TrainedOn, sizes: &[usize], count: usize) -> Vec<usize> {
    match trained_on {
        TrainedOn::Size(n) => vec![*n; count],
        TrainedOn::Mixed => (0..count).map(|k| sizes[k % sizes.len()]).collect(),
    }
}

/// Runs the table, writing `<out>/teams.{json,md}`.
pub fn teams(opts: &TeamsOptions, out: &Path, progress: &mut dyn Progress) -> Result<Teams> {
    let began = Instant::now();
    if opts.sizes.is_empty() || opts.minutes.is_empty() {
        bail!("the table needs at least one team size and one training length");
    }
    if let Some(m) = opts
        .minutes
        .iter()
        .find(|&&m| m == 0 || (m * 60) % opts.game_seconds != 0)
    {
        bail!(
            "the table trains on whole {} s games: expected minutes that are a multiple of {}, found {m}",
            opts.game_seconds,
            opts.game_seconds as f64 / 60.0
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    progress.phase("test games", opts.sizes.len() as u64);
    let mut tests = Vec::new();
    for &n in &opts.sizes {
        let games = (0..opts.test_games)
            .map(|k| game(opts, n, seed(2, n, k)))
            .collect::<Result<Vec<_>>>()?;
        tests.push(games);
        progress.step(&format!("{n} robots"));
    }
    let mut trained_on: Vec<TrainedOn> = opts.sizes.iter().map(|&n| TrainedOn::Size(n)).collect();
    trained_on.push(TrainedOn::Mixed);
    let mut rows = Vec::new();
    for &minutes in &opts.minutes {
        let count = (minutes * 60 / opts.game_seconds) as usize;
        for on in &trained_on {
            let fit_began = Instant::now();
            let sizes = training_sizes(on, &opts.sizes, count);
            let train = sizes
                .iter()
                .enumerate()
                .map(|(k, &n)| game(opts, n, seed(0, n, k)))
                .collect::<Result<Vec<_>>>()?;
            // One hold-out game of every size the training saw.
            let mut seen = sizes.clone();
            seen.sort_unstable();
            seen.dedup();
            let holdout = seen
                .iter()
                .map(|&n| game(opts, n, seed(1, n, 0)))
                .collect::<Result<Vec<_>>>()?;
            progress.phase(
                &format!("{minutes} min · trained on {}", on.name()),
                crate::learning::AGENT_L2_GRID.len() as u64,
            );
            let games: Vec<&[TrackFrame]> = train.iter().map(Vec::as_slice).collect();
            let selected = select_agent_model(
                seeker_features::agent_catalog::AgentCatalog::Tag,
                &games,
                &holdout,
                opts.likelihood,
                opts.sequence_length,
                opts.relative_decrease,
                &format!("teams: {minutes} min on {}", on.name()),
                progress,
            )?;
            let live = tests
                .iter()
                .map(|games| agent_error(&selected.model, games, AgentDecoder::Filter))
                .collect();
            rows.push(TeamsRow {
                trained_on: on.clone(),
                minutes,
                frames: selected.frames,
                lambda: selected.lambda,
                live,
                seconds: fit_began.elapsed().as_secs_f64(),
            });
        }
    }
    let table = Teams {
        options: opts.clone(),
        rows,
        seconds: began.elapsed().as_secs_f64(),
    };
    std::fs::write(
        out.join("teams.json"),
        serde_json::to_string_pretty(&table)?,
    )?;
    std::fs::write(out.join("teams.md"), markdown(&table))?;
    Ok(table)
}

/// The table: one row per trained model, one column per tested size.
pub fn markdown(t: &Teams) -> String {
    let o = &t.options;
    let mut s = format!(
        "# The agent model across team sizes\n\nLive (causal filter) test error, % of frames, on {} `{}` tag game(s) of {} s per size \
         (one seeker among N robots, on a field grown to the paper's area per robot). Each row is one agent model ({} likelihood, \
         ℓ2 with λ* on one hold-out game of each size it trained on), tested on every size. *Mixed* trains on games cycling \
         through the sizes. Made by `seeker teams` in {:.0} s.\n\n",
        o.test_games,
        o.source.name(),
        o.game_seconds,
        o.likelihood,
        t.seconds
    );
    s.push_str("| trained on | minutes | frames | λ* |");
    for n in &o.sizes {
        s.push_str(&format!(" N = {n} |"));
    }
    s.push_str(" fit s |\n|---|---:|---:|---:|");
    for _ in &o.sizes {
        s.push_str("---:|");
    }
    s.push_str("---:|\n");
    for r in &t.rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.2} |",
            r.trained_on.name(),
            r.minutes,
            r.frames,
            r.lambda
        ));
        for e in &r.live {
            s.push_str(&format!(" {:.2} |", 100.0 * e));
        }
        s.push_str(&format!(" {:.0} |\n", r.seconds));
    }
    s
}
