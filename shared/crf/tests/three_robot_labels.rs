//! The committed default model labels the three-robot fixture's `vision` game (seed 5, 7,200
//! frames: `shared/frontend/tests/three_robot_game.rs`) as it did with the dense EKF: the
//! tracker's rewrite per axis may move its estimates by rounding, and must not move a label.
//!
//! `tests/data/three-robot-game-labels.json` holds each decoder's labels as runs
//! `[first frame, label]`, written by 7acab09 (the last dense EKF) with
//! `write_the_labels`.

use seeker_crf::{Decoder, decode_model, file};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

const FRAMES: u64 = 7_200;
const SEED: u64 = 5;
const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default.model");
const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/three-robot-game-labels.json"
);
const DECODERS: [(&str, Decoder); 2] = [("filter", Decoder::Filter), ("viterbi", Decoder::Viterbi)];

/// Each decoder's labels of the game, as runs `[first frame, label]`.
fn labels_now() -> serde_json::Value {
    let (frames, _) =
        dataset::generate(&SourceConfig::new(SourceKind::Vision), SEED, FRAMES).unwrap();
    let model = file::load(std::path::Path::new(MODEL)).unwrap();
    let mut out = serde_json::Map::new();
    for (name, decoder) in DECODERS {
        let labels = decode_model(&model, &frames, decoder).unwrap();
        let runs: Vec<[u64; 2]> = labels
            .iter()
            .enumerate()
            .filter(|&(i, l)| i == 0 || labels[i - 1] != *l)
            .map(|(i, &l)| [i as u64, u64::from(l)])
            .collect();
        out.insert(name.into(), serde_json::json!(runs));
    }
    serde_json::Value::Object(out)
}

#[test]
fn the_default_model_labels_the_vision_game_as_before() {
    let before: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    let now = labels_now();
    for (name, _) in DECODERS {
        let (a, b) = (
            now[name].as_array().unwrap(),
            before[name].as_array().unwrap(),
        );
        assert!(b.len() > 10, "{name}: the fixture has {} runs", b.len());
        if let Some(i) = (0..a.len().min(b.len())).find(|&i| a[i] != b[i]) {
            panic!("{name}: run {i} is {} now, {} before", a[i], b[i]);
        }
        assert_eq!(a.len(), b.len(), "{name}: runs");
    }
}

/// Rewrites the fixture from this build.
#[test]
#[ignore = "writes the fixture: run only where the labels are meant to move"]
fn write_the_labels() {
    let text = serde_json::to_string(&labels_now()).unwrap();
    std::fs::write(FIXTURE, text + "\n").unwrap();
}
