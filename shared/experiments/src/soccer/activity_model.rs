//! The activity CRF on simulated robot soccer: trained on some seeds' games, both λ* chosen on
//! other seeds' games, then tested beside the rules on unseen ones.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use seeker_crf::activity::training::{self, ActivityFit, ActivityTrainOptions};
use seeker_crf::activity::{ActivityData, ActivityDataError, CompiledActivity, Labelled};
use seeker_crf::agent::AgentDecoder;
use seeker_crf::path::PathStep;
use seeker_features::space::activity::{ActivitySpace, ActivitySpec};
use seeker_features::space::{Field, Sizes, SpaceError};
use seeker_frames::{ActivityFrame, TrackFrame};
use seeker_frontend::{SoccerSource, SourceKind};
use seeker_soccerworld::{Activity, SoccerConfig, SoccerConfigError};

/// Chains are cut into sequences of this many frames (10 s at 60 Hz) for the fits' threads.
const SEQUENCE_FRAMES: usize = 600;
/// Every this many frames of a relational agent-frame is a training item for its target
/// (neighbouring frames say almost the same).
const PAIR_STRIDE: usize = 6;

/// The games a model is trained on and chosen on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainGames {
    pub train_seeds: Vec<u64>,
    pub holdout_seeds: Vec<u64>,
    pub seconds: f64,
    /// The games as which source saw them (a model file from before there was a choice:
    /// `sim`).
    #[serde(default = "sim_source")]
    pub source: SourceKind,
}

fn sim_source() -> SourceKind {
    SourceKind::Sim
}

#[derive(Debug, thiserror::Error)]
pub enum SoccerModelError {
    #[error(transparent)]
    Config(#[from] SoccerConfigError),
    #[error(transparent)]
    Space(#[from] SpaceError),
    #[error(transparent)]
    Data(#[from] ActivityDataError),
    #[error("{what}: expected at least one seed")]
    NoSeeds { what: &'static str },
}

/// A game's tracks, as the source of `kind` gives them, and every robot's activity, `seconds`
/// long.
pub fn play(
    cfg: &SoccerConfig,
    kind: SourceKind,
    seed: u64,
    seconds: f64,
) -> Result<(Vec<TrackFrame>, Vec<ActivityFrame>), SoccerConfigError> {
    let frames = (seconds * cfg.rate_hz).round() as usize;
    let mut source = SoccerSource::of_kind(*cfg, kind, seed)?;
    Ok((0..frames)
        .map(|_| {
            let (t, a, _) = source.next_frame(None);
            (t, a)
        })
        .unzip())
}

/// The field a soccer game is played on.
pub fn field(cfg: &SoccerConfig) -> Field {
    Field {
        length_mm: cfg.field.length_mm,
        width_mm: cfg.field.width_mm,
    }
}

/// The sizes a soccer recording's metadata states.
pub fn sizes(cfg: &SoccerConfig) -> Sizes {
    Sizes {
        field_length_mm: cfg.field.length_mm,
        field_width_mm: cfg.field.width_mm,
        agent_radius_mm: cfg.robot_radius_mm,
        rate_hz: cfg.rate_hz,
    }
}

pub fn class_names() -> Vec<String> {
    Activity::ALL.iter().map(|a| a.name().to_string()).collect()
}

pub fn relational() -> Vec<bool> {
    Activity::ALL.iter().map(|a| a.has_target()).collect()
}

/// Per class: whether its labels ever name a target (a relational class).
pub fn relational_of(
    classes: &[String],
    recordings: &[(Vec<TrackFrame>, Vec<ActivityFrame>)],
) -> Vec<bool> {
    let mut relational = vec![false; classes.len()];
    for (_, activities) in recordings {
        for a in activities {
            for i in 0..a.num_agents as usize {
                if let (Some(c), Some(_)) = (a.activity_of(i), a.target_of(i))
                    && c < relational.len()
                {
                    relational[c] = true;
                }
            }
        }
    }
    relational
}

/// Recordings as the activity model reads them, in `space`, with these classes.
pub fn data_with(
    space: &ActivitySpace,
    field: Field,
    classes: &[String],
    relational: &[bool],
    recordings: &[(Vec<TrackFrame>, Vec<ActivityFrame>)],
    pair_stride: usize,
) -> Result<ActivityData, ActivityDataError> {
    let labelled: Vec<Labelled> = recordings
        .iter()
        .map(|(frames, activities)| Labelled {
            field,
            frames,
            activities,
        })
        .collect();
    ActivityData::new(
        space.clone(),
        classes.to_vec(),
        relational.to_vec(),
        &labelled,
        SEQUENCE_FRAMES,
        pair_stride,
    )
}

/// What a training run says of itself (a model file's `training`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSummary {
    /// The soccer world's games, where the model was trained on them.
    pub games: Option<TrainGames>,
    pub agent_frames: usize,
    pub relation_items: usize,
    /// Weights the class path chose among: classes × row candidates, plus the transitions.
    pub class_weights: usize,
    pub row_quantities: usize,
    pub pair_weights: usize,
    pub class_steps: usize,
    pub lambda_star: f64,
    pub active_weights: usize,
    /// The row quantities with a nonzero weight (what the feature server would measure).
    pub selected_quantities: Vec<String>,
    pub holdout_macro_f1: f64,
    pub target_steps: usize,
    pub target_lambda_star: f64,
    pub active_target_weights: usize,
    pub selected_pair_quantities: Vec<String>,
    pub holdout_target_accuracy: f64,
    /// The classes whose frame's targets are decided together (exclusive in the training
    /// labels, and naming more right targets so on the hold-out games); none in files before.
    #[serde(default)]
    pub coupled_classes: Vec<String>,
    pub seconds: f64,
}

/// Trains the activity model on `games` of the soccer world; `progress` sees every path step.
pub fn train(
    cfg: &SoccerConfig,
    games: &TrainGames,
    progress: &mut dyn FnMut(&str, &PathStep),
) -> Result<(ActivityFit, TrainingSummary), SoccerModelError> {
    if games.train_seeds.is_empty() {
        return Err(SoccerModelError::NoSeeds {
            what: "training games",
        });
    }
    if games.holdout_seeds.is_empty() {
        return Err(SoccerModelError::NoSeeds {
            what: "hold-out games",
        });
    }
    let play_all = |seeds: &[u64]| -> Result<Vec<_>, SoccerConfigError> {
        seeds
            .iter()
            .map(|&s| play(cfg, games.source, s, games.seconds))
            .collect()
    };
    let began = Instant::now();
    let train_games = play_all(&games.train_seeds)?;
    let holdout_games = play_all(&games.holdout_seeds)?;
    let (fit, mut summary) = train_on(
        sizes(cfg),
        &class_names(),
        &relational(),
        &train_games,
        &holdout_games,
        training::MAX_STEPS,
        progress,
    )?;
    summary.games = Some(games.clone());
    summary.seconds = began.elapsed().as_secs_f64();
    Ok((fit, summary))
}

/// Trains the activity model on any recordings with activities: the space from the training
/// recordings' `sizes` and frames, both λ* on the hold-out's, each path at most `max_steps`
/// long.
pub fn train_on(
    sizes: Sizes,
    classes: &[String],
    relational: &[bool],
    train: &[(Vec<TrackFrame>, Vec<ActivityFrame>)],
    holdout: &[(Vec<TrackFrame>, Vec<ActivityFrame>)],
    max_steps: usize,
    progress: &mut dyn FnMut(&str, &PathStep),
) -> Result<(ActivityFit, TrainingSummary), SoccerModelError> {
    let began = Instant::now();
    let frames: Vec<&[TrackFrame]> = train.iter().map(|(f, _)| f.as_slice()).collect();
    let space = ActivitySpace::new(ActivitySpec::of_data(sizes, &frames)?)?;
    let field = space.spec.scale.field();
    let train_data = data_with(&space, field, classes, relational, train, PAIR_STRIDE)?;
    let holdout_data = data_with(&space, field, classes, relational, holdout, PAIR_STRIDE)?;
    let mut opts = ActivityTrainOptions::new(&train_data);
    opts.classes.max_steps = max_steps;
    opts.targets.max_steps = max_steps;
    let mut fit = training::train(&train_data, &holdout_data, &opts, progress);
    let coupled_classes = choose_coupling(&mut fit.model, field, classes, holdout)?;
    let model = &fit.model;
    let class_step = &fit.class_path.steps[fit.class_path.best];
    let target_step = &fit.target_path.steps[fit.target_path.best];
    let summary = TrainingSummary {
        games: None,
        agent_frames: train_data.labelled(),
        relation_items: train_data.items(),
        class_weights: model.layout.len(),
        row_quantities: space.rows.len(),
        pair_weights: model.layout.target_len(),
        class_steps: fit.class_path.steps.len(),
        lambda_star: class_step.lambda,
        active_weights: class_step.active,
        selected_quantities: model.selected_row_names(),
        holdout_macro_f1: fit.holdout_macro_f1,
        target_steps: fit.target_path.steps.len(),
        target_lambda_star: target_step.lambda,
        active_target_weights: target_step.active,
        selected_pair_quantities: model.selected_pair_names(),
        holdout_target_accuracy: fit.holdout_target_accuracy,
        coupled_classes,
        seconds: began.elapsed().as_secs_f64(),
    };
    Ok((fit, summary))
}

/// Keeps an exclusive class coupled (its frame's targets decided together, none shared) only
/// where that names the right target at least as often on `holdout` as deciding each alone,
/// live: a class the model confuses (two robots taken for the receiver) can lose a right
/// target to a wrong claimant. Returns the classes kept coupled.
pub fn choose_coupling(
    model: &mut CompiledActivity,
    field: Field,
    classes: &[String],
    holdout: &[(Vec<TrackFrame>, Vec<ActivityFrame>)],
) -> Result<Vec<String>, ActivityDataError> {
    if !model.exclusive.contains(&true) {
        return Ok(Vec::new());
    }
    let right = |m: &CompiledActivity| -> Result<Vec<(String, usize)>, ActivityDataError> {
        let scores = super::evaluate("", m, classes, field, holdout, AgentDecoder::Filter)?;
        Ok(scores
            .relations
            .into_iter()
            .map(|r| (r.class, r.right_target))
            .collect())
    };
    let coupled = right(model)?;
    let mut alone_model = model.clone();
    alone_model.exclusive.fill(false);
    let alone = right(&alone_model)?;
    let mut kept = Vec::new();
    for (c, name) in classes.iter().enumerate() {
        if !model.exclusive[c] {
            continue;
        }
        let of = |v: &[(String, usize)]| v.iter().find(|(n, _)| n == name).map_or(0, |x| x.1);
        if of(&coupled) >= of(&alone) {
            kept.push(name.clone());
        } else {
            model.exclusive[c] = false;
        }
    }
    Ok(kept)
}
