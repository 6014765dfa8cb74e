//! The feature server's work for FRAMES frames, full set or λ* set, for counting instructions
//! (`benches/feature_instructions.sh` runs it under callgrind at two frame counts and divides
//! the difference: setup cancels, and the count is deterministic where nanoseconds at 60 Hz
//! are set by cold caches).
//!
//! `cargo run --release --example feature_cost -- full|selected FRAMES`

use std::hint::black_box;

use seeker_features::{FeatureExtractor, FeatureSpace, Layout, ObservationPlan};
use seeker_frames::FeatureFrame;
use seeker_stages::{SourceConfig, SourceKind, dataset};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, set, frames] = &args[..] else {
        eprintln!("usage: feature_cost full|selected FRAMES");
        std::process::exit(2);
    };
    let frames: usize = frames.parse().expect("FRAMES");
    let plan = match set.as_str() {
        "full" => ObservationPlan::full(&FeatureSpace::new(Layout::Full)),
        "selected" => {
            let path =
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/default.model");
            seeker_crf::file::load(&path)
                .expect("models/default.model")
                .plan()
        }
        other => panic!("full or selected, not {other}"),
    };
    // The same 600 frames whatever FRAMES is, so their making cancels in the difference.
    let data = dataset::generate(&SourceConfig::new(SourceKind::Vision), 201, 600)
        .expect("valid config")
        .0;
    let mut extractor = FeatureExtractor::new(plan);
    let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
    let mut sum = 0.0;
    for k in 0..frames {
        extractor.process(black_box(&data[k % data.len()]), &mut out);
        sum += out.values().iter().sum::<f64>();
    }
    println!("{} functions, checksum {sum:.6}", extractor.plan().len());
}
