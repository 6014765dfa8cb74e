//! `seeker latency`: a label recording's latencies window by window (capture to publication,
//! and to the recorder's receipt), to see whether a long run drifts.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use seeker_frames::{FrameRate, LabelFrame};
use seeker_record::Recording;
use seeker_report::latency_windows;

#[derive(clap::Args)]
pub struct Args {
    /// A recording of a run's labels (`--record-topics labels`); one cut short by a crash is
    /// read up to where it stops.
    file: PathBuf,
    /// Window length, seconds.
    #[arg(long, default_value_t = 300.0)]
    window_s: f64,
    /// The run's frame rate (a label later than one period after capture missed its deadline).
    #[arg(long, default_value_t = FrameRate::SIMULATOR)]
    frame_rate: FrameRate,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    if !(args.window_s.is_finite() && args.window_s > 0.0 && args.window_s <= 86_400.0) {
        bail!(
            "--window-s: expected seconds in (0, 86400], found {}",
            args.window_s
        );
    }
    let (recording, _) = Recording::recover(&args.file)
        .with_context(|| format!("reading {}", args.file.display()))?;
    if !recording.has::<LabelFrame>() {
        bail!(
            "{}: no labels recorded (record them with --record-topics labels)",
            args.file.display()
        );
    }
    let labels = recording.frames::<LabelFrame>()?;
    let windows = latency_windows(
        &labels,
        recording.log_times::<LabelFrame>(),
        (args.window_s * 1e9) as u64,
        args.frame_rate.period_ns(),
    );
    if args.json {
        return super::print_json(&windows);
    }
    println!(
        "{:>9} {:>7} {:>7} {:>28} {:>28}",
        "from s", "labels", "misses", "to publish p50/p99/max µs", "to receipt p50/p99/max µs"
    );
    for w in &windows {
        let q =
            |q: &seeker_report::Quantiles| format!("{:.1} / {:.1} / {:.1}", q.p50, q.p99, q.max);
        println!(
            "{:>9.0} {:>7} {:>7} {:>28} {:>28}",
            w.start_s,
            w.labels,
            w.deadline_misses,
            q(&w.to_publish),
            q(&w.to_receipt)
        );
    }
    Ok(())
}
