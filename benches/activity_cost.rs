//! What the activity model costs the live feature server and classifier per frame, at a team
//! size: the committed model (`models/soccer.activity.json`) on a soccer game of 12 or 22
//! robots, the game played before anything is counted.
//!
//! - `activity_cost count features|classifier ROBOTS FRAMES`: the stage over FRAMES frames;
//!   callgrind counts the `features` or `classifier` call (`benches/activity.sh` at two frame
//!   counts: the difference is the per-frame count).
//! - `activity_cost time ROBOTS FRAMES`: each stage's median and p99 nanoseconds per frame
//!   natively, as JSON.
//!
//! `cargo run --release --example activity_cost -- …`

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use seeker_crf::activity::{ActivityDecider, ActivityFeatures, CompiledActivity};
use seeker_frames::{ActivityFeatureFrame, ActivityLabelFrame, TrackFrame};
use seeker_frontend::SoccerSource;
use seeker_soccerworld::SoccerConfig;
use seeker_stages::Field;

fn model() -> CompiledActivity {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/soccer.activity.json");
    seeker_crf::file::load_activity(&path)
        .unwrap_or_else(|e| panic!("{e}"))
        .1
}

fn game(robots: usize, frames: usize) -> Vec<TrackFrame> {
    let config = SoccerConfig::for_robots(robots).expect("12 or 22 robots");
    let mut source = SoccerSource::new(config, 11).expect("a valid game");
    (0..frames).map(|_| source.next_frame(None).0).collect()
}

/// The feature server as live: measuring on the field of the game it watches.
fn live_features(model: &CompiledActivity, robots: usize) -> ActivityFeatures {
    let field = SoccerConfig::for_robots(robots)
        .expect("12 or 22 robots")
        .field;
    let field = Field::new(field.length_mm, field.width_mm).expect("a field");
    ActivityFeatures::new(model)
        .expect("a live model")
        .on_field(field)
}

/// The feature server's work on every frame, into one frame as live.
#[inline(never)]
fn features(model: &CompiledActivity, robots: usize, tracks: &[TrackFrame]) -> u64 {
    let mut f = live_features(model, robots);
    let mut out: Box<ActivityFeatureFrame> = Box::new(bytemuck::Zeroable::zeroed());
    let mut sum = 0;
    for t in tracks {
        f.measure(t, &mut out);
        sum += u64::from(out.rows[0]);
    }
    sum
}

/// The features of every frame: the classifier's input, made before it is counted.
fn measure_all(
    model: &CompiledActivity,
    robots: usize,
    tracks: &[TrackFrame],
) -> Vec<Box<ActivityFeatureFrame>> {
    let mut f = live_features(model, robots);
    tracks
        .iter()
        .map(|t| {
            let mut out: Box<ActivityFeatureFrame> = Box::new(bytemuck::Zeroable::zeroed());
            f.measure(t, &mut out);
            out
        })
        .collect()
}

#[inline(never)]
fn classifier(model: &CompiledActivity, measured: &[Box<ActivityFeatureFrame>]) -> u64 {
    let mut d = ActivityDecider::new(model).expect("a live model");
    let mut out: Box<ActivityLabelFrame> = Box::new(bytemuck::Zeroable::zeroed());
    let mut sum = 0;
    for m in measured {
        d.decide(m, &mut out).expect("one model's space");
        sum += u64::from(out.activity[0]);
    }
    sum
}

fn percentile(sorted: &[u64], p: f64) -> u64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize| -> usize {
        args.get(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("argument {i}: expected a number"))
    };
    let model = model();
    match args.first().map(String::as_str) {
        Some("count") => {
            let robots = number(2);
            let tracks = game(robots, number(3));
            match args.get(1).map(String::as_str) {
                Some("features") => {
                    black_box(features(&model, robots, &tracks));
                }
                Some("classifier") => {
                    let measured = measure_all(&model, robots, &tracks);
                    black_box(classifier(&model, &measured));
                }
                other => panic!("expected features or classifier, found {other:?}"),
            }
        }
        Some("time") => {
            let robots = number(1);
            let tracks = game(robots, number(2));
            let mut f = live_features(&model, robots);
            let mut d = ActivityDecider::new(&model).expect("a live model");
            let mut measured: Box<ActivityFeatureFrame> = Box::new(bytemuck::Zeroable::zeroed());
            let mut out: Box<ActivityLabelFrame> = Box::new(bytemuck::Zeroable::zeroed());
            let (mut fe, mut cl) = (Vec::new(), Vec::new());
            for t in &tracks {
                let a = Instant::now();
                f.measure(t, &mut measured);
                let b = Instant::now();
                d.decide(&measured, &mut out).expect("one model's space");
                let c = Instant::now();
                fe.push((b - a).as_nanos() as u64);
                cl.push((c - b).as_nanos() as u64);
                black_box(&out);
            }
            fe.sort_unstable();
            cl.sort_unstable();
            println!(
                "{{\"robots\": {robots}, \"frames\": {}, \"features_ns\": {{\"p50\": {}, \"p99\": {}}}, \"classifier_ns\": {{\"p50\": {}, \"p99\": {}}}}}",
                tracks.len(),
                percentile(&fe, 0.5),
                percentile(&fe, 0.99),
                percentile(&cl, 0.5),
                percentile(&cl, 0.99)
            );
        }
        other => panic!("expected count or time, found {other:?}"),
    }
}
