//! Training the activity model: the ℓ1 path over the classes' chains, λ* the step whose live
//! filter has the best macro-F1 on hold-out recordings (a rare class counts as much as a
//! common one); then the ℓ1 path over the targets, λ* the step naming the most hold-out
//! targets right.

use rayon::prelude::*;
use serde::Serialize;

use seeker_features::metrics::{Scores, score_classes};
use seeker_frames::LABEL_UNKNOWN;

use super::{ActivityData, ActivityObjective, CompiledActivity, TargetObjective};
use crate::agent::{AgentDecoder, argmax};
use crate::objective::Likelihood;
use crate::path::{Path, PathOptions, PathStep, l1_path};
use crate::train::Loss;

/// The most steps each path takes.
pub const MAX_STEPS: usize = 40;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ActivityTrainOptions {
    pub likelihood: Likelihood,
    /// The decoder λ* is chosen for (the live filter).
    #[serde(skip)]
    pub decoder: AgentDecoder,
    pub classes: PathOptions,
    pub targets: PathOptions,
}

impl ActivityTrainOptions {
    /// The paths' defaults for `train`'s size: the agent model's path (proximal quasi-Newton
    /// keeping 30 curvature pairs from step to step, a fit ending once every optimality
    /// condition holds to 2 % of λ or the objective falls by less than 1e-4 over 10
    /// iterations), but λ falling by 0.8 a step (fewer steps than the paper's 0.9 to reach
    /// the small λ that hundreds of thousands of agent-frames support), and a path stopping
    /// after 4 steps without a better hold-out.
    pub fn new(train: &ActivityData) -> Self {
        let path = |frames: usize| {
            let mut p = PathOptions::new(frames);
            p.ratio = 0.8;
            p.max_steps = MAX_STEPS;
            p.patience = Some(4);
            p.optimizer = crate::L1Optimizer::ProxQn;
            p.termination.relative_decrease = 1e-4;
            p.kkt_tolerance = Some(0.02);
            p.warm_curvature = true;
            p.memory = 30;
            p
        };
        Self {
            likelihood: Likelihood::Filter,
            decoder: AgentDecoder::Filter,
            classes: path(train.labelled()),
            targets: path(train.items()),
        }
    }
}

/// A trained model and the paths it was chosen on.
#[derive(Debug, Clone)]
pub struct ActivityFit {
    pub model: CompiledActivity,
    pub class_path: Path,
    pub target_path: Path,
    /// The hold-out's macro-F1 at λ*.
    pub holdout_macro_f1: f64,
    /// The hold-out's share of relation items whose target is named right, at λ*.
    pub holdout_target_accuracy: f64,
}

/// Trains on `train`, choosing both λ* on `holdout`; `progress` sees every step of both
/// paths ("classes", then "targets").
pub fn train(
    train: &ActivityData,
    holdout: &ActivityData,
    opts: &ActivityTrainOptions,
    progress: &mut dyn FnMut(&str, &PathStep),
) -> ActivityFit {
    let objective = ActivityObjective::new(train, opts.likelihood);
    let layout = objective.layout.clone();
    let n = objective.num_features();
    let no_targets = vec![0.0; layout.target_len()];
    let class_error = |w: &[f64]| {
        let model = CompiledActivity::new(
            holdout.space.clone(),
            &holdout.relational,
            w.to_vec(),
            no_targets.clone(),
        );
        1.0 - class_scores(holdout, &model, opts.decoder).macro_f1
    };
    let class_path = l1_path(
        &objective,
        &class_error,
        &vec![true; n],
        &opts.classes,
        &mut |s| progress("classes", s),
    );
    let weights = class_path.steps[class_path.best].dense_weights(n);

    let targets = TargetObjective::new(train);
    let holdout_targets = TargetObjective::new(holdout);
    let target_error = |v: &[f64]| {
        let right = holdout_targets.right(v);
        1.0 - right.iter().filter(|r| **r).count() as f64 / right.len().max(1) as f64
    };
    let m = targets.num_features();
    let target_path = l1_path(
        &targets,
        &target_error,
        &vec![true; m],
        &opts.targets,
        &mut |s| progress("targets", s),
    );
    let target_weights = target_path.steps[target_path.best].dense_weights(m);
    let holdout_macro_f1 = 1.0 - class_path.steps[class_path.best].holdout_error;
    let holdout_target_accuracy = 1.0 - target_path.steps[target_path.best].holdout_error;
    let mut model = CompiledActivity::new(
        train.space.clone(),
        &train.relational,
        weights,
        target_weights,
    );
    model.exclusive = train.exclusive.clone();
    ActivityFit {
        model,
        class_path,
        target_path,
        holdout_macro_f1,
        holdout_target_accuracy,
    }
}

/// Every agent's decoded class on every labelled agent-frame of `data`, scored per class.
pub fn class_scores(
    data: &ActivityData,
    model: &CompiledActivity,
    decoder: AgentDecoder,
) -> Scores {
    let (truth, predicted): (Vec<Option<usize>>, Vec<Option<usize>>) = data
        .table
        .streams
        .par_iter()
        .map(|s| {
            let marginals = model.marginals(&data.table, s.rows.clone(), decoder);
            s.rows
                .clone()
                .zip(marginals)
                .filter(|(r, _)| data.labels[*r] != LABEL_UNKNOWN)
                .map(|(r, m)| (Some(usize::from(data.labels[r])), Some(argmax(&m))))
                .collect::<Vec<_>>()
        })
        .flatten()
        .unzip();
    score_classes(&data.classes, &truth, &predicted)
}
