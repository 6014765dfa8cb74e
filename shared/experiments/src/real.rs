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

mod heuristics;
pub use heuristics::{HEURISTICS, Nearest, heuristic_rows, tune};

mod models;
use models::features_of;
pub use models::{crfsuite_rows, generated_rows, seeker_rows};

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
