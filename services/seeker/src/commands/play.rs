//! `seeker play LOG --to GROUP:PORT`: a league log onto the network, as the league's
//! `ssl-log-player` does — ssl-vision's packets to the vision group, the tracker's to the
//! tracker group, the game controller's to the referee group, each at its recorded time (or
//! faster) — so a whole setup can be rehearsed from a file.

use std::collections::BTreeMap;
use std::net::SocketAddrV4;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use serde::Serialize;

use seeker_league::messages::Channel;
use seeker_league::ssl_log::{self, Records, TYPE_VISION_2014};

#[derive(clap::Args)]
pub struct Args {
    /// An SSL_LOG_FILE, plain or gzipped.
    log: PathBuf,
    /// ssl-vision's group and port.
    #[arg(long, default_value_t = seeker_feed::VISION)]
    to: SocketAddrV4,
    /// The trackers' group and port.
    #[arg(long, default_value_t = seeker_feed::TRACKER)]
    tracker_to: SocketAddrV4,
    /// The game controller's group and port.
    #[arg(long, default_value_t = seeker_feed::REFEREE)]
    referee_to: SocketAddrV4,
    /// The interface to send from (default: the routing table's choice for multicast).
    #[arg(long)]
    interface: Option<String>,
    /// Times the recorded pace, or "max" (as fast as the socket takes them).
    #[arg(long, default_value = "1")]
    speed: Speed,
    /// Which feeds to send (comma-separated: vision, tracker, referee).
    #[arg(long, value_delimiter = ',', default_value = "vision,tracker,referee")]
    only: Vec<ChannelArg>,
    /// Play the log again from its start when it ends, until interrupted.
    #[arg(long = "loop")]
    repeat: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum)]
enum ChannelArg {
    Vision,
    Tracker,
    Referee,
}

impl ChannelArg {
    fn channel(self) -> Channel {
        match self {
            ChannelArg::Vision => Channel::Vision,
            ChannelArg::Tracker => Channel::Tracker,
            ChannelArg::Referee => Channel::Referee,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Speed {
    Times(f64),
    Max,
}

impl std::str::FromStr for Speed {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "max" {
            return Ok(Speed::Max);
        }
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 && x <= 1000.0 => Ok(Speed::Times(x)),
            _ => Err(format!(
                "expected a speed from 0 (exclusive) to 1000 times the recorded pace, or \"max\", found {s:?}"
            )),
        }
    }
}

#[derive(Serialize, Default)]
struct Played {
    /// Datagrams sent, by feed.
    sent: BTreeMap<Channel, u64>,
    /// Records not sent: legacy vision copies, feeds not asked for, other types.
    skipped: u64,
    passes: u64,
    seconds: f64,
    /// How far behind its recorded time the latest datagram went out, ms.
    worst_lateness_ms: f64,
}

/// Whether the log holds ssl-vision's current wrapper (then its legacy copies are not sent).
fn has_current(path: &std::path::Path) -> Result<bool> {
    let records = Records::new(ssl_log::open(path)?).with_context(|| path.display().to_string())?;
    for record in records.take(1_000) {
        if record
            .with_context(|| path.display().to_string())?
            .message_type
            == TYPE_VISION_2014
        {
            return Ok(true);
        }
    }
    Ok(false)
}

pub fn run(args: Args) -> Result<()> {
    let name = args.log.display().to_string();
    let current = has_current(&args.log)?;
    let sender = seeker_feed::Sender::new(args.interface.as_deref())?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        // Ctrl-C and SIGTERM end the play after the datagram in flight.
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, std::sync::atomic::Ordering::SeqCst));
    }
    let wanted: Vec<Channel> = args.only.iter().map(|c| c.channel()).collect();
    let mut played = Played::default();
    let started = Instant::now();
    'passes: loop {
        let stream = ssl_log::open(&args.log).with_context(|| format!("cannot read {name}"))?;
        let pass_start = Instant::now();
        let mut first_ns = None;
        for record in Records::new(stream).with_context(|| name.clone())? {
            if stop.load(std::sync::atomic::Ordering::SeqCst) {
                break 'passes;
            }
            let record = record.with_context(|| name.clone())?;
            let Some((channel, bytes)) = ssl_log::datagram(&record, current)
                .with_context(|| format!("{name}: record {}", record.index))?
            else {
                played.skipped += 1;
                continue;
            };
            if !wanted.contains(&channel) {
                played.skipped += 1;
                continue;
            }
            let t0 = *first_ns.get_or_insert(record.receive_ns);
            if let Speed::Times(speed) = args.speed {
                let offset = (record.receive_ns - t0).max(0) as f64 / speed;
                let due = pass_start + Duration::from_nanos(offset as u64);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                } else {
                    let late = (now - due).as_secs_f64() * 1e3;
                    played.worst_lateness_ms = played.worst_lateness_ms.max(late);
                }
            }
            let group = match channel {
                Channel::Vision => args.to,
                Channel::Tracker => args.tracker_to,
                Channel::Referee => args.referee_to,
            };
            sender.send(group, &bytes)?;
            *played.sent.entry(channel).or_default() += 1;
        }
        played.passes += 1;
        if !args.repeat {
            break;
        }
    }
    played.seconds = started.elapsed().as_secs_f64();
    if played.sent.is_empty() {
        bail!("{name}: nothing to send (no record of the feeds asked for)");
    }
    if args.json {
        println!("{}", serde_json::to_string(&played)?);
    } else {
        let sent: Vec<String> = played
            .sent
            .iter()
            .map(|(c, n)| {
                format!(
                    "{n} {}",
                    serde_json::to_string(c)
                        .unwrap_or_default()
                        .trim_matches('"')
                )
            })
            .collect();
        println!(
            "played {name} {} time(s) in {:.1} s: {} sent, {} records skipped; worst lateness {:.2} ms",
            played.passes,
            played.seconds,
            sent.join(", "),
            played.skipped,
            played.worst_lateness_ms
        );
    }
    Ok(())
}
