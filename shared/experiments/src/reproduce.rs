//! The paper's experiments end to end: the six datasets, the ℓ1 path with hold-out selection, ℓ2
//! over the same λ grid, the unregularized fit, Tables I–III (`tables`), Figures 2 and 3, and
//! the online and fixed-lag errors.

mod tables;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::Progress;
use crate::figures;
use serde::Serialize;

use seeker_crf::optim::Termination;
use seeker_crf::path::{L2Step, PathOptions};
use seeker_crf::{
    CrfModel, Decoder, L1Optimizer, Likelihood, Objective, Regularizer, TrainingInfo, decode,
    error_rate, file, fit,
};
use seeker_features::Layout;
use seeker_frames::TrackFrame;
use seeker_frontend::dataset::{self, DatasetSummary};
use seeker_frontend::{SourceConfig, SourceKind};

use crate::training::{
    Holdout, Penalty, Recordings, Setup, TrainingSet, l2_on_grid, select_on_path,
};

/// The seeds of the six datasets: (train, hold-out, test).
pub const SEEDS: [(SourceKind, [u64; 3]); 2] = [
    (SourceKind::Sim, [101, 102, 103]),
    (SourceKind::Vision, [201, 202, 203]),
];

/// Fixed lags whose error is reported (frames; 60 = one second).
pub const LAGS: [usize; 9] = [0, 1, 2, 5, 10, 20, 30, 60, 120];

#[derive(Debug, Clone)]
pub struct Options {
    pub out: PathBuf,
    /// Frames per dataset (36,000 = the paper's ten minutes).
    pub frames: u64,
    /// Most λ values on each path.
    pub path_steps: usize,
    pub optimizer: L1Optimizer,
}

impl Options {
    pub fn full(out: PathBuf) -> Self {
        Self {
            out,
            frames: 36_000,
            path_steps: 150,
            optimizer: L1Optimizer::Pcg,
        }
    }

    /// The smoke test: two minutes of data, 30 λ values.
    pub fn quick(out: PathBuf) -> Self {
        Self {
            frames: 7_200,
            path_steps: 30,
            ..Self::full(out)
        }
    }
}

/// One source's three recordings and what is computed on them.
struct Source {
    kind: SourceKind,
    train: TrainingSet,
    holdout: Holdout,
    test_frames: Vec<TrackFrame>,
}

impl Source {
    /// The paper's setting: the joint likelihood, 1000-frame sequences, λ* by Viterbi.
    fn setup(&self, opts: &Options) -> Setup {
        let mut path = PathOptions::new(self.train.table.frames);
        path.max_steps = opts.path_steps;
        path.optimizer = opts.optimizer;
        Setup {
            penalty: Penalty::L1,
            likelihood: Likelihood::Joint,
            select_by: Decoder::Viterbi,
            criterion: seeker_crf::metrics::Criterion::Error,
            sequence_length: SEQUENCE_LENGTH,
            path,
        }
    }

    fn objective(&self) -> Objective<'_> {
        self.train.objective(SEQUENCE_LENGTH, Likelihood::Joint)
    }

    fn model(&self, weights: Vec<f64>, how: How) -> CrfModel {
        let How {
            regularizer,
            optimizer,
            iterations,
            objective,
            seconds,
            note,
        } = how;
        self.train.model(
            weights,
            TrainingInfo {
                regularizer: regularizer.name().to_string(),
                lambda: regularizer.lambda(),
                optimizer: optimizer.to_string(),
                iterations,
                evaluations: 0,
                objective,
                seconds,
                data_sha256: self.train.sha256.clone(),
                frames: self.train.table.frames,
                sequence_length: SEQUENCE_LENGTH,
                note: note.to_string(),
                likelihood: Likelihood::Joint.name().to_string(),
            },
        )
    }
}

/// Frames per training sequence in the paper's setting.
const SEQUENCE_LENGTH: usize = 1000;

/// How a model of the experiments was made.
struct How<'a> {
    regularizer: Regularizer,
    optimizer: &'a str,
    iterations: usize,
    objective: f64,
    seconds: f64,
    note: &'a str,
}

/// A model's test errors.
#[derive(Debug, Clone, Serialize)]
pub struct Errors {
    /// Viterbi over the test recording (the paper's figure).
    pub offline: f64,
    /// The causal filter (what the live classifier says).
    pub online: f64,
}

fn errors(model: &CrfModel, frames: &[TrackFrame]) -> Result<Errors> {
    let truth: Vec<u8> = frames.iter().map(|f| f.header.truth_label).collect();
    Ok(Errors {
        offline: error_rate(&decode(model, frames, Decoder::Viterbi)?, &truth),
        online: error_rate(&decode(model, frames, Decoder::Filter)?, &truth),
    })
}

/// One fitted model of Table I.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    pub active_features: usize,
    pub lambda: f64,
    pub test: Errors,
    pub iterations: usize,
    pub seconds: f64,
}

/// Everything a run measured; `tables.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Results {
    pub frames_per_dataset: u64,
    pub seeds: BTreeMap<String, [u64; 3]>,
    pub datasets: BTreeMap<String, DatasetSummary>,
    pub total_features: usize,
    /// Per source: "none", "l1", "l2".
    pub table_i: BTreeMap<String, BTreeMap<String, Fitted>>,
    /// (training source, test source) → the ℓ1 model's errors.
    pub table_ii: Vec<(String, String, Errors)>,
    /// (selection source, retraining source, regularizer) → errors and features.
    pub table_iii: Vec<TableIiiRow>,
    /// Per source: (lag in frames, test error of the ℓ1 model).
    pub lag_errors: BTreeMap<String, Vec<(usize, f64)>>,
    /// Per source: the ℓ1 path summary.
    pub paths: BTreeMap<String, PathSummary>,
    pub seconds: f64,
    pub paper: serde_json::Value,
}

#[derive(Debug, Clone, Serialize)]
pub struct TableIiiRow {
    pub selection: String,
    pub retraining: String,
    pub regularizer: String,
    pub features: usize,
    pub lambda: f64,
    pub test: Errors,
}

#[derive(Debug, Clone, Serialize)]
pub struct PathSummary {
    pub steps: usize,
    pub lambda_max: f64,
    pub best_step: usize,
    pub best_lambda: f64,
    pub best_active: usize,
    pub best_holdout_error: f64,
    pub max_active: usize,
    pub seconds: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub l2_best_lambda: f64,
    pub l2_best_holdout_error: f64,
    pub l2_seconds: f64,
}

fn name(kind: SourceKind) -> &'static str {
    kind.name()
}

fn load_source(
    kind: SourceKind,
    seeds: [u64; 3],
    opts: &Options,
    datasets: &mut BTreeMap<String, DatasetSummary>,
    progress: &mut dyn Progress,
) -> Result<Source> {
    let cfg = SourceConfig::new(kind);
    let data_dir = opts.out.join("data");
    std::fs::create_dir_all(&data_dir)
        .with_context(|| format!("cannot create {}", data_dir.display()))?;
    let mut frames: Vec<Vec<TrackFrame>> = Vec::new();
    let mut sha = Vec::new();
    for (split, seed) in ["train", "holdout", "test"].iter().zip(seeds) {
        let (f, summary) = dataset::generate(&cfg, seed, opts.frames).context("dataset")?;
        let path = data_dir.join(format!("{}-{split}.mcap", name(kind)));
        let meta = BTreeMap::from([
            ("kind".to_string(), "dataset".to_string()),
            ("source".to_string(), name(kind).to_string()),
            ("seed".to_string(), seed.to_string()),
            ("frames".to_string(), opts.frames.to_string()),
            ("config".to_string(), serde_json::to_string(&cfg)?),
        ]);
        seeker_record::write_frames(&path, &meta, &f)?;
        sha.push(file::sha256_file(&path)?);
        datasets.insert(format!("{}-{split}", name(kind)), summary);
        progress.step(&format!("{} {split} (seed {seed})", name(kind)));
        frames.push(f);
    }
    let test_frames = frames.pop().expect("three splits");
    let holdout_frames = frames.pop().expect("three splits");
    let train_frames = frames.pop().expect("three splits");
    let one = |frames: Vec<TrackFrame>, split: &str, sha: &String| Recordings {
        frames: vec![frames],
        names: vec![format!("{} {split}", name(kind))],
        ids: vec![sha.clone()],
    };
    let train = TrainingSet::new(Layout::Full, &one(train_frames, "train", &sha[0]))?;
    let holdout = Holdout::new(&train, &one(holdout_frames, "holdout", &sha[1]))?;
    Ok(Source {
        kind,
        train,
        holdout,
        test_frames,
    })
}

/// What one source's fits produced.
struct SourceFits {
    l1: CrfModel,
    l2: CrfModel,
    none: CrfModel,
    grid: Vec<f64>,
    path: seeker_crf::path::Path,
    l2_steps: Vec<L2Step>,
    l2_best: usize,
    l2_seconds: f64,
}

fn fit_source(s: &Source, opts: &Options, progress: &mut dyn Progress) -> Result<SourceFits> {
    let objective = s.objective();
    let live = s.train.live();
    let setup = s.setup(opts);
    progress.phase(
        &format!("{}: ℓ1 path", name(s.kind)),
        opts.path_steps as u64,
    );
    let selected = select_on_path(&s.train, &s.holdout, &setup, "reproduce", &mut |step| {
        progress.step(&format!(
            "λ {:.4} · {} active · hold-out {:.2} %",
            step.lambda,
            step.active,
            100.0 * step.holdout_error
        ));
    })?;
    let n = s.train.space.num_features();
    let grid: Vec<f64> = selected.path.steps.iter().map(|s| s.lambda).collect();
    progress.phase(
        &format!("{}: ℓ2 over the grid", name(s.kind)),
        grid.len() as u64,
    );
    let began = Instant::now();
    let (l2_steps, l2_best, l2) = l2_on_grid(
        &s.train,
        &s.holdout,
        &setup,
        &grid,
        &live,
        "reproduce: ℓ2 best on hold-out",
        &mut |step| {
            progress.step(&format!(
                "λ {:.4} · hold-out {:.2} %",
                step.lambda,
                100.0 * step.holdout_error
            ));
        },
    );
    let l2_seconds = began.elapsed().as_secs_f64();
    progress.phase(&format!("{}: no regularization", name(s.kind)), 1);
    let zero = vec![0.0; n];
    let f = fit(
        &objective,
        Regularizer::None,
        L1Optimizer::Pcg,
        &zero,
        &live,
        &Termination::for_frames(s.train.table.frames),
    );
    progress.step(&format!("{} iterations", f.iterations));
    let none = s.model(
        f.weights,
        How {
            regularizer: Regularizer::None,
            optimizer: "lbfgs",
            iterations: f.iterations,
            objective: f.objective,
            seconds: f.seconds,
            note: "reproduce: no regularization",
        },
    );
    Ok(SourceFits {
        l1: selected.model,
        l2,
        none,
        grid,
        path: selected.path,
        l2_steps,
        l2_best,
        l2_seconds,
    })
}

/// Retrains on `target`'s data with only the features `selected` keeps: none, and ℓ2 with λ
/// from `grid` chosen on `target`'s hold-out data.
fn retrain(
    selected: &CrfModel,
    target: &Source,
    grid: &[f64],
    opts: &Options,
) -> Result<(CrfModel, CrfModel)> {
    let objective = target.objective();
    let free: Vec<bool> = selected
        .weights
        .iter()
        .zip(&target.train.live())
        .map(|(w, l)| *w != 0.0 && *l)
        .collect();
    let zero = vec![0.0; free.len()];
    let setup = target.setup(opts);
    let f = fit(
        &objective,
        Regularizer::None,
        L1Optimizer::Pcg,
        &zero,
        &free,
        &setup.path.termination,
    );
    let none = target.model(
        f.weights,
        How {
            regularizer: Regularizer::None,
            optimizer: "lbfgs",
            iterations: f.iterations,
            objective: f.objective,
            seconds: f.seconds,
            note: "reproduce: retrained on the ℓ1-selected features",
        },
    );
    let (_, _, l2) = l2_on_grid(
        &target.train,
        &target.holdout,
        &setup,
        grid,
        &free,
        "reproduce: ℓ2 retrained on the ℓ1-selected features",
        &mut |_| {},
    );
    Ok((none, l2))
}

/// Runs every experiment and writes `tables.md`, `tables.json`, the figures and the models
/// into `opts.out`.
pub fn reproduce(opts: &Options, progress: &mut dyn Progress) -> Result<Results> {
    let began = Instant::now();
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create {}", opts.out.display()))?;
    let mut datasets = BTreeMap::new();
    progress.phase("datasets", 6);
    let mut sources = Vec::new();
    for (kind, seeds) in SEEDS {
        sources.push(load_source(kind, seeds, opts, &mut datasets, progress)?);
    }
    let mut fits = Vec::new();
    for s in &sources {
        fits.push(fit_source(s, opts, progress)?);
    }
    let models_dir = opts.out.join("models");
    std::fs::create_dir_all(&models_dir)?;
    let mut table_i = BTreeMap::new();
    let mut lag_errors = BTreeMap::new();
    let mut paths = BTreeMap::new();
    progress.phase("evaluation", 6);
    for (s, f) in sources.iter().zip(&fits) {
        let mut row = BTreeMap::new();
        for (reg, model) in [("none", &f.none), ("l1", &f.l1), ("l2", &f.l2)] {
            file::save(
                model,
                &models_dir.join(format!("{}-{reg}.model", name(s.kind))),
            )?;
            row.insert(
                reg.to_string(),
                Fitted {
                    active_features: model.active_features(),
                    lambda: model.training.lambda,
                    test: errors(model, &s.test_frames)?,
                    iterations: model.training.iterations,
                    seconds: model.training.seconds,
                },
            );
            progress.step(&format!("{} {reg}", name(s.kind)));
        }
        table_i.insert(name(s.kind).to_string(), row);
        let truth: Vec<u8> = s.test_frames.iter().map(|f| f.header.truth_label).collect();
        let lags = LAGS
            .iter()
            .map(|&lag| {
                let decoder = if lag == 0 {
                    Decoder::Filter
                } else {
                    Decoder::Lag(lag)
                };
                Ok((
                    lag,
                    error_rate(&decode(&f.l1, &s.test_frames, decoder)?, &truth),
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        lag_errors.insert(name(s.kind).to_string(), lags);
        let p = &f.path;
        let b = &p.steps[p.best];
        paths.insert(
            name(s.kind).to_string(),
            PathSummary {
                steps: p.steps.len(),
                lambda_max: p.lambda_max,
                best_step: b.step,
                best_lambda: b.lambda,
                best_active: b.active,
                best_holdout_error: b.holdout_error,
                max_active: p.steps.iter().map(|s| s.active).max().unwrap_or(0),
                seconds: p.seconds,
                iterations: p.steps.iter().map(|s| s.iterations).sum(),
                evaluations: p.steps.iter().map(|s| s.evaluations).sum(),
                l2_best_lambda: f.l2_steps[f.l2_best].lambda,
                l2_best_holdout_error: f.l2_steps[f.l2_best].holdout_error,
                l2_seconds: f.l2_seconds,
            },
        );
    }
    // Table II: the ℓ1 model of one source on the other's test data.
    let mut table_ii = Vec::new();
    for (a, fa) in sources.iter().zip(&fits) {
        for b in &sources {
            table_ii.push((
                name(a.kind).to_string(),
                name(b.kind).to_string(),
                errors(&fa.l1, &b.test_frames)?,
            ));
        }
    }
    // Table III: retrain on only the features the ℓ1 path selected on one source.
    progress.phase("retraining on the selected features", 4);
    let mut table_iii = Vec::new();
    for (a, fa) in sources.iter().zip(&fits) {
        for (b, fb) in sources.iter().zip(&fits) {
            let (none, l2) = retrain(&fa.l1, b, &fb.grid, opts)?;
            for (reg, model) in [("none", &none), ("l2", &l2)] {
                table_iii.push(TableIiiRow {
                    selection: name(a.kind).to_string(),
                    retraining: name(b.kind).to_string(),
                    regularizer: reg.to_string(),
                    features: model.active_features(),
                    lambda: model.training.lambda,
                    test: errors(model, &b.test_frames)?,
                });
            }
            progress.step(&format!(
                "selected on {}, retrained on {}",
                name(a.kind),
                name(b.kind)
            ));
        }
    }
    progress.phase("figures", 4);
    for (s, f) in sources.iter().zip(&fits) {
        let unregularized_l1: f64 = f.none.l1_norm();
        figures::path_weights(
            &opts.out.join(format!("figure2-{}", name(s.kind))),
            &f.path,
            unregularized_l1,
            &s.train.space,
            name(s.kind),
        )?;
        progress.step(&format!("Figure 2 ({})", name(s.kind)));
        figures::holdout_error(
            &opts.out.join(format!("figure3-{}", name(s.kind))),
            &f.path,
            s.train.space.num_features(),
            name(s.kind),
        )?;
        progress.step(&format!("Figure 3 ({})", name(s.kind)));
        // The paths themselves, for anyone who wants to plot them again.
        std::fs::write(
            opts.out.join(format!("path-{}.json", name(s.kind))),
            serde_json::to_string(&f.path)?,
        )?;
    }
    let results = Results {
        frames_per_dataset: opts.frames,
        seeds: SEEDS
            .iter()
            .map(|(k, s)| (name(*k).to_string(), *s))
            .collect(),
        datasets,
        total_features: sources[0].train.space.num_features(),
        table_i,
        table_ii,
        table_iii,
        lag_errors,
        paths,
        seconds: began.elapsed().as_secs_f64(),
        paper: tables::paper_json(),
    };
    std::fs::write(
        opts.out.join("tables.json"),
        serde_json::to_string_pretty(&results)?,
    )?;
    std::fs::write(opts.out.join("tables.md"), tables::markdown(&results))?;
    Ok(results)
}

pub use tables::{PAPER_TABLE_I, PAPER_TABLE_II, PAPER_TABLE_III};
