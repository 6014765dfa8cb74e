//! Every robot's activity in simulated robot soccer, recognized by each method on the same
//! unseen games and judged per class: precision, recall and F1 beside the error, and for the
//! relations, whether the right agent is named (the marked opponent, the pass's receiver, the
//! receiver's passer).

use serde::Serialize;

use seeker_crf::activity::training::class_scores;
use seeker_crf::activity::{ActivityRecognizer, CompiledActivity};
use seeker_crf::agent::AgentDecoder;
use seeker_features::metrics::{Scores, score_classes};
use seeker_features::space::Field;
use seeker_frames::ActivityFrame;
use seeker_frontend::SourceKind;
use seeker_soccerworld::SoccerConfig;

pub mod activity_model;
pub mod crfsuite;
pub mod figure;
pub mod rules;
pub use activity_model::{TrainGames, TrainingSummary};

/// The fixed lag the offline smoother is scored at: half a second at 60 Hz.
pub const LAG_FRAMES: usize = 30;

/// The games a benchmark plays.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerGames {
    pub config: SoccerConfig,
    pub seeds: Vec<u64>,
    pub seconds: f64,
    /// Which source's tracks the methods see: the true states or the tracker's.
    pub source: SourceKind,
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
    /// How soon a relation is named once it starts (the paper's example: a defender marking
    /// a particular attacker).
    pub onset: Onset,
}

/// The relations that start and last at least [`ONSET_EPISODE_S`] (one agent of the class
/// with one target, frame after frame of one game), and how soon after its start the method
/// first names each (that class, that target).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Onset {
    pub episodes: usize,
    /// Named within [`ONSET_WITHIN_S`] of the start.
    pub named_within: usize,
    /// named_within / episodes.
    pub named_within_rate: f64,
    /// Named at some point of the episode.
    pub named: usize,
    /// The median delay to the first naming, of the episodes named.
    pub median_delay_s: Option<f64>,
}

/// The aim's window: a relation named within half a second of its start.
pub const ONSET_WITHIN_S: f64 = 0.5;
/// Episodes shorter than the window cannot be named within it and are not counted.
pub const ONSET_EPISODE_S: f64 = 0.5;

/// One agent's current relation in the truth: its class and target, when it started and
/// ended (the frame's times), and when the method first named it.
#[derive(Debug, Clone, Copy)]
struct Episode {
    class: usize,
    target: usize,
    start_s: f64,
    last_s: f64,
    last_seq: u64,
    frames: usize,
    named_after_s: Option<f64>,
}

/// Every relational class's [`Onset`], in the order of `relational`'s true entries.
fn onsets(
    relational: &[bool],
    truth: &[ActivityFrame],
    answers: &[Vec<rules::Answer>],
) -> Vec<Onset> {
    let classes: Vec<usize> = (0..relational.len()).filter(|&c| relational[c]).collect();
    let mut delays: Vec<Vec<f64>> = vec![Vec::new(); classes.len()];
    let mut out = vec![Onset::default(); classes.len()];
    let close = |e: Episode, out: &mut Vec<Onset>, delays: &mut Vec<Vec<f64>>| {
        let Some(k) = classes.iter().position(|&c| c == e.class) else {
            return;
        };
        // Each frame stands for one period, the last one too.
        let lasted_s = if e.frames > 1 {
            (e.last_s - e.start_s) * e.frames as f64 / (e.frames - 1) as f64
        } else {
            0.0
        };
        if lasted_s < ONSET_EPISODE_S - 1e-9 {
            return;
        }
        out[k].episodes += 1;
        if let Some(d) = e.named_after_s {
            out[k].named += 1;
            out[k].named_within += usize::from(d <= ONSET_WITHIN_S + 1e-9);
            delays[k].push(d);
        }
    };
    let mut current: Vec<Option<Episode>> = Vec::new();
    for (frame, answer) in truth.iter().zip(answers) {
        let n = frame.num_agents as usize;
        current.resize(n.max(current.len()), None);
        let (seq, t) = (frame.header.seq, frame.t_frame);
        for (i, slot) in current.iter_mut().enumerate().take(n) {
            let now = match (frame.activity_of(i), frame.target_of(i)) {
                (Some(c), Some(j)) if relational.get(c).copied().unwrap_or(false) => Some((c, j)),
                _ => None,
            };
            // The same relation goes on in the next frame of the same game.
            let goes_on =
                slot.is_some_and(|e| now == Some((e.class, e.target)) && seq == e.last_seq + 1);
            if !goes_on {
                if let Some(e) = slot.take() {
                    close(e, &mut out, &mut delays);
                }
                *slot = now.map(|(class, target)| Episode {
                    class,
                    target,
                    start_s: t,
                    last_s: t,
                    last_seq: seq,
                    frames: 0,
                    named_after_s: None,
                });
            }
            if let Some(e) = slot.as_mut() {
                e.last_s = t;
                e.last_seq = seq;
                e.frames += 1;
                let said = answer.get(i).copied().unwrap_or((None, None));
                if e.named_after_s.is_none() && said == (Some(e.class), Some(e.target)) {
                    e.named_after_s = Some(t - e.start_s);
                }
            }
        }
    }
    for e in current.into_iter().flatten() {
        close(e, &mut out, &mut delays);
    }
    for (o, mut d) in out.iter_mut().zip(delays) {
        o.named_within_rate = if o.episodes == 0 {
            0.0
        } else {
            o.named_within as f64 / o.episodes as f64
        };
        d.sort_by(f64::total_cmp);
        o.median_delay_s = (!d.is_empty()).then(|| d[d.len() / 2]);
    }
    out
}

/// One method's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodScores {
    pub method: String,
    pub scores: Scores,
    pub relations: Vec<RelationScore>,
    /// How a peer's model was fitted (its parameters, its time), where the report did not
    /// train it itself.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fitted: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerReport {
    pub division: String,
    /// The test games' source.
    pub source: SourceKind,
    pub robots: usize,
    pub seeds: Vec<u64>,
    pub seconds_per_game: f64,
    pub agent_frames: usize,
    pub methods: Vec<MethodScores>,
    /// How the activity model was trained, where one was.
    pub training: Option<TrainingSummary>,
}

/// Scores answers against the truth, agent-frame by agent-frame, in the soccer world's classes.
pub fn judge(
    method: &str,
    truth: &[ActivityFrame],
    answers: &[Vec<rules::Answer>],
) -> MethodScores {
    judge_with(
        method,
        &activity_model::class_names(),
        &activity_model::relational(),
        truth,
        answers,
    )
}

/// Scores answers against the truth, agent-frame by agent-frame: per class, and for each
/// relational class whether the right agent is named.
pub fn judge_with(
    method: &str,
    names: &[String],
    relational: &[bool],
    truth: &[ActivityFrame],
    answers: &[Vec<rules::Answer>],
) -> MethodScores {
    let (mut t, mut p) = (Vec::new(), Vec::new());
    let mut relations: Vec<RelationScore> = names
        .iter()
        .zip(relational)
        .filter(|(_, r)| **r)
        .map(|(name, _)| RelationScore {
            class: name.clone(),
            support: 0,
            right_target: 0,
            accuracy: 0.0,
            onset: Onset::default(),
        })
        .collect();
    for (frame, answer) in truth.iter().zip(answers) {
        for (i, &(class, target)) in answer.iter().enumerate().take(frame.num_agents as usize) {
            let true_class = frame.activity_of(i);
            t.push(true_class);
            p.push(class);
            if let Some(c) = true_class
                && relational.get(c).copied().unwrap_or(false)
                && let Some(r) = relations.iter_mut().find(|r| r.class == names[c])
            {
                r.support += 1;
                r.right_target += usize::from(class == Some(c) && target == frame.target_of(i));
            }
        }
    }
    for (r, onset) in relations.iter_mut().zip(onsets(relational, truth, answers)) {
        r.onset = onset;
        r.accuracy = if r.support == 0 {
            0.0
        } else {
            r.right_target as f64 / r.support as f64
        };
    }
    MethodScores {
        method: method.to_string(),
        scores: score_classes(names, &t, &p),
        relations,
        fitted: None,
    }
}

/// A model's figures on recordings: live (the filter, frame by frame as the recognizer runs,
/// with its targets), or offline by a fixed lag or Viterbi (classes only).
pub fn evaluate(
    method: &str,
    model: &CompiledActivity,
    names: &[String],
    field: Field,
    recordings: &[(Vec<seeker_frames::TrackFrame>, Vec<ActivityFrame>)],
    decoder: AgentDecoder,
) -> Result<MethodScores, seeker_crf::activity::ActivityDataError> {
    let relational = &model.layout.relational;
    if decoder == AgentDecoder::Filter {
        let (mut truth, mut answers) = (Vec::new(), Vec::new());
        for (frames, activities) in recordings {
            let mut recognizer = ActivityRecognizer::new(model)?.on_field(field);
            let mut out = Vec::new();
            for (track, activity) in frames.iter().zip(activities) {
                recognizer.process(track, &mut out);
                answers.push(out.iter().map(|a| (a.class, a.target)).collect());
                truth.push(*activity);
            }
        }
        return Ok(judge_with(method, names, relational, &truth, &answers));
    }
    // The recordings' tables once, for the offline decoders; no relation items.
    let data = activity_model::data_with(
        &model.space,
        field,
        names,
        relational,
        recordings,
        usize::MAX,
    )?;
    Ok(MethodScores {
        method: method.to_string(),
        scores: class_scores(&data, model, decoder),
        relations: Vec::new(),
        fitted: None,
    })
}

/// Plays the games and scores the rules on them, and `model` where one is given: live (the
/// filter, with its targets) and offline (a fixed lag and Viterbi, classes only).
pub fn benchmark(
    games: &SoccerGames,
    model: Option<&CompiledActivity>,
) -> Result<SoccerReport, activity_model::SoccerModelError> {
    let cfg = games.config;
    let mut truth = Vec::new();
    let mut answers = Vec::new();
    let mut played = Vec::new();
    for &seed in &games.seeds {
        let (frames, activities) = activity_model::play(&cfg, games.source, seed, games.seconds)?;
        let mut rules = rules::SoccerRules::new(&cfg);
        for (track, activity) in frames.iter().zip(&activities) {
            answers.push(rules.label(track));
            truth.push(*activity);
        }
        if model.is_some() {
            played.push((frames, activities));
        }
    }
    let mut methods = vec![judge("rules", &truth, &answers)];
    if let Some(model) = model {
        let names = activity_model::class_names();
        for (name, decoder) in [
            (
                "activity CRF (filter, live)".to_string(),
                AgentDecoder::Filter,
            ),
            (
                format!("activity CRF (fixed lag {LAG_FRAMES})"),
                AgentDecoder::Lag(LAG_FRAMES),
            ),
            ("activity CRF (Viterbi)".to_string(), AgentDecoder::Viterbi),
        ] {
            let field = activity_model::field(&cfg);
            methods.push(evaluate(&name, model, &names, field, &played, decoder)?);
            if decoder == AgentDecoder::Filter && model.exclusive.contains(&true) {
                // What deciding a frame's exclusive targets together is worth.
                let mut uncoupled = model.clone();
                uncoupled.exclusive.fill(false);
                let name = "activity CRF (filter, each target alone)";
                methods.push(evaluate(name, &uncoupled, &names, field, &played, decoder)?);
            }
        }
    }
    Ok(SoccerReport {
        division: cfg.division.name().to_string(),
        source: games.source,
        robots: cfg.robots(),
        seeds: games.seeds.clone(),
        seconds_per_game: games.seconds,
        agent_frames: truth.iter().map(|f| f.num_agents as usize).sum(),
        methods,
        training: None,
    })
}

/// A report's file name: `soccer-activities-<division>`, then `-vision` for the `vision`
/// source's test games, then `-from-<source>` where the model was trained on the other source
/// (the transfer).
pub fn report_stem(report: &SoccerReport) -> String {
    let mut stem = format!("soccer-activities-{}", report.division);
    if report.source == SourceKind::Vision {
        stem += "-vision";
    }
    let trained_on = report
        .training
        .as_ref()
        .and_then(|t| t.games.as_ref())
        .map(|g| g.source);
    if let Some(source) = trained_on.filter(|&s| s != report.source) {
        stem += &format!("-from-{}", source.name());
    }
    stem
}

/// Writes `<out>/<stem>.{json,md,png,svg}`: the report, its tables and its figure.
pub fn write_report(
    out: &std::path::Path,
    stem: &str,
    report: &SoccerReport,
) -> anyhow::Result<()> {
    crate::output::write_result(out, stem, report, markdown(report), figure::per_class_f1)
}

/// The report as Markdown: per method, the per-class table and the relations.
pub fn markdown(report: &SoccerReport) -> String {
    let mut s = format!(
        "## Division {} ({} robots), `{}` source: seeds {:?}, {} s each, {} agent-frames\n\n",
        report.division.to_uppercase(),
        report.robots,
        report.source.name(),
        report.seeds,
        report.seconds_per_game,
        report.agent_frames
    );
    s += "| method | macro-F1 | error | marking: right target | passing: right target | receiving: right target |\n|---|---:|---:|---:|---:|---:|\n";
    for m in &report.methods {
        let relation = |class: &str| {
            m.relations
                .iter()
                .find(|r| r.class == class)
                .map_or("—".to_string(), |r| format!("{:.3}", r.accuracy))
        };
        s += &format!(
            "| {} | {:.3} | {:.2} % | {} | {} | {} |\n",
            m.method,
            m.scores.macro_f1,
            100.0 * m.scores.error_rate,
            relation("marking"),
            relation("passing"),
            relation("receiving")
        );
    }
    s += "\n";
    if let Some(t) = &report.training
        && let Some(games) = &t.games
    {
        s += &format!(
            "The activity CRF was trained on seeds {:?} and both λ* chosen on seeds {:?} (`{}` source, {} s each: {} agent-frames, {} relation items), in {:.0} s. The class path took {} steps over {} weights ({} row quantities × 9 classes, and the transitions); at λ* = {:.4} it keeps {} weights on {} quantities (hold-out macro-F1 {:.3}). The target path took {} steps over {} weights; at λ* = {:.4} it keeps {} on {} pair quantities (hold-out right target {:.3}). A frame's targets are decided together (distinct) for {}.\n\nSelected quantities: {}.\n\nSelected pair quantities: {}.\n\n",
            games.train_seeds,
            games.holdout_seeds,
            games.source.name(),
            games.seconds,
            t.agent_frames,
            t.relation_items,
            t.seconds,
            t.class_steps,
            t.class_weights,
            t.row_quantities,
            t.lambda_star,
            t.active_weights,
            t.selected_quantities.len(),
            t.holdout_macro_f1,
            t.target_steps,
            t.pair_weights,
            t.target_lambda_star,
            t.active_target_weights,
            t.selected_pair_quantities.len(),
            t.holdout_target_accuracy,
            if t.coupled_classes.is_empty() {
                "no class".to_string()
            } else {
                t.coupled_classes.join(" and ")
            },
            t.selected_quantities.join(", "),
            t.selected_pair_quantities.join(", "),
        );
    }
    for m in &report.methods {
        s += &format!("### {}\n\n{}\n", m.method, m.scores.table());
        if let Some(fitted) = &m.fitted {
            s += &format!("Fitted: {fitted}.\n\n");
        }
        if m.relations.is_empty() {
            continue;
        }
        s += &format!(
            "| relation | support | right target | accuracy | episodes ≥ {ONSET_EPISODE_S} s | named within {ONSET_WITHIN_S} s | named at all | median delay |\n|---|---:|---:|---:|---:|---:|---:|---:|\n"
        );
        for r in &m.relations {
            let o = &r.onset;
            s += &format!(
                "| {} | {} | {} | {:.3} | {} | {} ({:.1} %) | {} | {} |\n",
                r.class,
                r.support,
                r.right_target,
                r.accuracy,
                o.episodes,
                o.named_within,
                100.0 * o.named_within_rate,
                o.named,
                o.median_delay_s
                    .map_or("—".to_string(), |d| format!("{d:.2} s"))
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
    use seeker_soccerworld::Activity;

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

    /// Two games at 60 Hz. Game 1: robot 0 marks robot 2 for 1 s (named from 0.2 s on), then
    /// robot 1 for 1 s (never named); robot 1 marks robot 2 for 0.35 s (too short to count).
    /// Game 2: robot 0 marks robot 1 again for 1 s (named at 0.667 s): a new episode, not the
    /// first game's going on.
    #[test]
    fn a_relation_is_timed_from_its_start_to_its_first_naming_within_one_game() {
        let marking = Activity::Marking.index();
        let (mut truth, mut answers) = (Vec::new(), Vec::new());
        let mut frame = |seq: u64, marks: [Option<u8>; 2], said: [Option<usize>; 2]| {
            let mut f =
                ActivityFrame::unknown(Header::new(seq, 0, LABEL_UNKNOWN), seq as f64 / 60.0, 3, 9);
            let mut answer = vec![(Some(0), None); 3];
            for i in 0..2 {
                if let Some(j) = marks[i] {
                    f.activity[i] = marking as u8;
                    f.target[i] = j;
                }
                if let Some(j) = said[i] {
                    answer[i] = (Some(marking), Some(j));
                }
            }
            truth.push(f);
            answers.push(answer);
        };
        for seq in 0..120u64 {
            let target = if seq < 60 { 2 } else { 1 };
            let said = (12..60).contains(&seq).then_some(2);
            frame(seq, [Some(target), (seq < 21).then_some(2)], [said, None]);
        }
        for seq in 0..60u64 {
            frame(seq, [Some(1), None], [(seq >= 40).then_some(1), None]);
        }
        let m = judge("test", &truth, &answers);
        let onset = &m
            .relations
            .iter()
            .find(|r| r.class == "marking")
            .unwrap()
            .onset;
        assert_eq!((onset.episodes, onset.named, onset.named_within), (3, 2, 1));
        assert!((onset.named_within_rate - 1.0 / 3.0).abs() < 1e-12);
        // The delays are 0.2 s and 0.667 s; the median of two is the later.
        let median = onset.median_delay_s.unwrap();
        assert!((median - 40.0 / 60.0).abs() < 1e-9, "{median}");
    }

    #[test]
    fn a_reports_name_says_its_test_source_and_a_transfer() {
        let mut report = SoccerReport {
            division: "b".into(),
            source: SourceKind::Sim,
            robots: 12,
            seeds: vec![1],
            seconds_per_game: 1.0,
            agent_frames: 0,
            methods: Vec::new(),
            training: None,
        };
        assert_eq!(report_stem(&report), "soccer-activities-b");
        report.source = SourceKind::Vision;
        assert_eq!(report_stem(&report), "soccer-activities-b-vision");
        let games = activity_model::TrainGames {
            train_seeds: vec![1],
            holdout_seeds: vec![2],
            seconds: 1.0,
            source: SourceKind::Sim,
        };
        report.training = Some(activity_model::TrainingSummary {
            games: Some(games),
            agent_frames: 0,
            relation_items: 0,
            class_weights: 0,
            row_quantities: 0,
            pair_weights: 0,
            class_steps: 0,
            lambda_star: 0.0,
            active_weights: 0,
            selected_quantities: Vec::new(),
            holdout_macro_f1: 0.0,
            target_steps: 0,
            target_lambda_star: 0.0,
            active_target_weights: 0,
            selected_pair_quantities: Vec::new(),
            holdout_target_accuracy: 0.0,
            coupled_classes: Vec::new(),
            seconds: 0.0,
        });
        assert_eq!(report_stem(&report), "soccer-activities-b-vision-from-sim");
    }

    #[test]
    fn the_rules_name_the_goalies_and_the_holder_on_a_real_game() {
        let games = SoccerGames {
            config: SoccerConfig::division_b(),
            seeds: vec![9],
            seconds: 20.0,
            source: SourceKind::Sim,
        };
        let report = benchmark(&games, None).expect("valid");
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
