//! `replay`: publishes a recording on the service of the process it stands in for — the
//! VisionFrames of an MCAP recording or a real SSL_LOG_FILE (in place of `vision-sim`), or the
//! TrackFrames of a dataset (in place of `vision-sim` and `ekf-tracker`) — at the recorded
//! pace, a fixed rate, or as fast as the pipeline takes them. Frames are restamped on the
//! monotonic clock as they leave; the last is marked end-of-stream.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Parser;

use seeker_bus::{Bus, BusArgs};
use seeker_frames::{
    FLAG_END_OF_STREAM, Frame, Stage, StageStamps, TrackFrame, VisionFrame, monotonic_ns,
};
use seeker_record::Recording;
use seeker_service::Rate;
use seeker_supervise::source::{self, Source, VisionFile};
use seeker_vision::ssl_log;
use seeker_vision::ssl_stream::VisionFrames;

#[derive(Parser)]
#[command(
    name = "replay",
    version,
    about = "Publish a recording into the live pipeline"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    /// An MCAP recording (with VisionFrames or TrackFrames) or an SSL_LOG_FILE.
    #[arg(long)]
    file: PathBuf,
    /// recorded (the recording's own pace), a rate in Hz, or max.
    #[arg(long, default_value = "recorded")]
    rate: String,
    /// Publish TrackFrames even if the recording also has VisionFrames.
    #[arg(long)]
    tracks: bool,
    #[arg(long, default_value_t = 1)]
    wait_subscribers: usize,
    /// CLOCK_MONOTONIC nanoseconds of the first frame's time (the supervisor passes it to a
    /// restart, which resumes on that clock).
    #[arg(long)]
    epoch_ns: Option<u64>,
    /// At maximum rate (no clock to resume on), start at this frame: a restart passes the
    /// frame after the last one labelled (the classifier drops any it has labelled already).
    #[arg(long, default_value_t = 0)]
    from_seq: u64,
}

fn main() -> ExitCode {
    seeker_service::init_logging("replay");
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("replay: error: {e:#}");
            ExitCode::FAILURE
        }
    }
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

/// What a replay published: frames sent, and the last sequence number.
struct Published {
    sent: u64,
    last_seq: u64,
    wake: seeker_service::wake::WakeStats,
}

fn publish<F: Frame>(
    bus: &Bus,
    frames: Stream<F>,
    args: &Args,
    t_frame: fn(&F) -> f64,
) -> Result<Published> {
    let mut frames = frames.enumerate().peekable();
    let Some((_, Ok(first))) = frames.peek() else {
        return match frames.next() {
            Some((_, Err(e))) => Err(e),
            _ => bail!("the recording holds no {} frames", F::TOPIC),
        };
    };
    let t0 = t_frame(first);
    let pace: Option<Rate> = match args.rate.as_str() {
        "recorded" => None,
        r => Some(r.parse().map_err(anyhow::Error::msg)?),
    };
    let out = bus.publisher::<F>()?;
    if !out.wait_for_subscribers(args.wait_subscribers, Duration::from_secs(30)) {
        bail!("no subscriber on the {} service after 30 s", F::TOPIC);
    }
    out.settle();
    let epoch = args.epoch_ns.unwrap_or_else(|| monotonic_ns() + 1_000_000);
    let due = |k: usize, f: &F| match pace {
        None => epoch + ((t_frame(f) - t0).max(0.0) * 1e9) as u64,
        Some(Rate::Hz(hz)) => epoch + (k as f64 * 1e9 / hz) as u64,
        Some(Rate::Max) => 0,
    };
    // A restart resumes on the run's clock: the frames whose time passed while it was down
    // are the ones lost. At maximum rate there is no clock: it starts after the last frame
    // labelled, and nothing is lost. (The last frame is always sent: it ends the stream.)
    let now = monotonic_ns();
    let passed = |k: usize, f: &F| match (args.epoch_ns, pace) {
        (_, Some(Rate::Max)) => (k as u64) < args.from_seq,
        (Some(_), _) => due(k, f) < now,
        (None, _) => false,
    };
    let mut skipped = None;
    while let Some((k, Ok(f))) = frames.peek() {
        if !passed(*k, f) {
            break;
        }
        skipped = frames.next();
    }
    // Resumed past the end: the last frame is still sent, for it ends the stream.
    let mut frames = match frames.peek() {
        None => skipped.into_iter().chain(frames).peekable(),
        Some(_) => None.into_iter().chain(frames).peekable(),
    };
    let first_seq = frames.peek().map_or(0, |(k, _)| *k);
    let mut pacer = bus.pacer();
    bus.ready(serde_json::json!({
        "topic": F::TOPIC,
        "epoch_ns": epoch,
        "first_seq": first_seq,
    }));
    let mut published = Published {
        sent: 0,
        last_seq: 0,
        wake: Default::default(),
    };
    while let Some((k, f)) = frames.next() {
        let mut f = f?;
        if pace != Some(Rate::Max) {
            pacer.wait_until(due(k, &f), || bus.terminated());
        }
        // The slot first, then the frame: its capture time starts the latency.
        out.prepare();
        let terminated = bus.terminated();
        let last = frames.peek().is_none();
        let header = f.header_mut();
        header.seq = k as u64;
        header.t_capture_ns = monotonic_ns();
        if last || terminated {
            header.flags |= FLAG_END_OF_STREAM;
        }
        *f.stamps_mut() = StageStamps::default();
        f.stamps_mut().mark_published(Stage::Source);
        out.send(&f)?;
        published.sent += 1;
        published.last_seq = k as u64;
        if terminated {
            break;
        }
    }
    // Frames still in the readers' buffers vanish with this publisher: wait until they are done.
    if !out.linger(Duration::from_secs(10)) {
        tracing::warn!(
            "the {} readers did not finish within 10 s of the end of stream",
            F::TOPIC
        );
    }
    published.wake = pacer.stats();
    Ok(published)
}

fn run(args: Args) -> Result<()> {
    let frames = load(&args.file, args.tracks)?;
    let bus = Bus::open(&args.bus, "replay")?;
    let published = match frames {
        Frames::Vision(v) => publish(&bus, v, &args, |f| f.t_frame)?,
        Frames::Track(t) => publish(&bus, t, &args, |f| f.t_frame)?,
    };
    seeker_service::summary(&serde_json::json!({
        "frames_published": published.sent,
        "last_seq": published.last_seq,
        "wake": published.wake,
    }));
    Ok(())
}
