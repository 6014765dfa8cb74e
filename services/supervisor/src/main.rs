//! `supervisor`: runs the live pipeline. Starts the services downstream first (classifier,
//! feature server, tracker, recorder, then the source) so no frame is published before its
//! reader exists, waits for each to say it is ready, restarts a crashed one with backoff,
//! ends the run by the source's end-of-stream (or Ctrl-C: the source is stopped first and the
//! rest drain), stops stragglers with SIGTERM then SIGKILL, removes the run's iceoryx2 files,
//! and prints the report.

mod child;
mod config;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Parser;

use seeker_bus::{BusArgs, Delivery, cleanup_run, leftover_files};
use seeker_report::{ClassifierSummary, PipelineReport, ReportContext};
use seeker_service::{Line, Rate, field};

use child::{Message, Running, Spec};
use config::Source;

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
    /// "live" or "replay:FILE" (an MCAP recording or an SSL_LOG_FILE).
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
    /// Print the report as JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
}

const CLASSIFIER: &str = "crf-classifier";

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

struct Plan {
    specs: Vec<Spec>,
    source: Source,
    rate: Rate,
    seconds: f64,
    model: PathBuf,
    decoder: String,
    report: Option<PathBuf>,
}

fn plan(args: &Args) -> Result<(Plan, config::SuperviseConfig, PathBuf)> {
    let file = config::load(&args.config)?;
    let run = file.run;
    let seconds = args.seconds.unwrap_or(run.seconds);
    if !(seconds.is_finite() && seconds >= 0.0) {
        bail!("--seconds must be ≥ 0, found {seconds}");
    }
    let world = args.world.clone().unwrap_or(run.world);
    let source = config::source(args.source.as_deref().unwrap_or(&run.source), &world)?;
    let rate_text = args.rate.clone().unwrap_or(run.rate);
    let rate: Rate = rate_text
        .parse()
        .map_err(|e: String| anyhow::anyhow!("--rate: {e}"))?;
    let model = args.model.clone().unwrap_or(run.model);
    if !model.exists() {
        bail!(
            "model {} not found (models/make-default.sh makes the default)",
            model.display()
        );
    }
    let decoder = args.decoder.clone().unwrap_or(run.decoder);
    let report = args
        .report
        .clone()
        .or((!run.report.is_empty()).then(|| PathBuf::from(&run.report)));
    let record = args
        .record
        .clone()
        .or((!run.record.is_empty()).then(|| PathBuf::from(&run.record)));
    let topics = args.record_topics.clone().unwrap_or(run.record_topics);
    let seed = args.seed.unwrap_or(run.seed);
    let sup = file.supervise;
    let give_up = format!("{}", sup.upstream_give_up_s);
    let run_dir = std::env::temp_dir().join(format!(
        "seeker-run-{}-{}",
        std::process::id(),
        seeker_frames::monotonic_ns() % 1_000_000_000
    ));
    let model_arg = model.display().to_string();

    let mut specs = vec![
        Spec {
            name: CLASSIFIER,
            args: vec![
                "--model".into(),
                model_arg.clone(),
                "--decoder".into(),
                decoder.clone(),
                "--report".into(),
                run_dir.join("classifier.json").display().to_string(),
                "--give-up-s".into(),
                give_up.clone(),
            ],
            is_source: false,
        },
        Spec {
            name: "feature-server",
            args: vec![
                "--model".into(),
                model_arg,
                "--give-up-s".into(),
                give_up.clone(),
            ],
            is_source: false,
        },
    ];
    match &source {
        Source::Live { world } => specs.push(Spec {
            name: "ekf-tracker",
            args: vec![
                "--tracker".into(),
                if world == "sim" { "truth" } else { "ekf" }.into(),
                "--give-up-s".into(),
                give_up.clone(),
            ],
            is_source: false,
        }),
        Source::ReplayVision { ssl_field, .. } => {
            let mut a = vec!["--give-up-s".to_string(), give_up.clone()];
            if let Some((l, w)) = ssl_field {
                a.extend(["--ssl-field".to_string(), format!("{l}x{w}")]);
            }
            specs.push(Spec {
                name: "ekf-tracker",
                args: a,
                is_source: false,
            });
        }
        Source::ReplayTracks { .. } => {}
    }
    if let Some(out) = &record {
        specs.push(Spec {
            name: "recorder",
            args: vec![
                "--topics".into(),
                topics,
                "--out".into(),
                out.display().to_string(),
                "--give-up-s".into(),
                give_up.clone(),
            ],
            is_source: false,
        });
    }
    specs.push(match &source {
        Source::Live { world } => {
            let frames = match rate {
                Rate::Hz(hz) => (seconds * hz).round() as u64,
                Rate::Max => (seconds * 60.0).round() as u64,
            };
            Spec {
                name: "vision-sim",
                args: vec![
                    "--world".into(),
                    world.clone(),
                    "--seed".into(),
                    seed.to_string(),
                    "--frames".into(),
                    frames.to_string(),
                    "--rate".into(),
                    rate.name(),
                ],
                is_source: true,
            }
        }
        Source::ReplayVision { file, .. } | Source::ReplayTracks { file } => {
            let pace = match rate {
                Rate::Max => "max".to_string(),
                Rate::Hz(60.0) => "recorded".to_string(),
                Rate::Hz(hz) => format!("{hz}"),
            };
            let mut a = vec![
                "--file".into(),
                file.display().to_string(),
                "--rate".into(),
                pace,
            ];
            if matches!(source, Source::ReplayTracks { .. }) {
                a.push("--tracks".into());
            }
            Spec {
                name: "replay",
                args: a,
                is_source: true,
            }
        }
    });
    Ok((
        Plan {
            specs,
            source,
            rate,
            seconds,
            model,
            decoder,
            report,
        },
        sup,
        run_dir,
    ))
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

/// The run's processes and what they have said.
struct Pipeline {
    running: Vec<Running>,
    restarts: BTreeMap<&'static str, u64>,
    pending: Vec<(usize, Instant)>,
    summaries: BTreeMap<&'static str, serde_json::Value>,
    frames_published: u64,
    epoch_ns: Option<u64>,
    source_ready_at: Option<Instant>,
}

fn run(args: Args) -> Result<()> {
    let (plan, sup, run_dir) = plan(&args)?;
    let bins = bin_dir(&args)?;
    std::fs::create_dir_all(&run_dir)
        .with_context(|| format!("cannot create {}", run_dir.display()))?;
    let bus = BusArgs {
        bus_prefix: format!(
            "sk{}x{}_",
            std::process::id(),
            seeker_frames::monotonic_ns() % 1_000_000
        ),
        bus_root: run_dir.join("iox2"),
        delivery: if plan.rate == Rate::Max {
            Delivery::Lossless
        } else {
            Delivery::Realtime
        },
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
        "pipeline: {} · model {} · rate {} · {} s",
        plan.source.describe(),
        plan.model.display(),
        plan.rate.name(),
        plan.seconds
    );
    let outcome = supervise(&plan, &sup, &bins, &env, &interrupted);
    // Whatever happened, leave nothing behind.
    let cleaned = cleanup_run(&bus);
    let leftovers = leftover_files(&bus);
    let report_file = run_dir.join("classifier.json");
    let classifier = std::fs::read_to_string(&report_file).ok();
    let _ = std::fs::remove_dir_all(&run_dir);
    if let Err(e) = cleaned {
        tracing::warn!("cleaning the run's files: {e}");
    }
    if !leftovers.is_empty() {
        bail!("the run left files behind: {leftovers:?}");
    }
    let pipeline = outcome?;
    let Some(classifier) = classifier else {
        bail!("the classifier wrote no report: the run did not finish");
    };
    let value: serde_json::Value =
        serde_json::from_str(&classifier).context("the classifier's report")?;
    let summary: ClassifierSummary =
        serde_json::from_value(value.clone()).context("the classifier's report")?;
    let eos: Option<u64> = field(&value, "end_of_stream_seq");
    let published = pipeline.frames_published.max(eos.map_or(0, |s| s + 1));
    let cpu: BTreeMap<String, f64> = pipeline
        .running
        .iter()
        .map(|r| (r.spec.name.to_string(), r.cpu_seconds))
        .collect();
    let wall = pipeline
        .source_ready_at
        .map_or(0.0, |t| t.elapsed().as_secs_f64());
    let report = PipelineReport::new(
        &summary,
        published,
        pipeline
            .restarts
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect(),
        cpu,
        ReportContext {
            source: plan.source.describe(),
            model: plan.model.display().to_string(),
            decoder: plan.decoder.clone(),
            rate: plan.rate.name(),
            wall_seconds: wall,
        },
    );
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
    Ok(())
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
            bail!("{name} ended before it was ready ({ending})");
        }
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => {
                let ready = matches!(m.line, Line::Ready(_)) && m.service == name;
                absorb(p, m);
                if ready {
                    return Ok(());
                }
            }
            Err(_) if Instant::now() > until => bail!("{name} was not ready within {timeout:?}"),
            Err(_) => {}
        }
    }
}

/// Takes in what a service said.
fn absorb(p: &mut Pipeline, m: Message) {
    match m.line {
        Line::Ready(v) => {
            if let Some(epoch) = field::<u64>(&v, "epoch_ns") {
                p.epoch_ns = Some(epoch);
            }
            if matches!(m.service, "vision-sim" | "replay") && p.source_ready_at.is_none() {
                p.source_ready_at = Some(Instant::now());
            }
        }
        Line::Summary(v) => {
            if let Some(last) = field::<u64>(&v, "last_seq") {
                p.frames_published = p.frames_published.max(last + 1);
            }
            p.summaries.insert(m.service, v);
        }
        Line::Other(_) => {}
    }
}

fn supervise(
    plan: &Plan,
    sup: &config::SuperviseConfig,
    bins: &std::path::Path,
    env: &[(String, String)],
    interrupted: &AtomicBool,
) -> Result<Pipeline> {
    let (tx, rx) = crossbeam_channel::unbounded::<Message>();
    let mut p = Pipeline {
        running: Vec::new(),
        restarts: BTreeMap::new(),
        pending: Vec::new(),
        summaries: BTreeMap::new(),
        frames_published: 0,
        epoch_ns: None,
        source_ready_at: None,
    };
    let ready_timeout = Duration::from_secs_f64(sup.ready_timeout_s);
    let grace = Duration::from_secs_f64(sup.stop_timeout_s);
    let started = (|| -> Result<()> {
        for spec in &plan.specs {
            p.running
                .push(Running::spawn(spec.clone(), bins, env, 0, tx.clone(), 0.0)?);
            let index = p.running.len() - 1;
            wait_ready(&mut p, index, &rx, ready_timeout)?;
            eprintln!("pipeline: {} ready", spec.name);
        }
        Ok(())
    })();
    if let Err(e) = started {
        stop_all(&mut p, grace);
        return Err(e);
    }
    let safety = (plan.seconds > 0.0 && !plan.source.is_replay())
        .then(|| Instant::now() + Duration::from_secs_f64(plan.seconds * 1.5 + 30.0));
    let mut failure: Option<String> = None;
    let mut finished = false;
    let mut stopping_source = false;
    while !finished && failure.is_none() {
        while let Ok(m) = rx.try_recv() {
            absorb(&mut p, m);
        }
        for i in 0..p.running.len() {
            let was_running = p.running[i].ended.is_none();
            let Some(ending) = p.running[i].poll() else {
                continue;
            };
            if !was_running || p.pending.iter().any(|(j, _)| *j == i) {
                continue;
            }
            let name = p.running[i].spec.name;
            if ending.is_clean() {
                if name == CLASSIFIER {
                    finished = true;
                }
            } else if ending.is_crash() && !stopping_source {
                let n = p.restarts.entry(name).or_insert(0);
                if *n >= u64::from(sup.max_restarts) {
                    failure = Some(format!("{name} crashed ({ending}) {n} times; giving up"));
                } else {
                    let backoff = Duration::from_millis(sup.backoff_ms << (*n).min(10));
                    eprintln!("pipeline: {name} crashed ({ending}); restarting in {backoff:?}");
                    p.pending.push((i, Instant::now() + backoff));
                }
            } else if !stopping_source {
                failure = Some(format!("{name} failed ({ending})"));
            }
        }
        let now = Instant::now();
        let due: Vec<usize> = p
            .pending
            .iter()
            .filter(|(_, at)| *at <= now)
            .map(|(i, _)| *i)
            .collect();
        p.pending.retain(|(_, at)| *at > now);
        for i in due {
            let old = &p.running[i];
            let mut spec = old.spec.clone();
            if spec.name == "vision-sim"
                && let Some(epoch) = p.epoch_ns
            {
                spec.args
                    .extend(["--epoch-ns".to_string(), epoch.to_string()]);
            }
            let name = spec.name;
            let (incarnation, cpu) = (old.incarnation + 1, old.cpu_seconds);
            match Running::spawn(spec, bins, env, incarnation, tx.clone(), cpu) {
                Ok(r) => {
                    p.running[i] = r;
                    *p.restarts.entry(name).or_insert(0) += 1;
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
            if let Some(source) = p.running.iter().find(|r| r.spec.is_source) {
                source.signal(libc::SIGTERM);
            }
            let until = Instant::now() + grace * 2;
            while Instant::now() < until
                && !p
                    .running
                    .iter()
                    .any(|r| r.spec.name == CLASSIFIER && r.ended.is_some())
            {
                for r in &mut p.running {
                    r.poll();
                }
                while let Ok(m) = rx.try_recv() {
                    absorb(&mut p, m);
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
    stop_all(&mut p, grace);
    while let Ok(m) = rx.try_recv() {
        absorb(&mut p, m);
    }
    match failure {
        Some(f) => Err(anyhow::anyhow!(f)),
        None => Ok(p),
    }
}

/// Stops every service still running: the source first, the classifier and recorder last.
fn stop_all(p: &mut Pipeline, grace: Duration) {
    let mut order: Vec<usize> = (0..p.running.len()).collect();
    order.sort_by_key(|&i| {
        let r = &p.running[i];
        (
            !r.spec.is_source,
            r.spec.name == CLASSIFIER || r.spec.name == "recorder",
        )
    });
    for i in order {
        p.running[i].stop(grace);
    }
}
