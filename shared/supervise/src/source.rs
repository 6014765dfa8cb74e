//! What feeds a pipeline: `live` (the simulator) or `replay:FILE`, and what FILE holds. The
//! one place this is decided: the supervisor, `seeker run` and `replay` all ask here.

use std::path::{Path, PathBuf};

use seeker_frames::VisionFrame;
use seeker_record::Recording;
use seeker_vision::ssl_log;

/// The field of a real match log whose geometry says nothing (a full-size SSL field).
pub const DEFAULT_SSL_FIELD_MM: (f64, f64) = (12_040.0, 9_020.0);

/// What feeds the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `vision-sim` with this world ("sim" or "vision").
    Live { world: String },
    /// VisionFrames (a recording with them, or a real SSL log) in place of `vision-sim`.
    ReplayVision { file: PathBuf, kind: VisionFile },
    /// TrackFrames (a dataset) in place of `vision-sim` and `ekf-tracker`.
    ReplayTracks { file: PathBuf },
    /// TrackFrames from another host (`bridge receive`): this host runs the pipeline's
    /// second half.
    Bridge,
}

/// Where a replay's VisionFrames come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisionFile {
    /// An MCAP recording with a `vision` channel; an import says its field (`field_mm`).
    Recording { field_mm: Option<(f64, f64)> },
    /// A real `SSL_LOG_FILE` (plain or gzipped) on a field of this size, mm.
    SslLog { field_mm: (f64, f64) },
}

#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("--source must be \"live\", \"replay:FILE\" or \"bridge:track\", found {0:?}")]
    BadSpec(String),
    #[error("world must be \"sim\" or \"vision\", found {0:?}")]
    BadWorld(String),
    #[error("cannot read the replay file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    SslLog {
        path: PathBuf,
        source: ssl_log::SslLogError,
    },
    #[error(transparent)]
    Recording(#[from] seeker_record::RecordError),
}

impl Source {
    pub fn describe(&self) -> String {
        match self {
            Source::Live { world } => format!("live ({world})"),
            Source::ReplayVision { file, .. } => {
                format!("replay of {} (vision frames)", file.display())
            }
            Source::ReplayTracks { file } => format!("replay of {} (track frames)", file.display()),
            Source::Bridge => "bridge (track frames from another host)".to_string(),
        }
    }

    pub fn is_replay(&self) -> bool {
        !matches!(self, Source::Live { .. })
    }
}

/// Decides what `--source` names. For a real log this reads only up to its first geometry
/// message (the tracker needs the field size); for a recording, its channels are checked.
pub fn resolve(spec: &str, world: &str) -> Result<Source, SourceError> {
    if spec == "live" {
        if world != "sim" && world != "vision" {
            return Err(SourceError::BadWorld(world.to_string()));
        }
        return Ok(Source::Live {
            world: world.to_string(),
        });
    }
    if spec == "bridge:track" {
        return Ok(Source::Bridge);
    }
    let Some(file) = spec.strip_prefix("replay:") else {
        return Err(SourceError::BadSpec(spec.to_string()));
    };
    replay_file(Path::new(file), false)
}

/// What a replay of `file` publishes: its VisionFrames, or its TrackFrames when it has no
/// VisionFrames (or `tracks` asks for them).
pub fn replay_file(file: &Path, tracks: bool) -> Result<Source, SourceError> {
    let read = |source| SourceError::Read {
        path: file.to_owned(),
        source,
    };
    if ssl_log::is_ssl_log(file).map_err(read)? {
        let field = ssl_log::field_size(ssl_log::open(file).map_err(read)?).map_err(|source| {
            SourceError::SslLog {
                path: file.to_owned(),
                source,
            }
        })?;
        return Ok(Source::ReplayVision {
            file: file.to_owned(),
            kind: VisionFile::SslLog {
                field_mm: field.unwrap_or(DEFAULT_SSL_FIELD_MM),
            },
        });
    }
    let recording = Recording::open(file)?;
    Ok(if recording.has::<VisionFrame>() && !tracks {
        Source::ReplayVision {
            file: file.to_owned(),
            kind: VisionFile::Recording {
                field_mm: recording
                    .metadata
                    .get("field_mm")
                    .and_then(|f| seeker_tracker::parse_field_mm(f)),
            },
        }
    } else {
        Source::ReplayTracks {
            file: file.to_owned(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn live_and_bad_specs() {
        assert_eq!(
            resolve("live", "sim").unwrap(),
            Source::Live {
                world: "sim".into()
            }
        );
        assert!(matches!(
            resolve("live", "lab"),
            Err(SourceError::BadWorld(_))
        ));
        assert!(matches!(
            resolve("camera", "sim"),
            Err(SourceError::BadSpec(_))
        ));
        let e = resolve("replay:/no/such/file.mcap", "sim").unwrap_err();
        assert!(e.to_string().contains("/no/such/file.mcap"), "{e}");
    }

    #[test]
    fn a_log_that_fails_to_parse_is_an_error_not_a_default_field() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.log");
        let mut bytes = ssl_log::MAGIC.to_vec();
        bytes.extend_from_slice(&1i32.to_be_bytes());
        // A vision record whose protobuf is garbage.
        bytes.extend_from_slice(&0i64.to_be_bytes());
        bytes.extend_from_slice(&ssl_log::TYPE_VISION_2014.to_be_bytes());
        bytes.extend_from_slice(&4i32.to_be_bytes());
        bytes.extend_from_slice(&[0x0a, 0xff, 0xff, 0x03]);
        std::fs::write(&path, bytes).unwrap();
        let e = resolve(&format!("replay:{}", path.display()), "vision").unwrap_err();
        assert!(
            matches!(e, SourceError::SslLog { .. }) && e.to_string().contains("bad.log"),
            "{e}"
        );
    }

    #[test]
    fn the_real_log_resolves_to_its_field() {
        let log = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
        assert!(log.is_file(), "the real log is part of the repository");
        match resolve(&format!("replay:{}", log.display()), "vision").unwrap() {
            Source::ReplayVision {
                kind: VisionFile::SslLog { field_mm },
                ..
            } => assert_eq!(field_mm, (12_040.0, 9_020.0)),
            other => panic!("{other:?}"),
        }
    }
}
