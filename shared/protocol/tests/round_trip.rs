//! Every service kind's settings, with every field away from its default, rendered as the plan
//! renders them and parsed as the service parses them: what comes back is what went in, and
//! every flag the service declares was given (so no field can be left out of the render).

use std::collections::BTreeSet;
use std::fmt::Debug;
use std::path::PathBuf;

use clap::{Args, CommandFactory, FromArgMatches, Parser};

use seeker_frames::FrameRate;
use seeker_process::SendingRate;
use seeker_protocol::settings::*;
use seeker_protocol::{BusArgs, Launch, ServiceKind, Settings};

fn hz(hz: f64) -> FrameRate {
    FrameRate::new(hz).unwrap()
}
use seeker_process::wake::{Wake, WakeArgs};

/// What a service's main parses: its bus (from the environment, with its wake flags) and its
/// settings.
#[derive(Parser, Debug)]
struct Service<T: Args> {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: T,
}

fn wake() -> WakeArgs {
    WakeArgs {
        wake: Wake::Predictive,
        wake_lead_us: 250,
        spin_budget_us: 900,
        realtime_priority: Some(52),
        no_rehearsal: true,
    }
}

fn declared_flags(command: clap::Command) -> BTreeSet<String> {
    command
        .get_arguments()
        .filter_map(|a| a.get_long())
        .map(|l| format!("--{l}"))
        .collect()
}

fn round_trip<T>(settings: Settings, want: &T, kind: ServiceKind)
where
    T: Args + FromArgMatches + PartialEq + Debug,
{
    let launch = Launch {
        settings,
        wake: wake(),
    };
    assert_eq!(launch.kind(), kind);
    let args = launch.to_args();
    let given: BTreeSet<String> = args
        .iter()
        .filter(|a| a.starts_with("--"))
        .cloned()
        .collect();
    let mut declared = declared_flags(T::augment_args(clap::Command::new(kind.binary())));
    declared.extend(declared_flags(WakeArgs::augment_args(clap::Command::new(
        "wake",
    ))));
    assert_eq!(
        given, declared,
        "{kind}: every field, away from its default"
    );
    let parsed =
        Service::<T>::try_parse_from(std::iter::once(kind.binary().to_string()).chain(args))
            .unwrap_or_else(|e| panic!("{kind}: {e}"));
    assert_eq!(&parsed.settings, want, "{kind}");
    assert_eq!(parsed.bus.wake, launch.wake, "{kind}");
}

fn upstream() -> Upstream {
    Upstream { give_up_s: 2.5 }
}

fn start() -> SourceStart {
    SourceStart {
        epoch_ns: Some(123_456_789),
        wait_subscribers: 3,
    }
}

/// Settings of `kind` with every field away from its default (the match is exhaustive: a new
/// kind does not compile until it has its sample).
fn sample(kind: ServiceKind) -> Settings {
    let bridge = |direction| {
        Settings::Bridge(BridgeSettings {
            direction,
            net: NetArgs {
                net_listen: vec!["tcp/0.0.0.0:7447".into()],
                net_connect: vec!["tcp/10.0.0.2:7447".into(), "tcp/10.0.0.3:7447".into()],
                net_run: "match-3".into(),
                net_tls_ca: Some(PathBuf::from("certs/ca.pem")),
                net_tls_certificate: Some(PathBuf::from("certs/recognizer.pem")),
                net_tls_key: Some(PathBuf::from("certs/recognizer.key")),
                net_plain: true,
            },
            topic: "track".into(),
            upstream: upstream(),
            ledger: Some(PathBuf::from("forwarded")),
            ledger_segment: 512,
        })
    };
    match kind {
        ServiceKind::VisionSim => Settings::VisionSim(SimSettings {
            world: "sim".into(),
            robots: 11,
            seed: 7,
            frames: 600,
            rate: SendingRate::Hz(hz(30.0)),
            start: start(),
        }),
        ServiceKind::Replay => Settings::Replay(ReplaySettings {
            file: PathBuf::from("/data/a game.mcap"),
            rate: Pace::Rate(SendingRate::Hz(hz(25.0))),
            tracks: true,
            start: start(),
            from_seq: 41,
        }),
        ServiceKind::BridgeReceive => bridge(Direction::Receive),
        ServiceKind::SslReceive => Settings::SslReceive(SslReceiveSettings {
            feed: FeedKind::Tracker,
            group: "224.5.23.2:10020".parse().unwrap(),
            interface: Some("eth1".into()),
            tracker_source: Some("ER-Force".into()),
            referee: Some("224.5.23.1:10003".parse().unwrap()),
            reorder: 8,
            seconds: 12.5,
            robots: 11,
            wait_subscribers: 3,
            from_seq: 99,
        }),
        ServiceKind::Tracker => Settings::Tracker(TrackerSettings {
            tracker: "truth".into(),
            ssl_field: Some("12040x9020".parse().unwrap()),
            robots: 22,
            upstream: upstream(),
        }),
        ServiceKind::Features => Settings::Features(FeatureSettings {
            model: PathBuf::from("models/other.model"),
            field_mm: Some("12000x9000".parse().unwrap()),
            upstream: upstream(),
        }),
        ServiceKind::Classifier => Settings::Classifier(ClassifierSettings {
            model: PathBuf::from("m.model"),
            decoder: "lag:30".into(),
            report: Some(PathBuf::from("r.json")),
            ledger: Some(PathBuf::from("/run/ledger")),
            ledger_segment: 1_000,
            frame_rate: hz(29.97),
            upstream: upstream(),
        }),
        ServiceKind::BridgeSend => bridge(Direction::Send),
        ServiceKind::Recorder => Settings::Recorder(RecorderSettings {
            topics: "track,labels".parse().unwrap(),
            out: PathBuf::from("out.mcap"),
            segment: 2,
            upstream: upstream(),
        }),
        ServiceKind::Viewer => Settings::Viewer(ViewerSettings {
            ws: "127.0.0.1:9000".parse().unwrap(),
            http: "0.0.0.0:9001".parse().unwrap(),
            field_mm: Some("4000x3500.5".parse().unwrap()),
            frame_rate: hz(100.0),
            task: seeker_features::agent_catalog::AgentCatalog::Holder,
            activity_class: vec!["goalie".into(), "marking".into()],
            activity_truth: true,
            referee: true,
            allow_origin: vec![
                "https://app.foxglove.dev".parse().unwrap(),
                "http://lab-pc:8080".parse().unwrap(),
            ],
            upstream: upstream(),
        }),
    }
}

#[test]
fn every_kind_comes_back_as_it_went() {
    for kind in ServiceKind::ALL {
        let settings = sample(kind);
        match &settings {
            Settings::VisionSim(s) => round_trip(settings.clone(), s, kind),
            Settings::Replay(s) => round_trip(settings.clone(), s, kind),
            Settings::SslReceive(s) => round_trip(settings.clone(), s, kind),
            Settings::Tracker(s) => round_trip(settings.clone(), s, kind),
            Settings::Features(s) => round_trip(settings.clone(), s, kind),
            Settings::Classifier(s) => round_trip(settings.clone(), s, kind),
            Settings::Recorder(s) => round_trip(settings.clone(), s, kind),
            Settings::Viewer(s) => round_trip(settings.clone(), s, kind),
            Settings::Bridge(s) => round_trip(settings.clone(), s, kind),
        }
    }
}

#[test]
fn a_replay_at_maximum_rate_and_at_its_recorded_pace() {
    for rate in [Pace::Rate(SendingRate::Max), Pace::Source] {
        let Settings::Replay(mut s) = sample(ServiceKind::Replay) else {
            unreachable!()
        };
        s.rate = rate;
        let args = Settings::Replay(s.clone()).to_args();
        let parsed = Service::<ReplaySettings>::try_parse_from(
            std::iter::once("replay".to_string()).chain(args),
        )
        .unwrap();
        assert_eq!(parsed.settings, s);
    }
}

#[test]
fn the_bus_environment_is_what_the_services_read() {
    let bus = BusArgs {
        bus_prefix: "sk1x2_".into(),
        bus_root: PathBuf::from("/tmp/run/iox2"),
        delivery: Delivery::Lossless,
        wake: WakeArgs::default(),
    };
    let read: BTreeSet<String> = Service::<Upstream>::command()
        .get_arguments()
        .filter_map(|a| a.get_env())
        .map(|e| e.to_string_lossy().into_owned())
        .filter(|e| e.starts_with("SEEKER_BUS") || e == "SEEKER_DELIVERY")
        .collect();
    let given: BTreeSet<String> = bus.env().iter().map(|(k, _)| k.to_string()).collect();
    assert_eq!(given, read);
    assert!(bus.env().contains(&(DELIVERY_ENV, "lossless".to_string())));
}
