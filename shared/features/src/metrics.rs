//! A recognizer judged per class: precision, recall and F1 beside the error rate, and their
//! mean over the classes (macro-F1), since a rare label hides behind a low error.
//!
//! The classes are a task's: the tag game's agents (one class per slot); a ball game's teams
//! and nobody (`team`); nobody and "an agent" (`holder`), where naming the right agent is the
//! hit and naming another is both a miss of the true one and a false alarm.

use serde::{Deserialize, Serialize};

use crate::agent_catalog::AgentCatalog;
use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN};

/// One class's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassScore {
    pub class: String,
    /// Frames whose true label is of the class.
    pub support: usize,
    /// Frames predicted of the class.
    pub predicted: usize,
    /// Frames of the class predicted exactly right.
    pub hits: usize,
    /// hits / predicted (0 where nothing was predicted).
    pub precision: f64,
    /// hits / support (0 where the class never occurs).
    pub recall: f64,
    /// The harmonic mean of the two (0 where either is).
    pub f1: f64,
}

/// A decoder's figures on some frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// Frames scored (their label known).
    pub frames: usize,
    pub errors: usize,
    pub error_rate: f64,
    /// Every class that occurs or is predicted, in the task's order.
    pub classes: Vec<ClassScore>,
    /// The mean F1 over `classes`.
    pub macro_f1: f64,
}

/// The class of a frame label in `task`, and the classes' names in order.
fn class_of(task: AgentCatalog, label: u8) -> Option<usize> {
    match (task, label) {
        (_, LABEL_UNKNOWN) => None,
        (AgentCatalog::Tag, LABEL_NONE) => None,
        (AgentCatalog::Tag, a) => Some(usize::from(a)),
        (AgentCatalog::Team, LABEL_NONE) => Some(2),
        (AgentCatalog::Team, c) => (c < 2).then_some(usize::from(c)),
        (AgentCatalog::Holder, LABEL_NONE) => Some(0),
        (AgentCatalog::Holder, _) => Some(1),
    }
}

fn class_name(task: AgentCatalog, class: usize) -> String {
    match task {
        AgentCatalog::Tag => format!("agent {class}"),
        AgentCatalog::Team => ["home", "away", "none"][class].to_string(),
        AgentCatalog::Holder => ["none", "an agent"][class].to_string(),
    }
}

/// `predicted` against `truth` (frame labels: agents, classes, [`LABEL_NONE`]); frames whose
/// truth is unknown are not scored. A hit is the exact label (in the holder task, naming
/// another agent is "an agent", but not a hit).
pub fn score(task: AgentCatalog, truth: &[u8], predicted: &[u8]) -> Scores {
    let rows = truth.iter().zip(predicted).filter_map(|(&t, &p)| {
        let tc = class_of(task, t)?;
        Some((tc, class_of(task, p), t == p))
    });
    tally(rows, |c| class_name(task, c))
}

/// Classes against classes: `truth[k]` (`None`: unknown, not scored) and `predicted[k]`
/// (`None`: no class said), named by `names`. What a per-agent activity recognizer is judged
/// by, every agent-frame a row.
pub fn score_classes(
    names: &[String],
    truth: &[Option<usize>],
    predicted: &[Option<usize>],
) -> Scores {
    let rows = truth.iter().zip(predicted).filter_map(|(&t, &p)| {
        let tc = t?;
        Some((tc, p, p == Some(tc)))
    });
    tally(rows, |c| {
        names.get(c).cloned().unwrap_or(format!("class {c}"))
    })
}

/// The figures of scored rows: (true class, predicted class, whether it is a hit).
fn tally(
    rows: impl Iterator<Item = (usize, Option<usize>, bool)>,
    name: impl Fn(usize) -> String,
) -> Scores {
    let mut support: Vec<usize> = Vec::new();
    let mut said: Vec<usize> = Vec::new();
    let mut hits: Vec<usize> = Vec::new();
    let grow = |v: &mut Vec<usize>, c: usize| {
        if v.len() <= c {
            v.resize(c + 1, 0);
        }
    };
    let (mut frames, mut errors) = (0, 0);
    for (tc, pc, hit) in rows {
        frames += 1;
        errors += usize::from(!hit);
        grow(&mut support, tc);
        support[tc] += 1;
        if let Some(pc) = pc {
            grow(&mut said, pc);
            said[pc] += 1;
        }
        if hit {
            grow(&mut hits, tc);
            hits[tc] += 1;
        }
    }
    let n = support.len().max(said.len());
    let get = |v: &[usize], c: usize| v.get(c).copied().unwrap_or(0);
    let classes: Vec<ClassScore> = (0..n)
        .filter(|&c| get(&support, c) + get(&said, c) > 0)
        .map(|c| {
            let (s, p, h) = (get(&support, c), get(&said, c), get(&hits, c));
            let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
            let (precision, recall) = (ratio(h, p), ratio(h, s));
            let f1 = if precision + recall > 0.0 {
                2.0 * precision * recall / (precision + recall)
            } else {
                0.0
            };
            ClassScore {
                class: name(c),
                support: s,
                predicted: p,
                hits: h,
                precision,
                recall,
                f1,
            }
        })
        .collect();
    let macro_f1 = if classes.is_empty() {
        0.0
    } else {
        classes.iter().map(|c| c.f1).sum::<f64>() / classes.len() as f64
    };
    Scores {
        frames,
        errors,
        error_rate: if frames == 0 {
            f64::NAN
        } else {
            errors as f64 / frames as f64
        },
        classes,
        macro_f1,
    }
}

impl Scores {
    /// The per-class table, in Markdown.
    pub fn table(&self) -> String {
        let mut s = String::from("| class | support | predicted | precision | recall | F1 |\n");
        s += "|---|---:|---:|---:|---:|---:|\n";
        for c in &self.classes {
            s += &format!(
                "| {} | {} | {} | {:.3} | {:.3} | {:.3} |\n",
                c.class, c.support, c.predicted, c.precision, c.recall, c.f1
            );
        }
        s += &format!(
            "\nmacro-F1 {:.3}; error {:.2} % of {} frames\n",
            self.macro_f1,
            100.0 * self.error_rate,
            self.frames
        );
        s
    }
}

/// What picks λ* on a path's hold-out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// The lowest error rate.
    #[default]
    Error,
    /// The highest macro-F1.
    MacroF1,
}

impl Criterion {
    pub fn name(self) -> &'static str {
        match self {
            Criterion::Error => "error",
            Criterion::MacroF1 => "macro-f1",
        }
    }

    /// How `--select-by` spells this criterion on a decoder: the decoder's name for its error
    /// (as before macro-F1 existed), `macro-f1:DECODER` for the other.
    pub fn on(self, decoder: &str) -> String {
        match self {
            Criterion::Error => decoder.to_string(),
            Criterion::MacroF1 => format!("macro-f1:{decoder}"),
        }
    }

    /// The loss a path minimizes over its steps: the error, or 1 − macro-F1.
    pub fn loss(self, s: &Scores) -> f64 {
        match self {
            Criterion::Error => s.error_rate,
            Criterion::MacroF1 => 1.0 - s.macro_f1,
        }
    }
}

impl std::str::FromStr for Criterion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "error" => Ok(Criterion::Error),
            "macro-f1" => Ok(Criterion::MacroF1),
            other => Err(format!("expected error or macro-f1, found {other:?}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: u8 = LABEL_NONE;
    const U: u8 = LABEL_UNKNOWN;

    #[test]
    fn per_class_figures_and_macro_f1_are_the_hand_computed_confusion() {
        // Holder: truth / predicted over 10 frames (one unknown, not scored).
        //   none → none ×4, none → agent 3 ×1, agent 3 → agent 3 ×2, agent 3 → agent 5 ×1,
        //   agent 5 → none ×1.
        let truth = [N, N, N, N, N, 3, 3, 3, 5, U];
        let predicted = [N, N, N, N, 3, 3, 3, 5, N, 3];
        let s = score(AgentCatalog::Holder, &truth, &predicted);
        assert_eq!((s.frames, s.errors), (9, 3));
        // none: support 5, predicted 5 (4 + the agent-5 frame), hits 4.
        let none = &s.classes[0];
        assert_eq!((none.support, none.predicted, none.hits), (5, 5, 4));
        assert!((none.precision - 0.8).abs() < 1e-12 && (none.recall - 0.8).abs() < 1e-12);
        assert!((none.f1 - 0.8).abs() < 1e-12);
        // An agent: support 4, predicted 4 (3, 3, 3, 5), hits 2: naming agent 5 for agent 3 is
        // a miss and a false alarm.
        let agent = &s.classes[1];
        assert_eq!((agent.support, agent.predicted, agent.hits), (4, 4, 2));
        assert!((agent.f1 - 0.5).abs() < 1e-12);
        assert!((s.macro_f1 - 0.65).abs() < 1e-12);
        assert!((s.error_rate - 3.0 / 9.0).abs() < 1e-12);
    }

    #[test]
    fn classes_against_classes_count_unknown_truth_out_and_no_prediction_as_a_miss() {
        let names: Vec<String> = ["goalie", "marking", "shooting"].map(String::from).to_vec();
        let truth = [Some(0), Some(1), Some(1), Some(2), None, Some(1)];
        let predicted = [Some(0), Some(1), Some(2), None, Some(2), Some(1)];
        let s = score_classes(&names, &truth, &predicted);
        assert_eq!((s.frames, s.errors), (5, 2));
        let by: Vec<(&str, usize, usize, usize)> = s
            .classes
            .iter()
            .map(|c| (c.class.as_str(), c.support, c.predicted, c.hits))
            .collect();
        assert_eq!(
            by,
            [
                ("goalie", 1, 1, 1),
                ("marking", 3, 2, 2),
                ("shooting", 1, 1, 0)
            ]
        );
        // F1: goalie 1, marking 2·1·⅔/(1 + ⅔) = 0.8, shooting 0.
        assert!((s.macro_f1 - 1.8 / 3.0).abs() < 1e-12, "{}", s.macro_f1);
    }

    #[test]
    fn a_rare_class_hides_behind_a_low_error_and_macro_f1_shows_it() {
        // 96 frames of none, 4 of a holder: "always none" errs on 4 % and has macro-F1 ½·(F1
        // of none + 0).
        let mut truth = vec![N; 96];
        truth.extend([2, 2, 7, 7]);
        let always_none = vec![N; 100];
        let s = score(AgentCatalog::Holder, &truth, &always_none);
        assert!((s.error_rate - 0.04).abs() < 1e-12);
        let f1_none = 2.0 * 0.96 * 1.0 / (0.96 + 1.0);
        assert!((s.macro_f1 - f1_none / 2.0).abs() < 1e-12);
        assert_eq!(s.classes[1].f1, 0.0);
    }

    #[test]
    fn the_team_and_tag_tasks_have_their_own_classes() {
        let s = score(AgentCatalog::Team, &[0, 1, N, 0], &[0, 0, N, 1]);
        let names: Vec<&str> = s.classes.iter().map(|c| c.class.as_str()).collect();
        assert_eq!(names, ["home", "away", "none"]);
        assert_eq!(s.classes[1].hits, 0);
        // home: support 2, predicted 2, hits 1 → F1 ½; away: 0; none: 1.
        assert!((s.macro_f1 - (0.5 + 0.0 + 1.0) / 3.0).abs() < 1e-12);
        let s = score(AgentCatalog::Tag, &[0, 1, 2, 2], &[0, 2, 2, 2]);
        assert_eq!(s.classes.len(), 3);
        assert_eq!(s.classes[2].predicted, 3);
        assert_eq!("macro-f1".parse::<Criterion>(), Ok(Criterion::MacroF1));
        assert!(
            "f1".parse::<Criterion>()
                .unwrap_err()
                .contains("found \"f1\"")
        );
    }
}
