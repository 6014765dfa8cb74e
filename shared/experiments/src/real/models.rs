//! Seeker's CRFs and CRFsuite on the real streams: trained on one half, scored on the other.

use super::*;

/// A stream's features in `catalog` (made over the whole stream, in order).
pub(super) fn features_of(catalog: AgentCatalog, stream: &Stream) -> Vec<AgentFeatures> {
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
