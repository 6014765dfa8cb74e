//! A soccer dataset: the world's frame pairs (robots and ball, every robot's activity) and
//! what the game held.

use std::collections::BTreeMap;

use serde::Serialize;

use seeker_frames::{ActivityFrame, TrackFrame};
use seeker_soccerworld::{Activity, GameEvent, KickKind, SoccerConfig, SoccerConfigError};

use super::GenerateError;
use crate::soccer_source::{SOCCER_TEAMS, SoccerSource, activity_classes};

/// What a generated soccer dataset holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SoccerSummary {
    pub division: String,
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
pub fn metadata(cfg: &SoccerConfig, seed: u64, frames: u64) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("kind".to_string(), "dataset".to_string()),
        ("world".to_string(), "soccer".to_string()),
        ("source".to_string(), "sim".to_string()),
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
    ])
}

/// Plays `frames` ticks of `cfg`'s game from `seed`, handing each frame pair to `sink`.
pub fn generate_into<E>(
    cfg: &SoccerConfig,
    seed: u64,
    frames: u64,
    mut sink: impl FnMut(&TrackFrame, &ActivityFrame) -> Result<(), E>,
) -> Result<SoccerSummary, GenerateError<E, SoccerConfigError>> {
    let mut source = SoccerSource::new(*cfg, seed)?;
    let mut activity_frames: BTreeMap<String, u64> = Activity::ALL
        .iter()
        .map(|a| (a.name().to_string(), 0))
        .collect();
    let (mut passes, mut shots, mut restarts) = (0, 0, 0);
    let mut score = [0, 0];
    for _ in 0..frames {
        let (track, activity, truth) = source.next_frame(None);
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
        sink(&track, &activity).map_err(GenerateError::Sink)?;
    }
    Ok(SoccerSummary {
        division: cfg.division.name().to_string(),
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
