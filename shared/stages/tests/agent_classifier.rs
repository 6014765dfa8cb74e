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
use seeker_stages::{ClassifierStage, FeatureStage, label_tracks};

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
    assert!(seeker_crf::agent::Transitions::new(&model.weights).exp_safe());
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
    FeatureStage::for_model(&paper).process(&frames[0], &mut out);
    let mut classifier = ClassifierStage::new(&agent, 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(
        err.to_string()
            .contains("without the agent model's features"),
        "{err}"
    );
    FeatureStage::for_model(&agent).process(&frames[0], &mut out);
    assert_eq!(out.num_values, 0);
    assert_eq!(out.functions as usize, seeker_features::agent::functions(3));
    let mut classifier = ClassifierStage::new(&paper, 0, FrameRate::SIMULATOR).unwrap();
    let err = classifier.process(&out, 0, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("plan"), "{err}");
}
