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

fn publish<F: Frame>(
    bus: &Bus,
    mut frames: Vec<F>,
    rate: &str,
    wait: usize,
    t_frame: fn(&F) -> f64,
) -> Result<u64> {
    if frames.is_empty() {
        bail!("the recording holds no {} frames", F::TOPIC);
    }
    let out = bus.publisher::<F>()?;
    if !out.wait_for_subscribers(wait, Duration::from_secs(30)) {
        bail!("no subscriber on the {} service after 30 s", F::TOPIC);
    }
    out.settle();
    seeker_service::ready(&std::collections::BTreeMap::from([
        ("topic", F::TOPIC),
        ("frames", &frames.len().to_string()),
    ]));
    let pace: Option<Rate> = match rate {
        "recorded" => None,
        r => Some(r.parse().map_err(anyhow::Error::msg)?),
    };
    let start = monotonic_ns() + 1_000_000;
    let t0 = t_frame(&frames[0]);
    let last = frames.len() - 1;
    let mut sent = 0u64;
    for (k, f) in frames.iter_mut().enumerate() {
        let due = match pace {
            None => start + ((t_frame(f) - t0).max(0.0) * 1e9) as u64,
            Some(Rate::Hz(hz)) => start + (k as f64 * 1e9 / hz) as u64,
            Some(Rate::Max) => 0,
        };
        sleep_until(due);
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
        sent += 1;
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
    Ok(sent)
}

fn run(args: Args) -> Result<()> {
    let frames = load(&args.file, args.tracks)?;
    let bus = Bus::open(&args.bus, "replay")?;
    let sent = match frames {
        Frames::Vision(v) => publish(&bus, v, &args.rate, args.wait_subscribers, |f| f.t_frame)?,
        Frames::Track(t) => publish(&bus, t, &args.rate, args.wait_subscribers, |f| f.t_frame)?,
    };
    seeker_service::summary(&std::collections::BTreeMap::from([
        ("frames_published", sent),
        ("last_seq", sent.saturating_sub(1)),
    ]));
    Ok(())
}
