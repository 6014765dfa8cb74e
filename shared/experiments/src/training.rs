//! Training on labelled recordings: the training set (one or many recordings), the hold-out
//! check, and the ℓ1 path with hold-out selection. `seeker train`, `seeker path`, `seeker
//! reproduce` and the learning curve all go through here.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use seeker_crf::metrics::Criterion;
use seeker_crf::optim::{Groups, Termination};
use seeker_crf::path::{
    FunctionGroups, L2Step, PathOptions, PathStep, group_path, l1_path, l2_grid,
};
use seeker_crf::{
    CrfModel, Decoder, Fit, L1Optimizer, Likelihood, Objective, Regularizer, TrainingInfo,
    decode_potentials, error_rate, file, fit, fit_group, lambda_max,
};
use seeker_features::{CostTable, FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_frames::TrackFrame;
use seeker_record::Recording;

/// The TrackFrames of a recording; an error if it holds none.
pub fn load_frames(path: &Path) -> Result<Vec<TrackFrame>> {
    let frames = Recording::open(path)?.frames::<TrackFrame>()?;
    if frames.is_empty() {
        bail!("{}: the recording holds no TrackFrames", path.display());
    }
    Ok(frames)
}

/// Labelled recordings: their frames, names for errors, and identities for a model's record
/// (a file's SHA-256, or the seed of a game made in memory).
pub struct Recordings {
    pub frames: Vec<Vec<TrackFrame>>,
    pub names: Vec<String>,
    pub ids: Vec<String>,
}

impl Recordings {
    /// Reads recording files; the identity of each is its SHA-256.
    pub fn read(paths: &[PathBuf]) -> Result<Self> {
        if paths.is_empty() {
            bail!("no recordings given");
        }
        let mut out = Self {
            frames: Vec::new(),
            names: Vec::new(),
            ids: Vec::new(),
        };
        for p in paths {
            out.frames.push(load_frames(p)?);
            out.names.push(p.display().to_string());
            out.ids.push(
                file::sha256_file(p).with_context(|| format!("cannot read {}", p.display()))?,
            );
        }
        Ok(out)
    }
}

/// The observation table of several recordings, in order: a sequence never crosses from one
/// recording into the next.
fn table_of(space: &FeatureSpace, recordings: &Recordings) -> Result<ObservationTable> {
    let mut table: Option<ObservationTable> = None;
    for (frames, name) in recordings.frames.iter().zip(&recordings.names) {
        let t = ObservationTable::new(space, frames).with_context(|| name.clone())?;
        match &mut table {
            None => table = Some(t),
            Some(all) => all.append(t),
        }
    }
    table.context("no recordings given")
}

/// Labelled recordings ready for the objective: the standardization is the training data's.
pub struct TrainingSet {
    pub space: FeatureSpace,
    pub table: ObservationTable,
    pub standardization: Standardization,
    /// SHA-256 of each recording's file (or of its frames, for recordings made in memory).
    pub sha256: Vec<String>,
}

impl TrainingSet {
    pub fn new(layout: Layout, recordings: &Recordings) -> Result<Self> {
        let space = FeatureSpace::new(layout);
        let table = table_of(&space, recordings)?;
        let standardization = Standardization::from_table(&space, &table);
        Ok(Self {
            space,
            table,
            standardization,
            sha256: recordings.ids.clone(),
        })
    }

    /// From recording files.
    pub fn load(paths: &[PathBuf], layout: Layout) -> Result<Self> {
        Self::new(layout, &Recordings::read(paths)?)
    }

    pub fn objective(&self, sequence_length: usize, likelihood: Likelihood) -> Objective<'_> {
        Objective::new(
            &self.space,
            &self.table,
            &self.standardization,
            sequence_length,
        )
        .with_likelihood(likelihood)
    }

    /// Features whose observation function varies on the training data.
    pub fn live(&self) -> Vec<bool> {
        self.standardization.live_features(&self.space)
    }

    pub fn model(&self, weights: Vec<f64>, training: TrainingInfo) -> CrfModel {
        CrfModel {
            layout: self.space.layout,
            catalog_fingerprint: self.space.fingerprint(),
            standardization: self.standardization.clone(),
            weights,
            training,
        }
    }
}

/// How one fit at one λ runs: what `seeker train` and Python's `seeker.CRF.fit` share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    pub likelihood: Likelihood,
    /// ℓ1 or ℓ2 at a λ, or none.
    pub regularizer: Regularizer,
    /// λ Σ_f √|f| ‖w_f‖₂ over observation functions f at this λ, in place of `regularizer`.
    pub group_lambda: Option<f64>,
    pub optimizer: L1Optimizer,
    /// Frames per training chain: each recording is cut into chains this long.
    pub sequence_length: usize,
    pub relative_decrease: f64,
    pub max_iterations: usize,
}

impl FitSettings {
    /// `seeker train`'s defaults at `regularizer`.
    pub fn new(regularizer: Regularizer) -> Self {
        Self {
            likelihood: Likelihood::Joint,
            regularizer,
            group_lambda: None,
            optimizer: L1Optimizer::Pcg,
            sequence_length: 1000,
            relative_decrease: 1e-5,
            max_iterations: 5000,
        }
    }

    /// The penalty's name and λ, as a model records them.
    pub fn penalty(&self) -> (&'static str, f64) {
        match self.group_lambda {
            Some(lambda) => (Penalty::GroupL1.name(), lambda),
            None => (self.regularizer.name(), self.regularizer.lambda()),
        }
    }
}

/// One fit and what it says of itself.
pub struct Trained {
    pub model: CrfModel,
    pub fit: Fit,
    /// The smallest λ at which ℓ1 keeps no feature.
    pub lambda_max: f64,
    pub sequences: usize,
    /// Viterbi's error on the training data.
    pub training_error_rate: f64,
    /// The causal filter's.
    pub training_filter_error_rate: f64,
}

/// Fits the CRF at one λ from zero. `note` goes into the model's training record.
pub fn train_at(data: &TrainingSet, settings: &FitSettings, note: String) -> Trained {
    let objective = data.objective(settings.sequence_length, settings.likelihood);
    let free = data.live();
    let lambda_max = lambda_max(&objective, &free);
    let termination = Termination {
        relative_decrease: settings.relative_decrease,
        max_iterations: settings.max_iterations,
        ..Termination::for_frames(data.table.frames)
    };
    let zero = vec![0.0; data.space.num_features()];
    let fit = match settings.group_lambda {
        Some(lambda) => {
            let groups = FunctionGroups::new(&data.space, &free);
            let problem = Groups {
                weights: groups
                    .members
                    .iter()
                    .map(|m| (m.len() as f64).sqrt())
                    .collect(),
                members: groups.members,
            };
            fit_group(&objective, lambda, &problem, &zero, &free, &termination)
        }
        None => fit(
            &objective,
            settings.regularizer,
            settings.optimizer,
            &zero,
            &free,
            &termination,
        ),
    };
    let training_error = |decoder| {
        let mut predicted = Vec::with_capacity(data.table.frames);
        for r in &data.table.recordings {
            let (u, p) = objective.potentials(&fit.weights, r.clone());
            predicted.extend(decode_potentials(&u, &p, decoder));
        }
        error_rate(&predicted, &data.table.labels)
    };
    let training_error_rate = training_error(Decoder::Viterbi);
    let training_filter_error_rate = training_error(Decoder::Filter);
    let (regularizer, lambda) = settings.penalty();
    let model = data.model(
        fit.weights.clone(),
        TrainingInfo {
            regularizer: regularizer.to_string(),
            lambda,
            optimizer: fit.optimizer.to_string(),
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            objective: fit.objective,
            seconds: fit.seconds,
            data_sha256: data.sha256.clone(),
            frames: data.table.frames,
            sequence_length: settings.sequence_length,
            note,
            likelihood: settings.likelihood.name().to_string(),
        },
    );
    Trained {
        model,
        lambda_max,
        sequences: objective.sequences().len(),
        training_error_rate,
        training_filter_error_rate,
        fit,
    }
}

/// Held-out recordings, standardized as the training data and decoded one whole recording at
/// a time, as the live classifier sees them.
pub struct Holdout {
    table: ObservationTable,
    pub sha256: Vec<String>,
}

impl Holdout {
    pub fn new(train: &TrainingSet, recordings: &Recordings) -> Result<Self> {
        Ok(Self {
            table: table_of(&train.space, recordings)?,
            sha256: recordings.ids.clone(),
        })
    }

    pub fn load(train: &TrainingSet, paths: &[PathBuf]) -> Result<Self> {
        Self::new(train, &Recordings::read(paths)?)
    }

    pub fn frames(&self) -> usize {
        self.table.frames
    }

    /// What a path minimizes on the hold-out under weights w: the share of frames a decoder
    /// labels wrong, or 1 − its macro-F1 over the three robots.
    pub fn loss<'a>(
        &'a self,
        train: &'a TrainingSet,
        criterion: Criterion,
    ) -> impl Fn(&[f64], Decoder) -> f64 + 'a {
        let whole = Objective::new(
            &train.space,
            &self.table,
            &train.standardization,
            self.table.frames,
        );
        move |w, decoder| {
            let mut predicted = Vec::with_capacity(self.table.frames);
            for r in &self.table.recordings {
                let (u, p) = whole.potentials(w, r.clone());
                predicted.extend(decode_potentials(&u, &p, decoder));
            }
            match criterion {
                Criterion::Error => error_rate(&predicted, &self.table.labels),
                Criterion::MacroF1 => {
                    let scores = seeker_crf::metrics::score(
                        seeker_features::agent_catalog::AgentCatalog::Tag,
                        &self.table.labels,
                        &predicted,
                    );
                    Criterion::MacroF1.loss(&scores)
                }
            }
        }
    }

    /// The share of frames a decoder labels wrong under weights w, as a function of both:
    /// the table's columns are laid out once, for every step of a path.
    pub fn errors<'a>(&'a self, train: &'a TrainingSet) -> impl Fn(&[f64], Decoder) -> f64 + 'a {
        let whole = Objective::new(
            &train.space,
            &self.table,
            &train.standardization,
            self.table.frames,
        );
        move |w, decoder| {
            let mut predicted = Vec::with_capacity(self.table.frames);
            for r in &self.table.recordings {
                let (u, p) = whole.potentials(w, r.clone());
                predicted.extend(decode_potentials(&u, &p, decoder));
            }
            error_rate(&predicted, &self.table.labels)
        }
    }
}

/// The decoder λ* is chosen by when none is named: the one the likelihood trains for.
pub fn default_selection(likelihood: Likelihood) -> Decoder {
    match likelihood {
        Likelihood::Joint => Decoder::Viterbi,
        Likelihood::Filter => Decoder::Filter,
    }
}

/// What the path penalizes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Penalty {
    /// λ‖w‖₁: every weight alike (the paper's).
    #[default]
    L1,
    /// λ Σ_f √|f| ‖w_f‖₂ over observation functions f: a function is in or out whole.
    GroupL1,
    /// λ Σ_f c_f ‖w_f‖₂, c_f the function's measured cost in instructions with its shared
    /// parts charged among the active functions that use them
    /// ([`CostTable::group_weights`](seeker_features::CostTable::group_weights)).
    CostGroupL1,
}

impl Penalty {
    pub const ALL: [Penalty; 3] = [Penalty::L1, Penalty::GroupL1, Penalty::CostGroupL1];

    pub fn name(self) -> &'static str {
        match self {
            Penalty::L1 => "l1",
            Penalty::GroupL1 => "group_l1",
            Penalty::CostGroupL1 => "cost_group_l1",
        }
    }
}

/// How to train along the path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    #[serde(default)]
    pub penalty: Penalty,
    pub likelihood: Likelihood,
    /// The decoder whose hold-out error (or macro-F1: `criterion`) picks λ*.
    #[serde(with = "decoder_name")]
    pub select_by: Decoder,
    /// What of the decoder's labels picks λ*: the error (the paper's) or the macro-F1.
    #[serde(default)]
    pub criterion: Criterion,
    pub sequence_length: usize,
    pub path: PathOptions,
}

mod decoder_name {
    use seeker_crf::Decoder;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(d: &Decoder, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&d.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Decoder, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// A walked path and its λ* model.
pub struct Selected {
    pub path: seeker_crf::path::Path,
    pub model: CrfModel,
}

impl Selected {
    pub fn best(&self) -> &PathStep {
        &self.path.steps[self.path.best]
    }
}

/// What a model trained on `train`, selected on `holdout`, records of where it came from.
fn provenance(train: &TrainingSet, holdout: &Holdout, setup: &Setup, note: String) -> TrainingInfo {
    TrainingInfo {
        data_sha256: train
            .sha256
            .iter()
            .chain(&holdout.sha256)
            .cloned()
            .collect(),
        frames: train.table.frames,
        sequence_length: setup.sequence_length,
        note,
        likelihood: setup.likelihood.name().to_string(),
        ..TrainingInfo::default()
    }
}

/// Walks the path of `setup.penalty` on `train`, scores every step on `holdout` by
/// `setup.select_by`, and returns the path and the λ* model. `note` goes into the model's
/// training record.
pub fn select_on_path(
    train: &TrainingSet,
    holdout: &Holdout,
    setup: &Setup,
    note: &str,
    progress: &mut dyn FnMut(&PathStep),
) -> Result<Selected> {
    let objective = train.objective(setup.sequence_length, setup.likelihood);
    let error = holdout.loss(train, setup.criterion);
    let holdout_error = |w: &[f64]| error(w, setup.select_by);
    let free = train.live();
    let groups = FunctionGroups::new(&train.space, &free);
    let path = match setup.penalty {
        Penalty::L1 => l1_path(&objective, &holdout_error, &free, &setup.path, progress),
        Penalty::GroupL1 => {
            let sizes: Vec<f64> = groups
                .members
                .iter()
                .map(|m| (m.len() as f64).sqrt())
                .collect();
            group_path(
                &objective,
                &holdout_error,
                &free,
                &groups,
                &|_| sizes.clone(),
                &setup.path,
                progress,
            )
        }
        Penalty::CostGroupL1 => {
            let costs = CostTable::committed()?;
            // Every function has a cost (checked once here, so the weights cannot fail).
            costs.group_weights(&train.space, &groups.obs, &vec![false; groups.obs.len()])?;
            let weights = |active: &[bool]| {
                costs
                    .group_weights(&train.space, &groups.obs, active)
                    .expect("every function's cost was found above")
            };
            group_path(
                &objective,
                &holdout_error,
                &free,
                &groups,
                &weights,
                &setup.path,
                progress,
            )
        }
    };
    let best = &path.steps[path.best];
    let optimizer = match setup.penalty {
        Penalty::L1 => setup.path.optimizer.name(),
        Penalty::GroupL1 | Penalty::CostGroupL1 => "proximal_bb",
    };
    let model = train.model(
        best.dense_weights(train.space.num_features()),
        TrainingInfo {
            regularizer: setup.penalty.name().to_string(),
            lambda: best.lambda,
            optimizer: optimizer.to_string(),
            iterations: best.iterations,
            evaluations: best.evaluations,
            objective: best.objective,
            seconds: best.seconds,
            ..provenance(
                train,
                holdout,
                setup,
                format!(
                    "{note}: {} path step {} of {} (λ*, by {} hold-out error)",
                    setup.penalty.name(),
                    best.step,
                    path.steps.len(),
                    setup.select_by.name()
                ),
            )
        },
    );
    Ok(Selected { path, model })
}

/// ℓ2 over `grid`, warm-started, moving the `free` features, the best on `holdout` by
/// `setup.select_by`: the steps, the best's index and its model.
pub fn l2_on_grid(
    train: &TrainingSet,
    holdout: &Holdout,
    setup: &Setup,
    grid: &[f64],
    free: &[bool],
    note: &str,
    progress: &mut dyn FnMut(&L2Step),
) -> (Vec<L2Step>, usize, CrfModel) {
    let objective = train.objective(setup.sequence_length, setup.likelihood);
    let error = holdout.errors(train);
    let holdout_error = |w: &[f64]| error(w, setup.select_by);
    let (steps, best, weights) = l2_grid(
        &objective,
        &holdout_error,
        free,
        grid,
        &setup.path.termination,
        progress,
    );
    let b = &steps[best];
    let model = train.model(
        weights,
        TrainingInfo {
            regularizer: Regularizer::L2 { lambda: b.lambda }.name().to_string(),
            lambda: b.lambda,
            optimizer: "lbfgs".to_string(),
            iterations: b.iterations,
            evaluations: b.evaluations,
            objective: b.objective,
            seconds: b.seconds,
            ..provenance(
                train,
                holdout,
                setup,
                format!(
                    "{note}: ℓ2 grid point {best} (by {} hold-out error)",
                    setup.select_by.name()
                ),
            )
        },
    );
    (steps, best, model)
}
