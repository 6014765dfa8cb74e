//! Recognition on real data (`tests/data/real`): SkillCorner's whole match (the ball holder,
//! the team in possession) and Hawk-Eye's two windows (the team in possession), trained on
//! one half and tested on the other, then the reverse. Every method is scored on the same
//! frames, with the breakdown a reader needs: the ball seen or unseen, and the first second
//! after a change of possession.
//!
//! The labels are the providers' automatic pipelines', not a human's, and the broadcast hides
//! players (`tests/data/real/README.md`).

mod figure;

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use seeker_crf::Likelihood;
use seeker_crf::agent::{AgentData, AgentDecoder, AgentModel, argmax, labelled_runs};
use seeker_features::agent::AgentFeatures;
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::ball::ball_relative;

use crate::learning::select_agent_on;

mod crfsuite;
pub use crfsuite::Peer;
use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN, TRACK_UNTRACKED, TrackFrame};
use seeker_imports::tracks::{Units, read_tracks};

/// What a frame's label says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// The player holding the ball, among those on the broadcast, or none.
    Holder,
    /// The team in possession (home, away) or none.
    Team,
}

impl Task {
    pub fn name(self) -> &'static str {
        match self {
            Task::Holder => "ball holder",
            Task::Team => "team in possession",
        }
    }

    /// The agent model's catalog for the task.
    pub fn catalog(self) -> AgentCatalog {
        match self {
            Task::Holder => AgentCatalog::Holder,
            Task::Team => AgentCatalog::Team,
        }
    }
}

/// One labelled stream (a half, a window).
#[derive(Debug, Clone)]
pub struct Stream {
    pub name: String,
    pub task: Task,
    pub frames: Vec<TrackFrame>,
    /// Per team index of the frames' agents, its class (team task: home 0, away 1).
    team_class: Vec<u8>,
    /// The recording's sizes, as an import's metadata states them: its field (the players'
    /// reach), its rate, and an agent's radius a 250th of the field's length (a football
    /// player's reach about the ball, 0.4 m).
    pub sizes: seeker_features::space::Sizes,
}

/// The team task's classes, in the order of their label values.
pub const TEAM_CLASSES: [&str; 2] = ["home", "away"];

impl Stream {
    /// Reads `DIR/NAME.tracks.csv.gz` with the labels of `task` (`NAME.holder…`,
    /// `NAME.team…`); `frames` keeps only the first ones (the quick form).
    pub fn read(dir: &Path, name: &str, task: Task, frames: Option<usize>) -> Result<Self> {
        let open = |kind: &str| {
            let path = dir.join(format!("{name}.{kind}.csv.gz"));
            seeker_league::ssl_log::open(&path)
                .map(std::io::BufReader::new)
                .with_context(|| format!("cannot open {}", path.display()))
        };
        let mut tracks = read_tracks(open("tracks")?, Units::Metres)
            .with_context(|| format!("{name}.tracks.csv.gz"))?;
        let classes: Vec<String> = TEAM_CLASSES.iter().map(|c| c.to_string()).collect();
        let labels = match task {
            Task::Holder => "holder",
            Task::Team => "team",
        };
        tracks
            .apply_labels(open(labels)?, Some(&classes))
            .with_context(|| format!("{name}.{labels}.csv.gz"))?;
        let team_class = tracks
            .teams
            .iter()
            .map(|t| {
                TEAM_CLASSES
                    .iter()
                    .position(|c| c == t)
                    .map(|k| k as u8)
                    .with_context(|| format!("{name}: team {t:?} is neither home nor away"))
            })
            .collect::<Result<Vec<u8>>>()?;
        // The team catalog reads team k as class k (the import numbers teams so when the
        // classes name them), as the live feature server does.
        anyhow::ensure!(
            task != Task::Team
                || team_class
                    .iter()
                    .enumerate()
                    .all(|(k, &c)| usize::from(c) == k),
            "{name}: the teams are {:?}; the team task needs home, away in that order",
            tracks.teams
        );
        let (length, width) = tracks.field_mm;
        let sizes = seeker_features::space::Sizes {
            field_length_mm: length,
            field_width_mm: width,
            agent_radius_mm: length / crate::agent_path::DEFAULT_RADIUS_PER_LENGTH,
            rate_hz: tracks.rate.map_or(10.0, |r| r.hz()),
        };
        let mut frames_read = tracks.frames;
        if let Some(n) = frames {
            frames_read.truncate(n);
        }
        Ok(Self {
            name: name.to_string(),
            task,
            frames: frames_read,
            team_class,
            sizes,
        })
    }

    fn class_of(&self, team: u8) -> u8 {
        self.team_class
            .get(usize::from(team))
            .copied()
            .unwrap_or(LABEL_NONE)
    }
}

/// Agreement on a set of frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    pub frames: usize,
    pub agree: usize,
}

impl Rate {
    fn add(&mut self, agree: bool) {
        self.frames += 1;
        self.agree += usize::from(agree);
    }

    /// Agreement in percent (NaN on no frames).
    pub fn percent(&self) -> f64 {
        100.0 * self.agree as f64 / self.frames as f64
    }
}

/// Agreement with the labels, over the frames whose label is known, and by kind of frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    /// Every frame with a known label (none included).
    pub all: Rate,
    /// Frames labelled with a holder (an agent) or a team: not none.
    pub held: Rate,
    pub ball_seen: Rate,
    pub ball_unseen: Rate,
    /// Frames labelled with a holder (or team) while the ball is unseen: where only context
    /// can say who has it.
    pub held_ball_unseen: Rate,
    /// The first second after the label changed from one holder (or team) to another.
    pub after_change: Rate,
}

/// How long after a change of possession a frame counts as "after a change", s.
pub const AFTER_CHANGE_S: f64 = 1.0;

/// The per-class figures of `predicted` against the stream's labels.
pub fn class_scores(stream: &Stream, predicted: &[u8]) -> seeker_features::metrics::Scores {
    let truth: Vec<u8> = stream.frames.iter().map(|f| f.header.truth_label).collect();
    seeker_features::metrics::score(stream.task.catalog(), &truth, predicted)
}

/// Scores `predicted` (one label per frame) against the stream's labels.
pub fn score(stream: &Stream, predicted: &[u8]) -> Breakdown {
    let mut b = Breakdown::default();
    let (mut last, mut changed_at) = (None::<u8>, None::<f64>);
    for (f, &p) in stream.frames.iter().zip(predicted) {
        let label = f.header.truth_label;
        if label == LABEL_UNKNOWN {
            continue;
        }
        if label != LABEL_NONE {
            if last.is_some_and(|l| l != label) {
                changed_at = Some(f.t_frame);
            }
            last = Some(label);
        }
        let agree = p == label;
        b.all.add(agree);
        if label != LABEL_NONE {
            b.held.add(agree);
        }
        if f.ball.status == TRACK_UNTRACKED {
            b.ball_unseen.add(agree);
            if label != LABEL_NONE {
                b.held_ball_unseen.add(agree);
            }
        } else {
            b.ball_seen.add(agree);
        }
        if changed_at.is_some_and(|t| f.t_frame - t < AFTER_CHANGE_S) {
            b.after_change.add(agree);
        }
    }
    b
}

/// "Nearest to the ball", the rule a user would try first, in three strengths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Nearest {
    /// Nobody holds the ball when the nearest player is further than this, mm (holder task;
    /// infinite for the team task's plain rule).
    pub within_mm: f64,
    /// Keep the last answer while the ball is unseen (and, for a holder, on the broadcast).
    pub carry: bool,
    /// Hysteresis: keep the current holder (team) while it is at most this much further from
    /// the ball than the nearest other, mm.
    pub margin_mm: f64,
}

impl Nearest {
    /// One label per frame of `stream`.
    pub fn predict(&self, stream: &Stream) -> Vec<u8> {
        let mut out = Vec::with_capacity(stream.frames.len());
        let mut current = LABEL_NONE;
        for f in &stream.frames {
            let agents = f.agents();
            let present = |s: u8| agents.get(usize::from(s)).is_some_and(|a| a.present());
            let Some(relative) = ball_relative(f) else {
                let keep = self.carry
                    && match stream.task {
                        Task::Holder => current != LABEL_NONE && present(current),
                        Task::Team => current != LABEL_NONE,
                    };
                if !keep {
                    current = LABEL_NONE;
                }
                out.push(current);
                continue;
            };
            let distance = |s: usize| relative.agents[s].map_or(f64::INFINITY, |a| a.distance_mm);
            let nearest_where = |keep: &dyn Fn(usize) -> bool| {
                (0..agents.len())
                    .filter(|&s| agents[s].present() && keep(s))
                    .map(|s| (distance(s), s))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
            };
            current = match stream.task {
                Task::Holder => match nearest_where(&|_| true) {
                    Some((d, s)) if d <= self.within_mm => {
                        let held = current != LABEL_NONE
                            && present(current)
                            && distance(usize::from(current)) <= self.within_mm
                            && distance(usize::from(current)) <= d + self.margin_mm;
                        if held { current } else { s as u8 }
                    }
                    _ => LABEL_NONE,
                },
                Task::Team => {
                    let class = |s: usize| stream.class_of(agents[s].team);
                    match nearest_where(&|_| true) {
                        Some((d, s)) if d <= self.within_mm => {
                            let own = (current != LABEL_NONE)
                                .then(|| nearest_where(&|k| class(k) == current))
                                .flatten();
                            match own {
                                Some((own_d, _)) if own_d <= d + self.margin_mm => current,
                                _ => class(s),
                            }
                        }
                        _ => LABEL_NONE,
                    }
                }
            };
            out.push(current);
        }
        out
    }
}

/// The heuristics' variants, each tuned on the training half over these grids.
const WITHIN_MM: [f64; 8] = [
    500.0,
    1000.0,
    1500.0,
    2000.0,
    3000.0,
    5000.0,
    10_000.0,
    f64::INFINITY,
];
const MARGIN_MM: [f64; 6] = [250.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0];

/// The heuristic methods, from plain to the strongest: (name, carry-forward, radii tried,
/// margins tried). "Any distance" is the rule as a user states it (the nearest player always
/// holds a seen ball); the others choose their radius on the training half.
pub const HEURISTICS: [(&str, bool, &[f64], &[f64]); 4] = [
    ("nearest to ball", false, &WITHIN_MM, &[0.0]),
    ("nearest + carry-forward", true, &WITHIN_MM, &[0.0]),
    (
        "nearest + carry-forward, any distance",
        true,
        &[f64::INFINITY],
        &[0.0],
    ),
    ("nearest + carry + hysteresis", true, &WITHIN_MM, &MARGIN_MM),
];

/// The best parameters of heuristic `which` (an index of [`HEURISTICS`]) on `train`.
pub fn tune(which: usize, train: &[&Stream]) -> Nearest {
    let (_, carry, radii, margins) = HEURISTICS[which];
    let mut best = (f64::NEG_INFINITY, None);
    for &within_mm in radii {
        for &margin_mm in margins {
            let rule = Nearest {
                within_mm,
                carry,
                margin_mm,
            };
            let (agree, frames) = train.iter().fold((0, 0), |(a, n), s| {
                let b = score(s, &rule.predict(s)).all;
                (a + b.agree, n + b.frames)
            });
            let rate = agree as f64 / frames.max(1) as f64;
            if rate > best.0 {
                best = (rate, Some(rule));
            }
        }
    }
    best.1.expect("the grids are not empty")
}

/// One method on one split.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    pub task: Task,
    pub method: String,
    pub trained_on: String,
    pub tested_on: String,
    /// Agreement on the stream it was trained (tuned) on.
    pub train: Breakdown,
    pub test: Breakdown,
    /// Seconds to fit (tune) on the training stream.
    pub fit_s: f64,
    /// What was fitted, in words.
    pub fitted: String,
    /// Per class on the tested stream: precision, recall, F1, macro-F1 (`None` in a row kept
    /// from a report written before they were measured).
    #[serde(default)]
    pub test_scores: Option<seeker_features::metrics::Scores>,
}

/// Models by name (`team-skillcorner-p1`).
pub type NamedModels = Vec<(String, AgentModel)>;

/// Every row of the benchmark, and what it ran on.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RealReport {
    pub quick: bool,
    /// Whether python-crfsuite's rows were run (`--crfsuite PYTHON`).
    pub peer: bool,
    pub rows: Vec<Row>,
    /// Frames per stream read.
    pub streams: Vec<(String, usize)>,
    /// The methods whose rows are kept from an earlier report, and its file.
    #[serde(default)]
    pub kept: Vec<Kept>,
    /// Seeker's models, by task and training half (`team-skillcorner-p1`): files the live
    /// classifier runs.
    #[serde(skip)]
    pub models: NamedModels,
}

/// A method's rows taken from an earlier report of the same streams
/// ([`RealReport::keep_rows_from`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Kept {
    pub method: String,
    pub from: String,
}

/// The streams: SkillCorner's halves for both tasks, Hawk-Eye's windows for the team task.
pub struct RealData {
    pub holder: [Stream; 2],
    pub team: [Stream; 2],
    pub hawkeye: Vec<Stream>,
}

impl RealData {
    /// Reads `dir` (tests/data/real); `frames` keeps the first ones of each stream.
    pub fn read(dir: &Path, frames: Option<usize>) -> Result<Self> {
        let sc = |half: &str, task| Stream::read(dir, &format!("skillcorner-{half}"), task, frames);
        Ok(Self {
            holder: [sc("p1", Task::Holder)?, sc("p2", Task::Holder)?],
            team: [sc("p1", Task::Team)?, sc("p2", Task::Team)?],
            hawkeye: vec![
                Stream::read(dir, "hawkeye-p1", Task::Team, frames)?,
                Stream::read(dir, "hawkeye-p2", Task::Team, frames)?,
            ],
        })
    }
}

/// The heuristics on both tasks: tuned on one half, tested on the other (both ways), and for
/// the team task on Hawk-Eye's windows as well (tuned on the whole SkillCorner match).
pub fn heuristic_rows(data: &RealData) -> Vec<Row> {
    let mut rows = Vec::new();
    for (which, (method, ..)) in HEURISTICS.iter().enumerate() {
        for streams in [&data.holder, &data.team] {
            for (train, test) in [(&streams[0], &streams[1]), (&streams[1], &streams[0])] {
                let start = Instant::now();
                let rule = tune(which, &[train]);
                let fit_s = start.elapsed().as_secs_f64();
                let predicted = rule.predict(test);
                rows.push(Row {
                    task: train.task,
                    method: method.to_string(),
                    trained_on: train.name.clone(),
                    tested_on: test.name.clone(),
                    train: score(train, &rule.predict(train)),
                    test: score(test, &predicted),
                    fit_s,
                    fitted: describe(&rule),
                    test_scores: Some(class_scores(test, &predicted)),
                });
            }
        }
        let start = Instant::now();
        let rule = tune(which, &[&data.team[0], &data.team[1]]);
        let fit_s = start.elapsed().as_secs_f64();
        for test in &data.hawkeye {
            let predicted = rule.predict(test);
            rows.push(Row {
                task: Task::Team,
                method: method.to_string(),
                trained_on: "skillcorner".into(),
                tested_on: test.name.clone(),
                train: Breakdown::default(),
                test: score(test, &predicted),
                fit_s,
                fitted: describe(&rule),
                test_scores: Some(class_scores(test, &predicted)),
            });
        }
    }
    rows
}

/// A stream's features in `catalog` (made over the whole stream, in order).
fn features_of(catalog: AgentCatalog, stream: &Stream) -> Vec<AgentFeatures> {
    let mut extractor = catalog.extractor();
    stream.frames.iter().map(|f| extractor.process(f)).collect()
}

/// One label per frame by `decoder`.
fn decode(model: &AgentModel, features: &[AgentFeatures], decoder: AgentDecoder) -> Vec<u8> {
    model
        .marginals_of(features, decoder)
        .iter()
        .map(|m| model.catalog().label_of_slot(argmax(m)))
        .collect()
}

struct Quiet;
impl crate::Progress for Quiet {
    fn phase(&mut self, _: &str, _: u64) {}
    fn step(&mut self, _: &str) {}
}

/// The fixed lag of half a second at the stream's own rate, frames.
fn half_second(stream: &Stream) -> usize {
    let hz = seeker_frames::FrameRate::of_times(stream.frames.iter().map(|f| f.t_frame))
        .map_or(10.0, |r| r.hz());
    (0.5 * hz).round().max(1.0) as usize
}

/// Seeker's agent model on both tasks: trained for the live filter on the first 80 % of one
/// half (ℓ2, λ chosen on its last 20 %), tested on the other half live, at a lag of 0.5 s
/// and offline; the team model trained on the first half is tested on Hawk-Eye's windows too.
pub fn seeker_rows(data: &RealData) -> Result<(Vec<Row>, NamedModels)> {
    let mut rows = Vec::new();
    let mut models = Vec::new();
    for streams in [&data.holder, &data.team] {
        for (k, (train, test)) in [(&streams[0], &streams[1]), (&streams[1], &streams[0])]
            .into_iter()
            .enumerate()
        {
            let catalog = train.task.catalog();
            let start = Instant::now();
            let features = features_of(catalog, train);
            let cut = features.len() * 4 / 5;
            let fit_data = AgentData::from_features(
                labelled_runs(catalog, &features[..cut], &train.frames[..cut]),
                1000,
            )
            .with_context(|| format!("{} ({})", train.name, train.task.name()))?;
            let holdout = Stream {
                frames: train.frames[cut..].to_vec(),
                ..train.clone()
            };
            let holdout_features = &features[cut..];
            let selected = select_agent_on(
                catalog,
                &fit_data,
                &|model, decoder| {
                    let b = score(&holdout, &decode(model, holdout_features, decoder));
                    1.0 - b.all.agree as f64 / b.all.frames.max(1) as f64
                },
                Likelihood::Filter,
                1000,
                1e-4,
                &format!(
                    "seeker benchmark real: the {} on the first 80 % of {}, λ on the rest",
                    train.task.name(),
                    train.name
                ),
                &mut Quiet,
            );
            let fit_s = start.elapsed().as_secs_f64();
            let fitted = format!(
                "ℓ2 λ {:.3} on {} frames, {} weights active",
                selected.lambda,
                selected.frames,
                selected.model.active_features()
            );
            let mut tests = vec![test];
            if k == 0 && train.task == Task::Team {
                tests.extend(&data.hawkeye);
            }
            for test in tests {
                let test_features = features_of(catalog, test);
                for (method, decoder) in [
                    ("Seeker agent CRF, live (filter)", AgentDecoder::Filter),
                    (
                        "Seeker agent CRF, lag 0.5 s",
                        AgentDecoder::Lag(half_second(test)),
                    ),
                    ("Seeker agent CRF, offline (Viterbi)", AgentDecoder::Viterbi),
                ] {
                    let predicted = decode(&selected.model, &test_features, decoder);
                    rows.push(Row {
                        task: train.task,
                        method: method.to_string(),
                        trained_on: train.name.clone(),
                        tested_on: test.name.clone(),
                        train: score(train, &decode(&selected.model, &features, decoder)),
                        test: score(test, &predicted),
                        fit_s,
                        fitted: fitted.clone(),
                        test_scores: Some(class_scores(test, &predicted)),
                    });
                }
            }
            models.push((format!("{}-{}", catalog, train.name), selected.model));
        }
    }
    Ok((rows, models))
}

/// Seeker's agent model over the space generated from each stream's own sizes: the ℓ1 path on
/// the first 80 % of one half for the live filter, λ* by the task's criterion (macro-F1 of
/// the filter) on the rest, tested on the other half live, at a lag of 0.5 s and offline; the
/// team model trained on the first half on Hawk-Eye's windows too. The rows of `seeker_rows`,
/// with selection.
pub fn generated_rows(data: &RealData, quick: bool) -> Result<(Vec<Row>, NamedModels)> {
    let mut rows = Vec::new();
    let mut models = Vec::new();
    for streams in [&data.holder, &data.team] {
        for (k, (train, test)) in [(&streams[0], &streams[1]), (&streams[1], &streams[0])]
            .into_iter()
            .enumerate()
        {
            let task = train.task.catalog();
            let start = Instant::now();
            let cut = train.frames.len() * 4 / 5;
            let (fit_data, holdout) = crate::agent_path::prepare(
                task,
                train.sizes,
                &[&train.frames[..cut]],
                &[&train.frames[cut..]],
                1000,
            )
            .with_context(|| format!("{} ({})", train.name, train.task.name()))?;
            let mut setup = crate::agent_path::AgentPathSetup::new(task, fit_data.frames());
            setup.path.patience = Some(GENERATED_PATIENCE);
            // A quick run's path is a sketch: coarse steps, few of them, short fits (the
            // holder's 23 slots cost 15 µs a frame an evaluation, its small λ hundreds of
            // evaluations a step).
            if quick {
                setup.path.ratio = 0.6;
                setup.path.max_steps = 8;
                setup.path.patience = Some(3);
                setup.path.termination.max_iterations = 100;
            }
            let walked = crate::agent_path::walk(
                &fit_data,
                &holdout,
                &setup,
                &format!(
                    "seeker benchmark real: the {} on the first 80 % of {}, λ on the rest ({})",
                    train.task.name(),
                    train.name,
                    setup.select.name()
                ),
                &mut |_, _| {},
            )?;
            let fit_s = start.elapsed().as_secs_f64();
            let h = &walked.holdout[walked.best];
            let fitted = format!(
                "ℓ1 over {} candidates: {} selected ({} quantities) at λ {:.3}, by {}",
                walked.candidates,
                walked.model.active_features(),
                h.quantities,
                walked.best_step().lambda,
                setup.select.name()
            );
            let model = walked.model;
            let mut tests = vec![test];
            if k == 0 && train.task == Task::Team {
                tests.extend(&data.hawkeye);
            }
            for test in tests {
                for (method, decoder) in [
                    ("Seeker generated ℓ1, live (filter)", AgentDecoder::Filter),
                    (
                        "Seeker generated ℓ1, lag 0.5 s",
                        AgentDecoder::Lag(half_second(test)),
                    ),
                    (
                        "Seeker generated ℓ1, offline (Viterbi)",
                        AgentDecoder::Viterbi,
                    ),
                ] {
                    let predicted = model.decode(&test.frames, decoder);
                    rows.push(Row {
                        task: train.task,
                        method: method.to_string(),
                        trained_on: train.name.clone(),
                        tested_on: test.name.clone(),
                        train: score(train, &model.decode(&train.frames, decoder)),
                        test: score(test, &predicted),
                        fit_s,
                        fitted: fitted.clone(),
                        test_scores: Some(class_scores(test, &predicted)),
                    });
                }
            }
            models.push((format!("{}-generated-{}", task, train.name), model));
        }
    }
    Ok((rows, models))
}

/// The generated path stops this many λ past its best hold-out figure.
const GENERATED_PATIENCE: usize = 10;

fn describe(rule: &Nearest) -> String {
    let mut s = if rule.within_mm.is_finite() {
        format!("within {:.1} m", rule.within_mm / 1000.0)
    } else {
        "any distance".to_string()
    };
    if rule.margin_mm > 0.0 {
        s += &format!(", margin {:.2} m", rule.margin_mm / 1000.0);
    }
    s
}

/// python-crfsuite on both tasks and the same splits as [`seeker_rows`] ([`Peer`]); a quick
/// run tunes its ℓ1 over two of the grid's c1 (a sketch, as the quick form's paths are).
pub fn crfsuite_rows(data: &RealData, peer: &Peer, quick: bool) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for streams in [&data.holder, &data.team] {
        for (k, (train, test)) in [(&streams[0], &streams[1]), (&streams[1], &streams[0])]
            .into_iter()
            .enumerate()
        {
            let mut tests = vec![test];
            if k == 0 && train.task == Task::Team {
                tests.extend(&data.hawkeye);
            }
            rows.extend(crfsuite::rows(peer, train, &tests, quick)?);
        }
    }
    Ok(rows)
}

/// Which of Seeker's agent models a benchmark runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Spaces {
    /// The hand-written catalogs (ℓ2).
    Catalog,
    /// The generated spaces (ℓ1).
    Generated,
    Both,
}

/// The benchmark over `dir`, with python-crfsuite's rows where a `peer` is given.
pub fn benchmark(dir: &Path, quick: bool, peer: Option<&Peer>) -> Result<RealReport> {
    benchmark_of(dir, quick, peer, Spaces::Both)
}

/// [`benchmark`] of the agent models `spaces` names.
pub fn benchmark_of(
    dir: &Path,
    quick: bool,
    peer: Option<&Peer>,
    spaces: Spaces,
) -> Result<RealReport> {
    if let Some(peer) = peer {
        peer.check()?;
    }
    // The quick form: the first 3 minutes of each SkillCorner half, 20 s of each window.
    let data = RealData::read(dir, quick.then_some(1800))?;
    let mut streams: Vec<(String, usize)> = Vec::new();
    for s in data.holder.iter().chain(&data.team).chain(&data.hawkeye) {
        streams.push((format!("{} ({})", s.name, s.task.name()), s.frames.len()));
    }
    let mut rows = heuristic_rows(&data);
    let mut models = Vec::new();
    if spaces != Spaces::Generated {
        let (seeker, catalog_models) = seeker_rows(&data)?;
        rows.extend(seeker);
        models.extend(catalog_models);
    }
    if spaces != Spaces::Catalog {
        let (generated, generated_models) = generated_rows(&data, quick)?;
        rows.extend(generated);
        models.extend(generated_models);
    }
    if let Some(peer) = peer {
        rows.extend(crfsuite_rows(&data, peer, quick)?);
    }
    Ok(RealReport {
        quick,
        peer: peer.is_some(),
        rows,
        streams,
        kept: Vec::new(),
        models,
    })
}

impl RealReport {
    /// Reads a report `seeker benchmark real --json` (or its `real-data.json`) wrote.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the report {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a report of `seeker benchmark real` (its real-data.json)",
                path.display()
            )
        })
    }

    /// Adds the rows of every method of `earlier` that this report has none of: a long
    /// peer's fits (python-crfsuite's tuned grid takes half an hour) need not be run again to
    /// re-score Seeker. The streams must be the same frames, or the rows would not compare.
    pub fn keep_rows_from(&mut self, earlier: &RealReport, from: &str) -> Result<()> {
        if earlier.quick != self.quick || earlier.streams != self.streams {
            anyhow::bail!(
                "{from} was scored on other frames (quick {}, streams {:?}) than this run \
                 (quick {}, streams {:?}): its rows would not compare",
                earlier.quick,
                earlier.streams,
                self.quick,
                self.streams
            );
        }
        let present: std::collections::BTreeSet<String> =
            self.rows.iter().map(|r| r.method.clone()).collect();
        let mut methods = Vec::new();
        for row in &earlier.rows {
            if !present.contains(&row.method) {
                if !methods.contains(&row.method) {
                    methods.push(row.method.clone());
                }
                self.rows.push(row.clone());
            }
        }
        for method in methods {
            let kept_earlier = earlier.kept.iter().find(|k| k.method == method);
            self.kept.push(Kept {
                from: kept_earlier.map_or_else(|| from.to_string(), |k| k.from.clone()),
                method,
            });
        }
        Ok(())
    }

    /// Writes `<out>/real-data.{json,md,png,svg}`.
    pub fn write(&self, out: &Path) -> Result<()> {
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        crate::write_result(
            out,
            "real-data",
            self,
            self.markdown(),
            figure::real_agreement,
        )
    }

    /// The report as a Markdown table per task.
    pub fn markdown(&self) -> String {
        let mut out = String::from(
            "# Recognition on real data\n\n\
             SkillCorner, Bayern München – Borussia Dortmund (2019-11-09), 10 Hz broadcast \
             tracking; Hawk-Eye, Japan – Korea DPR (U20 Women's World Cup 2024), 50 Hz. The \
             labels are the providers' automatic pipelines', not a human's, and the broadcast \
             hides players (`tests/data/real/README.md`). Agreement in % of the frames whose \
             label is known; fitted on `trained on`, scored on `tested on`.\n\n",
        );
        if self.quick {
            out += "**Quick form**: the first 1,800 frames of each stream only.\n\n";
        }
        if !self.kept.is_empty() {
            let mut files: Vec<&str> = Vec::new();
            for k in &self.kept {
                if !files.contains(&k.from.as_str()) {
                    files.push(&k.from);
                }
            }
            out += &format!(
                "**Rows kept from an earlier run** of the same frames (`--keep-rows-from`): {}.\n\n",
                files
                    .iter()
                    .map(|f| {
                        let methods: Vec<&str> = self
                            .kept
                            .iter()
                            .filter(|k| k.from == *f)
                            .map(|k| k.method.as_str())
                            .collect();
                        format!("{} from `{f}`", methods.join(", "))
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            );
        }
        let peer_rows = self
            .rows
            .iter()
            .any(|r| r.method.starts_with("python-crfsuite"));
        if !self.peer && !peer_rows {
            out += "**python-crfsuite was not run** (`--crfsuite PYTHON` names a Python with \
                    `pycrfsuite`): its rows are missing.\n\n";
        }
        for task in [Task::Holder, Task::Team] {
            out += &format!("## {}\n\n", task.name());
            out += "| method | trained on | tested on | all | held | ball seen | ball unseen | held, ball unseen | 1 s after a change | macro-F1 | on the training stream | fit s | fitted |\n";
            out += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
            for r in self.rows.iter().filter(|r| r.task == task) {
                let p = |rate: Rate| {
                    if rate.frames == 0 {
                        "–".to_string()
                    } else {
                        format!("{:.1} ({})", rate.percent(), rate.frames)
                    }
                };
                let macro_f1 = r
                    .test_scores
                    .as_ref()
                    .map_or("–".to_string(), |s| format!("{:.3}", s.macro_f1));
                out += &format!(
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
                    r.method,
                    r.trained_on,
                    r.tested_on,
                    p(r.test.all),
                    p(r.test.held),
                    p(r.test.ball_seen),
                    p(r.test.ball_unseen),
                    p(r.test.held_ball_unseen),
                    p(r.test.after_change),
                    macro_f1,
                    p(r.train.all),
                    r.fit_s,
                    r.fitted
                );
            }
            out += "\n";
        }
        out += "Streams read: ";
        out += &self
            .streams
            .iter()
            .map(|(n, f)| format!("{n} {f} frames"))
            .collect::<Vec<_>>()
            .join("; ");
        out += ".\n";
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::{Header, TRACK_UPDATED};

    /// A frame as (the ball's x if seen, [(team, x)] with NaN for absent, label).
    type Sketch<'a> = (Option<f32>, &'a [(u8, f32)], u8);

    /// A stream of sketched frames: agents and ball on the line y = 0.
    fn stream(task: Task, frames: &[Sketch]) -> Stream {
        let frames = frames
            .iter()
            .enumerate()
            .map(|(k, (ball, agents, label))| {
                let mut f = TrackFrame::zeroed();
                f.header = Header::new(k as u64, 0, *label);
                f.t_frame = k as f64 * 0.1;
                f.num_agents = agents.len() as u32;
                for (slot, &(team, x)) in f.agents.iter_mut().zip(agents.iter()) {
                    slot.x = x;
                    slot.team = team;
                    slot.status = if x.is_nan() {
                        TRACK_UNTRACKED
                    } else {
                        TRACK_UPDATED
                    };
                }
                if let Some(x) = ball {
                    f.ball.x = *x;
                    f.ball.status = TRACK_UPDATED;
                }
                f
            })
            .collect();
        Stream {
            name: "test".into(),
            task,
            frames,
            team_class: vec![0, 1],
            sizes: seeker_features::space::Sizes {
                field_length_mm: 105_000.0,
                field_width_mm: 68_000.0,
                agent_radius_mm: 420.0,
                rate_hz: 10.0,
            },
        }
    }

    const N: u8 = LABEL_NONE;
    const U: u8 = LABEL_UNKNOWN;

    #[test]
    fn nearest_carry_and_hysteresis_do_what_they_say() {
        let nan = f32::NAN;
        let s = stream(
            Task::Holder,
            &[
                (Some(0.0), &[(0, 100.0), (1, 900.0)], 0),
                (None, &[(0, 100.0), (1, 900.0)], 0),
                (Some(480.0), &[(0, 450.0), (1, 540.0)], 0),
                (Some(520.0), &[(0, 450.0), (1, 540.0)], 1),
                (None, &[(0, nan), (1, 540.0)], 1),
                (Some(9000.0), &[(0, 0.0), (1, 540.0)], N),
                (Some(0.0), &[(0, 0.0), (1, 540.0)], U),
            ],
        );
        let plain = Nearest {
            within_mm: 1000.0,
            carry: false,
            margin_mm: 0.0,
        };
        assert_eq!(plain.predict(&s), [0, N, 0, 1, N, N, 0]);
        let carry = Nearest {
            carry: true,
            ..plain
        };
        // The holder is carried while unseen balls last, and dropped when it leaves the frame.
        assert_eq!(carry.predict(&s), [0, 0, 0, 1, 1, N, 0]);
        let sticky = Nearest {
            margin_mm: 100.0,
            ..carry
        };
        // Agent 1 is nearer at frame 3, but by less than the margin: agent 0 keeps the ball.
        assert_eq!(sticky.predict(&s), [0, 0, 0, 0, N, N, 0]);

        let b = score(&s, &carry.predict(&s));
        assert_eq!(
            (b.all.frames, b.all.agree),
            (6, 6),
            "the unknown frame is not scored"
        );
        assert_eq!(
            (b.held.frames, b.ball_unseen.frames, b.ball_seen.frames),
            (5, 2, 4)
        );
        assert_eq!(
            (b.held_ball_unseen.frames, b.held_ball_unseen.agree),
            (2, 2)
        );
        // The holder changes 0 → 1 at frame 3 (0.3 s): frames 3 and 4 are within 1 s of it,
        // and the none at 0.5 s too.
        assert_eq!(b.after_change.frames, 3);
    }

    #[test]
    fn the_team_rule_names_the_nearest_players_team_and_holds_it_with_a_margin() {
        let s = stream(
            Task::Team,
            &[
                (Some(0.0), &[(0, 100.0), (1, 900.0)], 0),
                (Some(480.0), &[(0, 420.0), (1, 560.0)], 0),
                (None, &[(0, 420.0), (1, 560.0)], 1),
                (Some(600.0), &[(0, 420.0), (1, 560.0)], 1),
            ],
        );
        let carry = Nearest {
            within_mm: f64::INFINITY,
            carry: true,
            margin_mm: 0.0,
        };
        assert_eq!(carry.predict(&s), [0, 0, 0, 1]);
        let sticky = Nearest {
            margin_mm: 200.0,
            ..carry
        };
        assert_eq!(sticky.predict(&s), [0, 0, 0, 0]);
        let b = score(&s, &carry.predict(&s));
        assert_eq!((b.all.agree, b.all.frames), (3, 4));
    }

    #[test]
    fn tuning_finds_the_radius_that_fits_the_labels() {
        // Nobody holds a ball 2 m away; the holder is within 0.8 m.
        let s = stream(
            Task::Holder,
            &[
                (Some(0.0), &[(0, 800.0), (1, 5000.0)], 0),
                (Some(0.0), &[(0, 2000.0), (1, 5000.0)], N),
                (Some(0.0), &[(0, 700.0), (1, 5000.0)], 0),
            ],
        );
        let rule = tune(0, &[&s]);
        assert!(
            rule.within_mm >= 800.0 && rule.within_mm < 2000.0,
            "{rule:?}"
        );
        assert_eq!(score(&s, &rule.predict(&s)).all.agree, 3);
    }

    fn row(method: &str, agree: usize) -> Row {
        let rate = Rate { frames: 10, agree };
        let b = Breakdown {
            all: rate,
            ..Breakdown::default()
        };
        Row {
            task: Task::Team,
            method: method.into(),
            trained_on: "a".into(),
            tested_on: "b".into(),
            train: b,
            test: b,
            fit_s: 1.0,
            fitted: String::new(),
            test_scores: None,
        }
    }

    fn report(rows: Vec<Row>) -> RealReport {
        RealReport {
            quick: false,
            peer: false,
            rows,
            streams: vec![("a (team in possession)".into(), 10)],
            kept: Vec::new(),
            models: Vec::new(),
        }
    }

    #[test]
    fn kept_rows_are_the_methods_a_run_lacks_and_only_of_the_same_frames() {
        let mut now = report(vec![row("rule", 5), row("Seeker", 6)]);
        let older = report(vec![row("rule", 1), row("peer", 7), row("Seeker", 2)]);
        // An earlier report survives its own JSON (a row without per-class scores too).
        let text = serde_json::to_string(&older).unwrap();
        let mut older: RealReport = serde_json::from_str(&text).unwrap();
        older.kept.clear();
        now.keep_rows_from(&older, "old.json").unwrap();
        let rows: Vec<(&str, usize)> = now
            .rows
            .iter()
            .map(|r| (r.method.as_str(), r.test.all.agree))
            .collect();
        assert_eq!(rows, [("rule", 5), ("Seeker", 6), ("peer", 7)]);
        assert_eq!(
            now.kept,
            [Kept {
                method: "peer".into(),
                from: "old.json".into()
            }]
        );
        let md = now.markdown();
        assert!(md.contains("peer from `old.json`"), "{md}");
        // A second file adds nothing the first gave, and names where a kept row came from.
        let third = report(vec![row("peer", 9)]);
        now.keep_rows_from(&third, "third.json").unwrap();
        assert_eq!(now.rows.len(), 3);
        let mut other = report(vec![row("peer", 9)]);
        other.streams[0].1 = 11;
        let err = now.keep_rows_from(&other, "other.json").unwrap_err();
        assert!(err.to_string().contains("other frames"), "{err}");
    }
}
