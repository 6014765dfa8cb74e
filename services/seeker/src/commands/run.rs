//! `seeker run --in-process`: the live pipeline's twin in one process (threads and channels
//! instead of processes and shared memory): the baseline of what the process boundary costs,
//! and the determinism check against the four processes.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Result, bail};

use seeker_features::PAPER_ROBOTS;
use seeker_frames::{TEAM_BLUE, TrackFrame};
use seeker_frontend::{SourceKind, TrackerStage};

use seeker_league::ssl_stream;
use seeker_process::wake::WakeArgs;
use seeker_protocol::settings::Pace;
use seeker_record::Recording;
use seeker_report::{PipelineReport, ReportContext, ServiceWake};
use seeker_stages::twin::{self, TwinLatency, TwinSource};
use seeker_supervise::run_plan::{self, RUN_SECONDS};
use seeker_supervise::source::{self, Source, VisionFile};
use seeker_tracker::{Slots, TrackerConfig};

#[derive(clap::Args)]
pub struct Args {
    /// Run the pipeline's stages as threads of this process (the only mode of this command;
    /// deploy/pipeline.sh runs the processes).
    #[arg(long)]
    in_process: bool,
    /// "live" or "replay:FILE" (an MCAP recording or an SSL_LOG_FILE).
    #[arg(long, default_value = "live")]
    source: String,
    #[arg(long, default_value = "vision", value_parser = ["sim", "vision"])]
    world: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Seconds of the live world.
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// "source" (the source's own rate: the simulator's 60 Hz, a recording's capture times),
    /// a rate in Hz, or "max". The deadline is one period of the run's frame rate.
    #[arg(long, default_value = "source")]
    rate: Pace,
    #[arg(long, default_value = "models/default.model")]
    model: PathBuf,
    /// "filter" or "lag:N".
    #[arg(long, default_value = "filter")]
    decoder: String,
    /// Record the labels to this MCAP file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Also write the JSON report here.
    #[arg(long)]
    report: Option<PathBuf>,
    #[arg(long)]
    json: bool,
    /// How the threads wait (as the processes do; `deploy/pipeline.sh --help`).
    #[command(flatten)]
    wake: WakeArgs,
    /// SCHED_FIFO for the threads, the classifier at 50 (or --realtime-priority) and each
    /// thread upstream one higher.
    #[arg(long)]
    realtime: bool,
}

pub fn run(args: Args) -> Result<()> {
    if !args.in_process {
        bail!(
            "`seeker run` runs the in-process twin: pass --in-process (deploy/pipeline.sh runs the four processes)"
        );
    }
    let lag = seeker_crf::decode::live_lag(&args.decoder)
        .map_err(|e| anyhow::anyhow!("--decoder: {e}"))?;
    let model = seeker_crf::file::load(&args.model)?;
    let kind: SourceKind = args.world.parse().map_err(anyhow::Error::msg)?;
    let resolved = source::resolve(&args.source, &args.world)?;
    let frame_rate = run_plan::frame_rate(&resolved, args.rate)?;
    let rate = run_plan::source_rate(args.rate, frame_rate);
    let (source, tracker) = match resolved {
        Source::Live { .. } => {
            let seconds = RUN_SECONDS.check("--seconds", args.seconds)?;
            if seconds == 0.0 {
                bail!("--seconds must be positive: the in-process twin runs a fixed length");
            }
            let frames = frame_rate.frames_in(seconds);
            (
                TwinSource::Live {
                    kind,
                    seed: args.seed,
                    frames,
                },
                twin::tracker_for(kind),
            )
        }
        Source::ReplayVision {
            file,
            kind: VisionFile::SslLog { field_mm: (l, w) },
        } => (
            TwinSource::Vision(ssl_stream::read_path(&file)?.vision_frames().0),
            TrackerStage::ekf(
                TrackerConfig::for_ssl_log(l, w),
                Slots::team(TEAM_BLUE, PAPER_ROBOTS),
            ),
        ),
        Source::ReplayVision {
            file,
            kind: VisionFile::Recording { field_mm, .. },
        } => (
            TwinSource::Vision(Recording::open(&file)?.frames()?),
            match field_mm {
                Some((l, w)) => TrackerStage::ekf(
                    TrackerConfig::for_ssl_log(l, w),
                    Slots::team(TEAM_BLUE, PAPER_ROBOTS),
                ),
                None => twin::tracker_for(SourceKind::Vision),
            },
        ),
        Source::ReplayTracks { file, .. } => (
            TwinSource::Tracks(Recording::open(&file)?.frames::<TrackFrame>()?),
            twin::tracker_for(SourceKind::Vision),
        ),
        Source::Bridge => bail!(
            "--source bridge:track takes frames from another host: run it with \
             deploy/pipeline.sh, not in one process"
        ),
        Source::Feed(_) => bail!(
            "a live feed is the network's: run it with deploy/pipeline.sh --source {}, or \
             record it there and run the recording here",
            args.source
        ),
    };
    let latency = TwinLatency {
        realtime_priority: match (args.realtime, args.wake.realtime_priority) {
            _ if !run_plan::realtime_allowed(args.rate) => None,
            (_, Some(p)) => Some(p.min(96)),
            (true, None) => Some(50),
            (false, None) => None,
        },
        wake: args.wake.clone(),
    };
    let out = twin::run(source, tracker, &model, lag, rate, frame_rate, &latency)?;
    if let Some(path) = &args.record {
        let meta = BTreeMap::from([
            ("kind".to_string(), "recording".to_string()),
            ("topics".to_string(), "labels".to_string()),
        ]);
        seeker_record::write_frames(path, &meta, &out.labels)?;
    }
    let report = PipelineReport::new(
        &out.summary,
        out.frames_published,
        BTreeMap::new(),
        BTreeMap::from([("in-process".to_string(), process_cpu_seconds())]),
        ReportContext {
            source: format!("{} (in process)", args.source),
            model: args.model.display().to_string(),
            decoder: args.decoder.clone(),
            rate: args.rate.to_string(),
            frame_rate,
            wall_seconds: out.wall_seconds,
            task: match &model {
                seeker_crf::Recognizer::Agent(m) => m.catalog(),
                seeker_crf::Recognizer::Paper(_) => {
                    seeker_features::agent_catalog::AgentCatalog::Tag
                }
            },
        },
    );
    let mut report = report;
    for (thread, (strategy, stats, realtime)) in &out.wake {
        report
            .wake
            .insert(thread.clone(), ServiceWake::new(*strategy, *stats));
        report.realtime.insert(thread.clone(), realtime.describe());
    }
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.report {
        std::fs::write(path, &json)?;
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

fn process_cpu_seconds() -> f64 {
    // SAFETY: getrusage writes only to the zeroed struct we pass.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(usage.ru_utime) + s(usage.ru_stime)
}
