//! What a run settles on from its flags and its file, and the rates that follow from its source.

use super::*;

/// The soccer world's robots: division B's (the default), division A's.
pub const SOCCER_ROBOTS: [usize; 2] = [12, 22];

/// The soccer world's model, beside the default model: every robot's activity and target.
pub const SOCCER_MODEL: &str = "soccer.activity.json";

/// Where the viewer listens, and which other pages it lets in.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewAddresses {
    pub ws: SocketAddr,
    pub http: SocketAddr,
    pub allowed_origins: Vec<WebOrigin>,
}

/// Everything a run is, resolved from the config file and the command line and checked,
/// before anything is laid out or started.
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub seconds: f64,
    pub source: Source,
    /// How fast the source publishes: its own pace, a rate, or as fast as the stages take.
    pub pace: Pace,
    /// The frames' rate: its period is every frame's deadline.
    pub frame_rate: FrameRate,
    /// Robots in the live game; a replay's tracker keeps slots 0..N for blue 0..N.
    pub robots: usize,
    pub seed: u64,
    pub model: PathBuf,
    /// The model is an activity model (every agent's activity and target).
    pub activity_model: bool,
    pub decoder: String,
    pub report: Option<PathBuf>,
    pub record: Option<PathBuf>,
    pub record_topics: Topics,
    pub supervision: Supervision,
    /// This host runs the pipeline's first half and forwards its tracks.
    pub forward: bool,
    pub view: Option<ViewAddresses>,
    /// Where the bridges meet the other host.
    pub net: NetArgs,
    /// How the services wait; `realtime` is already off at maximum rate.
    pub latency: LatencyConfig,
    /// `--wake`: every service's strategy, over the file's exceptions.
    pub wake_for_all: Option<Wake>,
}

/// The flag's value if given, else the file's, with the name to blame if it is wrong.
fn pick<T>(flag: Option<T>, file: T, flag_name: &str, key: &str) -> (T, String) {
    match flag {
        Some(v) => (v, flag_name.to_string()),
        None => (file, key.to_string()),
    }
}

pub(super) fn invalid(name: &str, message: impl Into<String>) -> PlanError {
    PlanError::Invalid {
        name: name.into(),
        message: message.into(),
    }
}

impl RunSettings {
    /// The file's settings, with the command line's over them (and `--host`'s share of
    /// `[hosts]`), every value checked.
    pub fn resolve(file: FileConfig, over: Overrides) -> Result<Self, PlanError> {
        let (mut over, placed_net) = on_host(&file, over)?;
        let net_over = std::mem::take(&mut over.net);
        let run = file.run;
        let supervision = file.supervise.check()?;
        let (seconds, name) = pick(over.seconds, run.seconds, "--seconds", "run.seconds");
        let seconds = RUN_SECONDS.check(&name, seconds)?;
        let (world, _) = pick(over.world, run.world, "--world", "run.world");
        let (spec, _) = pick(over.source, run.source, "--source", "run.source");
        let source = resolve(&spec, &world)?;
        let (rate_text, name) = pick(over.rate, run.rate, "--rate", "run.rate");
        let pace: Pace = rate_text
            .parse()
            .map_err(|message: String| invalid(&name, message))?;
        let frame_rate = frame_rate(&source, pace)?;
        // A recorded game says how many robots it has, unless the command line says otherwise.
        let recorded = match source {
            Source::ReplayVision {
                kind: VisionFile::Recording { robots, .. },
                ..
            } => robots,
            _ => None,
        };
        let soccer = matches!(&source, Source::Live { world } if is_soccer(world));
        let (robots, name) = match recorded {
            Some(n) if over.robots.is_none() => (n, "the recording's robots".to_string()),
            // The file's robots are the tag game's; the soccer game fields its division's.
            None if soccer && over.robots.is_none() => {
                (SOCCER_ROBOTS[0], "the soccer world's default".to_string())
            }
            _ => pick(over.robots, run.robots, "--robots", "run.robots"),
        };
        let robots = seeker_protocol::settings::robots(&robots.to_string())
            .map_err(|message| invalid(&name, message))?;
        if soccer && !SOCCER_ROBOTS.contains(&robots) {
            return Err(invalid(
                &name,
                format!(
                    "the soccer world plays 6 against 6 (12 robots, division B) or 11 against \
                     11 (22, division A), found {robots}"
                ),
            ));
        }
        let (model, _) = match over.model {
            // Beside the default model, the soccer world's: every robot's activity.
            None if soccer => (run.model.with_file_name(SOCCER_MODEL), String::new()),
            flag => pick(flag, run.model, "--model", "run.model"),
        };
        if !model.is_file() {
            return Err(PlanError::NoModel(model));
        }
        let activity_model = matches!(
            seeker_crf::file::load_live(&model),
            Ok(seeker_crf::file::LiveModel::Activity(_))
        );
        let (decoder, name) = pick(over.decoder, run.decoder, "--decoder", "run.decoder");
        let lag =
            seeker_crf::decode::live_lag(&decoder).map_err(|message| invalid(&name, message))?;
        if activity_model && lag > 0 {
            return Err(invalid(
                &name,
                format!("an activity model runs live by the causal filter only, found {decoder:?}"),
            ));
        }
        let non_empty = |s: String| (!s.is_empty()).then(|| PathBuf::from(s));
        let forward = match over.forward.as_deref() {
            None => false,
            Some("track") => true,
            Some(other) => {
                return Err(invalid(
                    "--forward",
                    format!("the pipeline crosses hosts at \"track\", found {other:?}"),
                ));
            }
        };
        if forward && source == Source::Bridge {
            return Err(invalid(
                "--forward",
                "a host that takes its tracks from a bridge has none to forward",
            ));
        }
        let view = if over.view.unwrap_or(file.view.enabled) {
            if forward {
                return Err(invalid(
                    "--view",
                    "a host that forwards its tracks labels none: start the viewer on the host \
                     that runs the classifier",
                ));
            }
            if pace.is_max() {
                return Err(invalid(
                    "--view",
                    "the viewer watches runs in real time; at --rate max every subscriber holds up \
                     the publishers (drop --view, or run at --rate source or a rate in Hz)",
                ));
            }
            let address = |flag: Option<String>, file: String, flag_name: &str, key: &str| {
                let (text, name) = pick(flag, file, flag_name, key);
                text.parse::<SocketAddr>().map_err(|_| {
                    invalid(
                        &name,
                        format!(
                            "expected an address HOST:PORT (e.g. 127.0.0.1:8080), found {text:?}"
                        ),
                    )
                })
            };
            let allowed_origins = file
                .view
                .allowed_origins
                .iter()
                .map(|o| o.parse().map_err(|e| invalid("view.allowed_origins", e)))
                .collect::<Result<Vec<WebOrigin>, _>>()?;
            Some(ViewAddresses {
                ws: address(over.view_ws, file.view.ws, "--view-ws", "view.ws")?,
                http: address(over.view_http, file.view.http, "--view-http", "view.http")?,
                allowed_origins,
            })
        } else {
            None
        };
        // A host whose bridge meets another: [net]'s name and doors (without --host too; the
        // command line gives the endpoints then), checked before anything starts.
        let net = if forward || source == Source::Bridge {
            let base = match placed_net {
                Some(net) => net,
                // Plain TCP chosen here needs none of [net]'s certificates.
                None if net_over.plain => NetArgs {
                    net_run: file.net.run.clone(),
                    ..NetArgs::default()
                },
                None => file.net.args(None)?,
            };
            let net = net_over.over(base);
            net.doors().map_err(|e| invalid("[net]", e.to_string()))?;
            net
        } else {
            NetArgs::default()
        };
        let (topics_text, name) = pick(
            over.record_topics,
            run.record_topics,
            "--record-topics",
            "run.record_topics",
        );
        let mut record_topics: Topics = topics_text
            .parse()
            .map_err(|message: String| invalid(&name, message))?;
        if activity_model && name == "run.record_topics" {
            // The file's default is the one-role classifier's labels: an activity model's
            // classifier publishes its answers instead.
            record_topics = record_topics.with_labels_as_activities();
        }
        let (published, absent) = if activity_model {
            (Topic::Activities, [Topic::Labels, Topic::Features])
        } else {
            (Topic::Labels, [Topic::Activities, Topic::Activities])
        };
        if let Some(t) = record_topics.iter().find(|t| absent.contains(t)) {
            return Err(invalid(
                &name,
                format!(
                    "this run's model publishes {:?}, not {:?}",
                    published.name(),
                    t.name()
                ),
            ));
        }
        let truth_live = matches!(&source, Source::Live { world } if is_soccer(world));
        if record_topics.iter().any(|t| t == Topic::Activity) && !truth_live {
            return Err(invalid(
                &name,
                format!(
                    "\"activity\" is the live soccer world's truth (--world soccer or \
                     soccer-vision); this run's source is {}",
                    source.describe()
                ),
            ));
        }
        if record_topics.iter().any(|t| t == Topic::Referee) && !matches!(source, Source::Feed(_)) {
            return Err(invalid(
                &name,
                format!(
                    "\"referee\" is a live league feed's game controller (--source ssl-vision or \
                     ssl-tracker); this run's source is {}",
                    source.describe()
                ),
            ));
        }
        let (lead, name) = pick(
            over.wake_lead_us,
            file.latency.lead_us,
            "--wake-lead-us",
            "latency.lead_us",
        );
        LEAD_US.check(&name, lead as f64)?;
        let latency = LatencyConfig {
            lead_us: lead,
            realtime: over.realtime.unwrap_or(file.latency.realtime) && realtime_allowed(pace),
            ..file.latency
        };
        Ok(Self {
            seconds,
            source,
            pace,
            frame_rate,
            robots,
            seed: over.seed.unwrap_or(run.seed),
            model,
            activity_model,
            decoder,
            report: over.report.or_else(|| non_empty(run.report)),
            record: over.record.or_else(|| non_empty(run.record)),
            record_topics,
            supervision,
            forward,
            view,
            net,
            latency,
            wake_for_all: over.wake,
        })
    }
}

/// The run's frame rate: a rate `--rate` names, else the source's own (the simulator's; a
/// recording's or a log's capture times; for another host's frames, which this host cannot
/// see, the simulator's unless `--rate` says).
pub fn frame_rate(source: &Source, pace: Pace) -> Result<FrameRate, PlanError> {
    Ok(match pace {
        Pace::Rate(SendingRate::Hz(rate)) => rate,
        Pace::Source | Pace::Rate(SendingRate::Max) => match source.own_rate()? {
            Some(rate) => rate,
            None if *source == Source::Bridge => FrameRate::SIMULATOR,
            None => {
                return Err(invalid(
                    "--rate",
                    format!(
                        "{} has too few frames to tell its rate: give it (--rate HZ)",
                        source.describe()
                    ),
                ));
            }
        },
    })
}

/// How fast the source sends: at its own pace, frames at the run's frame rate.
pub fn source_rate(pace: Pace, frame_rate: FrameRate) -> SendingRate {
    match pace {
        Pace::Source => SendingRate::Hz(frame_rate),
        Pace::Rate(rate) => rate,
    }
}

/// Whether the run may ask for SCHED_FIFO: not at maximum rate, where every stage is busy all
/// the time (it would starve the machine) and there is no deadline to meet.
pub fn realtime_allowed(pace: Pace) -> bool {
    !pace.is_max()
}
