//! What feeds a pipeline: `live` (the simulator), `replay:FILE` (and what FILE holds), a league
//! feed on the network (`ssl-vision`, `ssl-tracker`) or another host's tracks. The one place
//! this is decided: the supervisor, `seeker run` and `replay` all ask here.

use std::path::{Path, PathBuf};

use seeker_feed::Endpoint;
use seeker_frames::{FrameRate, TrackFrame, VisionFrame};
use seeker_league::ssl_log;
use seeker_league::ssl_stream::VisionFrames;
use seeker_protocol::settings::FeedKind;
use seeker_record::Recording;

pub use seeker_league::ssl_log::DEFAULT_FIELD_MM as DEFAULT_SSL_FIELD_MM;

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
    /// A league feed on the network (`ssl-receive`): ssl-vision's camera frames (tracked by
    /// the EKF) or a league tracker's frames (in place of it).
    Feed(LiveFeed),
}

/// A league feed, and what listening to it for a moment found.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveFeed {
    pub kind: FeedKind,
    pub endpoint: Endpoint,
    /// The tracker to follow, by uuid or source name.
    pub tracker_source: Option<String>,
    /// What the feed said while the run was planned (nothing, where nobody sent).
    pub heard: Heard,
}

/// What a short listen to a feed found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Heard {
    pub frames: usize,
    /// From its frames' own capture times.
    pub rate: Option<FrameRate>,
    /// From a geometry message (ssl-vision's).
    pub field_mm: Option<(f64, f64)>,
}

/// How long planning a run listens to a feed for its rate and field: ssl-vision sends its
/// geometry every few frames, and 2 s of frames give a rate that camera interleaving and a
/// lost datagram do not move.
pub const LISTEN: std::time::Duration = std::time::Duration::from_secs(2);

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
    #[error(
        "--source must be \"live\", \"replay:FILE\", \"bridge:track\", \"ssl-vision[:GROUP:PORT][@INTERFACE]\" or \"ssl-tracker[:GROUP:PORT][#SOURCE][@INTERFACE]\", found {0:?}"
    )]
    BadSpec(String),
    #[error("{spec:?}: {message}")]
    BadFeed { spec: String, message: String },
    #[error(transparent)]
    Feed(#[from] seeker_feed::FeedError),
    #[error("world must be \"sim\", \"vision\", \"soccer\" or \"soccer-vision\", found {0:?}")]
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
            Source::Feed(feed) => format!(
                "live {} feed {}{}{}",
                feed.kind.name(),
                feed.endpoint.group,
                feed.tracker_source
                    .as_deref()
                    .map(|s| format!(" from {s}"))
                    .unwrap_or_default(),
                feed.endpoint
                    .interface
                    .as_deref()
                    .map(|i| format!(" on {i}"))
                    .unwrap_or_default()
            ),
        }
    }

    /// Whether it plays a file (whose end ends the run), rather than a world or a network.
    pub fn is_replay(&self) -> bool {
        !matches!(self, Source::Live { .. } | Source::Feed(_))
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
            Source::Feed(feed) => feed.heard.rate,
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

/// The live worlds: the tag game on ideal robots and perfect cameras (`sim`), on real
/// dynamics, cameras and the EKF (`vision`), and the robot-soccer game, whose source publishes
/// its true tracks (`soccer`) or its cameras' frames, for the EKF and the ball filter
/// (`soccer-vision`).
pub const LIVE_WORLDS: [&str; 4] = ["sim", "vision", "soccer", SOCCER_VISION];

/// The robot-soccer world's name among [`LIVE_WORLDS`], as its true tracks.
pub const SOCCER: &str = "soccer";
/// The robot-soccer world through the cameras and the tracker.
pub const SOCCER_VISION: &str = "soccer-vision";

/// Whether a live world is the robot-soccer game (either source).
pub fn is_soccer(world: &str) -> bool {
    world == SOCCER || world == SOCCER_VISION
}

/// Decides what `--source` names. For a real log this reads only up to its first geometry
/// message (the tracker needs the field size); for a recording, its channels are checked.
pub fn resolve(spec: &str, world: &str) -> Result<Source, SourceError> {
    if spec == "live" {
        if !LIVE_WORLDS.contains(&world) {
            return Err(SourceError::BadWorld(world.to_string()));
        }
        return Ok(Source::Live {
            world: world.to_string(),
        });
    }
    if spec == "bridge:track" {
        return Ok(Source::Bridge);
    }
    if let Some(feed) = feed_spec(spec)? {
        let heard = listen(&feed, LISTEN)?;
        return Ok(Source::Feed(LiveFeed { heard, ..feed }));
    }
    let Some(file) = spec.strip_prefix("replay:") else {
        return Err(SourceError::BadSpec(spec.to_string()));
    };
    replay_file(Path::new(file), false)
}

/// Reads `ssl-vision[:GROUP:PORT | :PORT][@INTERFACE]` or
/// `ssl-tracker[:GROUP:PORT | :PORT][#SOURCE][@INTERFACE]`; `None` for any other spec.
pub fn feed_spec(spec: &str) -> Result<Option<LiveFeed>, SourceError> {
    let (kind, default, rest) = if let Some(rest) = spec.strip_prefix("ssl-vision") {
        (FeedKind::Vision, seeker_feed::VISION, rest)
    } else if let Some(rest) = spec.strip_prefix("ssl-tracker") {
        (FeedKind::Tracker, seeker_feed::TRACKER, rest)
    } else {
        return Ok(None);
    };
    let bad = |message: String| SourceError::BadFeed {
        spec: spec.to_string(),
        message,
    };
    let (rest, interface) = match rest.rsplit_once('@') {
        Some((rest, "")) => return Err(bad(format!("no interface after '@' in {rest:?}@"))),
        Some((rest, interface)) => (rest, Some(interface.to_string())),
        None => (rest, None),
    };
    let (rest, tracker_source) = match rest.split_once('#') {
        Some(_) if kind == FeedKind::Vision => {
            return Err(bad("'#SOURCE' picks a tracker: ssl-vision has none".into()));
        }
        Some((_, "")) => return Err(bad("no tracker name or uuid after '#'".into())),
        Some((rest, source)) => (rest, Some(source.to_string())),
        None => (rest, None),
    };
    let group = match rest {
        "" => default,
        _ => {
            let Some(address) = rest.strip_prefix(':') else {
                return Err(bad(format!(
                    "expected ':' and an address after the feed's name, found {rest:?}"
                )));
            };
            match address.parse::<std::net::SocketAddrV4>() {
                Ok(group) => group,
                Err(_) => match address.parse::<u16>() {
                    Ok(port) => std::net::SocketAddrV4::new(*default.ip(), port),
                    Err(_) => {
                        return Err(bad(format!(
                            "expected GROUP:PORT (e.g. {default}) or a port, found {address:?}"
                        )));
                    }
                },
            }
        }
    };
    if !group.ip().is_multicast() {
        return Err(seeker_feed::FeedError::NotMulticast(group).into());
    }
    Ok(Some(LiveFeed {
        kind,
        endpoint: Endpoint::new(group, interface),
        tracker_source,
        heard: Heard::default(),
    }))
}

/// Listens to `feed` for up to `wait`: its rate from its frames' capture times and (ssl-vision)
/// the field from its geometry, by the same code the live source runs. Nothing heard is not an
/// error here: the run's plan says what it needs that the feed did not say.
pub fn listen(feed: &LiveFeed, wait: std::time::Duration) -> Result<Heard, SourceError> {
    use seeker_league::live::{TrackerFeed, VisionFeed};
    let mut receiver =
        seeker_feed::Receiver::join(&feed.endpoint, std::time::Duration::from_millis(20))?;
    let mut vision = VisionFeed::new(0, 0);
    let mut tracker = TrackerFeed::new(feed.tracker_source.clone());
    let mut times = Vec::new();
    let mut buf = vec![0u8; seeker_feed::MAX_DATAGRAM];
    let until = std::time::Instant::now() + wait;
    while std::time::Instant::now() < until {
        let Ok(Some(a)) = receiver.recv(&mut buf) else {
            continue;
        };
        let bytes = &buf[..a.len];
        match feed.kind {
            FeedKind::Vision => {
                let from = a.from.map(|f| *f.ip());
                if let Some(frame) = vision.take(bytes, a.truncated, from, a.arrived_ns) {
                    times.push(frame.t_frame);
                }
            }
            FeedKind::Tracker => {
                if let Some(packet) = tracker.take(bytes, a.truncated, a.arrived_ns) {
                    times.push(packet.timestamp);
                }
            }
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(Heard {
        frames: times.len(),
        rate: FrameRate::of_times(times.iter().copied()),
        field_mm: vision.field_size_mm,
    })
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
    fn a_feed_spec_names_its_group_tracker_and_interface() {
        let v = feed_spec("ssl-vision").unwrap().unwrap();
        assert_eq!(
            (v.kind, v.endpoint.group),
            (FeedKind::Vision, seeker_feed::VISION)
        );
        let v = feed_spec("ssl-vision:10020@eth1").unwrap().unwrap();
        assert_eq!(v.endpoint.group.to_string(), "224.5.23.2:10020");
        assert_eq!(v.endpoint.interface.as_deref(), Some("eth1"));
        let t = feed_spec("ssl-tracker:224.5.23.9:10011#TIGERs@enp3s0")
            .unwrap()
            .unwrap();
        assert_eq!(t.kind, FeedKind::Tracker);
        assert_eq!(t.endpoint.group.to_string(), "224.5.23.9:10011");
        assert_eq!(t.tracker_source.as_deref(), Some("TIGERs"));
        assert_eq!(t.endpoint.interface.as_deref(), Some("enp3s0"));
        let t = feed_spec("ssl-tracker#ER-Force").unwrap().unwrap();
        assert_eq!(t.endpoint.group, seeker_feed::TRACKER);
        assert!(feed_spec("replay:x.log").unwrap().is_none());
        for (bad, says) in [
            ("ssl-vision#TIGERs", "picks a tracker"),
            ("ssl-vision:10.0.0.1:10006", "not a multicast group"),
            ("ssl-vision:lots", "GROUP:PORT"),
            ("ssl-vision@", "no interface"),
            ("ssl-tracker#", "no tracker name"),
            ("ssl-visionary", "expected ':'"),
        ] {
            let e = feed_spec(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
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
