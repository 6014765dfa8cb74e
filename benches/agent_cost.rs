//! The per-frame work of the tracker, the feature server and the classifier against the number
//! of agents, on an agent model (`MODEL`, or `models/default.model`), for counting and timing
//! (`benches/agents.sh`). The feature server's work is its own stage's (`FeatureStage`), so a
//! model of a generated space measures only the functions it selected.
//!
//! - `agent_cost measure STAGE N FRAMES`: STAGE (`tracker`, `features` or `classifier`) over
//!   FRAMES frames of an N-robot `vision` game, inputs made beforehand: callgrind counts the
//!   `measured` call at two frame counts, and the difference is the per-frame count.
//! - `agent_cost measure-on RECORDING STAGE FRAMES`: the same, STAGE `features` or
//!   `classifier`, over the first FRAMES track frames of a recording (an import of a real match:
//!   a ball game's model measured on its own data).
//! - `agent_cost time N FRAMES`: each stage timed natively frame by frame; prints JSON with the
//!   medians in ns.
//! - `agent_cost paced N FRAMES`: each stage timed frame by frame back to back and then with a
//!   frame period (16.7 ms) asleep before each frame, as the live stages run: what cold caches
//!   cost a stage's own work; and asleep, then rehearsed (a copy of the stage runs the previous
//!   frame first). Prints JSON with p50 and p99 in ns, each way.
//! - `agent_cost report ROWS NOTE OUT_STEM`: ROWS (JSON lines of
//!   `seeker_experiments::agent_cost::CostRow`) into the table, the growth exponents and the
//!   figure: OUT_STEM.{json,md,png,svg}.
//!
//! `cargo run --release --example agent_cost -- …`

use std::hint::black_box;
use std::time::Instant;

use seeker_crf::Recognizer;
use seeker_experiments::agent_cost::{CostReport, CostRow};
use seeker_frames::{FeatureFrame, FrameRate, TrackFrame, VisionFrame};
use seeker_frontend::{SourceConfig, SourceKind, TrackerStage, VisionSource};
use seeker_stages::{ClassifierStage, FeatureStage, PipelineStage};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        [_, "measure", stage, n, frames] => {
            let game = Game::new(parse(n), parse(frames));
            let sum = measured(stage, &game);
            println!("{stage} {n} robots {frames} frames, checksum {sum:.6}");
        }
        [_, "measure-on", recording, stage, frames] => {
            let game = Game::from_recording(std::path::Path::new(recording), parse(frames));
            let sum = measured(stage, &game);
            println!("{stage} on {recording} {frames} frames, checksum {sum:.6}");
        }
        [_, "time", n, frames] => {
            let game = Game::new(parse(n), parse(frames));
            let times: Vec<String> = ["tracker", "features", "classifier"]
                .iter()
                .map(|stage| format!("\"{stage}_ns\": {:.1}", median_ns(stage, &game)))
                .collect();
            println!("{{\"robots\": {n}, {}}}", times.join(", "));
        }
        [_, "paced", n, frames] => {
            let game = Game::new(parse(n), parse(frames));
            for stage in ["tracker", "features", "classifier"] {
                let (hot50, hot99) = quantiles_ns(per_frame_ns(stage, &game, Pace::BackToBack));
                let (cold50, cold99) = quantiles_ns(per_frame_ns(stage, &game, Pace::Asleep));
                let (warm50, warm99) = quantiles_ns(per_frame_ns(stage, &game, Pace::Rehearsed));
                println!(
                    "{{\"stage\": \"{stage}\", \"robots\": {n}, \"back_to_back_p50_ns\": {hot50:.0}, \"back_to_back_p99_ns\": {hot99:.0}, \"paced_p50_ns\": {cold50:.0}, \"paced_p99_ns\": {cold99:.0}, \"rehearsed_p50_ns\": {warm50:.0}, \"rehearsed_p99_ns\": {warm99:.0}}}"
                );
            }
        }
        [_, "report", rows, note, stem] => {
            let text = std::fs::read_to_string(rows).expect("the rows file");
            let rows: Vec<CostRow> = text
                .lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("a row: {e}: {l}")))
                .collect();
            let report = CostReport::new(rows, note.to_string());
            report
                .write(std::path::Path::new(stem))
                .expect("the report is written");
            print!("{}", report.markdown());
        }
        _ => {
            eprintln!(
                "usage: agent_cost measure tracker|features|classifier N FRAMES | measure-on RECORDING features|classifier FRAMES | time N FRAMES | paced N FRAMES | report ROWS NOTE OUT_STEM"
            );
            std::process::exit(2);
        }
    }
}

fn parse(n: &str) -> usize {
    n.parse().expect("a count")
}

/// One game's inputs to every stage, made before anything is counted.
struct Game {
    cfg: SourceConfig,
    vision: Vec<VisionFrame>,
    tracks: Vec<TrackFrame>,
    features: Vec<FeatureFrame>,
    model: Recognizer,
}

impl Game {
    fn new(robots: usize, frames: usize) -> Self {
        let cfg = SourceConfig::new(SourceKind::Vision).with_robots(robots);
        let mut source = VisionSource::new(&cfg, 301).expect("a valid game");
        let vision: Vec<VisionFrame> = (0..frames).map(|_| source.next_frame(None).0).collect();
        let mut tracker = TrackerStage::for_source(&cfg);
        let tracks: Vec<TrackFrame> = vision.iter().map(|v| tracker.track(v)).collect();
        Self::of_tracks(cfg, vision, tracks)
    }

    /// The first `frames` track frames of a recording (no vision frames: the tracker is not
    /// measured on it).
    fn from_recording(path: &std::path::Path, frames: usize) -> Self {
        let recording = seeker_record::Recording::open(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut tracks: Vec<TrackFrame> = recording
            .frames()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            tracks.len() >= frames,
            "{} has {} track frames, fewer than the {frames} asked for",
            path.display(),
            tracks.len()
        );
        tracks.truncate(frames);
        Self::of_tracks(SourceConfig::new(SourceKind::Vision), Vec::new(), tracks)
    }

    fn of_tracks(cfg: SourceConfig, vision: Vec<VisionFrame>, tracks: Vec<TrackFrame>) -> Self {
        let model = model();
        let mut stage = FeatureStage::for_model(&model);
        let features = tracks
            .iter()
            .map(|t| {
                let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
                stage.compute(t, &mut out);
                out
            })
            .collect();
        Self {
            cfg,
            vision,
            tracks,
            features,
            model,
        }
    }
}

/// The model measured: `MODEL` (a model file), or `models/default.model`; an agent model.
fn model() -> Recognizer {
    let path = std::env::var_os("MODEL").map_or_else(
        || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/default.model"),
        std::path::PathBuf::from,
    );
    let model = seeker_crf::file::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        model.kind(),
        "agent",
        "{} is an agent model",
        path.display()
    );
    model
}

/// One stage over the whole game: what callgrind counts.
#[inline(never)]
fn measured(stage: &str, game: &Game) -> f64 {
    let mut sum = 0.0;
    match stage {
        "tracker" => {
            let mut tracker = TrackerStage::for_source(&game.cfg);
            for v in &game.vision {
                sum += f64::from(black_box(tracker.track(black_box(v))).agents[0].x);
            }
        }
        "features" => {
            let mut stage = FeatureStage::for_model(&game.model);
            let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
            for t in &game.tracks {
                stage.compute(black_box(t), &mut out);
                sum += black_box(&out).agent.unary[0] as f64;
            }
        }
        "classifier" => {
            let mut classifier =
                ClassifierStage::new(&game.model, 0, FrameRate::SIMULATOR).expect("the model");
            for f in &game.features {
                classifier
                    .process(black_box(f), 0, &mut |l| sum += l.marginals[0])
                    .expect("agent features");
            }
        }
        other => panic!("unknown stage {other:?}: expected tracker, features or classifier"),
    }
    sum
}

/// How a stage waits for its next frame.
#[derive(Clone, Copy)]
enum Pace {
    BackToBack,
    /// A frame period asleep before each frame.
    Asleep,
    /// Asleep, then a rehearsal of the previous frame, as the live stages rehearse in their
    /// wait (`PipelineStage::rehearse`), so the real call finds its code and data in the
    /// caches.
    Rehearsed,
}

/// One stage's time for each frame of the game, paced by `pace`.
fn per_frame_ns(stage: &str, game: &Game, pace: Pace) -> Vec<f64> {
    let mut ns = Vec::with_capacity(game.vision.len());
    let rest = || {
        if !matches!(pace, Pace::BackToBack) {
            std::thread::sleep(std::time::Duration::from_nanos(16_666_667));
        }
    };
    let rehearse = matches!(pace, Pace::Rehearsed);
    match stage {
        "tracker" => {
            let mut tracker = TrackerStage::for_source(&game.cfg);
            for (k, v) in game.vision.iter().enumerate() {
                rest();
                if rehearse && k > 0 {
                    tracker.rehearse(&game.vision[k - 1]);
                }
                let start = Instant::now();
                black_box(tracker.track(black_box(v)));
                ns.push(start.elapsed().as_nanos() as f64);
            }
        }
        "features" => {
            let mut stage = FeatureStage::for_model(&game.model);
            let mut out: FeatureFrame = bytemuck::Zeroable::zeroed();
            for (k, t) in game.tracks.iter().enumerate() {
                rest();
                if rehearse && k > 0 {
                    stage.rehearse(&game.tracks[k - 1]);
                }
                let start = Instant::now();
                stage.compute(black_box(t), &mut out);
                ns.push(start.elapsed().as_nanos() as f64);
            }
        }
        _ => {
            let mut classifier =
                ClassifierStage::new(&game.model, 0, FrameRate::SIMULATOR).expect("the model");
            for (k, f) in game.features.iter().enumerate() {
                rest();
                if rehearse && k > 0 {
                    classifier.rehearse(&game.features[k - 1]);
                }
                let start = Instant::now();
                classifier
                    .process(black_box(f), 0, &mut |l| {
                        black_box(l);
                    })
                    .expect("agent features");
                ns.push(start.elapsed().as_nanos() as f64);
            }
        }
    }
    ns
}

/// p50 and p99 of per-frame times.
fn quantiles_ns(mut ns: Vec<f64>) -> (f64, f64) {
    ns.sort_by(f64::total_cmp);
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q) as usize];
    (at(0.5), at(0.99))
}

/// The median of one stage's per-frame time over the game, three times over.
fn median_ns(stage: &str, game: &Game) -> f64 {
    let ns: Vec<f64> = (0..3)
        .flat_map(|_| per_frame_ns(stage, game, Pace::BackToBack))
        .collect();
    quantiles_ns(ns).0
}
