//! `deploy/pipeline.toml`: the run and the supervision settings. Every number is checked
//! against the range where it means something before anything uses it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use seeker_process::bounds::{DAY_S, OutOfRange, Range};
use seeker_process::wake::{MAX_LEAD_US, Wake};

use crate::hosts::{HostConfig, NetConfig};
use crate::policy::RestartPolicy;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    pub run: RunConfig,
    pub supervise: SuperviseConfig,
    pub latency: LatencyConfig,
    /// `[view]`; a config without it runs no viewer.
    #[serde(default)]
    pub view: ViewConfig,
    /// `[net]`: what the hosts of a split run share.
    #[serde(default)]
    pub net: NetConfig,
    /// `[hosts.NAME]`: where each service runs when the run spans hosts (`--host NAME`).
    #[serde(default)]
    pub hosts: BTreeMap<String, HostConfig>,
}

/// `[view]`: the live view (the `viewer` service) beside the pipeline.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewConfig {
    /// Start the viewer with the pipeline (`--view`).
    pub enabled: bool,
    /// The Foxglove WebSocket's address.
    pub ws: String,
    /// The page's address.
    pub http: String,
    /// Web origins whose pages may connect besides the viewer's own (the Foxglove app's).
    #[serde(default)]
    pub allowed_origins: Vec<String>,
}

impl Default for ViewConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            ws: "127.0.0.1:8765".into(),
            http: "127.0.0.1:8080".into(),
            allowed_origins: Vec::new(),
        }
    }
}

fn paper_robots() -> usize {
    seeker_protocol::settings::PAPER_ROBOTS
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub seconds: f64,
    pub source: String,
    pub world: String,
    /// Robots in the live game (the paper's three where the file says nothing).
    #[serde(default = "paper_robots")]
    pub robots: usize,
    pub seed: u64,
    pub rate: String,
    pub model: PathBuf,
    pub decoder: String,
    pub report: String,
    pub record: String,
    pub record_topics: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperviseConfig {
    pub ready_timeout_s: f64,
    pub stop_timeout_s: f64,
    /// At most this many restarts of one service within `restart_window_s`.
    pub max_restarts: u32,
    pub restart_window_s: f64,
    pub backoff_ms: u64,
    /// A service that has run this long since its restart starts the backoff over.
    pub stable_after_s: f64,
    pub upstream_give_up_s: f64,
    /// Labels to a segment of the classifier's ledger (and frames to one of a forwarding
    /// bridge's): the supervisor folds each closed segment into the run's account and deletes it.
    #[serde(default = "ledger_segment_labels")]
    pub ledger_segment_labels: u64,
}

fn ledger_segment_labels() -> u64 {
    seeker_report::ledger::SEGMENT_RECORDS
}

/// `[latency]`: how the stages wait for their frames, and real-time scheduling.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatencyConfig {
    /// Every stage's and the source's wake strategy.
    pub wake: Wake,
    /// Exceptions by service name.
    #[serde(default)]
    pub wake_by_service: BTreeMap<String, Wake>,
    pub lead_us: u64,
    pub spin_budget_us: u64,
    pub realtime: bool,
    /// The classifier's SCHED_FIFO priority; each service upstream of it one higher.
    pub priority: u8,
    /// Each stage rehearses the previous frame in its predictive wait's window (so the frame
    /// finds warm caches); false leaves it out, to measure what it buys.
    #[serde(default = "rehearse_by_default")]
    pub rehearse: bool,
}

fn rehearse_by_default() -> bool {
    true
}

/// The accepted ranges of `[latency]`.
pub const LEAD_US: Range = Range::non_negative(MAX_LEAD_US as f64, "µs");
pub const SPIN_BUDGET_US: Range = Range::positive(MAX_LEAD_US as f64, "µs");
/// Room above for the five services upstream of the classifier across two hosts (this host's
/// three, and a sending host's tracker and source above its bridge), under the kernel's 99.
pub const PRIORITY: Range = Range::positive(93.0, "");

impl LatencyConfig {
    pub fn check(&self) -> Result<(), OutOfRange> {
        LEAD_US.check("latency.lead_us", self.lead_us as f64)?;
        SPIN_BUDGET_US.check("latency.spin_budget_us", self.spin_budget_us as f64)?;
        PRIORITY.check("latency.priority", f64::from(self.priority))?;
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read the pipeline config {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a valid pipeline config: {message}")]
    Syntax { path: PathBuf, message: String },
    #[error("{path}: {source}")]
    Value { path: PathBuf, source: OutOfRange },
}

/// Reads and parses the config file (its values are checked by [`SuperviseConfig::check`] and
/// the run plan).
pub fn load(path: &Path) -> Result<FileConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

/// Parses config text; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<FileConfig, ConfigError> {
    let config: FileConfig = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let value = |source| ConfigError::Value {
        path: path.to_owned(),
        source,
    };
    config.supervise.check().map_err(value)?;
    config.latency.check().map_err(value)?;
    Ok(config)
}

/// How long the supervisor waits for what, and how it restarts: the checked form of
/// [`SuperviseConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct Supervision {
    pub ready_timeout: Duration,
    pub stop_timeout: Duration,
    pub restart: RestartPolicy,
    /// Passed to every stage as `--give-up-s`.
    pub upstream_give_up_s: f64,
    /// Records to a ledger segment.
    pub ledger_segment: u64,
}

/// The accepted ranges of `[supervise]`.
pub const READY_TIMEOUT: Range = Range::positive(3_600.0, "s");
pub const STOP_TIMEOUT: Range = Range::positive(3_600.0, "s");
pub const MAX_RESTARTS: Range = Range::non_negative(1_000.0, "");
/// Up to a week: a window as long as the run makes `max_restarts` a count for the run.
pub const RESTART_WINDOW: Range = Range::positive(7.0 * DAY_S, "s");
pub const STABLE_AFTER: Range = Range::non_negative(DAY_S, "s");
pub const BACKOFF_MS: Range = Range::non_negative(60_000.0, "ms");
pub const UPSTREAM_GIVE_UP: Range = Range::positive(DAY_S, "s");
/// Up to 2^24 labels (6.3 GB of segment).
pub const LEDGER_SEGMENT: Range = Range::positive(16_777_216.0, "labels");

impl SuperviseConfig {
    pub fn check(&self) -> Result<Supervision, OutOfRange> {
        MAX_RESTARTS.check("supervise.max_restarts", self.max_restarts as f64)?;
        BACKOFF_MS.check("supervise.backoff_ms", self.backoff_ms as f64)?;
        LEDGER_SEGMENT.check(
            "supervise.ledger_segment_labels",
            self.ledger_segment_labels as f64,
        )?;
        Ok(Supervision {
            ready_timeout: READY_TIMEOUT
                .seconds("supervise.ready_timeout_s", self.ready_timeout_s)?,
            stop_timeout: STOP_TIMEOUT.seconds("supervise.stop_timeout_s", self.stop_timeout_s)?,
            restart: RestartPolicy {
                max_restarts: self.max_restarts,
                restart_window: RESTART_WINDOW
                    .seconds("supervise.restart_window_s", self.restart_window_s)?,
                backoff: Duration::from_millis(self.backoff_ms),
                stable_after: STABLE_AFTER
                    .seconds("supervise.stable_after_s", self.stable_after_s)?,
            },
            upstream_give_up_s: UPSTREAM_GIVE_UP
                .check("supervise.upstream_give_up_s", self.upstream_give_up_s)?,
            ledger_segment: self.ledger_segment_labels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../../deploy/pipeline.toml");

    /// The committed config with one `key = value` line replaced.
    fn with(key: &str, value: &str) -> String {
        GOOD.lines()
            .map(|l| {
                if l.split('=').next().map(str::trim) == Some(key) {
                    format!("{key} = {value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn the_committed_config_is_valid() {
        let c = parse(GOOD, Path::new("pipeline.toml")).unwrap();
        let s = c.supervise.check().unwrap();
        assert_eq!(s.restart.max_restarts, 5);
        assert_eq!(s.restart.restart_window, Duration::from_secs(60));
        assert_eq!(s.restart.stable_after, Duration::from_secs(10));
    }

    /// One row per class of bad value, for every number in `[supervise]`: the error names the
    /// key, the value and the accepted range.
    #[test]
    fn every_bad_number_in_the_file_is_refused_by_key() {
        let rows = [
            ("ready_timeout_s", "nan"),
            ("ready_timeout_s", "inf"),
            ("ready_timeout_s", "-1"),
            ("ready_timeout_s", "0"),
            ("ready_timeout_s", "1e300"),
            ("stop_timeout_s", "nan"),
            ("stop_timeout_s", "-inf"),
            ("stop_timeout_s", "0"),
            ("stop_timeout_s", "1e19"),
            ("upstream_give_up_s", "nan"),
            ("upstream_give_up_s", "-30"),
            ("upstream_give_up_s", "0"),
            ("upstream_give_up_s", "1e300"),
            ("backoff_ms", "3600000"),
            ("max_restarts", "100000"),
            ("restart_window_s", "0"),
            ("restart_window_s", "nan"),
            ("restart_window_s", "1e9"),
            ("stable_after_s", "-1"),
            ("stable_after_s", "inf"),
        ];
        let rows = rows.map(|(k, v)| (format!("supervise.{k}"), k, v));
        let latency = [
            ("lead_us", "20000"),
            ("spin_budget_us", "0"),
            ("spin_budget_us", "17000"),
            ("priority", "0"),
            ("priority", "97"),
        ]
        .map(|(k, v)| (format!("latency.{k}"), k, v));
        for (name, key, value) in rows.into_iter().chain(latency) {
            let text = with(key, value);
            let err = parse(&text, Path::new("p.toml"))
                .expect_err(&format!("{key} = {value} was accepted"))
                .to_string();
            assert!(
                err.contains(&name) && err.contains(" in "),
                "{key} = {value}: {err}"
            );
        }
        let err = parse(&with("wake", "\"fast\""), Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("wake") && err.contains("predictive"), "{err}");
        // Numbers TOML itself cannot hold in the key's type are a syntax error naming the key.
        for (key, value) in [("max_restarts", "-1"), ("backoff_ms", "1.5")] {
            let err = parse(&with(key, value), Path::new("p.toml"))
                .unwrap_err()
                .to_string();
            assert!(err.contains(key), "{key} = {value}: {err}");
        }
    }
}
