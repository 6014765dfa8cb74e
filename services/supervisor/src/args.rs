//! The supervisor's command line: the config file, and every option that overrides it.

use std::path::PathBuf;

use clap::Parser;

use seeker_process::wake::Wake;
use seeker_supervise::{NetOverrides, Overrides};

#[derive(Parser)]
#[command(
    name = "supervisor",
    version,
    about = "Run Seeker's live pipeline and report on it"
)]
pub struct Args {
    /// The pipeline's configuration (options below override it).
    #[arg(long, default_value = "deploy/pipeline.toml")]
    pub config: PathBuf,
    /// Seconds to run (0: until Ctrl-C).
    #[arg(long)]
    seconds: Option<f64>,
    /// "live", "replay:FILE" (an MCAP recording or an SSL_LOG_FILE, plain or gzipped), or a
    /// league's live feed: "ssl-vision[:GROUP:PORT][@INTERFACE]" or
    /// "ssl-tracker[:GROUP:PORT][#NAME-OR-UUID][@INTERFACE]".
    #[arg(long)]
    source: Option<String>,
    /// The live world: "sim", "vision" or "soccer" (the robot-soccer game, 12 or 22 robots).
    #[arg(long)]
    world: Option<String>,
    /// Robots in the live game, 2 to 32 (its field grows to keep the paper's area per robot).
    #[arg(long)]
    robots: Option<usize>,
    #[arg(long)]
    seed: Option<u64>,
    /// "source" (the source's own rate: the simulator's 60 Hz, a recording's capture times), a
    /// rate in Hz (1 to 1000), or "max". The deadline is one period of the run's frame rate.
    #[arg(long)]
    rate: Option<String>,
    #[arg(long)]
    model: Option<PathBuf>,
    /// "filter" or "lag:N".
    #[arg(long)]
    decoder: Option<String>,
    /// Write the JSON report here too.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Record topics to this MCAP file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Comma-separated topics to record: vision, track, features, labels.
    #[arg(long)]
    record_topics: Option<String>,
    /// Where the service binaries are (default: beside the supervisor).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Every service's wake strategy: auto (predictive where SCHED_FIFO was granted, else
    /// block), block, predictive, or spin (benchmarks only).
    #[arg(long, value_enum)]
    wake: Option<Wake>,
    /// Predictive: wake this many µs before the next frame is due.
    #[arg(long)]
    wake_lead_us: Option<u64>,
    /// Run the source and stages under SCHED_FIFO, upstream above downstream, with locked
    /// memory (where the system refuses, the run goes on and the report says why).
    #[arg(long, conflicts_with = "no_realtime")]
    realtime: bool,
    /// The normal scheduler for every service.
    #[arg(long)]
    no_realtime: bool,
    /// Print the report as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Start the viewer: the Foxglove WebSocket and the page (http://127.0.0.1:8080/).
    #[arg(long)]
    view: bool,
    /// The viewer's Foxglove WebSocket address (default from the config: 127.0.0.1:8765).
    #[arg(long)]
    view_ws: Option<String>,
    /// The viewer's page address (default from the config: 127.0.0.1:8080).
    #[arg(long)]
    view_http: Option<String>,
    /// Run this host's share of a run across hosts, as placed in the config's
    /// `[hosts.NAME]` (the source and tracker on one host, the feature server and classifier on
    /// the other); each host's supervisor gets its own name.
    #[arg(long, conflicts_with = "forward")]
    host: Option<String>,
    /// Run the pipeline's first half here and send its tracks to another host ("track"),
    /// whose supervisor runs `--source bridge:track` (what `--host` decides from the config).
    #[arg(long)]
    forward: Option<String>,
    /// The bridge's zenoh endpoints to listen on, e.g. tls/10.0.0.2:7447 (comma-separated).
    #[arg(long, value_delimiter = ',')]
    net_listen: Option<Vec<String>>,
    /// The other host's zenoh endpoints, e.g. tls/10.0.0.2:7447 (comma-separated).
    #[arg(long, value_delimiter = ',')]
    net_connect: Option<Vec<String>>,
    /// The run's name on the network: the same on both hosts.
    #[arg(long)]
    net_run: Option<String>,
    /// Plain TCP between the hosts (tcp/ endpoints), leaving out [net]'s certificates: no
    /// authentication, so any host that reaches the port can publish into the run and read
    /// it. Only on a network you trust.
    #[arg(long)]
    net_plain: bool,
}

impl Args {
    pub fn overrides(&self) -> Overrides {
        Overrides {
            seconds: self.seconds,
            source: self.source.clone(),
            world: self.world.clone(),
            robots: self.robots,
            seed: self.seed,
            rate: self.rate.clone(),
            model: self.model.clone(),
            decoder: self.decoder.clone(),
            report: self.report.clone(),
            record: self.record.clone(),
            record_topics: self.record_topics.clone(),
            wake: self.wake,
            wake_lead_us: self.wake_lead_us,
            realtime: match (self.realtime, self.no_realtime) {
                (true, _) => Some(true),
                (_, true) => Some(false),
                _ => None,
            },
            view: self.view.then_some(true),
            view_ws: self.view_ws.clone(),
            view_http: self.view_http.clone(),
            forward: self.forward.clone(),
            host: self.host.clone(),
            net: NetOverrides {
                listen: self.net_listen.clone(),
                connect: self.net_connect.clone(),
                run: self.net_run.clone(),
                plain: self.net_plain,
            },
        }
    }
}
