//! `seeker info`: what a recording or a real log holds.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde::Serialize;

use seeker_frames::{ActivityFrame, TrackFrame, VisionFrame};
use seeker_frontend::dataset::{TrackSummary, summarize_tracks};
use seeker_league::ssl_log;
use seeker_league::ssl_stream::LogSummary;
use seeker_league::ssl_stream::{CameraFrames, SummaryBuilder, to_vision_frame};
use seeker_record::{ChannelInfo, Metadata, Recording, Recovery};
use seeker_supervise::source::DEFAULT_SSL_FIELD_MM;
use seeker_tracker::{Tracker, TrackerConfig, TrackerStats, parse_field_mm};

use super::FileKind;

#[derive(clap::Args)]
pub struct Args {
    /// An MCAP recording or an SSL_LOG_FILE.
    file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct RecordingInfo<'a> {
    kind: &'static str,
    /// Whether the file ended as a finished recording does, and what was read back if not.
    recovery: &'a Recovery,
    metadata: &'a Metadata,
    channels: &'a [ChannelInfo],
    tracks: Option<TrackSummary>,
    /// For a recording of camera frames only (an import, say): the EKF's figures on them.
    tracked: Option<TrackedInfo>,
    /// For a recording with per-agent activities: agent-frames by class.
    activities: Option<ActivityInfo>,
}

#[derive(Serialize)]
struct ActivityInfo {
    frames: usize,
    /// Agent-frames of each class, by the recording's class names (`class <k>` where it has
    /// none), in class order.
    by_class: Vec<(String, u64)>,
    unknown: u64,
    with_target: u64,
}

/// Counts a recording's activities by class.
fn summarize_activities(frames: &[ActivityFrame], names: Option<&String>) -> ActivityInfo {
    let names: Vec<String> = names
        .map(|n| n.split(',').map(str::to_string).collect())
        .unwrap_or_default();
    let classes = frames
        .iter()
        .map(|f| f.num_classes as usize)
        .max()
        .unwrap_or(0);
    let mut counts = vec![0u64; classes];
    let (mut unknown, mut with_target) = (0, 0);
    for f in frames {
        for i in 0..f.num_agents as usize {
            match f.activity_of(i) {
                Some(c) => counts[c] += 1,
                None => unknown += 1,
            }
            with_target += u64::from(f.target_of(i).is_some());
        }
    }
    ActivityInfo {
        frames: frames.len(),
        by_class: counts
            .into_iter()
            .enumerate()
            .map(|(k, n)| (names.get(k).cloned().unwrap_or(format!("class {k}")), n))
            .collect(),
        unknown,
        with_target,
    }
}

#[derive(Serialize)]
struct TrackedInfo {
    robots_tracked: usize,
    tracker_gate_accept_rate: f64,
    tracker_mean_nis: f64,
    tracker: TrackerStats,
}

#[derive(Serialize)]
struct LogInfo {
    kind: &'static str,
    log: LogSummary,
    tracker: TrackerStats,
    tracker_mean_nis: f64,
    tracker_gate_accept_rate: f64,
    robots_tracked: usize,
}

pub fn run(args: Args) -> Result<()> {
    match super::sniff(&args.file)? {
        FileKind::Mcap => recording(&args),
        FileKind::SslLog => real_log(&args),
    }
}

fn recording(args: &Args) -> Result<()> {
    // A recording cut short by a crash is read up to its last whole record, as `mcap recover`.
    let (rec, recovery) = Recording::recover(&args.file)?;
    let tracks = if rec.has::<TrackFrame>() {
        Some(summarize_tracks(&rec.frames::<TrackFrame>()?))
    } else {
        None
    };
    let tracked = if rec.has::<VisionFrame>() && !rec.has::<TrackFrame>() {
        let config = match rec.metadata.get("field_mm").and_then(|f| parse_field_mm(f)) {
            Some((l, w)) => TrackerConfig::for_ssl_log(l, w),
            None => TrackerConfig::default(),
        };
        let mut tracker = Tracker::new(config);
        for f in rec.frames::<VisionFrame>()? {
            tracker.process(&f);
        }
        let stats = *tracker.stats();
        Some(TrackedInfo {
            robots_tracked: tracker.robots().count(),
            tracker_gate_accept_rate: stats.gate_accept_rate(),
            tracker_mean_nis: stats.mean_nis(),
            tracker: stats,
        })
    } else {
        None
    };
    let activities = if rec.has::<ActivityFrame>() {
        let frames = rec.frames::<ActivityFrame>()?;
        Some(summarize_activities(
            &frames,
            rec.metadata.get("activity_classes"),
        ))
    } else {
        None
    };
    let info = RecordingInfo {
        kind: "mcap",
        tracked,
        activities,
        recovery: &recovery,
        metadata: &rec.metadata,
        channels: rec.channels(),
        tracks,
    };
    if args.json {
        return super::print_json(&info);
    }
    println!("{}: MCAP recording", args.file.display());
    if !recovery.complete {
        println!(
            "  cut short ({}): {} messages recovered",
            recovery.stopped_by.as_deref().unwrap_or("no footer"),
            recovery.messages
        );
    }
    for key in [
        "kind",
        "world",
        "division",
        "source",
        "seed",
        "robots",
        "frames",
        "rate_hz",
        "field_mm",
        "teams",
        "agents",
        "labels",
        "classes",
        "seeker_version",
    ] {
        if let Some(v) = rec.metadata.get(key) {
            println!("  {key:<15} {v}");
        }
    }
    println!("  channels:");
    for c in rec.channels() {
        let span = match (c.first_log_time_ns, c.last_log_time_ns) {
            (Some(a), Some(b)) => (b.saturating_sub(a)) as f64 * 1e-9,
            _ => 0.0,
        };
        println!(
            "    {:<10} {:<24} {:>8} messages  {:>8.1} s",
            c.topic,
            format!("{} v{}", c.schema.type_name, c.schema.layout_version),
            c.messages,
            span
        );
    }
    if let Some(t) = &info.tracked {
        println!(
            "  EKF on the camera frames: {} robots tracked; gate accepted {:.2} %; mean NIS {:.2}",
            t.robots_tracked,
            100.0 * t.tracker_gate_accept_rate,
            t.tracker_mean_nis
        );
    }
    if let Some(t) = &info.tracks {
        println!(
            "  track frames: {} over {:.1} s, {} seq gaps",
            t.frames, t.seconds, t.seq_gaps
        );
        println!(
            "  frames per label (slot or class): {:?} (none {}, unlabelled {})",
            t.label_counts, t.none, t.unlabelled
        );
        println!(
            "  changes of label (tags): {} ({:.2} per minute)",
            t.tags, t.tags_per_minute
        );
        println!(
            "  robot-frames updated / coasting / untracked: {} / {} / {}",
            t.updated, t.coasting, t.untracked
        );
        if let Some(rmse) = t.position_rmse_mm {
            println!("  tracked position RMSE against the truth: {rmse:.3} mm");
        }
    }
    if let Some(a) = &info.activities {
        let classes: Vec<String> = a.by_class.iter().map(|(c, n)| format!("{c} {n}")).collect();
        println!("  agent-frames by activity: {}", classes.join(", "));
        println!(
            "  agent-frames unknown: {}; with a target: {}",
            a.unknown, a.with_target
        );
    }
    Ok(())
}

fn real_log(args: &Args) -> Result<()> {
    // One pass over the log as a stream: a whole match log never sits in memory.
    let stream = ssl_log::open(&args.file)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    let context = || format!("{}", args.file.display());
    let mut frames = CameraFrames::new(stream).with_context(context)?;
    let mut summary = SummaryBuilder::new();
    // The tracker is tuned to the field the log's geometry gives; it comes before the frames.
    let (length, width) = ssl_log::field_size(ssl_log::open(&args.file)?)
        .with_context(context)?
        .unwrap_or(DEFAULT_SSL_FIELD_MM);
    let mut tracker = Tracker::new(TrackerConfig::for_ssl_log(length, width));
    let (mut t0, mut seq, mut conversion) = (None, 0, Default::default());
    for frame in frames.by_ref() {
        let frame = frame.with_context(context)?;
        summary.add(&frame);
        let t0 = *t0.get_or_insert(frame.t_capture);
        tracker.process(&to_vision_frame(&frame, seq, t0, &mut conversion));
        seq += 1;
    }
    let summary = summary.finish(&frames.counts);
    let stats = *tracker.stats();
    let info = LogInfo {
        kind: "ssl_log",
        robots_tracked: tracker.robots().count(),
        tracker_mean_nis: stats.mean_nis(),
        tracker_gate_accept_rate: stats.gate_accept_rate(),
        tracker: stats,
        log: summary,
    };
    if args.json {
        return super::print_json(&info);
    }
    let s = &info.log;
    println!("{}: SSL_LOG_FILE", args.file.display());
    println!(
        "  records by type: {:?} (2 = vision 2010, 3 = referee, 4 = vision 2014, 5 = tracker)",
        s.records_by_type
    );
    println!(
        "  camera frames: {} after dropping {} repeats; {:.2} s",
        s.camera_frames, s.duplicates_dropped, s.duration_s
    );
    if let Some((l, w)) = s.field_size_mm {
        println!("  field: {l:.0} × {w:.0} mm");
    }
    for c in &s.cameras {
        println!(
            "  camera {}: {} frames (numbers {}–{}, {} missing), {:.1} Hz",
            c.camera_id,
            c.frames,
            c.first_frame_number,
            c.last_frame_number,
            c.missing_frame_numbers,
            c.rate_hz
        );
    }
    let blue = s.robots.iter().filter(|r| r.team == "blue").count();
    println!(
        "  robots: {} ({} blue, {} yellow), {:.1} per camera frame; t_sent − t_capture {:.1} ms",
        s.robots.len(),
        blue,
        s.robots.len() - blue,
        s.mean_robots_per_camera_frame,
        1e3 * s.mean_latency_s
    );
    for r in &s.robots {
        println!(
            "    {:<6} {:>2}: {:>4} detections, cameras {:?}",
            r.team, r.robot_id, r.detections, r.cameras
        );
    }
    println!(
        "  EKF: {} robots tracked; gate accepted {:.2} % ({} gated, {} manoeuvres); mean NIS {:.2}",
        info.robots_tracked,
        100.0 * info.tracker_gate_accept_rate,
        stats.gated,
        stats.manoeuvres,
        info.tracker_mean_nis
    );
    Ok(())
}
