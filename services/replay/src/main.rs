//! `replay`: publishes a recording on the service of the process it stands in for — the
//! VisionFrames of an MCAP recording or a real SSL_LOG_FILE (in place of `vision-sim`), or the
//! TrackFrames of a dataset (in place of `vision-sim` and `ekf-tracker`) — at the recorded
//! pace, a fixed rate, or as fast as the pipeline takes them (`seeker_bus::sending`). Frames are
//! restamped on the monotonic clock as they leave; the last is marked end-of-stream.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;

use seeker_bus::sending::{Due, Published, Schedule, offset_ns, publish};
use seeker_bus::{Bus, BusArgs};
use seeker_frames::{Frame, TrackFrame, VisionFrame, monotonic_ns};
use seeker_league::ssl_log;
use seeker_league::ssl_stream::VisionFrames;
use seeker_protocol::ServiceKind;
use seeker_protocol::settings::ReplaySettings;
use seeker_record::Recording;
use seeker_supervise::source::{self, Source, VisionFile};

const KIND: ServiceKind = ServiceKind::Replay;

#[derive(Parser)]
#[command(
    name = "replay",
    version,
    about = "Publish a recording into the live pipeline"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: ReplaySettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

/// A stream of frames: a recording's, checked whole on the way in, or a real log's, read
/// record by record as it is published (a 1 GB match log never sits in memory).
type Stream<F> = Box<dyn Iterator<Item = Result<F>>>;

enum Frames {
    Vision(Stream<VisionFrame>),
    Track(Stream<TrackFrame>),
}

/// Opens the file's frames. What the file is, is decided where the supervisor and `seeker run`
/// decide it.
fn load(path: &Path, tracks: bool) -> Result<Frames> {
    Ok(match source::replay_file(path, tracks)? {
        Source::ReplayVision {
            kind: VisionFile::SslLog { .. },
            ..
        } => {
            let name = path.display().to_string();
            let stream = ssl_log::open(path).with_context(|| format!("cannot read {name}"))?;
            let frames = VisionFrames::new(stream).with_context(|| name.clone())?;
            Frames::Vision(Box::new(
                frames.map(move |f| f.with_context(|| name.clone())),
            ))
        }
        Source::ReplayVision { .. } => Frames::Vision(Box::new(
            Recording::open(path)?.frames()?.into_iter().map(Ok),
        )),
        _ => Frames::Track(Box::new(
            Recording::open(path)?.frames()?.into_iter().map(Ok),
        )),
    })
}

/// A frame the file could not give, with every cause.
#[derive(Debug)]
struct Unreadable(anyhow::Error);

impl std::fmt::Display for Unreadable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for Unreadable {}

/// When frame `k` (captured at `t_frame` s) is due after the replay's epoch, at `pace`.
fn replay<F: Frame>(
    bus: &Bus,
    frames: Stream<F>,
    settings: &ReplaySettings,
    t_frame: fn(&F) -> f64,
) -> Result<Published> {
    let mut frames = frames.peekable();
    let t0 = match frames.peek() {
        Some(Ok(first)) => t_frame(first),
        Some(Err(_)) => return Err(frames.next().and_then(Result::err).expect("peeked")),
        None => bail!("the recording holds no {} frames", F::TOPIC),
    };
    let out = bus.publisher::<F>()?;
    let schedule = Schedule::new(
        settings.start.epoch_ns,
        settings.from_seq,
        monotonic_ns(),
        0,
    );
    let pace = settings.rate;
    let due = frames.zip(0..).map(move |(frame, seq)| {
        frame
            .map(|frame| Due {
                seq,
                offset_ns: offset_ns(pace, seq, t_frame(&frame), t0),
                frame,
            })
            .map_err(Unreadable)
    });
    Ok(publish(
        bus,
        &out,
        settings.start.wait_subscribers,
        schedule,
        due,
    )?)
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let frames = load(&settings.file, settings.tracks)?;
    let bus = Bus::open(&args.bus, KIND.binary())?;
    match frames {
        Frames::Vision(v) => replay(&bus, v, &settings, |f| f.t_frame)?,
        Frames::Track(t) => replay(&bus, t, &settings, |f| f.t_frame)?,
    };
    Ok(())
}
