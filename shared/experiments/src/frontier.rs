//! The cost–error front: for each source, catalog (paper, extended), likelihood (joint,
//! filter) and penalty (ℓ1, group-ℓ1, cost-weighted group-ℓ1), a path with hold-out
//! selection; every step of every path is a model with a measured cost per frame (the
//! committed cost table, shared parts charged once) and a test error by the filter (live),
//! a fixed lag and Viterbi, on games no training saw.

mod figure;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use seeker_crf::path::PathOptions;
use seeker_crf::{Decoder, Likelihood, TrainingInfo, file};
use seeker_features::{CostTable, FeatureSpace, Layout};
use seeker_frontend::SourceKind;

use crate::Progress;
use crate::learning::{games, seeds};
use crate::training::{Holdout, Penalty, Setup, TrainingSet, default_selection, select_on_path};

/// The front's settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrontOptions {
    pub sources: Vec<SourceKind>,
    pub layouts: Vec<Layout>,
    pub likelihoods: Vec<Likelihood>,
    pub penalties: Vec<Penalty>,
    /// Training games (nested from the learning curve's first seed) and their length.
    pub train_games: usize,
    pub game_seconds: u64,
    pub holdout_games: usize,
    pub test_games: usize,
    pub ratio: f64,
    pub steps: usize,
    pub patience: usize,
    pub relative_decrease: f64,
    /// Iterations of one fit at most: 24 paths are the cost.
    pub max_iterations: usize,
    pub sequence_length: usize,
    pub lag: usize,
}

impl FrontOptions {
    /// The committed front: 30 minutes of training game per source.
    pub fn full() -> Self {
        Self {
            sources: vec![SourceKind::Sim, SourceKind::Vision],
            layouts: vec![Layout::Full, Layout::Extended],
            likelihoods: Likelihood::ALL.to_vec(),
            penalties: Penalty::ALL.to_vec(),
            train_games: 3,
            game_seconds: 600,
            holdout_games: 1,
            test_games: 3,
            ratio: 0.8,
            steps: 40,
            patience: 5,
            relative_decrease: 1e-4,
            max_iterations: 1000,
            sequence_length: 1000,
            lag: 30,
        }
    }

    /// The smoke test: one-minute games, short paths.
    pub fn quick() -> Self {
        Self {
            sources: vec![SourceKind::Vision],
            train_games: 1,
            game_seconds: 60,
            test_games: 1,
            ratio: 0.6,
            steps: 6,
            patience: 2,
            ..Self::full()
        }
    }
}

/// One model on a path: its cost and errors.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrontPoint {
    pub step: usize,
    pub lambda: f64,
    pub features: usize,
    pub functions: usize,
    /// Per frame, by the cost table: base + the parts the functions need + their own.
    pub instructions: f64,
    pub ns: f64,
    pub holdout_error: f64,
    pub live: f64,
    pub lagged: f64,
    pub offline: f64,
}

/// One path.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Run {
    pub source: String,
    pub catalog: String,
    pub likelihood: Likelihood,
    pub penalty: Penalty,
    pub frames: usize,
    pub select_by: String,
    /// Index of λ* (by hold-out error) in `points`.
    pub best: usize,
    pub points: Vec<FrontPoint>,
    pub seconds: f64,
    pub evaluations: usize,
}

impl Run {
    pub fn chosen(&self) -> &FrontPoint {
        &self.points[self.best]
    }

    pub fn label(&self) -> String {
        format!(
            "{} · {} · {}",
            self.catalog,
            self.likelihood,
            self.penalty.name()
        )
    }
}

/// A set of functions marked on the figure, such as the paper's full set.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reference {
    pub name: String,
    pub functions: usize,
    pub instructions: f64,
    pub ns: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Front {
    pub options: FrontOptions,
    pub cost_method: String,
    pub paper_full: Reference,
    pub runs: Vec<Run>,
    pub seconds: f64,
}

/// The catalog names the front uses.
pub fn catalog_name(layout: Layout) -> &'static str {
    match layout {
        Layout::Extended => "extended",
        _ => "paper",
    }
}

/// Runs every path, writing `<out>/front.{json,md,png,svg}` and each λ* model under
/// `<out>/front-models/`. With `replace`, `<out>/front.json` is kept and only the runs of
/// `opts`' penalties are run again and replaced (its other settings must be the same).
pub fn frontier(
    opts: &FrontOptions,
    out: &Path,
    replace: bool,
    progress: &mut dyn Progress,
) -> Result<Front> {
    let kept: Option<Front> = if replace {
        let old: Front = crate::read_json(out, "front", "a cost–error front")?;
        let same = |o: &FrontOptions| {
            let mut o = o.clone();
            o.penalties = opts.penalties.clone();
            serde_json::to_value(o).ok()
        };
        if same(&old.options) != same(opts) {
            anyhow::bail!(
                "{}: made with other settings than these; run the whole front again",
                out.join("front.json").display()
            );
        }
        Some(old)
    } else {
        None
    };
    let began = Instant::now();
    let costs = CostTable::committed()?;
    let paper = FeatureSpace::new(Layout::Full);
    let all: Vec<usize> = (0..paper.observations().len()).collect();
    let full_cost = costs.of_set(&paper, &all)?;
    let paper_full = Reference {
        name: "the paper's full set".into(),
        functions: all.len(),
        instructions: full_cost.total.instructions,
        ns: full_cost.total.ns,
    };
    let models = out.join("front-models");
    std::fs::create_dir_all(&models)
        .with_context(|| format!("cannot create {}", models.display()))?;
    let mut runs = Vec::new();
    for &kind in &opts.sources {
        let (train_seed, holdout_seed, test_seed) = seeds(kind);
        progress.phase(&format!("{}: games", kind.name()), 3);
        let train_games = games(kind, train_seed, opts.train_games, opts.game_seconds)?;
        progress.step("training games");
        let holdout_games = games(kind, holdout_seed, opts.holdout_games, opts.game_seconds)?;
        progress.step("hold-out games");
        let test_games = games(kind, test_seed, opts.test_games, opts.game_seconds)?;
        progress.step("test games");
        for &layout in &opts.layouts {
            let train = TrainingSet::new(layout, &train_games)?;
            let holdout = Holdout::new(&train, &holdout_games)?;
            // The test games, standardized as the training data, laid out once.
            let test = Holdout::new(&train, &test_games)?;
            let test_error = test.errors(&train);
            for &likelihood in &opts.likelihoods {
                for &penalty in &opts.penalties {
                    let mut path = PathOptions::new(train.table.frames);
                    path.max_steps = opts.steps;
                    path.ratio = opts.ratio;
                    path.patience = Some(opts.patience);
                    path.termination.relative_decrease = opts.relative_decrease;
                    path.termination.max_iterations = opts.max_iterations;
                    let setup = Setup {
                        penalty,
                        likelihood,
                        select_by: default_selection(likelihood),
                        criterion: seeker_crf::metrics::Criterion::Error,
                        sequence_length: opts.sequence_length,
                        path,
                    };
                    let name = format!(
                        "{}-{}-{}-{}",
                        kind.name(),
                        catalog_name(layout),
                        likelihood,
                        penalty.name()
                    );
                    progress.phase(&name, opts.steps as u64);
                    let selected = select_on_path(&train, &holdout, &setup, "front", &mut |s| {
                        progress.step(&format!(
                            "λ {:.3} · {} active · hold-out {:.2} %",
                            s.lambda,
                            s.active,
                            100.0 * s.holdout_error
                        ));
                    })?;
                    file::save(&selected.model, &models.join(format!("{name}.model")))?;
                    let mut points = Vec::new();
                    for step in &selected.path.steps {
                        let weights = step.dense_weights(train.space.num_features());
                        let model = train.model(weights.clone(), TrainingInfo::default());
                        let used = model.used_observations();
                        let cost = costs.of_set(&train.space, &used)?;
                        points.push(FrontPoint {
                            step: step.step,
                            lambda: step.lambda,
                            features: step.active,
                            functions: used.len(),
                            instructions: cost.total.instructions,
                            ns: cost.total.ns,
                            holdout_error: step.holdout_error,
                            live: test_error(&weights, Decoder::Filter),
                            lagged: test_error(&weights, Decoder::Lag(opts.lag)),
                            offline: test_error(&weights, Decoder::Viterbi),
                        });
                    }
                    runs.push(Run {
                        source: kind.name().to_string(),
                        catalog: catalog_name(layout).to_string(),
                        likelihood,
                        penalty,
                        frames: train.table.frames,
                        select_by: setup.select_by.name(),
                        best: selected.path.best,
                        points,
                        seconds: selected.path.seconds,
                        evaluations: selected.path.steps.iter().map(|s| s.evaluations).sum(),
                    });
                }
            }
        }
    }
    let seconds = began.elapsed().as_secs_f64();
    let (options, runs, seconds) = match kept {
        None => (opts.clone(), runs, seconds),
        Some(old) => {
            let mut all: Vec<Run> = old
                .runs
                .into_iter()
                .filter(|r| !opts.penalties.contains(&r.penalty))
                .chain(runs)
                .collect();
            let order = |r: &Run| {
                (
                    old.options
                        .sources
                        .iter()
                        .position(|s| s.name() == r.source),
                    old.options
                        .layouts
                        .iter()
                        .position(|l| catalog_name(*l) == r.catalog),
                    old.options
                        .likelihoods
                        .iter()
                        .position(|l| *l == r.likelihood),
                    Penalty::ALL.iter().position(|p| *p == r.penalty),
                )
            };
            all.sort_by_key(order);
            (old.options, all, old.seconds + seconds)
        }
    };
    let front = Front {
        options,
        cost_method: costs.method.clone(),
        paper_full,
        runs,
        seconds,
    };
    write(&front, out)?;
    Ok(front)
}

/// Writes the table and figure again from `<out>/front.json`.
pub fn redraw(out: &Path) -> Result<Front> {
    let loaded: Front = crate::read_json(out, "front", "a cost–error front")?;
    write(&loaded, out)?;
    Ok(loaded)
}

fn write(front: &Front, out: &Path) -> Result<()> {
    crate::write_result(out, "front", front, markdown(front), figure::front)
}

/// The points of `source` no other point beats on both cost and live error, by cost.
pub fn pareto<'a>(front: &'a Front, source: &str) -> Vec<(&'a Run, &'a FrontPoint)> {
    let mut all: Vec<(&Run, &FrontPoint)> = front
        .runs
        .iter()
        .filter(|r| r.source == source)
        .flat_map(|r| r.points.iter().map(move |p| (r, p)))
        .collect();
    all.sort_by(|a, b| {
        a.1.instructions
            .total_cmp(&b.1.instructions)
            .then(a.1.live.total_cmp(&b.1.live))
    });
    let mut out: Vec<(&Run, &FrontPoint)> = Vec::new();
    for (r, p) in all {
        if out.last().is_none_or(|(_, q)| p.live < q.live) {
            out.push((r, p));
        }
    }
    out
}

/// The cheapest point of `source` within `margin` of the best live error on the front.
pub fn cheapest_within<'a>(
    front: &'a Front,
    source: &str,
    margin: f64,
) -> Option<(&'a Run, &'a FrontPoint)> {
    let points = pareto(front, source);
    let best = points
        .iter()
        .map(|(_, p)| p.live)
        .fold(f64::INFINITY, f64::min);
    points.into_iter().find(|(_, p)| p.live <= best + margin)
}

/// The front as markdown: each run's λ* point, then the cheap end of the front.
pub fn markdown(front: &Front) -> String {
    let o = &front.options;
    let full = front.paper_full.instructions;
    let mut s = format!(
        "# The cost–error front\n\nEvery row is a path (λₖ₊₁ = {} λₖ, stopped {} steps after the best) trained on {} game(s) of {} s \
         with λ* chosen on {} hold-out game(s) by the decoder the likelihood trains for, tested on {} game(s) no training saw. \
         Cost is per frame by the measured cost table (`shared/features/costs.json`, `benches/feature_costs.sh`): the feature \
         server's work, shared parts charged once. *×* is how many times cheaper than the paper's full set \
         ({} functions, {:.0} instructions, {:.0} ns). *Live* is the causal filter; *lag {}* answers {} frames late; *offline* is \
         Viterbi. Made by `seeker frontier --out results` in {:.0} s.\n\n",
        o.ratio,
        o.patience,
        o.train_games,
        o.game_seconds,
        o.holdout_games,
        o.test_games,
        front.paper_full.functions,
        full,
        front.paper_full.ns,
        o.lag,
        o.lag,
        front.seconds
    );
    s.push_str(&format!(
        "| source | catalog | likelihood | penalty | features | functions | instructions | ns | × | live | lag {} | offline | path s |\n",
        o.lag
    ));
    s.push_str("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in &front.runs {
        let p = r.chosen();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.0} | {:.0} | {:.1} | {:.2} | {:.2} | {:.2} | {:.0} |\n",
            r.source,
            r.catalog,
            r.likelihood,
            r.penalty.name(),
            p.features,
            p.functions,
            p.instructions,
            p.ns,
            full / p.instructions,
            100.0 * p.live,
            100.0 * p.lagged,
            100.0 * p.offline,
            r.seconds
        ));
    }
    let mut sources: BTreeMap<&str, ()> = BTreeMap::new();
    for r in &front.runs {
        sources.insert(&r.source, ());
    }
    s.push_str(
        "\n## The front (live error), per source\n\nEvery path step no other step beats on both cost and live test error:\n\n",
    );
    s.push_str(
        "| source | run | λ | functions | instructions | × | live | lag | offline | hold-out |\n",
    );
    s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for source in sources.keys() {
        for (r, p) in pareto(front, source) {
            s.push_str(&format!(
                "| {} | {} | {:.3} | {} | {:.0} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} |\n",
                source,
                r.label(),
                p.lambda,
                p.functions,
                p.instructions,
                full / p.instructions,
                100.0 * p.live,
                100.0 * p.lagged,
                100.0 * p.offline,
                100.0 * p.holdout_error
            ));
        }
    }
    s.push_str("\n## The aim: ≥ 10× cheaper than the paper's full set, within 0.5 points of the best live error\n\n");
    for source in sources.keys() {
        let best = pareto(front, source)
            .iter()
            .map(|(_, p)| p.live)
            .fold(f64::INFINITY, f64::min);
        if let Some((r, p)) = cheapest_within(front, source, 0.005) {
            s.push_str(&format!(
                "- {source}: best live {:.2} %; the cheapest within 0.5 points is {} step {} at {:.2} %: {} functions, {:.0} instructions, {:.1}× cheaper ({}).\n",
                100.0 * best,
                r.label(),
                p.step,
                100.0 * p.live,
                p.functions,
                p.instructions,
                full / p.instructions,
                if full / p.instructions >= 10.0 { "met" } else { "missed" }
            ));
        }
    }
    s
}
