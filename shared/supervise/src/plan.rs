//! The run plan: which services run, with which arguments, in which order — from the config
//! file and the command line, every value checked. A restart's command is built from the
//! service's spec and what the run knows by then ([`Resume`]); nothing is ever appended to a
//! spec.

use std::path::{Path, PathBuf};

use seeker_frames::Stage;
use seeker_service::Rate;
use seeker_service::bounds::{OutOfRange, Range, YEAR_S};
use seeker_service::wake::Wake;

use crate::config::{FileConfig, LEAD_US, LatencyConfig, Supervision};
use crate::hosts::{PlacementError, Share, place};
use crate::source::{Source, SourceError, VisionFile, resolve};

pub const CLASSIFIER: &str = "crf-classifier";
pub const RECORDER: &str = "recorder";
pub const VIEWER: &str = "viewer";
pub const BRIDGE: &str = "bridge";

/// What a service is in the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Publishes the frames (`vision-sim` or `replay`): started last, stopped first.
    Source,
    /// A stage that stamps the frames it passes on.
    Stage(Stage),
    /// Writes frames to a recording.
    Recorder,
    /// Shows the run (the `viewer`): watches, never holds up; its restart loses no frame of
    /// the pipeline's.
    Viewer,
    /// Sends the frames on to another host (`bridge send`): the last stage of a host that runs
    /// the pipeline's first half, and the end of its run.
    Forward,
}

impl ServiceSpec {
    /// Whether this service's end is the run's: the classifier's, or on a host that forwards
    /// its frames, the bridge's.
    pub fn ends_run(&self) -> bool {
        self.name == CLASSIFIER || self.role == Role::Forward
    }
}

impl Role {
    /// A sink beside the pipeline: nothing waits for it, so it blocks at normal priority.
    pub fn is_sink(self) -> bool {
        matches!(self, Role::Recorder | Role::Viewer)
    }
}

/// How one service is started.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceSpec {
    pub name: &'static str,
    pub args: Vec<String>,
    pub role: Role,
}

/// What the run knows that a restarted service needs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Resume {
    /// CLOCK_MONOTONIC ns of the source's frame 0 (its ready line says it).
    pub epoch_ns: Option<u64>,
    /// The last frame the classifier labelled, when the source is restarted: a replay at
    /// maximum rate (no clock) resumes after it.
    pub labelled_through: Option<u64>,
}

impl ServiceSpec {
    /// The arguments of incarnation `incarnation` (0 is the first start): the spec's own, and
    /// for a restart what lets it carry on — the source resumes on the run's clock, the
    /// recorder continues in a new segment.
    pub fn command(&self, incarnation: u32, resume: Resume) -> Vec<String> {
        let mut args = self.args.clone();
        if incarnation == 0 {
            return args;
        }
        if self.role == Role::Source
            && let Some(epoch) = resume.epoch_ns
        {
            args.extend(["--epoch-ns".to_string(), epoch.to_string()]);
        }
        if self.name == "replay" {
            let next = resume.labelled_through.map_or(0, |s| s + 1);
            args.extend(["--from-seq".to_string(), next.to_string()]);
        }
        if self.role == Role::Recorder {
            args.extend(["--segment".to_string(), incarnation.to_string()]);
        }
        args
    }
}

/// The command line's overrides of the config file (`None`: the file's value).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub seconds: Option<f64>,
    pub source: Option<String>,
    pub world: Option<String>,
    pub seed: Option<u64>,
    pub rate: Option<String>,
    pub model: Option<PathBuf>,
    pub decoder: Option<String>,
    pub report: Option<PathBuf>,
    pub record: Option<PathBuf>,
    pub record_topics: Option<String>,
    /// Every service's wake strategy (the file's exceptions then do not apply).
    pub wake: Option<Wake>,
    pub wake_lead_us: Option<u64>,
    pub realtime: Option<bool>,
    /// Start the viewer (`--view`), and where it listens.
    pub view: Option<bool>,
    pub view_ws: Option<String>,
    pub view_http: Option<String>,
    /// Run the pipeline's first half and send the tracks to another host (`--forward track`).
    pub forward: Option<String>,
    /// The bridge's zenoh arguments (`--net-listen`, `--net-connect`, `--net-run`), as given;
    /// with `host`, they replace the host's own.
    pub net_args: Vec<String>,
    /// Run this host's share of the placement in `[hosts]` (`--host NAME`).
    pub host: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Value(#[from] OutOfRange),
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error("{name}: {message}")]
    Invalid { name: String, message: String },
    #[error(transparent)]
    Placement(#[from] PlacementError),
    #[error("model {0} not found (models/make-default.sh makes the default)")]
    NoModel(PathBuf),
}

/// `--seconds`: 0 runs until Ctrl-C; nothing runs longer than a year.
pub const RUN_SECONDS: Range = Range::non_negative(YEAR_S, "s");

/// The whole run, decided before anything starts.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// In start order: downstream first, the source last.
    pub services: Vec<ServiceSpec>,
    pub source: Source,
    pub rate: Rate,
    pub seconds: f64,
    pub model: PathBuf,
    pub decoder: String,
    pub report: Option<PathBuf>,
    pub record: Option<PathBuf>,
    pub supervision: Supervision,
    /// The run's scratch directory (the ledger, iceoryx2's files).
    pub run_dir: PathBuf,
    /// Whether the services were asked to run under SCHED_FIFO.
    pub realtime: bool,
}

/// The flag's value if given, else the file's, with the name to blame if it is wrong.
fn pick<T>(flag: Option<T>, file: T, flag_name: &str, key: &str) -> (T, String) {
    match flag {
        Some(v) => (v, flag_name.to_string()),
        None => (file, key.to_string()),
    }
}

impl RunPlan {
    pub fn new(file: FileConfig, over: Overrides, run_dir: PathBuf) -> Result<Self, PlanError> {
        let over = on_host(&file, over)?;
        let run = file.run;
        let supervision = file.supervise.check()?;
        let (seconds, name) = pick(over.seconds, run.seconds, "--seconds", "run.seconds");
        let seconds = RUN_SECONDS.check(&name, seconds)?;
        let (world, _) = pick(over.world, run.world, "--world", "run.world");
        let (spec, _) = pick(over.source, run.source, "--source", "run.source");
        let source = resolve(&spec, &world)?;
        let (rate_text, name) = pick(over.rate, run.rate, "--rate", "run.rate");
        let rate: Rate = rate_text
            .parse()
            .map_err(|message| PlanError::Invalid { name, message })?;
        let (model, _) = pick(over.model, run.model, "--model", "run.model");
        if !model.is_file() {
            return Err(PlanError::NoModel(model));
        }
        let (decoder, name) = pick(over.decoder, run.decoder, "--decoder", "run.decoder");
        seeker_crf::decode::live_lag(&decoder)
            .map_err(|message| PlanError::Invalid { name, message })?;
        let non_empty = |s: String| (!s.is_empty()).then(|| PathBuf::from(s));
        let report = over.report.or_else(|| non_empty(run.report));
        let record = over.record.or_else(|| non_empty(run.record));
        let topics = over.record_topics.unwrap_or(run.record_topics);
        let seed = over.seed.unwrap_or(run.seed);

        let give_up = supervision.upstream_give_up_s.to_string();
        let stage = |name: &'static str, stage: Stage, mut args: Vec<String>| {
            args.extend(["--give-up-s".to_string(), give_up.clone()]);
            ServiceSpec {
                name,
                args,
                role: Role::Stage(stage),
            }
        };
        let model_arg = model.display().to_string();
        let forward = match over.forward.as_deref() {
            None => false,
            Some("track") => true,
            Some(other) => {
                return Err(PlanError::Invalid {
                    name: "--forward".into(),
                    message: format!("the pipeline crosses hosts at \"track\", found {other:?}"),
                });
            }
        };
        if forward && source == Source::Bridge {
            return Err(PlanError::Invalid {
                name: "--forward".into(),
                message: "a host that takes its tracks from a bridge has none to forward".into(),
            });
        }
        let bridge = |direction: &str| {
            let mut args = vec![direction.to_string()];
            args.extend(over.net_args.iter().cloned());
            args.extend(["--give-up-s".to_string(), give_up.clone()]);
            args
        };
        let mut services = if forward {
            let mut args = bridge("send");
            args.extend([
                "--ledger".to_string(),
                forward_ledger_path(&run_dir).display().to_string(),
            ]);
            vec![ServiceSpec {
                name: BRIDGE,
                args,
                role: Role::Forward,
            }]
        } else {
            vec![
                stage(
                    CLASSIFIER,
                    Stage::Classifier,
                    vec![
                        "--model".into(),
                        model_arg.clone(),
                        "--decoder".into(),
                        decoder.clone(),
                        "--ledger".into(),
                        ledger_path(&run_dir).display().to_string(),
                    ],
                ),
                stage(
                    "feature-server",
                    Stage::Features,
                    vec!["--model".into(), model_arg],
                ),
            ]
        };
        match &source {
            Source::Live { world } => services.push(stage(
                "ekf-tracker",
                Stage::Tracker,
                vec![
                    "--tracker".into(),
                    if world == "sim" { "truth" } else { "ekf" }.into(),
                ],
            )),
            Source::ReplayVision { .. } => {
                let mut args = Vec::new();
                if let Some((l, w)) = replay_field(&source) {
                    args.extend(["--ssl-field".to_string(), format!("{l}x{w}")]);
                }
                services.push(stage("ekf-tracker", Stage::Tracker, args));
            }
            Source::ReplayTracks { .. } | Source::Bridge => {}
        }
        let view = file.view;
        if over.view.unwrap_or(view.enabled) {
            if forward {
                return Err(PlanError::Invalid {
                    name: "--view".into(),
                    message: "a host that forwards its tracks labels none: start the viewer on \
                              the host that runs the classifier"
                        .into(),
                });
            }
            if rate == Rate::Max {
                return Err(PlanError::Invalid {
                    name: "--view".into(),
                    message: "the viewer watches runs at 60 Hz; at --rate max every subscriber \
                              holds up the publishers (drop --view, or --rate 60)"
                        .into(),
                });
            }
            let address = |flag: Option<String>, file: String, flag_name: &str, key: &str| {
                let (text, name) = pick(flag, file, flag_name, key);
                text.parse::<std::net::SocketAddr>()
                    .map(|_| text.clone())
                    .map_err(|_| PlanError::Invalid {
                        name,
                        message: format!(
                            "expected an address HOST:PORT (e.g. 127.0.0.1:8080), found {text:?}"
                        ),
                    })
            };
            let mut args = vec![
                "--ws".to_string(),
                address(over.view_ws, view.ws, "--view-ws", "view.ws")?,
                "--http".to_string(),
                address(over.view_http, view.http, "--view-http", "view.http")?,
                "--give-up-s".into(),
                give_up.clone(),
            ];
            if let Some((l, w)) = replay_field(&source) {
                args.extend(["--field-mm".to_string(), format!("{l}x{w}")]);
            }
            services.push(ServiceSpec {
                name: VIEWER,
                args,
                role: Role::Viewer,
            });
        }
        if let Some(out) = &record {
            services.push(ServiceSpec {
                name: RECORDER,
                args: vec![
                    "--topics".into(),
                    topics,
                    "--out".into(),
                    out.display().to_string(),
                    "--give-up-s".into(),
                    give_up.clone(),
                ],
                role: Role::Recorder,
            });
        }
        services.push(match &source {
            Source::Live { world } => {
                let hz = match rate {
                    Rate::Hz(hz) => hz,
                    Rate::Max => 60.0,
                };
                ServiceSpec {
                    name: "vision-sim",
                    args: vec![
                        "--world".into(),
                        world.clone(),
                        "--seed".into(),
                        seed.to_string(),
                        "--frames".into(),
                        ((seconds * hz).round() as u64).to_string(),
                        "--rate".into(),
                        rate.name(),
                    ],
                    role: Role::Source,
                }
            }
            Source::Bridge => ServiceSpec {
                name: BRIDGE,
                args: bridge("receive"),
                role: Role::Source,
            },
            Source::ReplayVision { file, .. } | Source::ReplayTracks { file } => {
                let pace = match rate {
                    Rate::Max => "max".to_string(),
                    Rate::Hz(60.0) => "recorded".to_string(),
                    Rate::Hz(hz) => format!("{hz}"),
                };
                let mut args = vec![
                    "--file".into(),
                    file.display().to_string(),
                    "--rate".into(),
                    pace,
                ];
                if matches!(source, Source::ReplayTracks { .. }) {
                    args.push("--tracks".into());
                }
                ServiceSpec {
                    name: "replay",
                    args,
                    role: Role::Source,
                }
            }
        });
        let (lead, name) = pick(
            over.wake_lead_us,
            file.latency.lead_us,
            "--wake-lead-us",
            "latency.lead_us",
        );
        LEAD_US.check(&name, lead as f64)?;
        let latency = LatencyConfig {
            lead_us: lead,
            // At maximum rate every service is busy all the time: under SCHED_FIFO they would
            // starve the machine, and there is no deadline to meet.
            realtime: over.realtime.unwrap_or(file.latency.realtime) && rate != Rate::Max,
            ..file.latency
        };
        apply_latency(&mut services, &latency, over.wake)?;
        Ok(Self {
            services,
            source,
            rate,
            seconds,
            model,
            decoder,
            report,
            record,
            supervision,
            run_dir,
            realtime: latency.realtime,
        })
    }

    pub fn ledger(&self) -> PathBuf {
        ledger_path(&self.run_dir)
    }

    /// The forwarding bridge's ledger of frames sent, on a host that forwards its tracks.
    pub fn forward_ledger(&self) -> Option<PathBuf> {
        self.services
            .iter()
            .any(|s| s.role == Role::Forward)
            .then(|| forward_ledger_path(&self.run_dir))
    }
}

/// The overrides with host `over.host`'s share of `[hosts]` applied: the sending host forwards
/// its tracks, the receiving host's source is its bridge, and the bridge gets the host's
/// endpoints (the command line's `--net-*` replace them one by one).
fn on_host(file: &FileConfig, mut over: Overrides) -> Result<Overrides, PlanError> {
    let Some(host) = over.host.clone() else {
        return Ok(over);
    };
    let placement = place(&file.hosts, &file.net, &host)?;
    let placed_by = |flag: &str, found: &str| PlanError::Invalid {
        name: flag.into(),
        message: format!(
            "host {host:?} takes its share from [hosts.{host}], which decides it; found {flag} \
             {found:?}"
        ),
    };
    match placement.share {
        Share::Whole => {}
        Share::Sends => {
            if let Some(f) = &over.forward {
                return Err(placed_by("--forward", f));
            }
            over.forward = Some("track".into());
        }
        Share::Receives => {
            if let Some(s) = &over.source {
                return Err(placed_by("--source", s));
            }
            over.source = Some("bridge:track".into());
        }
    }
    let given: Vec<&String> = over.net_args.iter().step_by(2).collect();
    let mut net_args: Vec<String> = placement
        .net_args
        .chunks(2)
        .filter(|pair| !given.contains(&&pair[0]))
        .flatten()
        .cloned()
        .collect();
    net_args.extend(over.net_args);
    over.net_args = net_args;
    Ok(over)
}

/// Gives every service its wake settings and, for a real-time run, its SCHED_FIFO priority:
/// the classifier `latency.priority`, each service upstream of it one higher, the source
/// highest. A predictive stage spins while it waits; with its upstream at a higher priority,
/// the stage holding the frame always preempts the stages spinning for it, and never the other
/// way round (`seeker_service::realtime`). The recorder blocks at the normal priority: it is a
/// sink, and nothing waits for it.
/// The services of a host that takes its tracks from a bridge: the bridge, the feature server
/// and the classifier.
pub const RECEIVING_HOST_SERVICES: u32 = 3;

fn apply_latency(
    services: &mut [ServiceSpec],
    latency: &LatencyConfig,
    wake_for_all: Option<Wake>,
) -> Result<(), PlanError> {
    for name in latency.wake_by_service.keys() {
        if !services.iter().any(|s| s.name == name) {
            let known: Vec<_> = services.iter().map(|s| s.name).collect();
            return Err(PlanError::Invalid {
                name: "latency.wake_by_service".into(),
                message: format!("no service {name:?} in this run; its services are {known:?}"),
            });
        }
    }
    if latency.realtime
        && services.iter().any(|s| {
            !s.role.is_sink()
                && wake_for_all
                    .or_else(|| latency.wake_by_service.get(s.name).copied())
                    .unwrap_or(latency.wake)
                    == Wake::Spin
        })
    {
        return Err(PlanError::Invalid {
            name: "--wake spin".into(),
            message: "spinning under SCHED_FIFO starves every process of normal priority, the \
                      supervisor's too: add --no-realtime (or latency.realtime = false)"
                .into(),
        });
    }
    // Start order is downstream first: the classifier, then each stage's upstream in turn. A
    // host that forwards its tracks is upstream of the other host's bridge, feature server and
    // classifier, so its ranks start above theirs: the chain's priorities then fall across
    // both hosts, and two hosts on one machine (the tests' namespaces) never have a spinning
    // stage of one hold the CPU the other's upstream needs. On two machines this changes
    // nothing.
    let mut rank = if services.iter().any(|s| s.role == Role::Forward) {
        RECEIVING_HOST_SERVICES
    } else {
        0
    };
    for spec in services.iter_mut() {
        let wake = match spec.role {
            Role::Recorder | Role::Viewer => Wake::Block,
            _ => wake_for_all
                .or_else(|| latency.wake_by_service.get(spec.name).copied())
                .unwrap_or(latency.wake),
        };
        spec.args.extend([
            "--wake".to_string(),
            wake.name().to_string(),
            "--wake-lead-us".to_string(),
            latency.lead_us.to_string(),
            "--spin-budget-us".to_string(),
            latency.spin_budget_us.to_string(),
        ]);
        if latency.realtime && !spec.role.is_sink() {
            let priority = u32::from(latency.priority) + rank;
            spec.args
                .extend(["--realtime-priority".to_string(), priority.to_string()]);
            rank += 1;
        }
    }
    Ok(())
}

/// The field a replayed vision file says it was recorded on (mm), where it says.
fn replay_field(source: &Source) -> Option<(f64, f64)> {
    match source {
        Source::ReplayVision {
            kind: VisionFile::SslLog { field_mm },
            ..
        } => Some(*field_mm),
        Source::ReplayVision {
            kind: VisionFile::Recording { field_mm },
            ..
        } => *field_mm,
        _ => None,
    }
}

fn ledger_path(run_dir: &Path) -> PathBuf {
    run_dir.join("labels.ledger")
}

fn forward_ledger_path(run_dir: &Path) -> PathBuf {
    run_dir.join("forwarded.ledger")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config;

    fn file() -> FileConfig {
        config::parse(
            include_str!("../../../deploy/pipeline.toml"),
            Path::new("pipeline.toml"),
        )
        .unwrap()
    }

    fn with_model(mut o: Overrides) -> Overrides {
        let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default.model");
        o.model = Some(model);
        o
    }

    fn plan(o: Overrides) -> Result<RunPlan, PlanError> {
        RunPlan::new(file(), with_model(o), PathBuf::from("/tmp/run"))
    }

    #[test]
    fn the_default_plan_starts_downstream_first_and_the_source_last() {
        let p = plan(Overrides::default()).unwrap();
        let names: Vec<_> = p.services.iter().map(|s| s.name).collect();
        assert_eq!(
            names,
            [
                "crf-classifier",
                "feature-server",
                "ekf-tracker",
                "vision-sim"
            ]
        );
        let source = &p.services[3].args;
        assert!(
            source.windows(2).any(|w| w == ["--frames", "3600"]),
            "{source:?}"
        );
        assert_eq!(p.services[3].role, Role::Source);
    }

    /// Every restart's command is the spec's own plus what the restart needs, however many
    /// restarts came before (it used to grow by an --epoch-ns per restart).
    #[test]
    fn restart_commands_are_built_from_the_spec_not_appended() {
        let p = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            ..Overrides::default()
        })
        .unwrap();
        let source = p.services.iter().find(|s| s.name == "vision-sim").unwrap();
        let resume = Resume {
            epoch_ns: Some(42),
            labelled_through: Some(7),
        };
        assert_eq!(source.command(0, resume), source.args);
        for n in 1..5 {
            let cmd = source.command(n, resume);
            assert_eq!(cmd.iter().filter(|a| *a == "--epoch-ns").count(), 1);
            assert_eq!(cmd[..source.args.len()], source.args[..]);
            assert_eq!(cmd.last().unwrap(), "42");
        }
        let recorder = p.services.iter().find(|s| s.name == RECORDER).unwrap();
        assert_eq!(
            recorder.command(3, resume)[recorder.args.len()..],
            ["--segment", "3"]
        );
        let classifier = &p.services[0];
        assert_eq!(classifier.command(2, resume), classifier.args);
    }

    /// One row per class of bad value of each checked flag; the error names the flag.
    #[test]
    fn bad_flags_are_refused_by_name() {
        let seconds = |v: f64| Overrides {
            seconds: Some(v),
            ..Overrides::default()
        };
        for v in [f64::NAN, f64::INFINITY, -1.0, 1e300] {
            let e = plan(seconds(v)).unwrap_err().to_string();
            assert!(e.contains("--seconds") && e.contains("[0, "), "{v}: {e}");
        }
        assert!(plan(seconds(0.0)).is_ok(), "0 runs until Ctrl-C");
        for rate in ["0", "-60", "nan", "inf", "1e9", "fast"] {
            let e = plan(Overrides {
                rate: Some(rate.into()),
                ..Overrides::default()
            })
            .unwrap_err()
            .to_string();
            assert!(e.contains("--rate"), "{rate}: {e}");
        }
        for decoder in ["lag:601", "lag:-1", "viterbi", "lag:x"] {
            let e = plan(Overrides {
                decoder: Some(decoder.into()),
                ..Overrides::default()
            })
            .unwrap_err()
            .to_string();
            assert!(e.contains("--decoder"), "{decoder}: {e}");
        }
        let e = plan(Overrides {
            world: Some("lab".into()),
            ..Overrides::default()
        })
        .unwrap_err();
        assert!(matches!(e, PlanError::Source(SourceError::BadWorld(_))));
    }

    fn view(over: Overrides) -> Result<RunPlan, PlanError> {
        plan(Overrides {
            view: Some(true),
            ..over
        })
    }

    /// The viewer starts before the source, on the addresses given, blocking without a
    /// priority like the recorder; it is refused where it would hold up a lossless run.
    #[test]
    fn the_viewer_watches_at_normal_priority_and_never_at_max_rate() {
        let p = view(Overrides {
            realtime: Some(true),
            view_http: Some("127.0.0.1:9090".into()),
            ..Overrides::default()
        })
        .unwrap();
        let names: Vec<_> = p.services.iter().map(|s| s.name).collect();
        let at = |n: &str| names.iter().position(|x| *x == n).unwrap();
        assert!(at(VIEWER) < at("vision-sim"), "{names:?}");
        let viewer = &p.services[at(VIEWER)];
        assert_eq!(viewer.role, Role::Viewer);
        assert_eq!(arg(viewer, "--http"), Some("127.0.0.1:9090"));
        assert_eq!(
            arg(viewer, "--ws"),
            Some("127.0.0.1:8765"),
            "the file's default"
        );
        assert_eq!(arg(viewer, "--wake"), Some("block"));
        assert_eq!(arg(viewer, "--realtime-priority"), None);
        assert!(
            plan(Overrides::default())
                .unwrap()
                .services
                .iter()
                .all(|s| s.name != VIEWER)
        );

        let e = view(Overrides {
            rate: Some("max".into()),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("--view") && e.contains("--rate max"), "{e}");
        for bad in ["8080", "localhost", "127.0.0.1:99999", ""] {
            let e = view(Overrides {
                view_ws: Some(bad.into()),
                ..Overrides::default()
            })
            .unwrap_err()
            .to_string();
            assert!(
                e.contains("--view-ws") && e.contains("HOST:PORT"),
                "{bad}: {e}"
            );
        }
    }

    /// A split run: host A forwards its tracks through a bridge that ends its run; host B's
    /// source is a bridge, and it runs no tracker. Both bridges get the zenoh arguments.
    #[test]
    fn a_split_run_puts_a_bridge_at_each_end() {
        let net = vec!["--net-run".to_string(), "lab".to_string()];
        let a = plan(Overrides {
            forward: Some("track".into()),
            net_args: net.clone(),
            ..Overrides::default()
        })
        .unwrap();
        let names: Vec<_> = a.services.iter().map(|s| s.name).collect();
        assert_eq!(names, [BRIDGE, "ekf-tracker", "vision-sim"]);
        assert!(a.services[0].ends_run());
        assert_eq!(a.services[0].args[0], "send");
        assert_eq!(arg(&a.services[0], "--net-run"), Some("lab"));
        let b = plan(Overrides {
            source: Some("bridge:track".into()),
            net_args: net,
            ..Overrides::default()
        })
        .unwrap();
        let names: Vec<_> = b.services.iter().map(|s| s.name).collect();
        assert_eq!(names, ["crf-classifier", "feature-server", BRIDGE]);
        let source = &b.services[2];
        assert_eq!(
            (source.role, source.args[0].as_str()),
            (Role::Source, "receive")
        );
        assert!(!source.ends_run());

        for (over, flag) in [
            (
                Overrides {
                    forward: Some("labels".into()),
                    ..Overrides::default()
                },
                "--forward",
            ),
            (
                Overrides {
                    forward: Some("track".into()),
                    view: Some(true),
                    ..Overrides::default()
                },
                "--view",
            ),
            (
                Overrides {
                    forward: Some("track".into()),
                    source: Some("bridge:track".into()),
                    ..Overrides::default()
                },
                "--forward",
            ),
        ] {
            let e = plan(over).unwrap_err().to_string();
            assert!(e.starts_with(flag), "{flag}: {e}");
        }
    }

    /// The committed `[hosts]`: `--host` gives each host its half and its endpoints, and the
    /// command line's endpoints replace the file's.
    #[test]
    fn the_committed_hosts_split_the_run_at_the_tracks() {
        let on = |host: &str, net_args: &[&str]| Overrides {
            host: Some(host.into()),
            net_args: net_args.iter().map(|s| s.to_string()).collect(),
            ..Overrides::default()
        };
        let a = plan(on("vision-pc", &[])).unwrap();
        let names: Vec<_> = a.services.iter().map(|s| s.name).collect();
        assert_eq!(names, [BRIDGE, "ekf-tracker", "vision-sim"]);
        assert_eq!(a.services[0].args[0], "send");
        assert_eq!(
            arg(&a.services[0], "--net-connect"),
            Some("tcp/192.168.10.2:7447")
        );
        assert_eq!(arg(&a.services[0], "--net-run"), Some("seeker"));
        let b = plan(on("recognizer", &["--net-listen", "tcp/10.1.1.2:7447"])).unwrap();
        let names: Vec<_> = b.services.iter().map(|s| s.name).collect();
        assert_eq!(names, ["crf-classifier", "feature-server", BRIDGE]);
        assert_eq!(b.source, Source::Bridge);
        let bridge = &b.services[2];
        assert_eq!(arg(bridge, "--net-listen"), Some("tcp/10.1.1.2:7447"));
        assert_eq!(
            bridge.args.iter().filter(|a| *a == "--net-listen").count(),
            1,
            "{:?}",
            bridge.args
        );
        // The placement decides the share: a flag that would decide it too is refused.
        let e = plan(Overrides {
            source: Some("live".into()),
            ..on("recognizer", &[])
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("--source") && e.contains("[hosts.recognizer]"),
            "{e}"
        );
        let e = plan(Overrides {
            forward: Some("track".into()),
            ..on("vision-pc", &[])
        })
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("--forward"), "{e}");
        let e = plan(on("laptop", &[])).unwrap_err().to_string();
        assert!(e.contains("recognizer, vision-pc"), "{e}");
    }

    fn arg<'a>(spec: &'a ServiceSpec, flag: &str) -> Option<&'a str> {
        spec.args
            .windows(2)
            .find(|w| w[0] == flag)
            .map(|w| w[1].as_str())
    }

    /// Upstream above downstream: the source highest, the classifier lowest, each stage one
    /// below the stage it waits for; the recorder blocks without a priority.
    #[test]
    fn realtime_priorities_fall_along_the_chain() {
        let p = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            realtime: Some(true),
            ..Overrides::default()
        })
        .unwrap();
        let priority = |name: &str| {
            let spec = p.services.iter().find(|s| s.name == name).unwrap();
            arg(spec, "--realtime-priority").map(|v| v.parse::<u8>().unwrap())
        };
        let chain = [
            "vision-sim",
            "ekf-tracker",
            "feature-server",
            "crf-classifier",
        ];
        let priorities: Vec<_> = chain.iter().map(|n| priority(n).unwrap()).collect();
        assert_eq!(priorities, [53, 52, 51, 50]);
        assert_eq!(priority(RECORDER), None);
        // Split across hosts, the chain's priorities fall across both: the sending host's
        // source, tracker and bridge above the receiving host's bridge, features, classifier.
        let on = |host: &str| {
            plan(Overrides {
                host: Some(host.into()),
                realtime: Some(true),
                ..Overrides::default()
            })
            .unwrap()
            .services
            .iter()
            .map(|s| {
                arg(s, "--realtime-priority")
                    .unwrap()
                    .parse::<u8>()
                    .unwrap()
            })
            .collect::<Vec<_>>()
        };
        // In start order: downstream first.
        assert_eq!(on("vision-pc"), [53, 54, 55]);
        assert_eq!(on("recognizer"), [50, 51, 52]);
        let recorder = p.services.iter().find(|s| s.name == RECORDER).unwrap();
        assert_eq!(arg(recorder, "--wake"), Some("block"));
        // At maximum rate every service is busy all the time: never SCHED_FIFO.
        for over in [
            Overrides {
                realtime: Some(false),
                ..Overrides::default()
            },
            Overrides {
                realtime: Some(true),
                rate: Some("max".into()),
                ..Overrides::default()
            },
        ] {
            let p = plan(over).unwrap();
            assert!(!p.realtime);
            assert!(
                p.services
                    .iter()
                    .all(|s| arg(s, "--realtime-priority").is_none())
            );
        }
    }

    #[test]
    fn the_wake_flag_overrides_every_service_and_the_file_names_only_real_ones() {
        let spin = Overrides {
            wake: Some(Wake::Spin),
            wake_lead_us: Some(150),
            ..Overrides::default()
        };
        let e = plan(spin.clone()).unwrap_err().to_string();
        assert!(e.contains("--no-realtime"), "spin under SCHED_FIFO: {e}");
        let p = plan(Overrides {
            realtime: Some(false),
            ..spin
        })
        .unwrap();
        for s in &p.services {
            assert_eq!(arg(s, "--wake"), Some("spin"), "{}", s.name);
            assert_eq!(arg(s, "--wake-lead-us"), Some("150"));
        }
        let mut f = file();
        f.latency.wake_by_service = [("crf-classifier".to_string(), Wake::Block)].into();
        let p = RunPlan::new(f.clone(), with_model(Overrides::default()), "/tmp/r".into()).unwrap();
        assert_eq!(arg(&p.services[0], "--wake"), Some("block"));
        assert_eq!(arg(&p.services[1], "--wake"), Some("auto"));
        f.latency.wake_by_service = [("classifier".to_string(), Wake::Block)].into();
        let e = RunPlan::new(f, with_model(Overrides::default()), "/tmp/r".into())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("wake_by_service") && e.contains("crf-classifier"),
            "{e}"
        );
        let e = plan(Overrides {
            wake_lead_us: Some(20_000),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("--wake-lead-us"), "{e}");
    }

    #[test]
    fn a_real_log_replay_tunes_the_tracker_to_its_field() {
        let log = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
        let p = plan(Overrides {
            source: Some(format!("replay:{}", log.display())),
            ..Overrides::default()
        })
        .unwrap();
        let tracker = p.services.iter().find(|s| s.name == "ekf-tracker").unwrap();
        assert!(
            tracker
                .args
                .windows(2)
                .any(|w| w == ["--ssl-field", "12040x9020"])
        );
        assert_eq!(p.services.last().unwrap().name, "replay");
    }
}
