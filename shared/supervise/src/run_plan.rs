//! The run plan, in two steps: [`RunSettings::resolve`] reads the config file and the command
//! line into typed settings, every value checked; [`RunPlan::lay_out`] turns them into the
//! run's services, in start order, each with its [`Launch`]. A restart's launch is built from
//! the first start's ([`Launch::incarnation`]); nothing is ever appended to it.

use seeker_features::agent_catalog::AgentCatalog;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use seeker_frames::{Frame, FrameRate, TrackFrame};
use seeker_process::SendingRate;
use seeker_process::bounds::{OutOfRange, Range, YEAR_S};
use seeker_process::wake::{Wake, WakeArgs};
use seeker_protocol::settings::{
    BridgeSettings, ClassifierSettings, Direction, FeatureSettings, FeedKind, FieldMm, NetArgs,
    PAPER_ROBOTS, Pace, RecorderSettings, ReplaySettings, SimSettings, SourceStart,
    SslReceiveSettings, Topic, Topics, TrackerSettings, Upstream, ViewerSettings, WebOrigin,
};
pub use seeker_protocol::settings::{Launch, Resume};
use seeker_protocol::{Role, ServiceKind, Settings};

use crate::config::{FileConfig, LEAD_US, LatencyConfig, Supervision};
use crate::hosts::{PlacementError, Share, place};
use crate::source::{
    DEFAULT_SSL_FIELD_MM, SOCCER, SOCCER_VISION, Source, SourceError, VisionFile, is_soccer,
    resolve,
};

mod run_settings;
use run_settings::invalid;
pub use run_settings::{
    RunSettings, SOCCER_MODEL, SOCCER_ROBOTS, ViewAddresses, frame_rate, realtime_allowed,
    source_rate,
};

/// The command line's overrides of the config file (`None`: the file's value).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub seconds: Option<f64>,
    pub source: Option<String>,
    pub world: Option<String>,
    pub robots: Option<usize>,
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
    /// The bridge's zenoh endpoints and run name; with `host`, each given replaces the host's.
    pub net: NetOverrides,
    /// Run this host's share of the placement in `[hosts]` (`--host NAME`).
    pub host: Option<String>,
}

/// `--net-listen`, `--net-connect`, `--net-run`, `--net-plain`, where given.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NetOverrides {
    pub listen: Option<Vec<String>>,
    pub connect: Option<Vec<String>>,
    pub run: Option<String>,
    /// Plain TCP chosen on the command line (the config's certificates are then left out).
    pub plain: bool,
}

impl NetOverrides {
    /// These over `base`, one by one.
    fn over(self, base: NetArgs) -> NetArgs {
        let plain = self.plain || base.net_plain;
        let unless_plain = |path: Option<PathBuf>| if plain { None } else { path };
        NetArgs {
            net_listen: self.listen.unwrap_or(base.net_listen),
            net_connect: self.connect.unwrap_or(base.net_connect),
            net_run: self.run.unwrap_or(base.net_run),
            net_tls_ca: unless_plain(base.net_tls_ca),
            net_tls_certificate: unless_plain(base.net_tls_certificate),
            net_tls_key: unless_plain(base.net_tls_key),
            net_plain: plain,
        }
    }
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

/// The services of a host that takes its tracks from a bridge: the bridge, the feature server
/// and the classifier.
pub const RECEIVING_HOST_SERVICES: u32 = 3;

/// The task of the model at `path`, for the viewer: what its labels stand for. A file that is
/// no model is the classifier's to refuse, by name; the view then shows the tag game's.
pub(crate) fn model_task(path: &Path) -> AgentCatalog {
    match seeker_crf::file::load(path) {
        Ok(seeker_crf::Recognizer::Agent(m)) => m.catalog(),
        _ => AgentCatalog::Tag,
    }
}

/// The classes of the activity model at `path`, in class order, for the viewer; none for a
/// model of one role (or a file the classifier will refuse).
pub(crate) fn activity_classes(path: &Path) -> Vec<String> {
    seeker_crf::file::load_activity(path)
        .map(|(file, _)| file.classes)
        .unwrap_or_default()
}

/// The whole run, decided before anything starts.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// In start order: downstream first, the source last.
    pub services: Vec<Launch>,
    /// What the run is, as resolved.
    pub run: RunSettings,
    /// The run's scratch directory (the ledger, iceoryx2's files).
    pub run_dir: PathBuf,
}

impl RunPlan {
    pub fn new(file: FileConfig, over: Overrides, run_dir: PathBuf) -> Result<Self, PlanError> {
        Self::lay_out(RunSettings::resolve(file, over)?, run_dir)
    }

    /// The run's services, with their settings, in start order.
    pub fn lay_out(run: RunSettings, run_dir: PathBuf) -> Result<Self, PlanError> {
        let upstream = Upstream {
            give_up_s: run.supervision.upstream_give_up_s,
        };
        let mut services = Vec::new();
        let field = replay_field(&run.source).or_else(|| live_field(&run));
        if run.forward {
            services.push(Settings::Bridge(BridgeSettings {
                direction: Direction::Send,
                net: run.net.clone(),
                topic: TrackFrame::TOPIC.into(),
                upstream,
                ledger: Some(forward_ledger_path(&run_dir)),
                ledger_segment: run.supervision.ledger_segment,
            }));
        } else {
            services.push(Settings::Classifier(ClassifierSettings {
                model: run.model.clone(),
                decoder: run.decoder.clone(),
                report: None,
                ledger: Some(ledger_path(&run_dir)),
                ledger_segment: run.supervision.ledger_segment,
                frame_rate: run.frame_rate,
                upstream,
            }));
            services.push(Settings::Features(FeatureSettings {
                model: run.model.clone(),
                // An activity model reads the goals and lines of the field the game is on.
                field_mm: field.filter(|_| run.activity_model),
                upstream,
            }));
        }
        let ssl_field = replay_field(&run.source);
        let tracker = |tracker: &str, ssl_field| {
            Settings::Tracker(TrackerSettings {
                tracker: tracker.into(),
                ssl_field,
                robots: run.robots,
                upstream,
            })
        };
        match &run.source {
            // The soccer world's source publishes its true tracks itself, or its cameras' frames
            // for the soccer tracker (both teams in fixed slots, the ball filter).
            Source::Live { world } if world == SOCCER => {}
            Source::Live { world } if world == SOCCER_VISION => {
                services.push(tracker("soccer", None))
            }
            Source::Live { world } => {
                services.push(tracker(if world == "sim" { "truth" } else { "ekf" }, None))
            }
            Source::ReplayVision { .. } => services.push(tracker("ekf", ssl_field)),
            Source::Feed(feed) if feed.kind == FeedKind::Vision => {
                services.push(tracker("ekf", ssl_field))
            }
            Source::ReplayTracks { .. } | Source::Bridge | Source::Feed(_) => {}
        }
        if let Some(view) = &run.view {
            services.push(Settings::Viewer(ViewerSettings {
                ws: view.ws,
                http: view.http,
                allow_origin: view.allowed_origins.clone(),
                field_mm: field,
                frame_rate: run.frame_rate,
                task: model_task(&run.model),
                activity_class: activity_classes(&run.model),
                // The live soccer world publishes every robot's true activity beside its tracks.
                activity_truth: run.activity_model
                    && matches!(&run.source, Source::Live { world } if is_soccer(world)),
                referee: matches!(run.source, Source::Feed(_)),
                upstream,
            }));
        }
        if let Some(out) = &run.record {
            services.push(Settings::Recorder(RecorderSettings {
                topics: run.record_topics.clone(),
                out: out.clone(),
                segment: 0,
                upstream,
            }));
        }
        services.push(match &run.source {
            Source::Live { world } => Settings::VisionSim(SimSettings {
                world: world.clone(),
                robots: run.robots,
                seed: run.seed,
                frames: run.frame_rate.frames_in(run.seconds),
                rate: source_rate(run.pace, run.frame_rate),
                start: SourceStart::default(),
            }),
            Source::Bridge => Settings::Bridge(BridgeSettings {
                direction: Direction::Receive,
                net: run.net.clone(),
                topic: TrackFrame::TOPIC.into(),
                upstream,
                ledger: None,
                ledger_segment: run.supervision.ledger_segment,
            }),
            Source::Feed(feed) => Settings::SslReceive(SslReceiveSettings {
                feed: feed.kind,
                group: feed.endpoint.group,
                interface: feed.endpoint.interface.clone(),
                tracker_source: feed.tracker_source.clone(),
                // The game controller is on every league network: its messages go beside.
                referee: Some(seeker_feed::REFEREE),
                reorder: 0,
                seconds: run.seconds,
                robots: run.robots,
                wait_subscribers: 1,
                from_seq: 0,
            }),
            Source::ReplayVision { file, .. } | Source::ReplayTracks { file, .. } => {
                Settings::Replay(ReplaySettings {
                    file: file.clone(),
                    rate: run.pace,
                    tracks: matches!(run.source, Source::ReplayTracks { .. }),
                    start: SourceStart::default(),
                    from_seq: 0,
                })
            }
        });
        // Downstream first, so that no frame is published before its reader exists.
        services.sort_by_key(|s| s.kind().start_rank());
        let services = with_wake(services, &run.latency, run.wake_for_all)?;
        Ok(Self {
            services,
            run,
            run_dir,
        })
    }

    pub fn ledger(&self) -> PathBuf {
        ledger_path(&self.run_dir)
    }

    /// The forwarding bridge's ledger of frames sent, on a host that forwards its tracks.
    pub fn forward_ledger(&self) -> Option<PathBuf> {
        self.services
            .iter()
            .any(|s| s.kind().role() == Role::Forward)
            .then(|| forward_ledger_path(&self.run_dir))
    }

    /// The service of `kind` in this run.
    pub fn service(&self, kind: ServiceKind) -> Option<&Launch> {
        self.services.iter().find(|s| s.kind() == kind)
    }
}

/// The overrides with host `over.host`'s share of `[hosts]` applied: the sending host forwards
/// its tracks, the receiving host's source is its bridge; and where the host's bridge meets the
/// other host's, as placed.
fn on_host(
    file: &FileConfig,
    mut over: Overrides,
) -> Result<(Overrides, Option<NetArgs>), PlanError> {
    let Some(host) = over.host.clone() else {
        return Ok((over, None));
    };
    let placement = place(&file.hosts, &file.net, &host)?;
    let placed_by = |flag: &str, found: &str| {
        invalid(
            flag,
            format!(
                "host {host:?} takes its share from [hosts.{host}], which decides it; found \
                 {flag} {found:?}"
            ),
        )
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
    Ok((over, placement.net))
}

/// Gives every service its wake settings and, for a real-time run, its SCHED_FIFO priority:
/// the classifier `latency.priority`, each service upstream of it one higher, the source
/// highest. A predictive stage spins while it waits; with its upstream at a higher priority,
/// the stage holding the frame always preempts the stages spinning for it, and never the other
/// way round (`seeker_process::realtime`). The recorder and the viewer block at the normal
/// priority: they are sinks, and nothing waits for them.
fn with_wake(
    services: Vec<Settings>,
    latency: &LatencyConfig,
    wake_for_all: Option<Wake>,
) -> Result<Vec<Launch>, PlanError> {
    for name in latency.wake_by_service.keys() {
        if !services.iter().any(|s| s.kind().binary() == name) {
            let known: Vec<_> = services.iter().map(|s| s.kind().binary()).collect();
            return Err(invalid(
                "latency.wake_by_service",
                format!("no service {name:?} in this run; its services are {known:?}"),
            ));
        }
    }
    let wake_of = |kind: ServiceKind| {
        if kind.role().is_sink() {
            Wake::Block
        } else {
            wake_for_all
                .or_else(|| latency.wake_by_service.get(kind.binary()).copied())
                .unwrap_or(latency.wake)
        }
    };
    if latency.realtime && services.iter().any(|s| wake_of(s.kind()) == Wake::Spin) {
        return Err(invalid(
            "--wake spin",
            "spinning under SCHED_FIFO starves every process of normal priority, the \
             supervisor's too: add --no-realtime (or latency.realtime = false)",
        ));
    }
    // Start order is downstream first: the classifier, then each stage's upstream in turn. A
    // host that forwards its tracks is upstream of the other host's bridge, feature server and
    // classifier, so its ranks start above theirs: the chain's priorities then fall across
    // both hosts, and two hosts on one machine (the tests' namespaces) never have a spinning
    // stage of one hold the CPU the other's upstream needs. On two machines this changes
    // nothing.
    let mut rank = if services.iter().any(|s| s.kind().role() == Role::Forward) {
        RECEIVING_HOST_SERVICES
    } else {
        0
    };
    Ok(services
        .into_iter()
        .map(|settings| {
            let kind = settings.kind();
            let realtime_priority = (latency.realtime && !kind.role().is_sink()).then(|| {
                let priority = u32::from(latency.priority) + rank;
                rank += 1;
                u8::try_from(priority).expect("latency.priority leaves room above it")
            });
            Launch {
                wake: WakeArgs {
                    wake: wake_of(kind),
                    wake_lead_us: latency.lead_us,
                    spin_budget_us: latency.spin_budget_us,
                    realtime_priority,
                    no_rehearsal: !latency.rehearse,
                },
                settings,
            }
        })
        .collect())
}

/// The field a replayed file says it was recorded on (mm), where it says.
fn replay_field(source: &Source) -> Option<FieldMm> {
    let (length_mm, width_mm) = match source {
        Source::ReplayVision {
            kind: VisionFile::SslLog { field_mm },
            ..
        } => *field_mm,
        Source::ReplayVision {
            kind:
                VisionFile::Recording {
                    field_mm: Some(field_mm),
                    ..
                },
            ..
        }
        | Source::ReplayTracks {
            field_mm: Some(field_mm),
            ..
        } => *field_mm,
        // ssl-vision's geometry, where it was heard; a tracker says no field.
        Source::Feed(feed) => feed.heard.field_mm.unwrap_or(DEFAULT_SSL_FIELD_MM),
        _ => return None,
    };
    Some(FieldMm {
        length_mm,
        width_mm,
    })
}

/// A live game's field, where it is not the paper's (more robots play on a larger one; the
/// soccer world on its division's).
fn live_field(run: &RunSettings) -> Option<FieldMm> {
    let Source::Live { world } = &run.source else {
        return None;
    };
    if is_soccer(world) {
        let cfg = seeker_soccerworld::SoccerConfig::for_robots(run.robots)?;
        return Some(FieldMm {
            length_mm: cfg.field.length_mm,
            width_mm: cfg.field.width_mm,
        });
    }
    if run.robots == PAPER_ROBOTS {
        return None;
    }
    let world = seeker_tagworld::WorldConfig::ideal().with_robots(run.robots);
    Some(FieldMm {
        length_mm: world.field_length_mm,
        width_mm: world.field_width_mm,
    })
}

fn ledger_path(run_dir: &Path) -> PathBuf {
    run_dir.join("labels")
}

fn forward_ledger_path(run_dir: &Path) -> PathBuf {
    run_dir.join("forwarded")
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

    fn kinds(p: &RunPlan) -> Vec<ServiceKind> {
        p.services.iter().map(Launch::kind).collect()
    }

    fn service(p: &RunPlan, kind: ServiceKind) -> &Launch {
        p.service(kind)
            .unwrap_or_else(|| panic!("no {kind} in {:?}", kinds(p)))
    }

    #[test]
    fn the_default_plan_starts_downstream_first_and_the_source_last() {
        let p = plan(Overrides::default()).unwrap();
        assert_eq!(
            kinds(&p),
            [
                ServiceKind::Classifier,
                ServiceKind::Features,
                ServiceKind::Tracker,
                ServiceKind::VisionSim,
            ]
        );
        let Settings::VisionSim(sim) = &p.services[3].settings else {
            panic!("{:?}", p.services[3]);
        };
        assert_eq!(sim.frames, 3600);
        assert_eq!(p.services[3].kind().role(), Role::Source);
    }

    /// Every restart's launch is the first start's plus what the restart needs, however many
    /// restarts came before (it used to grow by an --epoch-ns per restart).
    #[test]
    fn restart_launches_are_built_from_the_first_not_appended() {
        let p = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            ..Overrides::default()
        })
        .unwrap();
        let source = service(&p, ServiceKind::VisionSim);
        let resume = Resume {
            epoch_ns: Some(42),
            labelled_through: Some(7),
        };
        assert_eq!(&source.incarnation(0, resume), source);
        for n in 1..5 {
            let restart = source.incarnation(n, resume);
            let Settings::VisionSim(sim) = &restart.settings else {
                unreachable!()
            };
            assert_eq!(sim.start.epoch_ns, Some(42));
            let args = restart.to_args();
            assert_eq!(args.iter().filter(|a| *a == "--epoch-ns").count(), 1);
        }
        let recorder = service(&p, ServiceKind::Recorder);
        let Settings::Recorder(r) = recorder.incarnation(3, resume).settings else {
            unreachable!()
        };
        assert_eq!(r.segment, 3);
        let classifier = &p.services[0];
        assert_eq!(&classifier.incarnation(2, resume), classifier);
    }

    #[test]
    fn a_restarted_replay_at_maximum_rate_starts_after_the_last_label() {
        let recording = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
        let p = plan(Overrides {
            source: Some(format!("replay:{}", recording.display())),
            rate: Some("max".into()),
            ..Overrides::default()
        })
        .unwrap();
        let replay = service(&p, ServiceKind::Replay);
        let resume = Resume {
            epoch_ns: None,
            labelled_through: Some(99),
        };
        let Settings::Replay(r) = replay.incarnation(1, resume).settings else {
            unreachable!()
        };
        assert_eq!((r.from_seq, r.start.epoch_ns), (100, None));
        assert_eq!(r.rate, Pace::Rate(SendingRate::Max));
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

    /// `[view] allowed_origins` reach the viewer as its `--allow-origin`s; a bad one is refused
    /// by its key.
    #[test]
    fn the_viewers_other_origins_come_from_the_file_and_are_checked() {
        let mut f = file();
        f.view.allowed_origins = vec!["https://app.foxglove.dev".into()];
        let p = RunPlan::new(
            f.clone(),
            with_model(Overrides {
                view: Some(true),
                ..Overrides::default()
            }),
            PathBuf::from("/tmp/run"),
        )
        .unwrap();
        let viewer = service(&p, ServiceKind::Viewer);
        assert!(
            viewer
                .to_args()
                .windows(2)
                .any(|w| w == ["--allow-origin", "https://app.foxglove.dev"]),
            "{:?}",
            viewer.to_args()
        );
        f.view.allowed_origins = vec!["app.foxglove.dev".into()];
        let e = RunPlan::new(
            f,
            with_model(Overrides {
                view: Some(true),
                ..Overrides::default()
            }),
            PathBuf::from("/tmp/run"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("view.allowed_origins") && e.contains("\"app.foxglove.dev\""),
            "{e}"
        );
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
        let order = kinds(&p);
        let at = |k: ServiceKind| order.iter().position(|x| *x == k).unwrap();
        assert!(
            at(ServiceKind::Viewer) < at(ServiceKind::VisionSim),
            "{order:?}"
        );
        let viewer = service(&p, ServiceKind::Viewer);
        let Settings::Viewer(v) = &viewer.settings else {
            unreachable!()
        };
        assert_eq!(v.http, "127.0.0.1:9090".parse().unwrap());
        assert_eq!(
            v.ws,
            "127.0.0.1:8765".parse().unwrap(),
            "the file's default"
        );
        assert_eq!(viewer.wake.wake, Wake::Block);
        assert_eq!(viewer.wake.realtime_priority, None);
        assert_eq!(
            v.task,
            AgentCatalog::Tag,
            "the default model is the tag game's"
        );
        // A ball game's model: the viewer is told what its labels stand for.
        let team = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/real/team-skillcorner-p1.model");
        let p = RunPlan::new(
            file(),
            Overrides {
                model: Some(team),
                view: Some(true),
                ..Overrides::default()
            },
            PathBuf::from("/tmp/run"),
        )
        .unwrap();
        let Settings::Viewer(v) = &service(&p, ServiceKind::Viewer).settings else {
            unreachable!()
        };
        assert_eq!(v.task, AgentCatalog::Team);
        assert!(
            Settings::Viewer(v.clone())
                .to_args()
                .windows(2)
                .any(|w| w == ["--task", "team"]),
            "{:?}",
            Settings::Viewer(v.clone()).to_args()
        );
        assert!(
            plan(Overrides::default())
                .unwrap()
                .service(ServiceKind::Viewer)
                .is_none()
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

    fn net_of(launch: &Launch) -> &NetArgs {
        match &launch.settings {
            Settings::Bridge(b) => &b.net,
            other => panic!("not a bridge: {other:?}"),
        }
    }

    /// A split run: host A forwards its tracks through a bridge that ends its run; host B's
    /// source is a bridge, and it runs no tracker. Both bridges get the zenoh arguments.
    #[test]
    fn a_split_run_puts_a_bridge_at_each_end() {
        let net = NetOverrides {
            run: Some("lab".into()),
            connect: Some(vec!["tcp/10.0.0.2:7447".into()]),
            plain: true,
            ..NetOverrides::default()
        };
        // The committed [net]'s certificates are each host's: without --host, the plan cannot
        // say whose, and says so.
        let e = plan(Overrides {
            forward: Some("track".into()),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("{host}") && e.contains("--host"), "{e}");
        let a = plan(Overrides {
            forward: Some("track".into()),
            net: net.clone(),
            ..Overrides::default()
        })
        .unwrap();
        assert_eq!(
            kinds(&a),
            [
                ServiceKind::BridgeSend,
                ServiceKind::Tracker,
                ServiceKind::VisionSim
            ]
        );
        assert!(a.services[0].kind().ends_run());
        assert_eq!(a.services[0].to_args()[0], "send");
        assert_eq!(net_of(&a.services[0]).net_run, "lab");
        let b = plan(Overrides {
            source: Some("bridge:track".into()),
            net,
            ..Overrides::default()
        })
        .unwrap();
        assert_eq!(
            kinds(&b),
            [
                ServiceKind::Classifier,
                ServiceKind::Features,
                ServiceKind::BridgeReceive
            ]
        );
        let source = &b.services[2];
        assert_eq!(source.kind().role(), Role::Source);
        assert_eq!(source.to_args()[0], "receive");
        assert!(!source.kind().ends_run());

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
        let on = |host: &str, net: NetOverrides| Overrides {
            host: Some(host.into()),
            net,
            ..Overrides::default()
        };
        let a = plan(on("vision-pc", NetOverrides::default())).unwrap();
        assert_eq!(
            kinds(&a),
            [
                ServiceKind::BridgeSend,
                ServiceKind::Tracker,
                ServiceKind::VisionSim
            ]
        );
        let a_net = net_of(&a.services[0]);
        assert_eq!(a_net.net_connect, ["tls/192.168.10.2:7447"]);
        assert_eq!(a_net.net_run, "seeker");
        // Each host's own certificate, from the one config.
        assert_eq!(
            a_net.doors().unwrap(),
            seeker_protocol::settings::Doors::Tls {
                ca: "deploy/certs/ca.pem".into(),
                certificate: "deploy/certs/vision-pc.pem".into(),
                key: "deploy/certs/vision-pc.key".into(),
            }
        );
        let b = plan(on(
            "recognizer",
            NetOverrides {
                listen: Some(vec!["tls/10.1.1.2:7447".into()]),
                ..NetOverrides::default()
            },
        ))
        .unwrap();
        assert_eq!(
            net_of(&b.services[2]).net_tls_certificate,
            Some("deploy/certs/recognizer.pem".into())
        );
        // Plain TCP only by choice: a tcp/ endpoint over the TLS config is refused, naming
        // the choice; with --net-plain it is taken, and the certificates are left out.
        let tcp = || NetOverrides {
            listen: Some(vec!["tcp/10.1.1.2:7447".into()]),
            ..NetOverrides::default()
        };
        let e = plan(on("recognizer", tcp())).unwrap_err().to_string();
        assert!(
            e.contains("[net]") && e.contains("tcp/10.1.1.2:7447") && e.contains("--net-plain"),
            "{e}"
        );
        let plain = plan(on(
            "recognizer",
            NetOverrides {
                plain: true,
                ..tcp()
            },
        ))
        .unwrap();
        let plain_net = net_of(&plain.services[2]);
        assert_eq!(
            plain_net.doors().unwrap(),
            seeker_protocol::settings::Doors::Plain
        );
        assert_eq!(plain_net.net_tls_ca, None);
        assert_eq!(
            kinds(&b),
            [
                ServiceKind::Classifier,
                ServiceKind::Features,
                ServiceKind::BridgeReceive
            ]
        );
        assert_eq!(b.run.source, Source::Bridge);
        assert_eq!(net_of(&b.services[2]).net_listen, ["tls/10.1.1.2:7447"]);
        // The placement decides the share: a flag that would decide it too is refused.
        let e = plan(Overrides {
            source: Some("live".into()),
            ..on("recognizer", NetOverrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("--source") && e.contains("[hosts.recognizer]"),
            "{e}"
        );
        let e = plan(Overrides {
            forward: Some("track".into()),
            ..on("vision-pc", NetOverrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("--forward"), "{e}");
        let e = plan(on("laptop", NetOverrides::default()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("recognizer, vision-pc"), "{e}");
    }

    /// The stages rehearse by default; `[latency] rehearse = false` reaches every service as
    /// `--no-rehearsal`, and the key may be left out of an older config.
    #[test]
    fn the_rehearsal_is_on_unless_the_config_leaves_it_out() {
        let flags = |p: &RunPlan| -> Vec<bool> {
            p.services
                .iter()
                .map(|s| s.to_args().iter().any(|a| a == "--no-rehearsal"))
                .collect()
        };
        let on = plan(Overrides::default()).unwrap();
        assert!(flags(&on).iter().all(|f| !f), "{:?}", kinds(&on));
        let committed = include_str!("../../../deploy/pipeline.toml");
        assert!(committed.contains("\nrehearse = true\n"));
        for (text, rehearses) in [
            (
                committed.replace("\nrehearse = true\n", "\nrehearse = false\n"),
                false,
            ),
            (committed.replace("\nrehearse = true\n", "\n"), true),
        ] {
            let file = config::parse(&text, Path::new("pipeline.toml")).unwrap();
            let p =
                RunPlan::new(file, with_model(Overrides::default()), "/tmp/run".into()).unwrap();
            assert!(flags(&p).iter().all(|f| *f != rehearses), "{:?}", kinds(&p));
        }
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
        let priority = |kind| service(&p, kind).wake.realtime_priority;
        let chain = [
            ServiceKind::VisionSim,
            ServiceKind::Tracker,
            ServiceKind::Features,
            ServiceKind::Classifier,
        ];
        let priorities: Vec<_> = chain.iter().map(|k| priority(*k).unwrap()).collect();
        assert_eq!(priorities, [53, 52, 51, 50]);
        assert_eq!(priority(ServiceKind::Recorder), None);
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
            .map(|s| s.wake.realtime_priority.unwrap())
            .collect::<Vec<_>>()
        };
        // In start order: downstream first.
        assert_eq!(on("vision-pc"), [53, 54, 55]);
        assert_eq!(on("recognizer"), [50, 51, 52]);
        assert_eq!(service(&p, ServiceKind::Recorder).wake.wake, Wake::Block);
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
            assert!(!p.run.latency.realtime);
            assert!(
                p.services
                    .iter()
                    .all(|s| s.wake.realtime_priority.is_none())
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
            assert_eq!(s.wake.wake, Wake::Spin, "{}", s.kind());
            assert_eq!(s.wake.wake_lead_us, 150);
        }
        let mut f = file();
        f.latency.wake_by_service = [("crf-classifier".to_string(), Wake::Block)].into();
        let p = RunPlan::new(f.clone(), with_model(Overrides::default()), "/tmp/r".into()).unwrap();
        assert_eq!(p.services[0].wake.wake, Wake::Block);
        assert_eq!(p.services[1].wake.wake, Wake::Auto);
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
        let Settings::Tracker(tracker) = &service(&p, ServiceKind::Tracker).settings else {
            unreachable!()
        };
        assert_eq!(tracker.ssl_field, Some("12040x9020".parse().unwrap()));
        assert_eq!(p.services.last().unwrap().kind(), ServiceKind::Replay);
    }

    /// The soccer world's feature server reads the goals and lines of its division's field;
    /// a model of one role is given no field.
    #[test]
    fn an_activity_model_is_given_the_field_its_game_is_on() {
        let soccer_model =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/soccer.activity.json");
        let field_of = |robots: usize| {
            let p = RunPlan::new(
                file(),
                Overrides {
                    world: Some("soccer".into()),
                    robots: Some(robots),
                    model: Some(soccer_model.clone()),
                    ..Overrides::default()
                },
                PathBuf::from("/tmp/run"),
            )
            .unwrap();
            let Settings::Features(f) = &service(&p, ServiceKind::Features).settings else {
                unreachable!()
            };
            f.field_mm.map(|f| (f.length_mm, f.width_mm))
        };
        assert_eq!(field_of(12), Some((9000.0, 6000.0)));
        assert_eq!(field_of(22), Some((12_000.0, 9000.0)));
        let p = plan(Overrides::default()).unwrap();
        let Settings::Features(f) = &service(&p, ServiceKind::Features).settings else {
            unreachable!()
        };
        assert_eq!(f.field_mm, None);
    }

    /// The soccer world's true tracks need no tracker; its cameras' frames go through the soccer
    /// tracker (both teams, the ball filter), and the field is the division's either way.
    #[test]
    fn the_soccer_world_through_the_cameras_gets_the_soccer_tracker() {
        let soccer_model =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/soccer.activity.json");
        let plan_of = |world: &str| {
            RunPlan::new(
                file(),
                Overrides {
                    world: Some(world.into()),
                    robots: Some(22),
                    model: Some(soccer_model.clone()),
                    ..Overrides::default()
                },
                PathBuf::from("/tmp/run"),
            )
            .unwrap()
        };
        let truth = plan_of("soccer");
        assert!(
            truth
                .services
                .iter()
                .all(|s| s.kind() != ServiceKind::Tracker)
        );
        let seen = plan_of("soccer-vision");
        let Settings::Tracker(t) = &service(&seen, ServiceKind::Tracker).settings else {
            unreachable!()
        };
        assert_eq!((t.tracker.as_str(), t.robots), ("soccer", 22));
        let Settings::VisionSim(sim) = &service(&seen, ServiceKind::VisionSim).settings else {
            unreachable!()
        };
        assert_eq!(sim.world, "soccer-vision");
        let Settings::Features(f) = &service(&seen, ServiceKind::Features).settings else {
            unreachable!()
        };
        assert_eq!(
            f.field_mm.map(|f| (f.length_mm, f.width_mm)),
            Some((12_000.0, 9000.0))
        );
    }

    /// The soccer world's viewer is told the activity model's classes, in class order, and
    /// that the source publishes the truth; a one-role model's viewer is told neither.
    #[test]
    fn an_activity_models_viewer_knows_its_classes_and_where_the_truth_is() {
        let soccer_model =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/soccer.activity.json");
        let viewer_of = |over: Overrides| {
            let over = Overrides {
                view: Some(true),
                ..over
            };
            let p = match over.model {
                Some(_) => RunPlan::new(file(), over, PathBuf::from("/tmp/run")),
                None => plan(over),
            }
            .unwrap();
            let Settings::Viewer(v) = &service(&p, ServiceKind::Viewer).settings else {
                unreachable!()
            };
            v.clone()
        };
        let v = viewer_of(Overrides {
            world: Some("soccer".into()),
            model: Some(soccer_model.clone()),
            ..Overrides::default()
        });
        let (model, _) = seeker_crf::file::load_activity(&soccer_model).unwrap();
        assert_eq!(v.activity_class, model.classes);
        assert!(v.activity_class.contains(&"marking".to_string()));
        assert!(v.activity_truth);
        let v = viewer_of(Overrides::default());
        assert!(v.activity_class.is_empty() && !v.activity_truth);
    }

    /// An import of tracks says its field; the viewer draws that field, not the live world's.
    #[test]
    fn a_tracks_replay_gives_the_viewer_its_field() {
        use bytemuck::Zeroable;
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("import.mcap");
        let frames: Vec<seeker_frames::TrackFrame> = (0..3)
            .map(|k| {
                let mut f = seeker_frames::TrackFrame::zeroed();
                f.header = seeker_frames::Header::new(k, k * 100_000_000, 0);
                f.t_frame = k as f64 * 0.1;
                f
            })
            .collect();
        let metadata = [("field_mm".to_string(), "109000x72000".to_string())].into();
        seeker_record::write_frames(&file, &metadata, &frames).unwrap();
        let p = view(Overrides {
            source: Some(format!("replay:{}", file.display())),
            ..Overrides::default()
        })
        .unwrap();
        let Settings::Viewer(v) = &service(&p, ServiceKind::Viewer).settings else {
            unreachable!()
        };
        let field = v.field_mm.expect("the import's field");
        assert_eq!((field.length_mm, field.width_mm), (109_000.0, 72_000.0));
        assert!((v.frame_rate.hz() - 10.0).abs() < 1e-6, "{}", v.frame_rate);
    }

    /// A topic the recorder cannot record is refused before anything starts, naming the
    /// option and the topic; the recorder gets the topics as parsed.
    #[test]
    fn record_topics_are_checked_by_the_plan() {
        let e = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            record_topics: Some("track,lables".into()),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--record-topics") && e.contains("\"lables\""),
            "{e}"
        );
        let e = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            record_topics: Some("labels,referee".into()),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("live league feed") && e.contains("live (vision)"),
            "{e}"
        );
        let p = plan(Overrides {
            record: Some("/tmp/r.mcap".into()),
            record_topics: Some("labels, track".into()),
            ..Overrides::default()
        })
        .unwrap();
        let Settings::Recorder(r) = &service(&p, ServiceKind::Recorder).settings else {
            unreachable!()
        };
        assert_eq!(r.topics.to_string(), "labels,track");
    }

    /// The run's frame rate is `--rate`'s where it names one, the simulator's where the
    /// source's own is asked for; the source makes that many frames a second, and the
    /// classifier and the viewer count against its period.
    #[test]
    fn the_frame_rate_reaches_the_source_the_classifier_and_the_viewer() {
        for (rate, hz) in [(None, 60.0), (Some("30"), 30.0), (Some("max"), 60.0)] {
            let p = plan(Overrides {
                rate: rate.map(String::from),
                seconds: Some(10.0),
                view: Some(rate != Some("max")),
                ..Overrides::default()
            })
            .unwrap();
            assert_eq!(p.run.frame_rate.hz(), hz);
            let Settings::VisionSim(sim) = &service(&p, ServiceKind::VisionSim).settings else {
                unreachable!()
            };
            assert_eq!(sim.frames, (10.0 * hz) as u64);
            let Settings::Classifier(c) = &service(&p, ServiceKind::Classifier).settings else {
                unreachable!()
            };
            assert_eq!(c.frame_rate.hz(), hz);
            if rate != Some("max") {
                let Settings::Viewer(v) = &service(&p, ServiceKind::Viewer).settings else {
                    unreachable!()
                };
                assert_eq!(v.frame_rate.hz(), hz);
            }
        }
        let e = plan(Overrides {
            rate: Some("0".into()),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--rate") && e.contains("from 1 to 1000 Hz"),
            "{e}"
        );
    }
}
