//! N = 3 plays the game it played before frames grew to `MAX_AGENTS` slots: the same
//! positions, tracks, tags and labels, frame for frame.
//!
//! `tests/data/three-robot-game.json` was written by commit f616180 (frames of exactly three
//! robots), from the fields listed in `content`. The layout changed since, so the test compares
//! contents, not bytes: a digest of every field of the three robots' slots, the truth and the
//! label of every frame, and the list of tags in the clear so that a mismatch shows where.

use seeker_frames::TrackFrame;
use seeker_frontend::{SourceConfig, SourceKind, dataset};
use sha2::{Digest, Sha256};

const FRAMES: u64 = 7_200;
const SEED: u64 = 5;

/// Every field the three-robot frames carried, as little-endian bits.
fn content(frames: &[TrackFrame]) -> String {
    let mut h = Sha256::new();
    for f in frames {
        h.update(f.header.seq.to_le_bytes());
        h.update(f.header.t_capture_ns.to_le_bytes());
        h.update([f.header.truth_label, f.header.flags]);
        h.update(f.t_frame.to_le_bytes());
        for r in &f.agents[..3] {
            for v in [
                r.x,
                r.y,
                r.theta,
                r.vx,
                r.vy,
                r.omega,
                r.sigma_xy,
                r.sigma_theta,
                r.sigma_v,
            ] {
                h.update(v.to_le_bytes());
            }
            h.update(r.frames_unseen.to_le_bytes());
            h.update([r.robot_id, r.team, r.status]);
        }
        h.update(f.truth.valid.to_le_bytes());
        for p in &f.truth.poses[..3] {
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

fn game(kind: SourceKind) -> serde_json::Value {
    let cfg = SourceConfig::new(kind);
    let (frames, summary) = dataset::generate(&cfg, SEED, FRAMES).unwrap();
    serde_json::json!({
        "content_sha256": content(&frames),
        "tags": tags(&frames),
        "summary": summary,
    })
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
    let now = serde_json::json!({
        "seed": SEED,
        "frames": FRAMES,
        "sim": game(SourceKind::Sim),
        "vision": game(SourceKind::Vision),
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
        assert_eq!(
            now[kind]["content_sha256"], before[kind]["content_sha256"],
            "{kind}: positions, tracks or labels"
        );
    }
}
