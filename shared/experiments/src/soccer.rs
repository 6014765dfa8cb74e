//! Every robot's activity in simulated robot soccer, recognized by each method on the same
//! unseen games and judged per class: precision, recall and F1 beside the error, and for the
//! relations, whether the right agent is named (the marked opponent, the pass's receiver, the
//! receiver's passer).

use serde::Serialize;

use seeker_features::metrics::{Scores, score_classes};
use seeker_frames::ActivityFrame;
use seeker_frontend::SoccerSource;
use seeker_soccerworld::{Activity, SoccerConfig, SoccerConfigError};

pub mod rules;

/// The games a benchmark plays.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerGames {
    pub config: SoccerConfig,
    pub seeds: Vec<u64>,
    pub seconds: f64,
}

/// How often a relational class names the right agent: of the agent-frames truly of the
/// class, those predicted of it with the true target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RelationScore {
    pub class: String,
    pub support: usize,
    pub right_target: usize,
    /// right_target / support.
    pub accuracy: f64,
}

/// One method's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodScores {
    pub method: String,
    pub scores: Scores,
    pub relations: Vec<RelationScore>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerReport {
    pub division: String,
    pub robots: usize,
    pub seeds: Vec<u64>,
    pub seconds_per_game: f64,
    pub agent_frames: usize,
    pub methods: Vec<MethodScores>,
}

/// Scores answers against the truth, agent-frame by agent-frame.
pub fn judge(
    method: &str,
    truth: &[ActivityFrame],
    answers: &[Vec<rules::Answer>],
) -> MethodScores {
    let names: Vec<String> = Activity::ALL.iter().map(|a| a.name().to_string()).collect();
    let (mut t, mut p) = (Vec::new(), Vec::new());
    let mut relations: Vec<RelationScore> = Activity::ALL
        .iter()
        .filter(|a| a.has_target())
        .map(|a| RelationScore {
            class: a.name().to_string(),
            support: 0,
            right_target: 0,
            accuracy: 0.0,
        })
        .collect();
    for (frame, answer) in truth.iter().zip(answers) {
        for (i, &(class, target)) in answer.iter().enumerate().take(frame.num_agents as usize) {
            let true_class = frame.activity_of(i);
            t.push(true_class);
            p.push(class);
            if let Some(c) = true_class
                && Activity::ALL[c].has_target()
                && let Some(r) = relations
                    .iter_mut()
                    .find(|r| r.class == Activity::ALL[c].name())
            {
                r.support += 1;
                r.right_target += usize::from(class == Some(c) && target == frame.target_of(i));
            }
        }
    }
    for r in &mut relations {
        r.accuracy = if r.support == 0 {
            0.0
        } else {
            r.right_target as f64 / r.support as f64
        };
    }
    MethodScores {
        method: method.to_string(),
        scores: score_classes(&names, &t, &p),
        relations,
    }
}

/// Plays the games and scores the rules on them.
pub fn benchmark(games: &SoccerGames) -> Result<SoccerReport, SoccerConfigError> {
    let cfg = games.config;
    let frames = (games.seconds * cfg.rate_hz).round() as usize;
    let mut truth = Vec::new();
    let mut answers = Vec::new();
    for &seed in &games.seeds {
        let mut source = SoccerSource::new(cfg, seed)?;
        let mut rules = rules::SoccerRules::new(&cfg);
        for _ in 0..frames {
            let (track, activity, _) = source.next_frame(None);
            answers.push(rules.label(&track));
            truth.push(activity);
        }
    }
    Ok(SoccerReport {
        division: cfg.division.name().to_string(),
        robots: cfg.robots(),
        seeds: games.seeds.clone(),
        seconds_per_game: games.seconds,
        agent_frames: truth.iter().map(|f| f.num_agents as usize).sum(),
        methods: vec![judge("rules", &truth, &answers)],
    })
}

/// The report as Markdown: per method, the per-class table and the relations.
pub fn markdown(report: &SoccerReport) -> String {
    let mut s = format!(
        "## Division {} ({} robots): seeds {:?}, {} s each, {} agent-frames\n\n",
        report.division.to_uppercase(),
        report.robots,
        report.seeds,
        report.seconds_per_game,
        report.agent_frames
    );
    for m in &report.methods {
        s += &format!("### {}\n\n{}\n", m.method, m.scores.table());
        s += "| relation | support | right target | accuracy |\n|---|---:|---:|---:|\n";
        for r in &m.relations {
            s += &format!(
                "| {} | {} | {} | {:.3} |\n",
                r.class, r.support, r.right_target, r.accuracy
            );
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::{Header, LABEL_UNKNOWN};

    #[test]
    fn a_relation_counts_only_the_right_class_with_the_right_target() {
        let mut f = ActivityFrame::unknown(Header::new(0, 0, LABEL_UNKNOWN), 0.0, 3, 9);
        let marking = Activity::Marking.index();
        f.activity[..3].copy_from_slice(&[
            marking as u8,
            marking as u8,
            Activity::Goalie.index() as u8,
        ]);
        f.target[0] = 2;
        f.target[1] = 2;
        let answers = vec![vec![
            (Some(marking), Some(2)),
            (Some(marking), Some(0)),
            (Some(0), None),
        ]];
        let m = judge("test", &[f], &answers);
        let mark = m
            .relations
            .iter()
            .find(|r| r.class == "marking")
            .expect("marking has targets");
        assert_eq!((mark.support, mark.right_target), (2, 1));
        assert_eq!(
            m.scores.errors, 0,
            "both markers are marking: the class is right"
        );
    }

    #[test]
    fn the_rules_name_the_goalies_and_the_holder_on_a_real_game() {
        let games = SoccerGames {
            config: SoccerConfig::division_b(),
            seeds: vec![9],
            seconds: 20.0,
        };
        let report = benchmark(&games).expect("valid");
        let rules = &report.methods[0];
        let goalie = rules
            .scores
            .classes
            .iter()
            .find(|c| c.class == "goalie")
            .expect("goalies");
        assert_eq!((goalie.precision, goalie.recall), (1.0, 1.0));
        let dribbling = rules
            .scores
            .classes
            .iter()
            .find(|c| c.class == "dribbling")
            .expect("a holder");
        assert!(dribbling.recall > 0.8, "{dribbling:?}");
        assert_eq!(report.agent_frames, 12 * 1200);
    }
}
