//! Where a hop's microseconds go: one publisher process, one subscriber process, nothing else.
//!
//! The publisher stamps each frame just before `send` and the subscriber takes the difference
//! on arrival (both on CLOCK_MONOTONIC), at a chosen period: at 60 Hz the subscriber's CPU has
//! gone idle between frames, at 10 kHz it has hardly begun to. A third figure is the same process
//! sleeping to a deadline with no IPC at all — what waking a sleeping thread costs on this
//! machine, whatever woke it.
//!
//!   cargo run --release -p seeker-bus --example wakeup -- --period-us 16667 --frames 1200
//!
//! Prints one JSON object: percentiles in microseconds of the hop and of the timer overshoot.

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::Duration;

use clap::Parser;
use seeker_bus::{Bus, BusArgs, Delivery, Flow, Patience};
use seeker_frames::{FLAG_END_OF_STREAM, Frame, LabelFrame, Stage, monotonic_ns};

#[derive(Parser)]
struct Args {
    /// Time between frames (at least 1 µs: back to back, the figure would be queueing).
    #[arg(long, default_value_t = seeker_frames::FrameRate::SIMULATOR.period_ns() / 1000, value_parser = clap::value_parser!(u64).range(1..))]
    period_us: u64,
    #[arg(long, default_value_t = 1200)]
    frames: u64,
    /// Internal: run as the subscriber of the run with this prefix.
    #[arg(long, hide = true)]
    listen: Option<String>,
}

fn bus_args(prefix: &str) -> BusArgs {
    BusArgs {
        bus_prefix: prefix.to_string(),
        bus_root: std::env::temp_dir().join(format!("{prefix}root")),
        delivery: Delivery::Lossless,
        wake: Default::default(),
    }
}

fn percentiles(mut us: Vec<f64>) -> serde_json::Value {
    us.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let v = us[((us.len() - 1) as f64 * q).round() as usize];
        (v * 10.0).round() / 10.0
    };
    serde_json::json!({"n": us.len(), "p50": at(0.5), "p99": at(0.99), "p999": at(0.999), "max": at(1.0)})
}

fn listen(prefix: &str) -> anyhow::Result<()> {
    let bus = Bus::open(&bus_args(prefix), "wakeup-listener")?;
    let subscriber = bus.subscriber::<LabelFrame>()?;
    let mut hops = Vec::new();
    subscriber.run(Patience::default(), |frame, arrived| {
        if frame.header().end_of_stream() {
            return Flow::Stop;
        }
        let sent = frame.stamps().published_ns[Stage::Classifier as usize];
        hops.push(arrived.saturating_sub(sent) as f64 / 1e3);
        Flow::Continue
    })?;
    println!("{}", percentiles(hops));
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if let Some(prefix) = &args.listen {
        return listen(prefix);
    }
    let prefix = format!("wakeup{}_", std::process::id());
    let bus_args = bus_args(&prefix);
    let bus = Bus::open(&bus_args, "wakeup-publisher")?;
    let publisher = bus.publisher::<LabelFrame>()?;
    let mut child = Command::new(std::env::current_exe()?)
        .args(["--listen", &prefix])
        .stdout(Stdio::piped())
        .spawn()?;
    anyhow::ensure!(
        publisher.wait_for_subscribers(1, Duration::from_secs(10)),
        "the listener did not connect within 10 s"
    );
    publisher.settle();

    let period = Duration::from_micros(args.period_us);
    let mut frame: LabelFrame = bytemuck::Zeroable::zeroed();
    frame.num_labels = 3;
    let mut overshoot = Vec::new();
    let mut next = std::time::Instant::now() + period;
    for seq in 0..args.frames {
        std::thread::sleep(next.saturating_duration_since(std::time::Instant::now()));
        overshoot.push(next.elapsed().as_nanos() as f64 / 1e3);
        next += period;
        frame.header.seq = seq;
        frame.stamps.published_ns[Stage::Classifier as usize] = monotonic_ns();
        publisher.send(&frame)?;
    }
    frame.header.flags = FLAG_END_OF_STREAM;
    publisher.send(&frame)?;

    let mut hop = String::new();
    std::io::BufReader::new(child.stdout.take().expect("piped"))
        .read_line(&mut hop)
        .ok();
    child.wait()?;
    drop(publisher);
    drop(bus);
    seeker_bus::cleanup_run(&bus_args)?;
    let hop: serde_json::Value = serde_json::from_str(hop.trim())
        .map_err(|e| anyhow::anyhow!("the listener's report {hop:?} is not JSON: {e}"))?;
    let report = serde_json::json!({
        "period_us": args.period_us,
        "hop_us": hop,
        "timer_overshoot_us": percentiles(overshoot),
    });
    println!("{report}");
    Ok(())
}
