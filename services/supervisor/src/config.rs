//! The pipeline's configuration: deploy/pipeline.toml, overridden by the command line.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    pub run: RunConfig,
    pub supervise: SuperviseConfig,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub seconds: f64,
    pub source: String,
    pub world: String,
    pub seed: u64,
    pub rate: String,
    pub model: PathBuf,
    pub decoder: String,
    pub report: String,
    pub record: String,
    pub record_topics: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperviseConfig {
    pub ready_timeout_s: f64,
    pub stop_timeout_s: f64,
    pub max_restarts: u32,
    pub backoff_ms: u64,
    pub upstream_give_up_s: f64,
}

/// What feeds the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `vision-sim` with this world.
    Live { world: String },
    /// `replay` of VisionFrames (a recording with them, or a real log) in place of `vision-sim`.
    ReplayVision {
        file: PathBuf,
        ssl_field: Option<(f64, f64)>,
    },
    /// `replay` of TrackFrames (a dataset) in place of `vision-sim` and `ekf-tracker`.
    ReplayTracks { file: PathBuf },
}

impl Source {
    pub fn describe(&self) -> String {
        match self {
            Source::Live { world } => format!("live ({world})"),
            Source::ReplayVision { file, .. } => {
                format!("replay of {} (vision frames)", file.display())
            }
            Source::ReplayTracks { file } => format!("replay of {} (track frames)", file.display()),
        }
    }

    pub fn is_replay(&self) -> bool {
        !matches!(self, Source::Live { .. })
    }
}

pub fn load(path: &Path) -> Result<FileConfig> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the pipeline config {}", path.display()))?;
    toml::from_str(&text)
        .with_context(|| format!("{}: not a valid pipeline config", path.display()))
}

/// Decides what a `--source` names, looking into the file for what it holds.
pub fn source(spec: &str, world: &str) -> Result<Source> {
    if spec == "live" {
        if world != "sim" && world != "vision" {
            bail!("world must be \"sim\" or \"vision\", found {world:?}");
        }
        return Ok(Source::Live {
            world: world.to_string(),
        });
    }
    let Some(file) = spec.strip_prefix("replay:") else {
        bail!("--source must be \"live\" or \"replay:FILE\", found {spec:?}");
    };
    let file = PathBuf::from(file);
    use std::io::Read;
    let mut head = [0u8; 12];
    let n = std::fs::File::open(&file)
        .and_then(|mut f| f.read(&mut head))
        .with_context(|| format!("cannot read the replay file {}", file.display()))?;
    if head[..n].starts_with(b"SSL_LOG_FILE") {
        // The log's geometry tunes the tracker; the replay process checks the rest of the log.
        let bytes = std::fs::read(&file)?;
        let ssl_field = seeker_vision::ssl_log::parse(&bytes)
            .ok()
            .and_then(|log| log.field_size_mm);
        return Ok(Source::ReplayVision {
            file,
            ssl_field: ssl_field.or(Some((12_040.0, 9_020.0))),
        });
    }
    // An unreadable recording is the replay's to report (and the pipeline's to stop on).
    match seeker_record::Recording::open(&file) {
        Ok(rec) if !rec.has::<seeker_frames::VisionFrame>() => Ok(Source::ReplayTracks { file }),
        _ => Ok(Source::ReplayVision {
            file,
            ssl_field: None,
        }),
    }
}
