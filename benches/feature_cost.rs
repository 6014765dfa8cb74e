//! The feature server's work per frame, for counting and timing.
//!
//! - `feature_cost full|selected FRAMES`: the full set or the default model's plan for FRAMES
//!   frames (`benches/feature_instructions.sh` counts it under callgrind at two frame counts).
//! - `feature_cost model FILE FRAMES`: a model file's plan likewise (`benches/front.sh`).
//! - `feature_cost probe N1 N2`: every measurement the cost table needs, each at N1 and then N2
//!   frames, each inside one call of `measured` (`benches/feature_costs.sh` runs it under
//!   callgrind with a dump after each call; the difference of a pair is N2 − N1 frames' work,
//!   setup cancelled).
//! - `feature_cost table COUNTS N2-N1 OUT`: times the same measurements natively and writes the cost
//!   table (`seeker_features::cost`) from COUNTS, the instruction counts of `probe`, one per
//!   line in its order.
//!
//! `cargo run --release --example feature_cost -- …`

use std::hint::black_box;
use std::time::Instant;

use seeker_features::cost::{Check, Cost, CostTable, NamedCost};
use seeker_features::{
    FeatureExtractor, FeatureSpace, Layout, Needs, ObsKind, ObservationPlan, Part,
};
use seeker_frames::{MAX_OBSERVATIONS, TrackFrame};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let data = frames();
    match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        [_, set @ ("full" | "selected"), n] => {
            let plan = match set {
                "full" => ObservationPlan::full(&FeatureSpace::new(Layout::Full)),
                _ => default_plan(),
            };
            let sum = measured(&plan, &data, parse(n));
            println!("{} functions, checksum {sum:.6}", plan.len());
        }
        [_, "model", path, n] => {
            let plan =
                seeker_crf::file::load_paper(std::path::Path::new(path), "the feature-cost bench")
                    .unwrap_or_else(|e| panic!("{e}"))
                    .plan();
            let sum = measured(&plan, &data, parse(n));
            println!("{} functions, checksum {sum:.6}", plan.len());
        }
        [_, "probe", n1, n2] => {
            let (n1, n2) = (parse(n1), parse(n2));
            for m in measurements() {
                black_box(measured(&m.plan, &data, n1));
                black_box(measured(&m.plan, &data, n2));
            }
        }
        [_, "table", counts, frames, out] => {
            let text = std::fs::read_to_string(counts).expect("the counts file");
            let counts: Vec<f64> = text
                .lines()
                .map(|l| l.trim().parse().expect("a count"))
                .collect();
            let table = build_table(&data, &counts, parse(frames) as f64);
            let json = serde_json::to_string_pretty(&table).expect("a table serializes");
            std::fs::write(out, json + "\n").expect("the table is written");
            let worst = table
                .checks
                .iter()
                .map(|c| (c.predicted.instructions / c.measured.instructions - 1.0).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "{} functions, {} parts, base {:.1} instructions; the model is within {:.1} % on {} whole plans",
                table.functions.len(),
                table.parts.len(),
                table.base.instructions,
                100.0 * worst,
                table.checks.len()
            );
        }
        _ => {
            eprintln!(
                "usage: feature_cost full|selected FRAMES | probe N1 N2 | table COUNTS N2-N1 OUT"
            );
            std::process::exit(2);
        }
    }
}

fn parse(n: &str) -> usize {
    n.parse().expect("a frame count")
}

/// The same frames of play whatever is measured, so their making cancels. A run longer than
/// them laps, and the history restarts at each lap (time goes back): once in 1,200 frames.
fn frames() -> Vec<TrackFrame> {
    dataset::generate(&SourceConfig::new(SourceKind::Vision), 201, 1200)
        .expect("valid config")
        .0
}

fn default_plan() -> ObservationPlan {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/paper.model");
    seeker_crf::file::load_paper(&path, "the feature-cost bench")
        .expect("models/paper.model")
        .plan()
}

/// The work the feature server times (`FeatureExtractor::compute`), `frames` times: what
/// callgrind counts.
#[inline(never)]
fn measured(plan: &ObservationPlan, data: &[TrackFrame], frames: usize) -> f64 {
    let mut extractor = FeatureExtractor::new(plan.clone());
    let mut values = [0.0; MAX_OBSERVATIONS];
    let mut sum = 0.0;
    for k in 0..frames {
        extractor.compute(black_box(&data[k % data.len()]), &mut values);
        sum += values[0];
    }
    sum
}

struct Measurement {
    name: String,
    plan: ObservationPlan,
}

/// Every plan the table is made from, in a fixed order: the anchor (the intercept alone:
/// every model computes at least one function, and the loop over them costs something once);
/// each part with and without itself, beside the anchor; each function beside the anchor,
/// and the anchor with the function's parts alone; whole plans to check the model.
fn measurements() -> Vec<Measurement> {
    let space = FeatureSpace::new(Layout::Extended);
    let plan = |obs: Vec<usize>, extra: Needs| {
        ObservationPlan::with_needs(&space, obs, extra).expect("a valid plan")
    };
    let anchor = 0;
    assert_eq!(space.observations()[anchor].kind, ObsKind::Constant);
    let mut out = vec![Measurement {
        name: "base".into(),
        plan: plan(vec![anchor], Needs::NONE),
    }];
    for p in Part::ALL {
        let with = Needs::of_part(p);
        out.push(Measurement {
            name: format!("part:{}", p.name()),
            plan: plan(vec![anchor], with),
        });
        out.push(Measurement {
            name: format!("part-deps:{}", p.name()),
            plan: plan(vec![anchor], with.without(p)),
        });
    }
    for (i, o) in space.observations().iter().enumerate() {
        let name = o.kind.name(o.conditioning);
        out.push(Measurement {
            name: format!("fn:{name}"),
            plan: plan(vec![anchor, i], Needs::NONE),
        });
        out.push(Measurement {
            name: format!("fn-parts:{name}"),
            plan: plan(vec![anchor], Needs::of(o.kind)),
        });
    }
    let n = space.observations().len();
    out.push(Measurement {
        name: "check:paper-full".into(),
        plan: plan((0..185).collect(), Needs::NONE),
    });
    out.push(Measurement {
        name: "check:extended-full".into(),
        plan: plan((0..n).collect(), Needs::NONE),
    });
    out.push(Measurement {
        name: "check:default-model".into(),
        plan: plan(default_plan().observations().to_vec(), Needs::NONE),
    });
    // Random subsets (a fixed linear congruential sequence).
    let mut state: u64 = 0x5eed;
    for k in [5, 20, 60, 150] {
        let mut obs = Vec::new();
        while obs.len() < k {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (state >> 33) as usize % n;
            if !obs.contains(&i) {
                obs.push(i);
            }
        }
        out.push(Measurement {
            name: format!("check:random-{k}"),
            plan: plan(obs, Needs::NONE),
        });
    }
    out
}

/// Median nanoseconds per frame over repeated runs.
fn time_per_frame(plan: &ObservationPlan, data: &[TrackFrame]) -> f64 {
    const FRAMES: usize = 1200;
    let mut runs: Vec<f64> = (0..7)
        .map(|_| {
            let began = Instant::now();
            black_box(measured(plan, data, FRAMES));
            began.elapsed().as_nanos() as f64 / FRAMES as f64
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    runs[runs.len() / 2]
}

/// `counts`: two per measurement, at N1 and N2 frames; `frames` = N2 − N1.
fn build_table(data: &[TrackFrame], counts: &[f64], frames: f64) -> CostTable {
    let measurements = measurements();
    assert_eq!(
        counts.len(),
        2 * measurements.len(),
        "two counts (N1 and N2 frames) per measurement"
    );
    let cost: std::collections::HashMap<String, Cost> = measurements
        .iter()
        .zip(counts.chunks(2))
        .map(|(m, pair)| {
            let c = Cost {
                instructions: pair[1] - pair[0],
                ns: time_per_frame(&m.plan, data),
            };
            (m.name.clone(), c)
        })
        .collect();
    let per_frame = |c: Cost| Cost {
        instructions: c.instructions / frames,
        ns: c.ns,
    };
    let get = |name: &str| per_frame(cost[name]);
    let space = FeatureSpace::new(Layout::Extended);
    let mut table = CostTable {
        catalog_fingerprint: space.fingerprint(),
        method: format!(
            "instructions: callgrind, per frame over {frames} frames (the difference of two run lengths), on benches/feature_cost.rs's loop over the feature server's FeatureExtractor::process; ns: the median of 7 native runs of 1200 frames. Base is the plan of the intercept alone (the frame taken in, the loop over functions). Beside the intercept, a part costs the plan with it less the plan with its dependencies only, and a function costs the plan with it less the plan with its parts only; the intercept is in base. A set costs base + each part it needs once + each member's own cost."
        ),
        base: get("base"),
        parts: Part::ALL
            .iter()
            .map(|p| NamedCost {
                name: p.name(),
                cost: Cost::difference(
                    get(&format!("part:{}", p.name())),
                    get(&format!("part-deps:{}", p.name())),
                ),
            })
            .collect(),
        functions: space
            .observations()
            .iter()
            .map(|o| {
                let name = o.kind.name(o.conditioning);
                NamedCost {
                    cost: Cost::difference(
                        get(&format!("fn:{name}")),
                        get(&format!("fn-parts:{name}")),
                    ),
                    name,
                }
            })
            .collect(),
        checks: Vec::new(),
    };
    for m in measurements.iter().filter(|m| m.name.starts_with("check:")) {
        let predicted = table
            .of_set(&space, m.plan.observations())
            .expect("every function was measured")
            .total;
        table.checks.push(Check {
            set: m.name["check:".len()..].to_string(),
            functions: m.plan.len(),
            measured: get(&m.name),
            predicted,
        });
    }
    table
}
