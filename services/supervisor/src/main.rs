//! `supervisor`: runs the live pipeline. Starts the services downstream first (classifier,
//! feature server, tracker, recorder, then the source) so no frame is published before its
//! reader exists, waits for each to say it is ready, restarts a crashed one with backoff,
//! ends the run by the source's end-of-stream (or Ctrl-C: the source is stopped first and the
//! rest drain), stops stragglers with SIGTERM then SIGKILL, removes the run's iceoryx2 files,
//! and writes the report — whether the run succeeded or not. The decisions (plan, restart
//! policy, validation, the restart log) are `seeker_supervise`'s; this is the shell that
//! spawns, watches and stops processes.

mod child;
mod recording;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use clap::Parser;

use seeker_bus::{BusArgs, Delivery, cleanup_run, leftover_files};
use seeker_frames::monotonic_ns;
use seeker_report::{
    ClassifierStats, NetworkHop, PipelineReport, ReportContext, ServiceWake, ViewSummary, ledger,
};
use seeker_service::realtime::RealtimeStatus;
use seeker_service::wake::{Wake, WakeArgs, WakeStats};
use seeker_service::{Line, Rate, field};
use seeker_supervise::plan::{BRIDGE, VIEWER};
use seeker_supervise::restarts::RestartLog;
use seeker_supervise::state::{Outcome, Services};
use seeker_supervise::{Overrides, Resume, Role, RunId, RunPlan, Source, config, run_id};

use child::{Message, Running};

#[derive(Parser)]
#[command(
    name = "supervisor",
    version,
    about = "Run Seeker's live pipeline and report on it"
)]
struct Args {
    /// The pipeline's configuration (options below override it).
    #[arg(long, default_value = "deploy/pipeline.toml")]
    config: PathBuf,
    /// Seconds to run (0: until Ctrl-C).
    #[arg(long)]
    seconds: Option<f64>,
    /// "live" or "replay:FILE" (an MCAP recording or an SSL_LOG_FILE, plain or gzipped).
    #[arg(long)]
    source: Option<String>,
    /// The live world: "sim" or "vision".
    #[arg(long)]
    world: Option<String>,
    #[arg(long)]
    seed: Option<u64>,
    /// "60" (Hz; for a replay: its recorded pace) or "max".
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
    bin_dir: Option<PathBuf>,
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
    json: bool,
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
    /// The bridge's zenoh endpoints to listen on, e.g. tcp/10.0.0.2:7447 (comma-separated).
    #[arg(long)]
    net_listen: Option<String>,
    /// The other host's zenoh endpoints, e.g. tcp/10.0.0.2:7447 (comma-separated).
    #[arg(long)]
    net_connect: Option<String>,
    /// The run's name on the network: the same on both hosts.
    #[arg(long)]
    net_run: Option<String>,
}

impl Args {
    fn overrides(&self) -> Overrides {
        Overrides {
            seconds: self.seconds,
            source: self.source.clone(),
            world: self.world.clone(),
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
            net_args: [
                ("--net-listen", &self.net_listen),
                ("--net-connect", &self.net_connect),
                ("--net-run", &self.net_run),
            ]
            .into_iter()
            .filter_map(|(flag, v)| v.as_ref().map(|v| [flag.to_string(), v.clone()]))
            .flatten()
            .collect(),
        }
    }
}

fn main() -> ExitCode {
    seeker_service::init_logging("supervisor");
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pipeline: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn bin_dir(args: &Args) -> Result<PathBuf> {
    match &args.bin_dir {
        Some(d) => Ok(d.clone()),
        None => {
            let exe = std::env::current_exe().context("cannot find the supervisor's own path")?;
            Ok(exe
                .parent()
                .context("the supervisor lives in no directory")?
                .to_owned())
        }
    }
}

/// Removes what runs whose supervisor died (a `kill -9`, a power cut) left behind.
fn clean_dead_runs(scratch: &Path) {
    for (id, dir) in run_id::dead_runs(scratch) {
        let bus = BusArgs {
            bus_prefix: id.bus_prefix(),
            bus_root: dir.join("iox2"),
            delivery: Delivery::Realtime,
            wake: WakeArgs::default(),
        };
        let removed = cleanup_run(&bus).unwrap_or(0);
        let _ = std::fs::remove_dir_all(&dir);
        eprintln!(
            "pipeline: removed {removed} iceoryx2 files of a dead run (supervisor pid {})",
            id.pid
        );
    }
}

/// The run's processes and what they have said.
struct Pipeline {
    running: Vec<Running>,
    services: Services,
    /// Frames each service dropped as malformed, over its incarnations that said so.
    malformed: BTreeMap<&'static str, u64>,
    frames_published: u64,
    resume: Resume,
    source_ready_at: Option<Instant>,
    /// Each service's wake strategy in effect and its scheduling, as its last incarnation said.
    latency: BTreeMap<&'static str, (Wake, RealtimeStatus)>,
    /// Each service's waiting, summed over the incarnations that said.
    wake: BTreeMap<&'static str, WakeStats>,
    /// The viewer's account, summed over its incarnations that said.
    view: Option<ViewSummary>,
    /// The network hop, as the receiving bridge's last incarnation timed it.
    network: Option<NetworkHop>,
}

fn run(args: Args) -> Result<()> {
    let scratch = std::env::temp_dir();
    clean_dead_runs(&scratch);
    let id = RunId::new();
    let run_dir = scratch.join(id.dir_name());
    let config = config::load(&args.config)?;
    let plan = RunPlan::new(config, args.overrides(), run_dir.clone())?;
    let bins = bin_dir(&args)?;
    std::fs::create_dir_all(&run_dir)
        .with_context(|| format!("cannot create {}", run_dir.display()))?;
    let bus = BusArgs {
        bus_prefix: id.bus_prefix(),
        bus_root: run_dir.join("iox2"),
        delivery: if plan.rate == Rate::Max {
            Delivery::Lossless
        } else {
            Delivery::Realtime
        },
        wake: WakeArgs::default(),
    };
    let env = vec![
        ("SEEKER_BUS_PREFIX".to_string(), bus.bus_prefix.clone()),
        (
            "SEEKER_BUS_ROOT".to_string(),
            bus.bus_root.display().to_string(),
        ),
        (
            "SEEKER_DELIVERY".to_string(),
            if bus.delivery == Delivery::Lossless {
                "lossless"
            } else {
                "realtime"
            }
            .to_string(),
        ),
    ];
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
            .context("cannot handle Ctrl-C")?;
    }
    eprintln!(
        "pipeline: {} · model {} · rate {} · {} s{}",
        plan.source.describe(),
        plan.model.display(),
        plan.rate.name(),
        plan.seconds,
        if plan.realtime { " · realtime" } else { "" }
    );
    let mut p = Pipeline {
        running: Vec::new(),
        services: Services::default(),
        malformed: BTreeMap::new(),
        frames_published: 0,
        resume: Resume::default(),
        source_ready_at: None,
        latency: BTreeMap::new(),
        wake: BTreeMap::new(),
        view: None,
        network: None,
    };
    let outcome = supervise(&mut p, &plan, &bins, &env, &interrupted);
    // Whatever happened, leave nothing behind and write the report.
    let cleaned = cleanup_run(&bus);
    let leftovers = leftover_files(&bus);
    // One pass over the ledger (a long run's labels never sit in memory at once).
    let mut stats = ClassifierStats::default();
    let mut restarts = RestartLog::new(&p.services.crashes);
    let read = ledger::for_each(&plan.ledger(), |l| {
        stats.record(l);
        restarts.add(l);
    });
    // A forwarding host labels nothing: what it sent, and what each crash there cost, are in
    // its bridges' ledger (a killed bridge's frames too).
    let forwarded = plan
        .forward_ledger()
        .map(|path| ledger::for_each_forwarded(&path, |f| restarts.add_forwarded(f)));
    let _ = std::fs::remove_dir_all(&run_dir);
    if let Err(e) = cleaned {
        tracing::warn!("cleaning the run's files: {e}");
    }
    let mut failure = outcome.err().map(|e| format!("{e:#}"));
    if !leftovers.is_empty() && failure.is_none() {
        failure = Some(format!("the run left files behind: {leftovers:?}"));
    }
    if let Err(e) = read {
        failure.get_or_insert(format!("{e}"));
    }
    let forwarded = match forwarded.transpose() {
        Ok(n) => n,
        Err(e) => {
            failure.get_or_insert(format!("{e}"));
            None
        }
    };
    let segments = match &plan.record {
        Some(out) => {
            let restarts = p.services.restarts(seeker_supervise::plan::RECORDER);
            match recording::gather(out, restarts) {
                Ok(s) => s,
                Err(e) => {
                    failure.get_or_insert(format!("{e:#}"));
                    Vec::new()
                }
            }
        }
        None => Vec::new(),
    };
    let published = p
        .frames_published
        .max(stats.end_of_stream_seq.map_or(0, |s| s + 1))
        .max(stats.seqs_seen());
    let cpu: BTreeMap<String, f64> = p
        .running
        .iter()
        .map(|r| (r.spec.name.to_string(), r.cpu_seconds))
        .collect();
    let wall = match plan.source {
        // A bridge is ready long before the other host sends: this host's run is its labels'.
        Source::Bridge => stats.labelling_seconds().unwrap_or(0.0),
        _ => p.source_ready_at.map_or(0.0, |t| t.elapsed().as_secs_f64()),
    };
    let mut report = PipelineReport::new(
        &stats.summary(),
        published,
        p.services.restarts_by_service(),
        cpu,
        ReportContext {
            source: plan.source.describe(),
            model: plan.model.display().to_string(),
            decoder: plan.decoder.clone(),
            rate: plan.rate.name(),
            wall_seconds: wall,
        },
    );
    report.restart_log = restarts.finish(published, &segments);
    report.peak_rss_mib = p
        .running
        .iter()
        .map(|r| (r.spec.name.to_string(), r.peak_rss_mib))
        .collect();
    report.malformed_frames = p
        .malformed
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    report.wake = p
        .latency
        .iter()
        .map(|(name, (strategy, _))| {
            let stats = p.wake.get(name).copied().unwrap_or_default();
            (name.to_string(), ServiceWake::new(*strategy, stats))
        })
        .collect();
    report.view = p.view;
    report.network_hop = p.network.clone();
    if let Some(n) = forwarded {
        // This host labels nothing: what it did not forward is what it lost.
        report.frames_forwarded = Some(n);
        report.frames_per_second = n as f64 / wall.max(1e-9);
        report.frames_lost = published.saturating_sub(n);
    }
    report.realtime = p
        .latency
        .iter()
        .map(|(name, (_, rt))| (name.to_string(), rt.describe()))
        .collect();
    if let Some(f) = &failure {
        report = report.failed(f.clone());
    }
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &plan.report {
        std::fs::write(path, &json)
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", report.table());
    }
    match failure {
        Some(f) => Err(anyhow!(f)),
        None => Ok(()),
    }
}

fn wait_ready(
    p: &mut Pipeline,
    index: usize,
    rx: &crossbeam_channel::Receiver<Message>,
    timeout: Duration,
) -> Result<()> {
    let name = p.running[index].spec.name;
    let until = Instant::now() + timeout;
    loop {
        if let Some(ending) = p.running[index].poll() {
            return Err(anyhow!("{name} ended before it was ready ({ending})"));
        }
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => {
                let ready = matches!(m.line, Line::Ready(_)) && m.service == name;
                absorb(p, m);
                if ready {
                    return Ok(());
                }
            }
            Err(_) if Instant::now() > until => {
                return Err(anyhow!("{name} was not ready within {timeout:?}"));
            }
            Err(_) => {}
        }
    }
}

/// Takes in what a service said.
fn absorb(p: &mut Pipeline, m: Message) {
    match m.line {
        Line::Ready(v) => {
            if let Some(epoch) = field::<u64>(&v, "epoch_ns") {
                p.resume.epoch_ns = Some(epoch);
            }
            if p.running
                .iter()
                .any(|r| r.spec.name == m.service && r.spec.role == Role::Source)
                && p.source_ready_at.is_none()
            {
                p.source_ready_at = Some(Instant::now());
            }
            if let (Some(wake), Some(rt)) = (field::<Wake>(&v, "wake"), field(&v, "realtime")) {
                p.latency.insert(m.service, (wake, rt));
            }
        }
        Line::Summary(v) => {
            if let Some(last) = field::<u64>(&v, "last_seq") {
                p.frames_published = p.frames_published.max(last + 1);
            }
            if let Some(n) = field::<u64>(&v, "malformed").filter(|&n| n > 0) {
                *p.malformed.entry(m.service).or_insert(0) += n;
            }
            if let Some(stats) = field::<WakeStats>(&v, "wake") {
                p.wake.entry(m.service).or_default().add(&stats);
            }
            if m.service == VIEWER
                && let Ok(view) = serde_json::from_value::<ViewSummary>(v.clone())
            {
                p.view.get_or_insert_default().add(&view);
            }
            if m.service == BRIDGE
                && v.get("network_us").is_some()
                && let Ok(hop) = serde_json::from_value::<NetworkHop>(v.clone())
            {
                p.network = Some(hop);
            }
        }
        Line::Other(_) => {}
    }
}

/// How services are started: where their binaries are, their environment, where their lines go.
struct Launcher<'a> {
    bins: &'a Path,
    env: &'a [(String, String)],
    lines: crossbeam_channel::Sender<Message>,
}

impl Launcher<'_> {
    /// Starts incarnation `incarnation` of service `index`, with the command its spec gives.
    fn spawn(
        &self,
        p: &Pipeline,
        plan: &RunPlan,
        index: usize,
        incarnation: u32,
        cpu: f64,
    ) -> Result<Running> {
        let spec = plan.services[index].clone();
        let mut resume = p.resume;
        if incarnation > 0 && spec.role == Role::Source {
            ledger::for_each(&plan.ledger(), |l| {
                resume.labelled_through = Some(l.header.seq)
            })?;
        }
        let args = spec.command(incarnation, resume);
        Running::spawn(
            spec,
            &args,
            self.bins,
            self.env,
            incarnation,
            self.lines.clone(),
            cpu,
        )
    }
}

fn supervise(
    p: &mut Pipeline,
    plan: &RunPlan,
    bins: &Path,
    env: &[(String, String)],
    interrupted: &AtomicBool,
) -> Result<()> {
    let (tx, rx) = crossbeam_channel::unbounded::<Message>();
    let launcher = Launcher {
        bins,
        env,
        lines: tx,
    };
    let sup = &plan.supervision;
    let grace = sup.stop_timeout;
    let started = (|| -> Result<()> {
        for index in 0..plan.services.len() {
            let r = launcher.spawn(p, plan, index, 0, 0.0)?;
            p.running.push(r);
            wait_ready(p, index, &rx, sup.ready_timeout)?;
            eprintln!("pipeline: {} ready", plan.services[index].name);
        }
        Ok(())
    })();
    if let Err(e) = started {
        stop_all(p, grace);
        return Err(e);
    }
    let safety = (plan.seconds > 0.0 && !plan.source.is_replay())
        .then(|| Instant::now() + Duration::from_secs_f64(plan.seconds * 1.5 + 30.0));
    let mut failure: Option<String> = None;
    let mut finished = false;
    let mut stopping_source = false;
    while !finished && failure.is_none() {
        while let Ok(m) = rx.try_recv() {
            absorb(p, m);
        }
        for i in 0..p.running.len() {
            let was_running = p.running[i].ended.is_none();
            let Some(ending) = p.running[i].poll() else {
                continue;
            };
            if !was_running || p.services.is_pending(i) || stopping_source {
                continue;
            }
            let spec = &plan.services[i];
            let now = Instant::now();
            match p
                .services
                .ended(i, spec, ending, &sup.restart, now, monotonic_ns())
            {
                Outcome::Finished { run_done } => finished |= run_done,
                Outcome::Failed(why) => failure = Some(why),
                Outcome::Restarting { after } => eprintln!(
                    "pipeline: {} crashed ({ending}); restarting in {after:?}",
                    spec.name
                ),
            }
        }
        for i in p.services.due(Instant::now()) {
            let name = plan.services[i].name;
            let (incarnation, cpu) = (p.running[i].incarnation + 1, p.running[i].cpu_seconds);
            let rss = p.running[i].peak_rss_mib;
            match launcher.spawn(p, plan, i, incarnation, cpu) {
                Ok(mut r) => {
                    r.peak_rss_mib = rss;
                    p.running[i] = r;
                    p.services.restarted(name);
                }
                Err(e) => failure = Some(format!("cannot restart {name}: {e:#}")),
            }
        }
        let out_of_time = safety.is_some_and(|t| Instant::now() > t);
        if (interrupted.load(Ordering::SeqCst) || out_of_time) && !stopping_source {
            // Stop the source first: it sends its end-of-stream, and the rest drain and end.
            eprintln!(
                "pipeline: stopping{}",
                if out_of_time { " (out of time)" } else { "" }
            );
            stopping_source = true;
            if let Some(source) = p.running.iter().find(|r| r.spec.role == Role::Source) {
                source.signal(libc::SIGTERM);
            }
            let until = Instant::now() + grace * 2;
            while Instant::now() < until
                && !p
                    .running
                    .iter()
                    .any(|r| r.spec.ends_run() && r.ended.is_some())
            {
                for r in &mut p.running {
                    r.poll();
                }
                while let Ok(m) = rx.try_recv() {
                    absorb(p, m);
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            finished = true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    // After the end of stream the other services end by themselves; stragglers are stopped.
    let until = Instant::now() + grace;
    while Instant::now() < until && p.running.iter_mut().any(|r| r.poll().is_none()) {
        std::thread::sleep(Duration::from_millis(10));
    }
    stop_all(p, grace);
    while let Ok(m) = rx.try_recv() {
        absorb(p, m);
    }
    match failure {
        Some(f) => Err(anyhow!(f)),
        None => Ok(()),
    }
}

/// Stops every service still running: the source first, the classifier and recorder last.
fn stop_all(p: &mut Pipeline, grace: Duration) {
    let mut order: Vec<usize> = (0..p.running.len()).collect();
    order.sort_by_key(|&i| {
        let r = &p.running[i];
        (
            r.spec.role != Role::Source,
            r.spec.ends_run() || r.spec.role == Role::Recorder,
        )
    });
    for i in order {
        p.running[i].stop(grace);
    }
}
