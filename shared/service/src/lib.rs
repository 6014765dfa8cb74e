//! What every Seeker process shares: logging to stderr under `RUST_LOG`, and the two lines it
//! prints on stdout for its supervisor — `seeker:ready {json}` once its ports are open, and
//! `seeker:summary {json}` as it ends. Anything else on stdout is ignored.

use std::io::Write;

pub mod bounds;
mod rate;
pub mod realtime;
pub mod wake;
pub use rate::Rate;

use serde::Serialize;
use serde::de::DeserializeOwned;

pub const READY: &str = "seeker:ready";
pub const SUMMARY: &str = "seeker:summary";

/// Logs to stderr, filtered by `RUST_LOG` (default: warnings), each line tagged with the
/// service's name.
pub fn init_logging(service: &'static str) {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    tracing::info!("{service} starting");
}

fn line<T: Serialize>(tag: &str, value: &T) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "{tag} {}",
        serde_json::to_string(value).unwrap_or_default()
    );
    let _ = out.flush();
}

/// Tells the supervisor the service is ready (its ports are open).
pub fn ready<T: Serialize>(details: &T) {
    line(READY, details);
}

/// Tells the supervisor what the service did, as it ends.
pub fn summary<T: Serialize>(details: &T) {
    line(SUMMARY, details);
}

/// A line a supervisor read from a service.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    Ready(serde_json::Value),
    Summary(serde_json::Value),
    Other(String),
}

pub fn parse_line(text: &str) -> Line {
    let parse = |rest: &str| serde_json::from_str(rest.trim()).unwrap_or(serde_json::Value::Null);
    if let Some(rest) = text.strip_prefix(READY) {
        Line::Ready(parse(rest))
    } else if let Some(rest) = text.strip_prefix(SUMMARY) {
        Line::Summary(parse(rest))
    } else {
        Line::Other(text.to_string())
    }
}

/// Reads a field of a summary or ready line.
pub fn field<T: DeserializeOwned>(value: &serde_json::Value, key: &str) -> Option<T> {
    value
        .get(key)
        .and_then(|v| serde_json::from_value(v.clone()).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip() {
        match parse_line(r#"seeker:ready {"epoch_ns": 12}"#) {
            Line::Ready(v) => assert_eq!(field::<u64>(&v, "epoch_ns"), Some(12)),
            other => panic!("{other:?}"),
        }
        assert!(matches!(parse_line("seeker:summary {}"), Line::Summary(_)));
        assert_eq!(parse_line("hello"), Line::Other("hello".into()));
    }
}
