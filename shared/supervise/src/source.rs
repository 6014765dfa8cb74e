//! What feeds a pipeline: `live` (the simulator) or `replay:FILE`, and what FILE holds. The
//! one place this is decided: the supervisor, `seeker run` and `replay` all ask here.

use std::path::{Path, PathBuf};

use seeker_frames::{FrameRate, TrackFrame, VisionFrame};
use seeker_record::Recording;
use seeker_vision::ssl_log;
use seeker_vision::ssl_stream::VisionFrames;

/// The field of a real match log whose geometry says nothing (a full-size SSL field).
pub const DEFAULT_SSL_FIELD_MM: (f64, f64) = (12_040.0, 9_020.0);

/// What feeds the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `vision-sim` with this world ("sim" or "vision").
    Live { world: String },
    /// VisionFrames (a recording with them, or a real SSL log) in place of `vision-sim`.
    ReplayVision { file: PathBuf, kind: VisionFile },
    /// TrackFrames (a dataset, an import) in place of `vision-sim` and `ekf-tracker`; an
    /// import says its field (`field_mm`).
    ReplayTracks {
        file: PathBuf,
        field_mm: Option<(f64, f64)>,
    },
    /// TrackFrames from another host (`bridge receive`): this host runs the pipeline's
    /// second half.
    Bridge,
}

/// Where a replay's VisionFrames come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisionFile {
    /// An MCAP recording with a `vision` channel; an import says its field (`field_mm`), a
    /// simulated game its robots (`robots`).
    Recording {
        field_mm: Option<(f64, f64)>,
        robots: Option<usize>,
    },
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
            Source::ReplayTracks { file, .. } => {
                format!("replay of {} (track frames)", file.display())
            }
            Source::Bridge => "bridge (track frames from another host)".to_string(),
        }
    }

    pub fn is_replay(&self) -> bool {
        !matches!(self, Source::Live { .. })
    }

    /// The frame rate of what this source publishes: the simulator's, or the median spacing of
    /// a file's first frames' capture times. `None` where it cannot say (another host's
    /// frames, or a file with fewer than two distinct times).
    pub fn own_rate(&self) -> Result<Option<FrameRate>, SourceError> {
        /// Enough frames for a median that outages and camera interleaving do not move.
        const SAMPLE: usize = 600;
        let read = |file: &Path, source| SourceError::Read {
            path: file.to_owned(),
            source,
        };
        Ok(match self {
            Source::Live { .. } => Some(FrameRate::SIMULATOR),
            Source::Bridge => None,
            Source::ReplayVision {
                file,
                kind: VisionFile::SslLog { .. },
            } => {
                let stream = ssl_log::open(file).map_err(|e| read(file, e))?;
                let frames = VisionFrames::new(stream).map_err(|source| SourceError::SslLog {
                    path: file.to_owned(),
                    source,
                })?;
                let mut times = Vec::with_capacity(SAMPLE);
                for frame in frames.take(SAMPLE) {
                    times.push(
                        frame
                            .map_err(|source| SourceError::SslLog {
                                path: file.to_owned(),
                                source,
                            })?
                            .t_frame,
                    );
                }
                FrameRate::of_times(times)
            }
            Source::ReplayVision { file, .. } => {
                let frames = Recording::open(file)?.frames::<VisionFrame>()?;
                FrameRate::of_times(frames.iter().take(SAMPLE).map(|f| f.t_frame))
            }
            Source::ReplayTracks { file, .. } => {
                let frames = Recording::open(file)?.frames::<TrackFrame>()?;
                FrameRate::of_times(frames.iter().take(SAMPLE).map(|f| f.t_frame))
            }
        })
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
    let field_mm = recording
        .metadata
        .get("field_mm")
        .and_then(|f| seeker_tracker::parse_field_mm(f));
    Ok(if recording.has::<VisionFrame>() && !tracks {
        Source::ReplayVision {
            file: file.to_owned(),
            kind: VisionFile::Recording {
                field_mm,
                robots: recording
                    .metadata
                    .get("robots")
                    .and_then(|n| n.parse().ok()),
            },
        }
    } else {
        Source::ReplayTracks {
            file: file.to_owned(),
            field_mm,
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

    /// A recording's rate is its capture times': 25 Hz tracks with an outage of 3 frames are
    /// a 25 Hz source; a single frame says nothing.
    #[test]
    fn a_recording_says_its_own_rate() {
        use bytemuck::Zeroable;
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, times: &[f64]| {
            let frames: Vec<TrackFrame> = times
                .iter()
                .enumerate()
                .map(|(k, &t)| {
                    let mut f = TrackFrame::zeroed();
                    f.header = seeker_frames::Header::new(k as u64, 0, 0);
                    f.num_agents = 3;
                    f.t_frame = t;
                    f
                })
                .collect();
            let path = dir.path().join(name);
            seeker_record::write_frames(&path, &Default::default(), &frames).unwrap();
            Source::ReplayTracks {
                file: path,
                field_mm: None,
            }
        };
        let times: Vec<f64> = (0..100)
            .filter(|k| !(40..43).contains(k))
            .map(|k| k as f64 / 25.0)
            .collect();
        let rate = write("25hz.mcap", &times).own_rate().unwrap().unwrap();
        assert!((rate.hz() - 25.0).abs() < 1e-6, "{rate}");
        assert_eq!(write("one.mcap", &[3.0]).own_rate().unwrap(), None);
        assert_eq!(
            Source::Live {
                world: "sim".into()
            }
            .own_rate()
            .unwrap(),
            Some(FrameRate::SIMULATOR)
        );
        assert_eq!(Source::Bridge.own_rate().unwrap(), None);
    }

    /// The real log's frames are its cameras' frames interleaved, one VisionFrame each: 145.7
    /// a second, so each must be labelled within 6.9 ms to keep up.
    #[test]
    fn the_real_log_says_its_cameras_rate() {
        let log = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
        let source = resolve(&format!("replay:{}", log.display()), "vision").unwrap();
        let rate = source.own_rate().unwrap().expect("the log has frames");
        assert!((rate.hz() - 145.69).abs() < 0.01, "{rate}");
    }
}
