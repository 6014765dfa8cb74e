//! python-crfsuite, the linear-chain CRF a user would otherwise pick, on the same frames and
//! the same bits as Seeker's agent model ([`super::seeker_rows`]).
//!
//! CRFsuite has a fixed set of labels and a weight per (attribute, label): it cannot tie one
//! weight across the agents, nor put an observation on a pair of labels (its transitions are
//! one weight per label pair). So each frame goes out as one item whose attributes are every
//! set unary and staying bit named with its slot (`nearest_to_ball@5`, `stays_nearest@5:stay`)
//! and a `present@s` per
//! agent on the broadcast; the label is the slot. The switch bits, which describe a change
//! j → i, have no place there (as attributes of the frame they were 95 % of its 510, and the
//! plain `switch` bit is CRFsuite's own transition weight). That is what a CRFsuite user with
//! these features would write, and the penalty it pays for the slots being exchangeable is
//! part of the comparison.
//!
//! The fitting is `benches/crfsuite_real.py` (carried in the binary): CRFsuite's defaults (L-BFGS, c2 = 1), and ℓ1
//! (OWL-QN, c2 = 0) with c1 chosen on the same hold-out as Seeker's λ. It writes one label per
//! frame back, and the rows are scored here, by [`super::score`], like every other method.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, ensure};

use super::{Row, Stream, Task, features_of, score};
use seeker_crf::agent::labelled_runs;
use seeker_features::agent::AgentFeatures;
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::catalog::crfsuite_attribute;

pub use crate::crfsuite_peer::Peer;
use crate::crfsuite_peer::run_peer;

/// The attributes of one frame, as CRFsuite's data format writes them (tab-separated
/// `name:1`, the names escaped).
fn attributes(catalog: AgentCatalog, f: &AgentFeatures) -> String {
    let (unary_names, _, stay_names) = catalog.names();
    let mut out = String::from("bias:1");
    let mut bits = |names: &[&str], mask: u64, slot: &dyn std::fmt::Display| {
        debug_assert_eq!(mask >> names.len(), 0, "a bit without a name: {names:?}");
        for (b, name) in names.iter().enumerate() {
            if mask >> b & 1 == 1 {
                out += &format!("\t{}:1", crfsuite_attribute(&format!("{name}@{slot}")));
            }
        }
    };
    for s in 0..f.agents {
        if let Some(unary) = f.unary[s] {
            bits(&["present"], 1, &s);
            bits(unary_names, unary, &s);
            // Staying bits apart from the unary ones: the holder's `ball<=1m` is both.
            bits(stay_names, f.stay[s], &format_args!("{s}:stay"));
        }
    }
    out
}

/// Writes sequences of (slot or unknown, features) in CRFsuite's data format: one item a
/// line, `?` for an unknown label, a blank line after each sequence.
fn write_sequences<'a>(
    path: &Path,
    catalog: AgentCatalog,
    sequences: impl IntoIterator<Item = Vec<(Option<u8>, &'a AgentFeatures)>>,
) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = std::io::BufWriter::new(file);
    for sequence in sequences {
        for (slot, f) in sequence {
            match slot {
                Some(s) => write!(out, "{s}")?,
                None => write!(out, "?")?,
            }
            writeln!(out, "\t{}", attributes(catalog, f))?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

/// The peer on one task and split: fitted on the first 80 % of `train`'s labelled runs (in
/// sequences of 1,000 frames, as Seeker's), c1 chosen on the rest, then tagging `train` and
/// each of `tests` whole.
pub(super) fn rows(
    peer: &Peer,
    train: &Stream,
    tests: &[&Stream],
    quick: bool,
) -> Result<Vec<Row>> {
    let catalog = train.task.catalog();
    let dir = peer
        .work
        .join(format!("{}-{}", task_tag(train.task), train.name));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let features = features_of(catalog, train);
    let cut = features.len() * 4 / 5;
    let runs = labelled_runs(catalog, &features[..cut], &train.frames[..cut]);
    let fit = dir.join("fit.crfsuite");
    write_sequences(
        &fit,
        catalog,
        runs.iter().flat_map(|(run, labels)| {
            seeker_crf::split_sequences(run.len(), 1000)
                .into_iter()
                .map(|r| r.map(|t| (Some(labels[t]), &run[t])).collect::<Vec<_>>())
        }),
    )?;
    let holdout = dir.join("holdout.crfsuite");
    write_sequences(
        &holdout,
        catalog,
        [train.frames[cut..]
            .iter()
            .zip(&features[cut..])
            .map(|(frame, f)| (catalog.slot_of_label(frame.header.truth_label), f))
            .collect()],
    )?;
    let mut predicted: Vec<(&Stream, std::path::PathBuf)> = Vec::new();
    let test_features: Vec<Vec<AgentFeatures>> =
        tests.iter().map(|t| features_of(catalog, t)).collect();
    for (stream, f) in
        std::iter::once((train, &features)).chain(tests.iter().copied().zip(&test_features))
    {
        let path = dir.join(format!("tag-{}.crfsuite", stream.name));
        // Labels stay out of the files the peer tags: it has nothing to read but the bits.
        let items: Vec<(Option<u8>, &AgentFeatures)> = f.iter().map(|f| (None, f)).collect();
        write_sequences(&path, catalog, [items])?;
        predicted.push((stream, path));
    }

    let tags: Vec<(String, std::path::PathBuf)> = predicted
        .iter()
        .map(|(stream, path)| (stream.name.clone(), path.clone()))
        .collect();
    let fits = run_peer(peer, &fit, &holdout, &tags, quick)?;

    let mut rows = Vec::new();
    for fitted in fits {
        let labels_of = |stream: &Stream| -> Result<Vec<u8>> {
            let tagged = fitted
                .predictions
                .get(&stream.name)
                .with_context(|| format!("the peer tagged no {}", stream.name))?;
            ensure!(
                tagged.len() == stream.frames.len(),
                "the peer tagged {} items of {}'s {} frames",
                tagged.len(),
                stream.name,
                stream.frames.len()
            );
            tagged
                .iter()
                .map(|l| {
                    l.parse::<usize>()
                        .map(|slot| catalog.label_of_slot(slot))
                        .with_context(|| format!("the peer's label {l:?} is no slot"))
                })
                .collect()
        };
        let on_train = score(train, &labels_of(train)?);
        for test in tests {
            let predicted = labels_of(test)?;
            rows.push(Row {
                task: train.task,
                method: format!("python-crfsuite, {} (Viterbi)", fitted.method),
                trained_on: train.name.clone(),
                tested_on: test.name.clone(),
                train: on_train,
                test: score(test, &predicted),
                fit_s: fitted.fit_s,
                fitted: fitted.fitted.clone(),
                test_scores: Some(super::class_scores(test, &predicted)),
            });
        }
    }
    Ok(rows)
}

fn task_tag(task: Task) -> &'static str {
    match task {
        Task::Holder => "holder",
        Task::Team => "team",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(agents: usize) -> AgentFeatures {
        AgentFeatures {
            agents,
            unary: vec![Some(0); agents],
            pair: vec![0; agents * agents],
            stay: vec![0; agents],
            enter: Vec::new(),
            leave: Vec::new(),
        }
    }

    #[test]
    fn every_set_bit_is_one_attribute_named_by_its_slot() {
        let mut f = frame(3);
        f.unary[1] = Some(0b101);
        f.unary[2] = None;
        f.stay[1] = 0b1;
        // Switch bits are no attributes: they describe a pair of labels.
        f.pair[1] = 0b101;
        let names = AgentCatalog::Team.names();
        let escaped = |name: &str, slot: &str| format!("{name}@{slot}").replace(':', "\\:") + ":1";
        let expected = [
            "bias:1".to_string(),
            "present@0:1".into(),
            "present@1:1".into(),
            escaped(names.0[0], "1"),
            escaped(names.0[2], "1"),
            escaped(names.2[0], "1:stay"),
        ];
        assert_eq!(attributes(AgentCatalog::Team, &f), expected.join("\t"));
    }

    #[test]
    fn the_tasks_bit_names_are_distinct_and_keep_clear_of_the_slot_mark() {
        for catalog in AgentCatalog::ALL {
            // The attributes are the unary and the staying bits, each family marked apart
            // (switch bits describe a pair, and are none).
            let (u, _, s) = catalog.names();
            for names in [u, s] {
                for name in names {
                    assert!(!name.contains(['\\', '\t', '@']), "{name}");
                }
                let mut sorted = names.to_vec();
                sorted.sort();
                sorted.dedup();
                // No two share a name (one attribute would carry both).
                assert_eq!(sorted.len(), names.len(), "{names:?}");
            }
        }
    }
}
