//! python-crfsuite on the soccer games, one sequence per robot: the linear-chain CRF a user
//! would otherwise pick, given the activity model's own space.
//!
//! Each agent-frame goes out as one item whose attributes are its row quantities' counts, one
//! attribute a quantity (`17=3`: quantity 17's bin between two of its ladder's thresholds,
//! one-hot), and a bias; the label is the class. CRFsuite has no relations (it names no
//! target) and its tagger is Viterbi over each whole sequence, so its rows are scored on the
//! classes, offline. The fitting is `benches/crfsuite_real.py`, as in `seeker benchmark real`:
//! CRFsuite's defaults, and ℓ1 (OWL-QN) with c1 ∈ {1, 10} chosen by agreement on the hold-out
//! games.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, ensure};

use seeker_crf::activity::ActivityData;
use seeker_features::space::Field;
use seeker_features::space::activity::ActivitySpace;
use seeker_frames::{ActivityFrame, LABEL_UNKNOWN, TrackFrame};

use super::{MethodScores, activity_model, judge_with, rules};
use crate::crfsuite_peer::{Peer, run_peer};

/// Fit sequences' longest run, as the real benchmark's.
const FIT_SEQUENCE: usize = 1000;

type Games = [(Vec<TrackFrame>, Vec<ActivityFrame>)];

/// The attributes of one agent-frame's row of counts: quantity q's bin as `q=count` (by its
/// index, not its name: the files are hundreds of megabytes, and Python reads them whole).
fn attributes(counts: &[u8]) -> String {
    let mut out = String::from("bias:1");
    for (q, c) in counts.iter().enumerate() {
        out += &format!("\t{q}={c}:1");
    }
    out
}

/// Writes every robot's chain of `data` as sequences (cut at `longest` frames): with its
/// known labels (unknown frames left out), or every frame with `?`.
fn write_chains(path: &Path, data: &ActivityData, labelled: bool, longest: usize) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = std::io::BufWriter::new(file);
    for stream in &data.table.streams {
        let mut run = 0;
        for r in stream.rows.clone() {
            let label = data.labels[r];
            if labelled && label == LABEL_UNKNOWN {
                // A fit learns from known labels only: an unknown frame ends the sequence.
                if run > 0 {
                    writeln!(out)?;
                }
                run = 0;
                continue;
            }
            if run == longest {
                writeln!(out)?;
                run = 0;
            }
            match label {
                c if labelled => write!(out, "{c}")?,
                _ => write!(out, "?")?,
            }
            writeln!(out, "\t{}", attributes(data.table.row(r)))?;
            run += 1;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

/// python-crfsuite's two fits on the `train` games (c1 chosen on `holdout`), each scored on
/// the `tests` games, in `space`.
pub fn scores(
    peer: &Peer,
    space: &ActivitySpace,
    field: Field,
    train: &Games,
    holdout: &Games,
    tests: &Games,
) -> Result<Vec<MethodScores>> {
    peer.check()?;
    let (names, relational) = (activity_model::class_names(), activity_model::relational());
    let data = |games: &Games| {
        activity_model::data_with(space, field, &names, &relational, games, usize::MAX)
            .context("the games in the activity space")
    };
    let dir = peer.work.join("soccer");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let (fit, hold, tag) = (
        dir.join("fit.crfsuite"),
        dir.join("holdout.crfsuite"),
        dir.join("test.crfsuite"),
    );
    let train_data = data(train)?;
    let train_rows = train_data.table.rows();
    write_chains(&fit, &train_data, true, FIT_SEQUENCE)?;
    drop(train_data);
    write_chains(&hold, &data(holdout)?, true, usize::MAX)?;
    let test = data(tests)?;
    write_chains(&tag, &test, false, usize::MAX)?;
    // The quick grid of c1 (two fits): one fit on 216,000 agent-frames takes 15–30 min here.
    let fits = run_peer(
        peer,
        &fit,
        &hold,
        &[("test".to_string(), tag.clone())],
        true,
    )?;

    let truth: Vec<ActivityFrame> = tests.iter().flat_map(|(_, a)| a.iter().copied()).collect();
    let mut out = Vec::new();
    for fitted in fits {
        let tagged = fitted
            .predictions
            .get("test")
            .context("the peer tagged no test games")?;
        ensure!(
            tagged.len() == test.table.rows(),
            "the peer tagged {} items of the tests' {} agent-frames",
            tagged.len(),
            test.table.rows()
        );
        // Back from robot-major chains to frames: the answers of frame t, robot by robot.
        let mut answers: Vec<Vec<rules::Answer>> = tests
            .iter()
            .flat_map(|(frames, _)| frames.iter().map(|f| vec![(None, None); f.agents().len()]))
            .collect();
        let mut first_frame = vec![0];
        for (frames, _) in tests {
            first_frame.push(first_frame.last().copied().unwrap_or(0) + frames.len());
        }
        // Items in the order they were written: stream by stream, frame by frame.
        let mut items = tagged.iter();
        for stream in &test.table.streams {
            for t in 0..stream.rows.len() {
                let label = items.next().context("the peer tagged too few items")?;
                let class: usize = label
                    .parse()
                    .ok()
                    .filter(|&c| c < names.len())
                    .with_context(|| format!("the peer's label {label:?} is no class"))?;
                answers[first_frame[stream.recording] + t][stream.agent] = (Some(class), None);
            }
        }
        let mut scored = judge_with(
            &format!("python-crfsuite, {} (Viterbi)", fitted.method),
            &names,
            &relational,
            &truth,
            &answers,
        );
        // It names no target: its relations are not its to score.
        scored.relations.clear();
        scored.fitted = Some(format!(
            "{} on the training games' {} agent-frames (chains of at most {FIT_SEQUENCE} frames), in {:.0} s",
            fitted.fitted, train_rows, fitted.fit_s
        ));
        tracing::info!("python-crfsuite {}: {}", fitted.method, fitted.fitted);
        out.push(scored);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_features::space::activity::ActivitySpec;
    use seeker_frontend::SourceKind;
    use seeker_soccerworld::SoccerConfig;

    #[test]
    fn every_robots_chain_is_written_as_its_sequences_one_attribute_a_quantity() {
        let cfg = SoccerConfig::division_b();
        let games = vec![activity_model::play(&cfg, SourceKind::Sim, 9, 1.0).unwrap()];
        let frames: Vec<&[TrackFrame]> = games.iter().map(|(f, _)| f.as_slice()).collect();
        let spec = ActivitySpec::of_data(activity_model::sizes(&cfg), &frames).unwrap();
        let space = ActivitySpace::new(spec).unwrap();
        let (names, relational) = (activity_model::class_names(), activity_model::relational());
        let data = activity_model::data_with(
            &space,
            activity_model::field(&cfg),
            &names,
            &relational,
            &games,
            usize::MAX,
        )
        .unwrap();
        let dir = std::env::temp_dir().join(format!("seeker-crfsuite-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (fit, tag) = (dir.join("fit"), dir.join("tag"));
        write_chains(&fit, &data, true, 25).unwrap();
        write_chains(&tag, &data, false, usize::MAX).unwrap();
        let text = |p: &Path| std::fs::read_to_string(p).unwrap();
        let sequences = |s: &str| -> Vec<Vec<String>> {
            s.split("\n\n")
                .filter(|b| !b.trim().is_empty())
                .map(|b| b.lines().map(str::to_string).collect())
                .collect()
        };
        let (fit, tag) = (sequences(&text(&fit)), sequences(&text(&tag)));
        // 12 robots × 60 frames: whole chains to tag, chains cut at 25 frames to fit.
        assert_eq!(tag.len(), 12);
        assert!(tag.iter().all(|s| s.len() == 60));
        assert_eq!(fit.len(), 12 * 3);
        let quantities = space.rows.len();
        for (s, stream) in data.table.streams.iter().enumerate() {
            for (t, r) in stream.rows.clone().enumerate() {
                let fields: Vec<&str> = tag[s][t].split('\t').collect();
                assert_eq!(fields[0], "?");
                assert_eq!(
                    fields.len(),
                    2 + quantities,
                    "a label, the bias, a quantity each"
                );
                let count = data.table.row(r)[0];
                assert_eq!(fields[2], format!("0={count}:1"));
                let fit_line = &fit[s * 3 + t / 25][t % 25];
                let label: u8 = fit_line.split('\t').next().unwrap().parse().unwrap();
                assert_eq!(label, data.labels[r], "robot {s} frame {t}");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
