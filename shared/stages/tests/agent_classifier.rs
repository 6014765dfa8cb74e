//! The live classifier on the agent model: the feature server's and the classifier's per-frame
//! functions give, frame for frame, what the offline decoders give on the whole recording,
//! for games of any size and for streams whose agents join as they go.

use bytemuck::Zeroable;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seeker_crf::agent::{AgentDecoder, AgentModel, WEIGHTS};
use seeker_crf::{Recognizer, TrainingInfo};
use seeker_frames::{FeatureFrame, FrameRate, LabelFrame, TrackFrame};
use seeker_frontend::{SourceConfig, SourceKind, dataset};
use seeker_stages::{ClassifierStage, FeatureStage, PipelineStage, label_tracks};

fn game(robots: usize, seed: u64, frames: u64) -> Vec<TrackFrame> {
    let cfg = SourceConfig::new(SourceKind::Vision).with_robots(robots);
    dataset::generate(&cfg, seed, frames).unwrap().0
}

fn random_model(seed: u64) -> AgentModel {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    AgentModel::new(
        (0..WEIGHTS).map(|_| rng.random_range(-1.5..1.5)).collect(),
        TrainingInfo::default(),
    )
}

/// Live labels against the offline marginals: equal on the labels the live one weighs, and 0
/// beyond them (slots that had not joined yet).
fn assert_same(live: &[LabelFrame], offline: &[Vec<f64>], what: &str) {
    assert_eq!(live.len(), offline.len(), "{what}: one label per frame");
    for (t, (l, m)) in live.iter().zip(offline).enumerate() {
        let n = l.num_labels as usize;
        assert!(n <= m.len(), "{what} frame {t}: {n} labels of {}", m.len());
        for (i, want) in m.iter().enumerate() {
            let got = if i < n { l.marginals[i] } else { 0.0 };
            assert!(
                (got - want).abs() < 1e-9,
                "{what} frame {t} slot {i}: live {got}, offline {want}"
            );
        }
        assert_eq!(
            l.label as usize,
            seeker_crf::agent::argmax(m),
            "{what} frame {t}"
        );
        assert_eq!(l.header.seq, t as u64, "{what}: labels in frame order");
    }
}

#[test]
fn the_live_path_labels_every_game_size_as_the_offline_decoders_do() {
    let model = random_model(1);
    let recognizer = Recognizer::Agent(model.clone());
    for (robots, seed) in [(3, 11), (6, 12), (11, 13)] {
        let frames = game(robots, seed, 400);
        for (lag, decoder) in [(0, AgentDecoder::Filter), (9, AgentDecoder::Lag(9))] {
            let live = label_tracks(&recognizer, lag, &frames).unwrap();
            let offline = model.marginals(&frames, decoder);
            assert_same(&live, &offline, &format!("{robots} robots, lag {lag}"));
            assert!(live.iter().all(|l| l.num_labels as usize == robots));
            assert_eq!(live.last().unwrap().lag, lag as u16);
        }
    }
}

#[test]
fn agents_joining_a_stream_widen_the_classifier_without_a_restart() {
    // Five robots, of which only three are in the stream for the first 150 frames (the
    // tracker gives a newcomer the next slot): as if the other two came into view.
    let mut frames = game(5, 21, 400);
    for f in &mut frames[..150] {
        f.num_agents = 3;
        if f.header.truth_label >= 3 {
            f.header.truth_label = 0;
        }
    }
    let model = random_model(2);
    let recognizer = Recognizer::Agent(model.clone());
    for (lag, decoder) in [(0, AgentDecoder::Filter), (30, AgentDecoder::Lag(30))] {
        let live = label_tracks(&recognizer, lag, &frames).unwrap();
        let offline = model.marginals(&frames, decoder);
        assert_same(&live, &offline, &format!("lag {lag}"));
        assert_eq!(live[0].num_labels, 3, "lag {lag}: three slots at first");
        assert_eq!(live.last().unwrap().num_labels, 5);
    }
}

#[test]
fn the_default_model_is_filtered_in_probability_space() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default.model");
    let Recognizer::Agent(model) = seeker_crf::file::load(&path).expect("the committed default")
    else {
        panic!("models/default.model is the agent model");
    };
    // Its transitions are far inside the range where exp is exact (no step falls to logs).
    assert!(seeker_crf::agent::Transitions::new(model.block_weights()).exp_safe());
}

#[test]
fn a_classifier_refuses_the_other_kinds_features_by_name() {
    let frames = game(3, 31, 5);
    let agent = Recognizer::Agent(random_model(3));
    let paper = Recognizer::Paper(
        seeker_crf::file::load_paper(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/paper.model"),
            "this test",
        )
        .expect("the committed paper model"),
    );
    let mut out = FeatureFrame::zeroed();
    FeatureStage::for_model(&paper).compute(&frames[0], &mut out);
    let mut classifier = ClassifierStage::new(&agent, 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(
        err.to_string()
            .contains("without the agent model's features"),
        "{err}"
    );
    FeatureStage::for_model(&agent).compute(&frames[0], &mut out);
    assert_eq!(out.num_values, 0);
    assert_eq!(out.functions as usize, seeker_features::agent::functions(3));
    let mut classifier = ClassifierStage::new(&paper, 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("plan"), "{err}");
}

/// A tag game with a ball at agent 0's feet on the first half of each second, unseen on the
/// other: the ball catalogs' features have both cases to read.
fn ball_game(seed: u64, frames: u64) -> Vec<TrackFrame> {
    let mut game = game(5, seed, frames);
    for (t, f) in game.iter_mut().enumerate() {
        if t % 60 < 30 {
            let holder = f.agents[0];
            f.ball.x = holder.x + 100.0;
            f.ball.y = holder.y;
            f.ball.status = seeker_frames::TRACK_UPDATED;
        } else {
            f.ball.status = seeker_frames::TRACK_UNTRACKED;
        }
    }
    game
}

#[test]
fn a_ball_games_model_labels_agents_or_classes_and_none_as_offline() {
    use seeker_features::agent_catalog::AgentCatalog;
    let frames = ball_game(41, 600);
    for (catalog, seed) in [(AgentCatalog::Holder, 5), (AgentCatalog::Team, 6)] {
        let mut weights = random_model(seed).weights;
        // Nobody while the ball is unseen, its nearest (team) while it is seen: both kinds of
        // label come out.
        weights[17] = 4.0;
        weights[4] = 4.0;
        let model = AgentModel::of_catalog(catalog, weights, TrainingInfo::default());
        let recognizer = Recognizer::Agent(model.clone());
        let live = label_tracks(&recognizer, 0, &frames).unwrap();
        let offline = model.marginals(&frames, AgentDecoder::Filter);
        let nobody = catalog.nobody().unwrap();
        assert_eq!(live.len(), offline.len());
        let (mut none, mut some) = (0, 0);
        for (t, (l, m)) in live.iter().zip(&offline).enumerate() {
            let others: Vec<f64> = (0..m.len())
                .filter(|&s| s != nobody)
                .map(|s| m[s])
                .collect();
            assert_eq!(l.num_labels as usize, others.len(), "{catalog} frame {t}");
            assert!(
                (l.marginal_none - m[nobody]).abs() < 1e-9,
                "{catalog} frame {t}"
            );
            for (got, want) in l.marginals().iter().zip(&others) {
                assert!((got - want).abs() < 1e-9, "{catalog} frame {t}");
            }
            let total: f64 = l.marginals().iter().sum::<f64>() + l.marginal_none;
            assert!((total - 1.0).abs() < 1e-9, "{catalog} frame {t}: {total}");
            let best = seeker_crf::agent::argmax(m);
            assert_eq!(l.label, catalog.label_of_slot(best), "{catalog} frame {t}");
            if best == nobody {
                assert_eq!(l.label, seeker_frames::LABEL_NONE);
                none += 1;
            } else {
                some += 1;
            }
        }
        assert!(none > 0 && some > 0, "{catalog}: {none} none, {some} held");
        if catalog == AgentCatalog::Team {
            assert!(live.iter().all(|l| l.num_labels == 2), "home and away");
        }
    }
}

#[test]
fn a_classifier_refuses_another_catalogs_features_by_name() {
    use seeker_features::agent_catalog::AgentCatalog;
    let frames = ball_game(42, 5);
    let model = |c| {
        Recognizer::Agent(AgentModel::of_catalog(
            c,
            random_model(7).weights,
            TrainingInfo::default(),
        ))
    };
    let (team, holder) = (model(AgentCatalog::Team), model(AgentCatalog::Holder));
    let mut out = FeatureFrame::zeroed();
    FeatureStage::for_model(&holder).compute(&frames[0], &mut out);
    assert_eq!(out.plan_id, AgentCatalog::Holder.fingerprint());
    let mut classifier = ClassifierStage::new(&team, 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(
        err.to_string()
            .contains("of the agent model's holder catalog, but the model is of the team catalog"),
        "{err}"
    );
    // A tag model on them too: the tag game's default knows no holder features.
    let mut classifier =
        ClassifierStage::new(&Recognizer::Agent(random_model(8)), 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("holder catalog"), "{err}");
}

/// A rehearsal (`PipelineStage::rehearse`: the previous frame, or any other, run again while
/// the stage waits) changes nothing a stage decides or counts: with one before every frame, of
/// the frame before and of a wider one from later in the stream (which the classifier must
/// skip, since it cannot widen in a rehearsal), the labels are those of the plain run, for the
/// agent model (filter and lag, agents joining) and the paper's model.
#[test]
fn a_rehearsal_between_frames_changes_no_label() {
    let mut frames = game(5, 31, 300);
    for f in &mut frames[..100] {
        f.num_agents = 3;
        if f.header.truth_label >= 3 {
            f.header.truth_label = 0;
        }
    }
    let paper = seeker_crf::file::load_paper(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/paper.model"),
        "this test",
    )
    .expect("the committed paper model");
    let paper_frames = game(3, 32, 300);
    let cases = [
        ("agent", Recognizer::Agent(random_model(3)), 0, &frames),
        ("agent", Recognizer::Agent(random_model(3)), 12, &frames),
        ("paper", Recognizer::Paper(paper.clone()), 0, &paper_frames),
        ("paper", Recognizer::Paper(paper), 7, &paper_frames),
    ];
    for (model, recognizer, lag, frames) in cases {
        let plain = label_tracks(&recognizer, lag, frames).unwrap();
        let mut features = FeatureStage::for_model(&recognizer);
        let mut classifier = ClassifierStage::new(&recognizer, lag, FrameRate::SIMULATOR).unwrap();
        let mut out = FeatureFrame::zeroed();
        let mut wide = FeatureFrame::zeroed();
        FeatureStage::for_model(&recognizer).compute(&frames[frames.len() - 1], &mut wide);
        let mut rehearsed = Vec::new();
        let mut before: Option<FeatureFrame> = None;
        for (i, track) in frames.iter().enumerate() {
            let mut track = *track;
            if i + 1 == frames.len() {
                track.header.flags |= seeker_frames::FLAG_END_OF_STREAM;
            }
            if i > 0 {
                features.rehearse(&frames[i - 1]);
            }
            if let Some(f) = &before {
                classifier.rehearse(f);
                classifier.rehearse(&wide);
            }
            features.compute(&track, &mut out);
            classifier
                .process(&out, 0, &mut |label| rehearsed.push(*label))
                .unwrap();
            before = Some(out);
        }
        assert_eq!(rehearsed.len(), plain.len());
        for (t, (got, want)) in rehearsed.iter().zip(&plain).enumerate() {
            // The stamps and the feature server's time are the clock's, not the model's.
            let got = LabelFrame {
                stamps: seeker_frames::StageStamps::default(),
                feature_compute_ns: 0,
                ..*got
            };
            let want = LabelFrame {
                feature_compute_ns: 0,
                ..*want
            };
            assert_eq!(
                bytemuck::bytes_of(&got),
                bytemuck::bytes_of(&want),
                "{model} model, lag {lag}, label {t}"
            );
        }
    }
}
