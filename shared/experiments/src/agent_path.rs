//! The agent model's regularization path over a generated space: the space from the training
//! recordings' own sizes, the warm-started ℓ1 path (λₖ₊₁ = 0.9 λₖ, the sequential strong rule,
//! the optimality conditions checked after each fit), group-ℓ1 over the quantities and its
//! cost-weighted form, or ℓ2 over the same λ; λ* on the hold-out by the error or the macro-F1
//! of a decoder, among the steps whose selection fits a feature frame. `seeker path --model
//! agent`, Python's `seeker.path` and the remade default models go through here.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use seeker_crf::agent::{AgentDecoder, AgentModel};
use seeker_crf::metrics::{Criterion, Scores, score};
use seeker_crf::path::{
    CostWeighted, L2Step, Path, PathOptions, PathStep, group_path, l1_path, l2_grid,
};
use seeker_crf::space::{NO_SLOT, SpaceData, SpaceObjective};
use seeker_crf::{Likelihood, TrainingInfo, lambda_max};
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::plan::Selection;
use seeker_features::space::{CandidateSpace, Family, Sizes, SpaceSpec};
use seeker_frames::{FrameRate, TrackFrame};
use seeker_record::Metadata;

mod groups;
pub use groups::{candidate_costs, candidate_groups, group_weights, quantity_groups};

/// How a path's λ* is chosen: by what, of which decoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Selector {
    pub criterion: Criterion,
    pub decoder: AgentDecoderName,
}

/// An [`AgentDecoder`] as settings name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentDecoderName {
    Filter,
    Lag(usize),
    Viterbi,
}

impl From<AgentDecoderName> for AgentDecoder {
    fn from(d: AgentDecoderName) -> Self {
        match d {
            AgentDecoderName::Filter => AgentDecoder::Filter,
            AgentDecoderName::Lag(n) => AgentDecoder::Lag(n),
            AgentDecoderName::Viterbi => AgentDecoder::Viterbi,
        }
    }
}

impl AgentDecoderName {
    pub fn name(self) -> String {
        match self {
            AgentDecoderName::Filter => "filter".into(),
            AgentDecoderName::Lag(n) => format!("lag:{n}"),
            AgentDecoderName::Viterbi => "viterbi".into(),
        }
    }

    /// The decoder a likelihood trains for: Viterbi for the joint, the filter for the
    /// filter's.
    pub fn for_likelihood(likelihood: Likelihood) -> Self {
        match likelihood {
            Likelihood::Joint => AgentDecoderName::Viterbi,
            Likelihood::Filter => AgentDecoderName::Filter,
        }
    }
}

impl Selector {
    /// A task's default: the tag game labels every frame with one of the agents, which share
    /// the frames evenly, so the error decides; a ball game's "nobody" or one team can hold
    /// most frames, and a model that never names the rare class wins on error, so macro-F1
    /// decides. Either of the decoder the likelihood trains for.
    pub fn default_for(task: AgentCatalog, likelihood: Likelihood) -> Self {
        Self {
            criterion: match task {
                AgentCatalog::Tag => Criterion::Error,
                AgentCatalog::Team | AgentCatalog::Holder => Criterion::MacroF1,
            },
            decoder: AgentDecoderName::for_likelihood(likelihood),
        }
    }

    /// `filter` (its error), `macro-f1:viterbi`, …
    pub fn name(&self) -> String {
        self.criterion.on(&self.decoder.name())
    }
}

/// The penalty of an agent path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AgentPenalty {
    /// Every candidate alike (the paper's).
    L1,
    /// One group per quantity: all its thresholds and families, so a group at zero is a
    /// quantity the feature server need not measure.
    GroupL1,
    /// The groups weighed by the quantities' measured cost.
    CostGroupL1,
    /// ℓ1 with each candidate weighed by its quantity's measured cost: cheap quantities enter
    /// first, and, unlike the groups, a quantity enters with only the thresholds that help (a
    /// frame's 64 bits a family hold the selection where a whole group's do not).
    CostL1,
    /// ℓ2 over the ℓ1 path's λ: it selects nothing (every live candidate stays).
    L2,
}

impl AgentPenalty {
    pub fn name(self) -> &'static str {
        match self {
            AgentPenalty::L1 => "l1",
            AgentPenalty::GroupL1 => "group-l1",
            AgentPenalty::CostGroupL1 => "cost-group-l1",
            AgentPenalty::CostL1 => "cost-l1",
            AgentPenalty::L2 => "l2",
        }
    }
}

/// A step's fit ends once every weight's optimality condition holds to this share of λ.
pub const KKT_TOLERANCE: f64 = 0.02;

/// Curvature pairs an agent path's fits keep: on a tag path (9,000 frames, 80 λ) 30 pairs
/// took 7,962 evaluations where 10 took 10,817, and ended nearer each optimum.
pub const PATH_MEMORY: usize = 30;

/// How to walk an agent path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgentPathSetup {
    pub likelihood: Likelihood,
    pub penalty: AgentPenalty,
    pub select: Selector,
    pub sequence_length: usize,
    pub path: PathOptions,
}

impl AgentPathSetup {
    /// The defaults for `task` on `frames` training frames: the filter's likelihood (what the
    /// live classifier runs), ℓ1 with the strong rule, proximal quasi-Newton, the task's
    /// selector, no patience.
    pub fn new(task: AgentCatalog, frames: usize) -> Self {
        let mut path = PathOptions::new(frames);
        path.max_steps = 100;
        path.optimizer = seeker_crf::L1Optimizer::ProxQn;
        path.patience = None;
        path.termination.relative_decrease = 1e-4;
        path.kkt_tolerance = Some(KKT_TOLERANCE);
        path.warm_curvature = true;
        path.memory = PATH_MEMORY;
        Self {
            likelihood: Likelihood::Filter,
            penalty: AgentPenalty::L1,
            select: Selector::default_for(task, Likelihood::Filter),
            sequence_length: 1000,
            path,
        }
    }
}

/// What a recording says of its sizes: a dataset's world (the tag game's or the soccer
/// world's), an import's field and rate (and the
/// agent's radius where the import was told it: otherwise a 250th of the field's length).
pub fn sizes_of(metadata: &Metadata, frames: &[TrackFrame], what: &str) -> Result<Sizes> {
    let rate = |stated: Option<&String>| -> Result<f64> {
        match stated {
            Some(r) => r
                .parse::<f64>()
                .with_context(|| format!("{what}: its rate_hz {r:?} is not a number")),
            None => FrameRate::of_times(frames.iter().map(|f| f.t_frame))
                .map(|r| r.hz())
                .with_context(|| format!("{what}: no rate_hz, and its frames' times give none")),
        }
    };
    if metadata.get("world").map(String::as_str) == Some("soccer")
        && let Some(config) = metadata.get("config")
    {
        let cfg: seeker_soccerworld::SoccerConfig = serde_json::from_str(config)
            .with_context(|| format!("{what}: its soccer config is not a SoccerConfig"))?;
        return Ok(crate::soccer::activity_model::sizes(&cfg));
    }
    if let Some(config) = metadata.get("config") {
        let v: serde_json::Value = serde_json::from_str(config)
            .with_context(|| format!("{what}: its config is not JSON"))?;
        let world = &v["world"];
        let get = |k: &str| {
            world[k]
                .as_f64()
                .with_context(|| format!("{what}: its config's world has no {k}"))
        };
        return Ok(Sizes {
            field_length_mm: get("field_length_mm")?,
            field_width_mm: get("field_width_mm")?,
            agent_radius_mm: get("robot_radius_mm")?,
            rate_hz: get("rate_hz")?,
        });
    }
    let Some(field) = metadata.get("field_mm") else {
        bail!(
            "{what}: its metadata names no field (a dataset's config or an import's field_mm): \
             the generated space takes its thresholds from the recording's sizes"
        );
    };
    let (length, width) = field
        .split_once('x')
        .and_then(|(l, w)| Some((l.parse::<f64>().ok()?, w.parse::<f64>().ok()?)))
        .with_context(|| format!("{what}: field_mm {field:?} is not LENGTHxWIDTH in mm"))?;
    let radius = match metadata.get("agent_radius_mm") {
        Some(r) => r
            .parse::<f64>()
            .with_context(|| format!("{what}: agent_radius_mm {r:?} is not a number"))?,
        None => length / DEFAULT_RADIUS_PER_LENGTH,
    };
    Ok(Sizes {
        field_length_mm: length,
        field_width_mm: width,
        agent_radius_mm: radius,
        rate_hz: rate(metadata.get("rate_hz"))?,
    })
}

/// The training and hold-out tables of `task` over the recordings, in the space the training
/// recordings' `sizes` and frames give: what `seeker path --model agent` and Python's
/// `seeker.path` train on.
pub fn prepare(
    task: AgentCatalog,
    sizes: Sizes,
    train: &[&[TrackFrame]],
    holdout: &[&[TrackFrame]],
    sequence_length: usize,
) -> Result<(SpaceData, SpaceData)> {
    let spec = SpaceSpec::of_data(task, sizes, train)?;
    let space = CandidateSpace::new(spec)?;
    let train_data = SpaceData::new(space.clone(), train, sequence_length)
        .map_err(|e| anyhow::anyhow!("the training recordings: {e}"))?;
    let holdout_data = SpaceData::new(space, holdout, usize::MAX)
        .map_err(|e| anyhow::anyhow!("the hold-out recordings: {e}"))?;
    Ok((train_data, holdout_data))
}

/// One ℓ1 fit over the generated space at `lambda` from zero (OWL-QN), and the model of the
/// candidates it selects: Python's `seeker.CRF(model="agent", penalty="l1").fit`.
pub fn fit_space_at(
    data: &SpaceData,
    likelihood: Likelihood,
    lambda: f64,
    termination: &seeker_crf::optim::Termination,
    note: &str,
) -> Result<(AgentModel, seeker_crf::Fit)> {
    let objective = SpaceObjective::new(data, likelihood);
    let live = data.live();
    let fit = seeker_crf::fit(
        &objective,
        seeker_crf::Regularizer::L1 { lambda },
        seeker_crf::L1Optimizer::Owlqn,
        &vec![0.0; data.space.len()],
        &live,
        termination,
    );
    let (selection, weights) = Selection::from_weights(&data.space, &fit.weights)
        .with_context(|| format!("at λ = {lambda} the fit selects more than a feature frame carries: raise λ (lower C)"))?;
    let model = AgentModel::of_selection(
        selection,
        weights,
        TrainingInfo {
            regularizer: "l1".into(),
            lambda,
            optimizer: fit.optimizer.into(),
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            objective: fit.objective,
            seconds: fit.seconds,
            data_sha256: Vec::new(),
            frames: data.frames(),
            sequence_length: 0,
            note: note.into(),
            likelihood: likelihood.name().into(),
        },
    );
    Ok((model, fit))
}

/// An import that states no agent radius gets the field's length over this.
pub const DEFAULT_RADIUS_PER_LENGTH: f64 = 250.0;

/// One step's hold-out figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HoldoutStep {
    pub step: usize,
    pub lambda: f64,
    pub active: usize,
    /// Selected candidates per family: unary, pair, stay, enter, leave.
    pub families: [usize; 5],
    /// Whether the selection fits a feature frame (at most 64 a family, 32 pairs).
    pub fits: bool,
    /// Quantities the selection reads.
    pub quantities: usize,
    pub scores: Scores,
}

/// A walked agent path and its chosen model.
pub struct AgentPath {
    pub task: AgentCatalog,
    pub spec: SpaceSpec,
    pub candidates: usize,
    pub live: usize,
    pub path: Path,
    pub holdout: Vec<HoldoutStep>,
    /// Index of λ* in `path.steps`.
    pub best: usize,
    pub model: AgentModel,
    pub l2: Option<Vec<L2Step>>,
    pub seconds: f64,
}

impl AgentPath {
    pub fn best_step(&self) -> &PathStep {
        &self.path.steps[self.best]
    }

    /// The step `criterion` would have picked on the same hold-out, among those whose
    /// selection fits a frame (ties to fewer candidates): every step's figures are kept, so a
    /// path answers for either criterion.
    pub fn best_by(&self, criterion: Criterion) -> usize {
        let errors: Vec<(f64, usize)> = self
            .holdout
            .iter()
            .map(|h| {
                let loss = criterion.loss(&h.scores);
                (if h.fits { loss } else { 2.0 + loss }, h.active)
            })
            .collect();
        seeker_crf::path::select_best(&errors)
    }
}

/// The frame labels of a table's frames from slots.
fn labels_of_slots(task: AgentCatalog, slots: &[u8]) -> Vec<u8> {
    slots
        .iter()
        .map(|&s| {
            if s == NO_SLOT {
                seeker_frames::LABEL_UNKNOWN
            } else {
                task.label_of_slot(usize::from(s))
            }
        })
        .collect()
}

/// The hold-out's figures with candidate weights `w`, each stream decoded on its own.
pub fn holdout_scores(
    holdout: &SpaceData,
    likelihood: Likelihood,
    w: &[f64],
    decoder: AgentDecoder,
) -> Scores {
    let task = holdout.space.spec.task;
    let objective = SpaceObjective::new(holdout, likelihood);
    let mut truth = Vec::new();
    let mut predicted = Vec::new();
    for stream in &holdout.streams {
        truth.extend(labels_of_slots(task, &holdout.slots[stream.clone()]));
        predicted.extend(
            objective
                .decode(w, stream.clone(), decoder)
                .iter()
                .map(|&s| task.label_of_slot(usize::from(s))),
        );
    }
    score(task, &truth, &predicted)
}

/// The families' sizes of the candidates `w` selects, and the quantities they read.
fn selected(space: &CandidateSpace, w: &[f64]) -> ([usize; 5], usize) {
    let mut families = [0usize; 5];
    let mut quantities = std::collections::BTreeSet::new();
    for b in &space.blocks {
        let n = w[b.first..b.first + b.len()]
            .iter()
            .filter(|v| **v != 0.0)
            .count();
        if n > 0 {
            let f = seeker_features::space::plan::MODEL_ORDER
                .iter()
                .position(|&m| m == b.family)
                .expect("every family");
            families[f] += n;
            quantities.insert(b.quantity);
        }
    }
    (families, quantities.len())
}

/// Walks the path on `train`, choosing λ* on `holdout` (built in `train`'s space).
pub fn walk(
    train: &SpaceData,
    holdout: &SpaceData,
    setup: &AgentPathSetup,
    note: &str,
    progress: &mut dyn FnMut(&PathStep, &HoldoutStep),
) -> Result<AgentPath> {
    if holdout.space != train.space {
        bail!("the hold-out must be measured in the training data's space");
    }
    let began = Instant::now();
    let space = &train.space;
    let objective = SpaceObjective::new(train, setup.likelihood);
    let live = train.live();
    let decoder: AgentDecoder = setup.select.decoder.into();
    let steps = std::cell::RefCell::new(Vec::<HoldoutStep>::new());
    let evaluate = |w: &[f64]| -> f64 {
        let scores = holdout_scores(holdout, setup.likelihood, w, decoder);
        let (families, quantities) = selected(space, w);
        let fits = Selection::fits(families);
        let loss = setup.select.criterion.loss(&scores);
        let mut steps = steps.borrow_mut();
        let step = steps.len();
        steps.push(HoldoutStep {
            step,
            lambda: f64::NAN,
            active: families.iter().sum(),
            families,
            fits,
            quantities,
            scores,
        });
        // A selection no frame can carry is never λ*: its loss is past any that fits.
        if fits { loss } else { 2.0 + loss }
    };
    let mut record = |s: &PathStep| {
        let mut steps = steps.borrow_mut();
        if let Some(h) = steps.last_mut() {
            h.step = s.step;
            h.lambda = s.lambda;
            tracing::debug!(
                step = s.step,
                lambda = s.lambda,
                active = s.active,
                iterations = s.iterations,
                evaluations = s.evaluations,
                seconds = s.seconds,
                screened = s.screened,
                readmitted = s.readmitted,
                holdout_error = h.scores.error_rate,
                macro_f1 = h.scores.macro_f1,
                "agent path step"
            );
            progress(s, h);
        }
    };
    let path = match setup.penalty {
        AgentPenalty::L1 | AgentPenalty::L2 => {
            l1_path(&objective, &evaluate, &live, &setup.path, &mut record)
        }
        AgentPenalty::GroupL1 | AgentPenalty::CostGroupL1 => {
            let groups = quantity_groups(space, &live);
            let weights = group_weights(space, &groups, setup.penalty)?;
            group_path(
                &objective,
                &evaluate,
                &live,
                &groups,
                &|_active: &[bool]| weights.clone(),
                &setup.path,
                &mut record,
            )
        }
        AgentPenalty::CostL1 => {
            // The ℓ1 path (OWL-QN, the strong rule, the optimality check) in the variables
            // cⱼ wⱼ, where plain ℓ1 is the weighted penalty.
            let weighted = CostWeighted::new(&objective, candidate_costs(space, &live)?);
            let path = l1_path(
                &weighted,
                &|v: &[f64]| evaluate(&weighted.weights(v)),
                &live,
                &setup.path,
                &mut record,
            );
            weighted.unscale(path)
        }
    };
    let holdout_steps = steps.into_inner();
    let mut best = path.best;
    let mut l2 = None;
    let mut weights = path.steps[best].dense_weights(space.len());
    if setup.penalty == AgentPenalty::L2 {
        // ℓ2 over the same λ: every live candidate, so no selection fits a frame unless the
        // space is small; λ* by the same hold-out.
        let grid: Vec<f64> = path.steps.iter().map(|s| s.lambda).collect();
        let (l2_steps, index, w) = l2_grid(
            &objective,
            &|w| {
                setup
                    .select
                    .criterion
                    .loss(&holdout_scores(holdout, setup.likelihood, w, decoder))
            },
            &live,
            &grid,
            &setup.path.termination,
            &mut |_| {},
        );
        best = index;
        weights = w;
        l2 = Some(l2_steps);
    }
    let (selection, compact) = Selection::from_weights(space, &weights).with_context(|| {
        format!(
            "λ* selects more than a feature frame carries ({} per family, {} of pairs)",
            Family::Unary.capacity(),
            Family::Pair.capacity()
        )
    })?;
    let step = &path.steps[best.min(path.steps.len() - 1)];
    let model = AgentModel::of_selection(
        selection,
        compact,
        TrainingInfo {
            regularizer: setup.penalty.name().into(),
            lambda: l2
                .as_ref()
                .map_or(step.lambda, |s: &Vec<L2Step>| s[best].lambda),
            optimizer: setup.path.optimizer.name().into(),
            iterations: path.steps.iter().map(|s| s.iterations).sum(),
            evaluations: path.steps.iter().map(|s| s.evaluations).sum(),
            objective: step.objective,
            seconds: path.seconds,
            data_sha256: Vec::new(),
            frames: train.frames(),
            sequence_length: setup.sequence_length,
            note: note.into(),
            likelihood: setup.likelihood.name().into(),
        },
    );
    Ok(AgentPath {
        task: space.spec.task,
        spec: space.spec,
        candidates: space.len(),
        live: live.iter().filter(|l| **l).count(),
        best,
        path,
        holdout: holdout_steps,
        model,
        l2,
        seconds: began.elapsed().as_secs_f64(),
    })
}

/// The smallest λ with the empty model optimal, over the live candidates.
pub fn agent_lambda_max(train: &SpaceData, likelihood: Likelihood) -> f64 {
    lambda_max(&SpaceObjective::new(train, likelihood), &train.live())
}
