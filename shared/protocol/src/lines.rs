//! What a service tells its supervisor on stdout: `seeker:ready {json}` once its ports are
//! open, `seeker:summary {json}` as it ends. Both sides use these types: a field missing,
//! renamed or unknown is an error the supervisor reports, never a silent `None`. Anything else
//! on stdout is the service's own output, passed through.

use std::io::Write;

use serde::{Deserialize, Deserializer, Serialize};

use seeker_process::realtime::RealtimeStatus;
use seeker_process::wake::{Wake, WakeStats};
use seeker_report::{NetworkHop, ViewSummary};

pub const READY: &str = "seeker:ready";
pub const SUMMARY: &str = "seeker:summary";

/// An `Option` that must be there, as `null` if empty: without this, serde reads a missing
/// field as `None`, and a field renamed on one side would silently read as nothing.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

/// How a process on the bus waits, and the scheduling it got.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheduling {
    /// The wake strategy in effect (`auto` resolved).
    pub wake: Wake,
    pub realtime: RealtimeStatus,
}

/// A source's clock: frame 0's time, and the first frame it sends (a restart's is later).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceClock {
    pub epoch_ns: u64,
    pub first_seq: u64,
}

/// What a service says once its ports are open.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ready {
    /// `None` from a process that paces nothing (the recorder).
    #[serde(deserialize_with = "present")]
    pub scheduling: Option<Scheduling>,
    /// A source's.
    #[serde(deserialize_with = "present")]
    pub clock: Option<SourceClock>,
}

/// What a service says as it ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Frames it handled: published, passed on, labelled, written, shown or sent.
    pub frames: u64,
    /// A source's last frame (the bridge's too, on the host it feeds).
    #[serde(deserialize_with = "present")]
    pub last_seq: Option<u64>,
    /// Frames it dropped as malformed.
    pub malformed: u64,
    /// How it waited; `None` from a process that paces nothing.
    #[serde(deserialize_with = "present")]
    pub wake: Option<WakeStats>,
    /// The viewer's account of what it showed.
    #[serde(deserialize_with = "present")]
    pub view: Option<ViewSummary>,
    /// A receiving bridge's: the network hop as it timed it, and what it could not take.
    #[serde(deserialize_with = "present")]
    pub network: Option<NetworkSummary>,
    /// A live feed's account of its datagrams (boxed: most lines have none).
    #[serde(deserialize_with = "present")]
    pub feed: Option<Box<seeker_report::FeedReport>>,
}

impl Summary {
    /// A service that handled `frames`, dropped `malformed` and waited as `wake` says.
    pub fn new(frames: u64, malformed: u64, wake: Option<WakeStats>) -> Self {
        Self {
            frames,
            last_seq: None,
            malformed,
            wake,
            view: None,
            network: None,
            feed: None,
        }
    }
}

/// A receiving bridge's account of the network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSummary {
    pub hop: NetworkHop,
    /// Frames refused (malformed, of another layout).
    pub refused: u64,
    /// Frames that came before the hosts' clock offset was known (untimed).
    pub before_the_clock: u64,
}

fn say<T: Serialize>(tag: &str, value: &T) {
    let json = serde_json::to_string(value).expect("a service's line serializes");
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{tag} {json}");
    let _ = out.flush();
}

/// Tells the supervisor the service is ready (its ports are open).
pub fn say_ready(ready: &Ready) {
    say(READY, ready);
}

/// Tells the supervisor what the service did, as it ends.
pub fn say_summary(summary: &Summary) {
    say(SUMMARY, summary);
}

/// A line a supervisor read from a service.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    Ready(Ready),
    Summary(Summary),
    /// The service's own output.
    Other(String),
}

/// A ready or summary line the supervisor cannot read: the service speaks another protocol.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("a {tag} line the supervisor cannot read ({reason}): {line}")]
pub struct LineError {
    pub tag: &'static str,
    pub reason: String,
    pub line: String,
}

pub fn parse_line(text: &str) -> Result<Line, LineError> {
    fn parse<T: for<'de> Deserialize<'de>>(
        tag: &'static str,
        rest: &str,
        line: &str,
    ) -> Result<T, LineError> {
        serde_json::from_str(rest.trim()).map_err(|e| LineError {
            tag,
            reason: e.to_string(),
            line: line.to_string(),
        })
    }
    if let Some(rest) = text.strip_prefix(READY) {
        parse(READY, rest, text).map(Line::Ready)
    } else if let Some(rest) = text.strip_prefix(SUMMARY) {
        parse(SUMMARY, rest, text).map(Line::Summary)
    } else {
        Ok(Line::Other(text.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line<T: Serialize>(tag: &str, value: &T) -> String {
        format!("{tag} {}", serde_json::to_string(value).unwrap())
    }

    #[test]
    fn lines_round_trip() {
        let ready = Ready {
            scheduling: Some(Scheduling {
                wake: Wake::Predictive,
                realtime: RealtimeStatus::Fifo {
                    priority: 53,
                    memory: "locked".into(),
                },
            }),
            clock: Some(SourceClock {
                epoch_ns: 12,
                first_seq: 3,
            }),
        };
        assert_eq!(
            parse_line(&line(READY, &ready)),
            Ok(Line::Ready(ready.clone()))
        );
        let summary = Summary {
            last_seq: Some(599),
            view: Some(ViewSummary {
                frames_shown: 5,
                ..Default::default()
            }),
            ..Summary::new(600, 2, Some(WakeStats::default()))
        };
        assert_eq!(
            parse_line(&line(SUMMARY, &summary)),
            Ok(Line::Summary(summary))
        );
        assert_eq!(parse_line("hello"), Ok(Line::Other("hello".into())));
    }

    #[test]
    fn a_missing_renamed_or_unknown_field_is_an_error_not_a_none() {
        let missing = r#"seeker:ready {"scheduling": null}"#;
        let e = parse_line(missing).unwrap_err();
        assert!(e.reason.contains("clock"), "{e}");
        let renamed = r#"seeker:ready {"scheduling": null, "clocks": null}"#;
        assert!(parse_line(renamed).unwrap_err().reason.contains("clocks"));
        let summary = r#"seeker:summary {"frames": 1, "malformed": 0, "wake": null, "view": null, "network": null}"#;
        assert!(parse_line(summary).unwrap_err().reason.contains("last_seq"));
        assert!(parse_line("seeker:summary not json").is_err());
    }
}
