//! `deploy/pipeline.toml`: the run and the supervision settings. Every number is checked
//! against the range where it means something before anything uses it.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use seeker_service::bounds::{DAY_S, OutOfRange, Range};

use crate::policy::RestartPolicy;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    pub run: RunConfig,
    pub supervise: SuperviseConfig,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub seconds: f64,
    pub source: String,
    pub world: String,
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
    pub max_restarts: u32,
    pub backoff_ms: u64,
    pub upstream_give_up_s: f64,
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
    config
        .supervise
        .check()
        .map_err(|source| ConfigError::Value {
            path: path.to_owned(),
            source,
        })?;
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
}

/// The accepted ranges of `[supervise]`.
pub const READY_TIMEOUT: Range = Range::positive(3_600.0, "s");
pub const STOP_TIMEOUT: Range = Range::positive(3_600.0, "s");
pub const MAX_RESTARTS: Range = Range::non_negative(1_000.0, "");
pub const BACKOFF_MS: Range = Range::non_negative(60_000.0, "ms");
pub const UPSTREAM_GIVE_UP: Range = Range::positive(DAY_S, "s");

impl SuperviseConfig {
    pub fn check(&self) -> Result<Supervision, OutOfRange> {
        MAX_RESTARTS.check("supervise.max_restarts", self.max_restarts as f64)?;
        BACKOFF_MS.check("supervise.backoff_ms", self.backoff_ms as f64)?;
        Ok(Supervision {
            ready_timeout: READY_TIMEOUT
                .seconds("supervise.ready_timeout_s", self.ready_timeout_s)?,
            stop_timeout: STOP_TIMEOUT.seconds("supervise.stop_timeout_s", self.stop_timeout_s)?,
            restart: RestartPolicy {
                max_restarts: self.max_restarts,
                backoff: Duration::from_millis(self.backoff_ms),
            },
            upstream_give_up_s: UPSTREAM_GIVE_UP
                .check("supervise.upstream_give_up_s", self.upstream_give_up_s)?,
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
        ];
        for (key, value) in rows {
            let text = with(key, value);
            let err = parse(&text, Path::new("p.toml"))
                .expect_err(&format!("{key} = {value} was accepted"))
                .to_string();
            assert!(
                err.contains(&format!("supervise.{key}")) && err.contains(" in "),
                "{key} = {value}: {err}"
            );
        }
        // Numbers TOML itself cannot hold in the key's type are a syntax error naming the key.
        for (key, value) in [("max_restarts", "-1"), ("backoff_ms", "1.5")] {
            let err = parse(&with(key, value), Path::new("p.toml"))
                .unwrap_err()
                .to_string();
            assert!(err.contains(key), "{key} = {value}: {err}");
        }
    }
}
