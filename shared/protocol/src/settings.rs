//! What the supervisor tells each service: one struct per kind, parsed by the service with clap
//! and rendered by the supervisor's plan with [`crate::to_args`]. A flag is a field's name,
//! written once; `tests/round_trip.rs` renders and parses every kind.

use seeker_features::agent_catalog::AgentCatalog;
use std::net::SocketAddr;
use std::path::PathBuf;

use serde::{Serialize, Serializer};

use seeker_frames::{
    ActivityFrame, ActivityLabelFrame, FeatureFrame, Frame, FrameRate, LabelFrame, MAX_AGENTS,
    RefereeFrame, TrackFrame, VisionFrame,
};
use seeker_process::SendingRate;
use seeker_process::bounds::give_up_seconds;
use seeker_process::wake::WakeArgs;

use crate::render::to_args;
use crate::services::ServiceKind;

mod hosts;
pub use hosts::{BridgeSettings, Direction, Doors, DoorsError, NetArgs};

mod values;
pub use values::{FieldMm, Pace, Topic, Topics, WebOrigin};

/// Environment variables every service of a run is started with.
pub const BUS_PREFIX_ENV: &str = "SEEKER_BUS_PREFIX";
pub const BUS_ROOT_ENV: &str = "SEEKER_BUS_ROOT";
pub const DELIVERY_ENV: &str = "SEEKER_DELIVERY";

/// How frames are delivered on a run's bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Delivery {
    /// A full buffer drops its oldest frame (live runs).
    Realtime,
    /// The publisher waits for room (replay at maximum rate).
    Lossless,
}

impl Delivery {
    pub fn name(self) -> &'static str {
        match self {
            Delivery::Realtime => "realtime",
            Delivery::Lossless => "lossless",
        }
    }
}

/// Where a run's processes meet. Every service takes these: the supervisor sets the bus in the
/// environment ([`BusArgs::env`]) and the wake settings as flags, per service.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct BusArgs {
    /// The run's prefix for iceoryx2's shared-memory files: two runs with different prefixes
    /// never see each other.
    #[arg(long, env = BUS_PREFIX_ENV, default_value = "seeker_")]
    pub bus_prefix: String,
    /// The run's directory for iceoryx2's bookkeeping files.
    #[arg(long, env = BUS_ROOT_ENV, default_value = "/tmp/iceoryx2/")]
    pub bus_root: PathBuf,
    #[arg(long, env = DELIVERY_ENV, value_enum, default_value = "realtime")]
    pub delivery: Delivery,
    #[command(flatten)]
    pub wake: WakeArgs,
}

impl BusArgs {
    /// The bus as the environment a run's services are started with (their wake settings are
    /// their own flags).
    pub fn env(&self) -> Vec<(&'static str, String)> {
        vec![
            (BUS_PREFIX_ENV, self.bus_prefix.clone()),
            (BUS_ROOT_ENV, self.bus_root.display().to_string()),
            (DELIVERY_ENV, self.delivery.name().to_string()),
        ]
    }
}

/// How long a service waits for its upstream before it gives up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct Upstream {
    /// Give up after this many seconds without a frame.
    #[arg(long, default_value_t = 30.0, value_parser = give_up_seconds)]
    pub give_up_s: f64,
}

impl Default for Upstream {
    fn default() -> Self {
        Self { give_up_s: 30.0 }
    }
}

impl Upstream {
    pub fn give_up_after(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(self.give_up_s)
    }
}

/// What every source takes: when its clock starts, and whom it waits for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct SourceStart {
    /// CLOCK_MONOTONIC nanoseconds of frame 0 (the supervisor passes it to a restart, which
    /// resumes on that clock: the frames whose time passed while it was down are the ones
    /// lost).
    #[arg(long)]
    pub epoch_ns: Option<u64>,
    /// Subscribers to wait for before the first frame.
    #[arg(long, default_value_t = 1)]
    pub wait_subscribers: usize,
}

impl Default for SourceStart {
    fn default() -> Self {
        Self {
            epoch_ns: None,
            wait_subscribers: 1,
        }
    }
}

/// The robots of a simulated game: 2 to [`MAX_AGENTS`], one of them seeker.
pub fn robots(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if (2..=MAX_AGENTS).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a number of robots from 2 to {MAX_AGENTS}, found {text:?}"
        )),
    }
}

/// The paper's game.
pub const PAPER_ROBOTS: usize = 3;

/// `vision-sim`: the simulated tag world's camera frames.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct SimSettings {
    /// sim: ideal robots, perfect cameras; vision: real dynamics, calibrated cameras; soccer:
    /// the robot-soccer game (12 robots: division B, or 22: division A), its true tracks;
    /// soccer-vision: the same game's camera frames, robots and ball.
    #[arg(long, default_value = "vision", value_parser = ["sim", "vision", "soccer", "soccer-vision"])]
    pub world: String,
    /// Robots in the game (its field grows to keep the paper's area per robot).
    #[arg(long, default_value_t = PAPER_ROBOTS, value_parser = robots)]
    pub robots: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frames to publish, the last marked end-of-stream; 0 publishes until SIGTERM.
    #[arg(long, default_value_t = 0)]
    pub frames: u64,
    /// Frames per second, or "max".
    #[arg(long, default_value_t = SendingRate::Hz(FrameRate::SIMULATOR))]
    pub rate: SendingRate,
    #[command(flatten)]
    #[serde(flatten)]
    pub start: SourceStart,
}

/// `replay`: a recording or a real log, published in place of the processes that made it.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct ReplaySettings {
    /// An MCAP recording (with VisionFrames or TrackFrames) or an SSL_LOG_FILE.
    #[arg(long)]
    pub file: PathBuf,
    /// source (the recording's own pace), a rate in Hz, or max.
    #[arg(long, default_value = "source")]
    pub rate: Pace,
    /// Publish TrackFrames even if the recording also has VisionFrames.
    #[arg(long)]
    pub tracks: bool,
    #[command(flatten)]
    #[serde(flatten)]
    pub start: SourceStart,
    /// At maximum rate (no clock to resume on), start at this frame: a restart passes the
    /// frame after the last one labelled (the classifier drops any it has labelled already).
    #[arg(long, default_value_t = 0)]
    pub from_seq: u64,
}

/// Which league feed a live source takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FeedKind {
    /// ssl-vision's `SSL_WrapperPacket`s: camera frames, tracked here by the EKF.
    Vision,
    /// A league tracker's `TrackerWrapperPacket`s: TrackFrames, in place of the EKF.
    Tracker,
}

impl FeedKind {
    pub fn name(self) -> &'static str {
        match self {
            FeedKind::Vision => "vision",
            FeedKind::Tracker => "tracker",
        }
    }
}

/// `ssl-receive`: a league feed on the network, published in place of the processes it stands
/// for, each frame as its datagram arrives.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct SslReceiveSettings {
    #[arg(long, value_enum)]
    pub feed: FeedKind,
    /// The feed's multicast group and port (ssl-vision 224.5.23.2:10006, a tracker
    /// 224.5.23.2:10010).
    #[arg(long)]
    pub group: std::net::SocketAddrV4,
    /// The network interface to join the group on (default: the one the routing table picks).
    #[arg(long)]
    pub interface: Option<String>,
    /// The tracker to follow, by uuid or source name (default: the first one heard).
    #[arg(long)]
    pub tracker_source: Option<String>,
    /// Also take the game controller's referee messages from this group (on the same
    /// interface) and publish them as RefereeFrames.
    #[arg(long)]
    pub referee: Option<std::net::SocketAddrV4>,
    /// Camera frames held back to put the cameras in capture order (0: each goes on as it
    /// comes, and the EKF takes a late one at its own time).
    #[arg(long, default_value_t = 0)]
    pub reorder: usize,
    /// Seconds from the first frame until the feed's end (0: until SIGTERM).
    #[arg(long, default_value_t = 0.0)]
    pub seconds: f64,
    /// A tracker feed's slots: blue 0..N first, as the EKF gives them, then others as they
    /// appear.
    #[arg(long, default_value_t = PAPER_ROBOTS, value_parser = robots)]
    pub robots: usize,
    /// Subscribers to wait for before the first frame.
    #[arg(long, default_value_t = 1)]
    pub wait_subscribers: usize,
    /// The first frame's number: a restart passes the frame after the last labelled.
    #[arg(long, default_value_t = 0)]
    pub from_seq: u64,
}

/// `ekf-tracker`: VisionFrames in, TrackFrames out.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct TrackerSettings {
    /// ekf: the tracker; truth: take the perfect cameras' detections as the state (sim world);
    /// soccer: the EKF and the ball filter on the soccer world's field of `--robots` (12:
    /// division B, 22: division A), each team's robots in fixed slots.
    #[arg(long, default_value = "ekf", value_parser = ["ekf", "truth", "soccer"])]
    pub tracker: String,
    /// Tune for a real SSL log on a field LENGTHxWIDTH mm (e.g. 12040x9020).
    #[arg(long)]
    pub ssl_field: Option<FieldMm>,
    /// The simulated game's robots: blue 0..N hold slots 0..N (their truth labels); any other
    /// robot gets the next slot when first tracked.
    #[arg(long, default_value_t = PAPER_ROBOTS, value_parser = robots)]
    pub robots: usize,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
}

/// `feature-server`: TrackFrames in, FeatureFrames out.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct FeatureSettings {
    /// The model whose observation functions to compute.
    #[arg(long)]
    pub model: PathBuf,
    /// The field the game is played on, LENGTHxWIDTH mm: an activity model reads its goals
    /// and lines there (default: the field the model was trained on).
    #[arg(long)]
    pub field_mm: Option<FieldMm>,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
}

/// `crf-classifier`: FeatureFrames in, LabelFrames out.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct ClassifierSettings {
    #[arg(long)]
    pub model: PathBuf,
    /// filter (causal) or lag:N (each frame labelled N frames later, from N frames more).
    #[arg(long, default_value = "filter")]
    pub decoder: String,
    /// Where to write the JSON report when the run ends.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Append every label to the ledger in this directory, and resume the statistics of the
    /// labels still in it (a restart; under a supervisor, which folds the ledger's closed
    /// segments into the run's account as it goes, those of the segments not yet folded).
    #[arg(long)]
    pub ledger: Option<PathBuf>,
    /// Labels to a ledger segment.
    #[arg(long, default_value_t = seeker_report::ledger::SEGMENT_RECORDS)]
    pub ledger_segment: u64,
    /// The run's frame rate: a label later than one period after its frame's capture missed
    /// its deadline.
    #[arg(long, default_value_t = FrameRate::SIMULATOR)]
    pub frame_rate: FrameRate,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
}

/// `recorder`: frame services to an MCAP recording.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct RecorderSettings {
    /// Comma-separated: vision, track, features, labels.
    #[arg(long, default_value = "labels")]
    pub topics: Topics,
    #[arg(long)]
    pub out: PathBuf,
    /// Write segment N of the recording: `OUT` is segment 0, `OUT` with `.N` before its
    /// extension is segment N (the supervisor passes it to a restarted recorder).
    #[arg(long, default_value_t = 0)]
    pub segment: u32,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
}

/// `viewer`: the Foxglove WebSocket and the page.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct ViewerSettings {
    /// The Foxglove WebSocket's address (Foxglove, Lichtblick and the page connect here).
    #[arg(long, default_value = "127.0.0.1:8765")]
    pub ws: SocketAddr,
    /// The page's address (http://ADDR/).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: SocketAddr,
    /// The field's size, LENGTHxWIDTH in millimetres (default: the live world's).
    #[arg(long)]
    pub field_mm: Option<FieldMm>,
    /// The run's frame rate: a label later than one period after its frame's capture missed
    /// its deadline.
    #[arg(long, default_value_t = FrameRate::SIMULATOR)]
    pub frame_rate: FrameRate,
    /// What the labels stand for, the model's task: tag (the tag game's seeker), holder (a
    /// ball game's holder: an agent or none) or team (a ball game's team in possession: every
    /// player of it is marked).
    #[arg(long, default_value_t = AgentCatalog::Tag)]
    pub task: AgentCatalog,
    /// An activity model's class, once per class in class order: the viewer then shows every
    /// agent's activity and target (the classifier's ActivityLabelFrames) instead of one
    /// role's labels.
    #[arg(long)]
    pub activity_class: Vec<String>,
    /// Show the truth beside an activity model's answers: the source publishes every agent's
    /// true activity and target (ActivityFrames; the live soccer world does).
    #[arg(long)]
    pub activity_truth: bool,
    /// Show what the game controller says (a live league feed publishes its RefereeFrames).
    #[arg(long)]
    pub referee: bool,
    /// A web origin whose pages may connect besides the viewer's own page, e.g.
    /// https://app.foxglove.dev (repeatable). A browser's handshake from any other origin is
    /// refused with 403, so a web page the user opens cannot read the stream.
    #[arg(long)]
    pub allow_origin: Vec<WebOrigin>,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
}

/// One service's settings, of whichever kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Settings {
    VisionSim(SimSettings),
    Replay(ReplaySettings),
    SslReceive(SslReceiveSettings),
    Tracker(TrackerSettings),
    Features(FeatureSettings),
    Classifier(ClassifierSettings),
    Recorder(RecorderSettings),
    Viewer(ViewerSettings),
    Bridge(BridgeSettings),
}

impl Settings {
    pub fn kind(&self) -> ServiceKind {
        match self {
            Settings::VisionSim(_) => ServiceKind::VisionSim,
            Settings::Replay(_) => ServiceKind::Replay,
            Settings::SslReceive(_) => ServiceKind::SslReceive,
            Settings::Tracker(_) => ServiceKind::Tracker,
            Settings::Features(_) => ServiceKind::Features,
            Settings::Classifier(_) => ServiceKind::Classifier,
            Settings::Recorder(_) => ServiceKind::Recorder,
            Settings::Viewer(_) => ServiceKind::Viewer,
            Settings::Bridge(b) => match b.direction {
                Direction::Send => ServiceKind::BridgeSend,
                Direction::Receive => ServiceKind::BridgeReceive,
            },
        }
    }

    /// The command line the service parses back into these settings.
    pub fn to_args(&self) -> Vec<String> {
        match self {
            Settings::VisionSim(s) => to_args(s),
            Settings::Replay(s) => to_args(s),
            Settings::SslReceive(s) => to_args(s),
            Settings::Tracker(s) => to_args(s),
            Settings::Features(s) => to_args(s),
            Settings::Classifier(s) => to_args(s),
            Settings::Recorder(s) => to_args(s),
            Settings::Viewer(s) => to_args(s),
            // The direction is the bridge's first word.
            Settings::Bridge(s) => std::iter::once(s.direction.name())
                .chain(to_args(s))
                .collect(),
        }
    }

    /// A source's start, where this is a source that keeps a clock.
    pub fn source_start_mut(&mut self) -> Option<&mut SourceStart> {
        match self {
            Settings::VisionSim(s) => Some(&mut s.start),
            Settings::Replay(s) => Some(&mut s.start),
            _ => None,
        }
    }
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

/// How a service is started: its settings and how it waits.
#[derive(Debug, Clone, PartialEq)]
pub struct Launch {
    pub settings: Settings,
    pub wake: WakeArgs,
}

impl Launch {
    pub fn kind(&self) -> ServiceKind {
        self.settings.kind()
    }

    /// Incarnation `incarnation` (0 is the first start): for a restart, what lets it carry on —
    /// a source resumes on the run's clock (a replay at maximum rate after the last frame
    /// labelled), the recorder continues in a new segment. Built from the first start's
    /// settings each time, never added to them.
    pub fn incarnation(&self, incarnation: u32, resume: Resume) -> Launch {
        let mut launch = self.clone();
        if incarnation == 0 {
            return launch;
        }
        if let Some(start) = launch.settings.source_start_mut()
            && resume.epoch_ns.is_some()
        {
            start.epoch_ns = resume.epoch_ns;
        }
        match &mut launch.settings {
            Settings::Replay(replay) => {
                replay.from_seq = resume.labelled_through.map_or(0, |s| s + 1);
            }
            // A live feed has no clock to resume on: it numbers on after the last labelled.
            Settings::SslReceive(feed) => {
                feed.from_seq = resume.labelled_through.map_or(0, |s| s + 1);
            }
            Settings::Recorder(recorder) => recorder.segment = incarnation,
            _ => {}
        }
        launch
    }

    /// The whole command line (its bus comes in the environment).
    pub fn to_args(&self) -> Vec<String> {
        let mut args = self.settings.to_args();
        args.extend(to_args(&self.wake));
        args
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn web_origins_are_scheme_host_and_port_only() {
        for good in [
            "https://app.foxglove.dev",
            "http://lab-pc:8080",
            "http://127.0.0.1:8080",
            "http://[::1]:8080",
            "http://[::1]",
        ] {
            let o: WebOrigin = good.parse().unwrap_or_else(|e| panic!("{good}: {e}"));
            assert_eq!(o.as_str(), good);
        }
        assert_eq!(
            "HTTPS://App.Foxglove.dev".parse::<WebOrigin>(),
            Err(
                "expected a web origin scheme://host[:port] (e.g. https://app.foxglove.dev or \
                 http://lab-pc:8080) with scheme http or https, found \"HTTPS://App.Foxglove.dev\""
                    .into()
            ),
            "browsers send the scheme lower-case"
        );
        assert_eq!(
            "http://Lab-PC:8080".parse::<WebOrigin>().unwrap().as_str(),
            "http://lab-pc:8080"
        );
        for (bad, why) in [
            ("app.foxglove.dev", "with its scheme"),
            ("ws://lab-pc:8765", "scheme http or https"),
            ("https://app.foxglove.dev/", "no path"),
            ("http://", "no path"),
            ("http://lab-pc:80800", "a port"),
            ("http://lab-pc:x", "a port"),
        ] {
            let e = bad.parse::<WebOrigin>().unwrap_err();
            assert!(e.contains(why) && e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn topics_are_named_once_each_and_a_wrong_one_is_named_back() {
        let t: Topics = " track, labels ".parse().unwrap();
        assert_eq!(t.iter().collect::<Vec<_>>(), [Topic::Track, Topic::Labels]);
        assert_eq!(t.to_string(), "track,labels");
        let e = "track,lables".parse::<Topics>().unwrap_err();
        assert!(
            e.contains("\"lables\"") && e.contains("vision, track, features, labels"),
            "{e}"
        );
        assert!(
            "labels,labels"
                .parse::<Topics>()
                .unwrap_err()
                .contains("twice")
        );
        assert!(
            " , "
                .parse::<Topics>()
                .unwrap_err()
                .contains("names no topic")
        );
    }

    /// Every way a host's links can be configured: the secured and the chosen plain ones
    /// pass, and each other is refused naming what was expected and what was found.
    #[test]
    fn the_doors_are_tls_with_all_three_files_or_plain_by_choice() {
        let net = |endpoints: &[&str], files: bool, plain: bool| NetArgs {
            net_listen: endpoints.iter().map(|e| e.to_string()).collect(),
            net_tls_ca: files.then(|| PathBuf::from("ca.pem")),
            net_tls_certificate: files.then(|| PathBuf::from("b.pem")),
            net_tls_key: files.then(|| PathBuf::from("b.key")),
            net_plain: plain,
            ..NetArgs::default()
        };
        assert_eq!(
            net(&["tls/10.0.0.2:7447"], true, false).doors(),
            Ok(Doors::Tls {
                ca: "ca.pem".into(),
                certificate: "b.pem".into(),
                key: "b.key".into()
            })
        );
        assert_eq!(
            net(&["tcp/10.0.0.2:7447"], false, true).doors(),
            Ok(Doors::Plain)
        );
        assert_eq!(net(&[], false, false).doors(), Ok(Doors::None));
        let refused = |args: NetArgs, words: &[&str]| {
            let e = args.doors().expect_err("refused").to_string();
            for w in words {
                assert!(e.contains(w), "{w:?} not in: {e}");
            }
        };
        refused(
            net(&["tcp/10.0.0.2:7447"], false, false),
            &["tcp/10.0.0.2:7447", "plain = true", "--net-plain", "tls/"],
        );
        refused(
            net(&["tcp/10.0.0.2:7447"], true, false),
            &["tcp/10.0.0.2:7447", "plain"],
        );
        refused(
            net(&["tls/10.0.0.2:7447"], false, false),
            &["tls/10.0.0.2:7447", "--net-tls-ca"],
        );
        let mut no_key = net(&["tls/10.0.0.2:7447"], true, false);
        no_key.net_tls_key = None;
        refused(no_key, &["--net-tls-key"]);
        refused(
            net(&["udp/10.0.0.2:7447"], true, false),
            &["udp/10.0.0.2:7447", "expected a tls/HOST:PORT"],
        );
        refused(
            net(&["tls/10.0.0.2:7447", "tcp/10.0.0.3:7447"], true, true),
            &["tls/10.0.0.2:7447", "tcp/10.0.0.3:7447", "mixed"],
        );
        refused(
            net(&["tls/10.0.0.2:7447"], true, true),
            &["plain TCP is chosen", "tls/"],
        );
        refused(
            net(&["tcp/10.0.0.2:7447"], true, true),
            &["plain TCP is chosen", "--net-tls-ca"],
        );
    }
}
