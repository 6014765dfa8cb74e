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
use seeker_service::{Rate, sleep_until};
use seeker_supervise::source::{self, Source, VisionFile};
use seeker_vision::ssl_log;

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

enum Frames {
    Vision(Vec<VisionFrame>),
    Track(Vec<TrackFrame>),
}

/// Reads and checks the whole recording before anything is published. What the file is, is
/// decided where the supervisor and `seeker run` decide it.
fn load(path: &Path, tracks: bool) -> Result<Frames> {
    Ok(match source::replay_file(path, tracks)? {
        Source::ReplayVision {
            kind: VisionFile::SslLog { .. },
            ..
        } => {
            let log = ssl_log::read_path(path).with_context(|| format!("{}", path.display()))?;
            Frames::Vision(log.vision_frames().0)
        }
        Source::ReplayVision { .. } => Frames::Vision(Recording::open(path)?.frames()?),
        _ => Frames::Track(Recording::open(path)?.frames()?),
    })
}

/// What a replay published: frames sent, and the last sequence number.
struct Published {
    sent: u64,
    last_seq: u64,
}

fn publish<F: Frame>(
    bus: &Bus,
    mut frames: Vec<F>,
    args: &Args,
    t_frame: fn(&F) -> f64,
) -> Result<Published> {
    if frames.is_empty() {
        bail!("the recording holds no {} frames", F::TOPIC);
    }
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
    let t0 = t_frame(&frames[0]);
    let due = |k: usize, f: &F| match pace {
        None => epoch + ((t_frame(f) - t0).max(0.0) * 1e9) as u64,
        Some(Rate::Hz(hz)) => epoch + (k as f64 * 1e9 / hz) as u64,
        Some(Rate::Max) => 0,
    };
    // A restart resumes on the run's clock: the frames whose time passed while it was down
    // are the ones lost. At maximum rate there is no clock: it starts after the last frame
    // labelled, and nothing is lost.
    let first = match (args.epoch_ns, pace) {
        (_, Some(Rate::Max)) => args.from_seq as usize,
        (Some(_), _) => {
            let now = monotonic_ns();
            frames
                .iter()
                .enumerate()
                .position(|(k, f)| due(k, f) >= now)
                .unwrap_or(frames.len() - 1)
        }
        (None, _) => 0,
    }
    .min(frames.len() - 1);
    seeker_service::ready(&serde_json::json!({
        "topic": F::TOPIC,
        "frames": frames.len(),
        "epoch_ns": epoch,
        "first_seq": first,
    }));
    let last = frames.len() - 1;
    let mut published = Published {
        sent: 0,
        last_seq: 0,
    };
    for k in first..frames.len() {
        sleep_until(due(k, &frames[k]));
        let f = &mut frames[k];
        let terminated = bus.terminated();
        let header = f.header_mut();
        header.seq = k as u64;
        header.t_capture_ns = monotonic_ns();
        if k == last || terminated {
            header.flags |= FLAG_END_OF_STREAM;
        }
        *f.stamps_mut() = StageStamps::default();
        f.stamps_mut().mark_published(Stage::Source);
        out.send(f)?;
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
    }));
    Ok(())
}
