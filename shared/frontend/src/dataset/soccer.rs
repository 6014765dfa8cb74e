//! A soccer dataset: the world's frame pairs (robots and ball, every robot's activity) and
//! what the game held.

use std::collections::BTreeMap;

use serde::Serialize;

use seeker_frames::{ActivityFrame, TrackFrame, VisionFrame};
use seeker_soccerworld::{Activity, GameEvent, KickKind, SoccerConfig, SoccerConfigError};

use super::GenerateError;
use crate::simulated::SourceKind;
use crate::soccer_source::{
    SOCCER_TEAMS, SoccerSource, activity_classes, soccer_tracker_config, soccer_vision,
};

/// What a generated soccer dataset holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerSummary {
    pub division: String,
    pub source: SourceKind,
    pub seed: u64,
    pub frames: u64,
    pub seconds: f64,
    pub robots: usize,
    /// Goals, blue's then yellow's.
    pub score: [u32; 2],
    pub passes: u64,
    pub shots: u64,
    /// Stops for a restart (free kicks, kick-offs, forced starts).
    pub restarts: u64,
    /// Robot-frames of each activity, by name.
    pub activity_frames: BTreeMap<String, u64>,
}

/// What a soccer dataset's recording says of itself.
pub fn metadata(
    cfg: &SoccerConfig,
    kind: SourceKind,
    seed: u64,
    frames: u64,
) -> BTreeMap<String, String> {
    let mut metadata = BTreeMap::from([
        ("kind".to_string(), "dataset".to_string()),
        ("world".to_string(), "soccer".to_string()),
        ("source".to_string(), kind.name().to_string()),
        ("division".to_string(), cfg.division.name().to_string()),
        ("seed".to_string(), seed.to_string()),
        ("robots".to_string(), cfg.robots().to_string()),
        ("frames".to_string(), frames.to_string()),
        ("rate_hz".to_string(), cfg.rate_hz.to_string()),
        ("teams".to_string(), SOCCER_TEAMS.join(",")),
        ("activity_classes".to_string(), activity_classes().join(",")),
        (
            "config".to_string(),
            serde_json::to_string(cfg).expect("a soccer configuration serializes"),
        ),
        (
            "seeker_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ]);
    if kind == SourceKind::Vision {
        // What the cameras and the tracker were, beside the game.
        for (key, value) in [
            ("vision", serde_json::to_string(&soccer_vision(cfg))),
            (
                "tracker",
                serde_json::to_string(&soccer_tracker_config(cfg)),
            ),
        ] {
            metadata.insert(
                key.to_string(),
                value.expect("a camera and tracker configuration serializes"),
            );
        }
    }
    metadata
}

/// Plays `frames` ticks of `cfg`'s game from `seed` as the source of `kind` shows it, handing
/// each tick's frames to `sink` (the cameras' frame for `vision` only).
pub fn generate_into<E>(
    cfg: &SoccerConfig,
    kind: SourceKind,
    seed: u64,
    frames: u64,
    mut sink: impl FnMut(Option<&VisionFrame>, &TrackFrame, &ActivityFrame) -> Result<(), E>,
) -> Result<SoccerSummary, GenerateError<E, SoccerConfigError>> {
    let mut source = SoccerSource::of_kind(*cfg, kind, seed)?;
    let mut activity_frames: BTreeMap<String, u64> = Activity::ALL
        .iter()
        .map(|a| (a.name().to_string(), 0))
        .collect();
    let (mut passes, mut shots, mut restarts) = (0, 0, 0);
    let mut score = [0, 0];
    for _ in 0..frames {
        let seen = source.next_frames(None);
        let truth = source.world().snapshot_ref();
        for a in &truth.activities {
            *activity_frames
                .entry(a.activity.name().to_string())
                .or_default() += 1;
        }
        for e in &truth.events {
            match e {
                GameEvent::Kick {
                    kind: KickKind::Pass { .. },
                    ..
                } => passes += 1,
                GameEvent::Kick {
                    kind: KickKind::Shot,
                    ..
                } => shots += 1,
                GameEvent::Stopped { .. } => restarts += 1,
                _ => {}
            }
        }
        score = truth.score;
        sink(seen.vision.as_ref(), &seen.track, &seen.activity).map_err(GenerateError::Sink)?;
    }
    Ok(SoccerSummary {
        division: cfg.division.name().to_string(),
        source: kind,
        seed,
        frames,
        seconds: frames as f64 * cfg.dt(),
        robots: cfg.robots(),
        score,
        passes,
        shots,
        restarts,
        activity_frames,
    })
}
