//! N = 3 plays the game it played before frames grew to `MAX_AGENTS` slots: the same
//! positions, tracks, tags and labels, frame for frame.
//!
//! `tests/data/three-robot-game.json` was written by commit f616180 (frames of exactly three
//! robots), from the fields listed in `content`. The layout changed since, so the test compares
//! contents, not bytes: a digest of every field of the three robots' slots, the truth and the
//! label of every frame, and the list of tags in the clear so that a mismatch shows where.
//!
//! The `vision` game's estimates (the EKF's position, velocity and σ of each robot) may change
//! by rounding: since the EKF runs per axis (commit after 7acab09) its sums run in another
//! order. So for `vision` the digest leaves them out, and they are compared, frame by frame,
//! to `tests/data/three-robot-game-vision-estimates.f32.gz` within [`ESTIMATE_TOLERANCE`]. That
//! file was written by 7acab09, the last dense EKF, whose frames gave f616180's digest.
//! `write_the_vision_estimates` rewrites it (run it only where the estimates are meant to move).

use std::io::{Read, Write};

use seeker_frames::{TrackFrame, TrackedAgent};
use seeker_frontend::{SourceConfig, SourceKind, dataset};
use sha2::{Digest, Sha256};

const FRAMES: u64 = 7_200;
const SEED: u64 = 5;
const ROBOTS: usize = 3;
/// An estimate may differ from the fixture's by this much relative to its size (at least 1):
/// the f64 filter's rounding, carried into an f32 that keeps 7 digits, moves it by a unit of
/// its last place (6e-8) or two; anything larger is a change of the filter.
const ESTIMATE_TOLERANCE: f64 = 1e-6;
const ESTIMATES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/three-robot-game-vision-estimates.f32.gz"
);

/// The EKF's estimates of a slot.
fn estimates(r: &TrackedAgent) -> [f32; 9] {
    [
        r.x,
        r.y,
        r.theta,
        r.vx,
        r.vy,
        r.omega,
        r.sigma_xy,
        r.sigma_theta,
        r.sigma_v,
    ]
}

/// Every field the three-robot frames carried, as little-endian bits; without the EKF's
/// estimates when `with_estimates` is false.
fn content(frames: &[TrackFrame], with_estimates: bool) -> String {
    let mut h = Sha256::new();
    for f in frames {
        h.update(f.header.seq.to_le_bytes());
        h.update(f.header.t_capture_ns.to_le_bytes());
        h.update([f.header.truth_label, f.header.flags]);
        h.update(f.t_frame.to_le_bytes());
        for r in &f.agents[..ROBOTS] {
            if with_estimates {
                for v in estimates(r) {
                    h.update(v.to_le_bytes());
                }
            }
            h.update(r.frames_unseen.to_le_bytes());
            h.update([r.robot_id, r.team, r.status]);
        }
        h.update(f.truth.valid.to_le_bytes());
        for p in &f.truth.poses[..ROBOTS] {
            for v in [p.x, p.y, p.theta] {
                h.update(v.to_le_bytes());
            }
        }
    }
    format!("{:x}", h.finalize())
}

/// (frame, old seeker, new seeker) at every change of label.
fn tags(frames: &[TrackFrame]) -> Vec<[u64; 3]> {
    frames
        .windows(2)
        .filter(|w| w[0].header.truth_label != w[1].header.truth_label)
        .map(|w| {
            [
                w[1].header.seq,
                w[0].header.truth_label as u64,
                w[1].header.truth_label as u64,
            ]
        })
        .collect()
}

fn frames(kind: SourceKind) -> (Vec<TrackFrame>, serde_json::Value) {
    let cfg = SourceConfig::new(kind);
    let (frames, summary) = dataset::generate(&cfg, SEED, FRAMES).unwrap();
    (frames, serde_json::to_value(summary).unwrap())
}

fn game(kind: SourceKind, frames: &[TrackFrame], summary: serde_json::Value) -> serde_json::Value {
    let key = match kind {
        SourceKind::Vision => "content_without_estimates_sha256",
        _ => "content_sha256",
    };
    serde_json::json!({
        key: content(frames, kind != SourceKind::Vision),
        "tags": tags(frames),
        "summary": summary,
    })
}

/// Every frame's estimates, slot by slot, as little-endian f32.
fn estimate_bytes(frames: &[TrackFrame]) -> Vec<u8> {
    frames
        .iter()
        .flat_map(|f| f.agents[..ROBOTS].iter().flat_map(estimates))
        .flat_map(f32::to_le_bytes)
        .collect()
}

/// Equal, but for floats parsed back from text with their last bit off.
fn same(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: fields");
            for (k, v) in x {
                same(v, &y[k], &format!("{at}.{k}"));
            }
        }
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{at}: {x} vs {y}"
            );
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn three_robots_play_the_game_they_played_before() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/three-robot-game.json"
    );
    let (sim, sim_summary) = frames(SourceKind::Sim);
    let (vision, vision_summary) = frames(SourceKind::Vision);
    let now = serde_json::json!({
        "seed": SEED,
        "frames": FRAMES,
        "sim": game(SourceKind::Sim, &sim, sim_summary),
        "vision": game(SourceKind::Vision, &vision, vision_summary),
    });
    let before: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for kind in ["sim", "vision"] {
        assert_eq!(now[kind]["tags"], before[kind]["tags"], "{kind}: tags");
        same(
            &now[kind]["summary"],
            &before[kind]["summary"],
            &format!("{kind}: summary"),
        );
    }
    assert_eq!(
        now["sim"]["content_sha256"], before["sim"]["content_sha256"],
        "sim: positions, tracks or labels"
    );
    assert_eq!(
        now["vision"]["content_without_estimates_sha256"],
        before["vision"]["content_without_estimates_sha256"],
        "vision: positions, track status or labels"
    );

    let mut fixture = Vec::new();
    flate2::read::GzDecoder::new(std::fs::File::open(ESTIMATES).unwrap())
        .read_to_end(&mut fixture)
        .unwrap();
    let now = estimate_bytes(&vision);
    assert_eq!(
        now.len(),
        fixture.len(),
        "estimates: frames × slots × 9 f32"
    );
    let value = |b: &[u8]| f64::from(f32::from_le_bytes(b.try_into().unwrap()));
    let (mut moved, mut worst) = (0usize, 0.0f64);
    for (i, (a, b)) in now.chunks(4).zip(fixture.chunks(4)).enumerate() {
        let (a, b) = (value(a), value(b));
        let off = (a - b).abs() / a.abs().max(b.abs()).max(1.0);
        assert!(
            off <= ESTIMATE_TOLERANCE,
            "vision: frame {}, slot {}, estimate {}: {a} against {b} before",
            i / (9 * ROBOTS),
            i / 9 % ROBOTS,
            i % 9
        );
        moved += usize::from(a != b);
        worst = worst.max(off);
    }
    eprintln!(
        "vision: {moved} of {} estimates moved by rounding, at most {worst:e} of their size",
        now.len() / 4
    );
}

/// Rewrites the `vision` estimates' fixture from this build's EKF.
#[test]
#[ignore = "writes the fixture: run only where the estimates are meant to move"]
fn write_the_vision_estimates() {
    let (vision, _) = frames(SourceKind::Vision);
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(ESTIMATES).unwrap(),
        flate2::Compression::best(),
    );
    gz.write_all(&estimate_bytes(&vision)).unwrap();
    gz.finish().unwrap();
    println!(
        "vision content without estimates: {}",
        content(&vision, false)
    );
}
