//! The contract between the supervisor and its services, written once and used by both sides:
//!
//! - [`services`]: the table of service kinds — binary, role, start order, half of a split run;
//! - [`settings`]: one struct per kind, which the supervisor's plan renders to argv
//!   ([`to_args`]) and the service parses with clap; the bus's environment ([`BusArgs`]);
//! - [`lines`]: the ready and summary lines a service prints for its supervisor.
//!
//! No flag is spelled as a string anywhere else: a flag is a settings field's name.
//!
//! ```
//! use clap::Parser;
//! use seeker_protocol::{settings::ClassifierSettings, to_args};
//! #[derive(Parser)]
//! struct Classifier {
//!     #[command(flatten)]
//!     settings: ClassifierSettings,
//! }
//! let parse = |argv: Vec<String>| Classifier::try_parse_from(["crf-classifier".to_string()].into_iter().chain(argv));
//! let given = parse(vec!["--model".into(), "m.model".into(), "--decoder".into(), "lag:30".into()])?.settings;
//! let rendered = to_args(&given); // the supervisor's argv for the service
//! assert_eq!(parse(rendered)?.settings, given); // the service parses what it was given
//! # Ok::<(), clap::Error>(())
//! ```

pub mod lines;
mod render;
pub mod services;
pub mod settings;

pub use lines::{Line, Ready, Summary, parse_line, say_ready, say_summary};
pub use render::to_args;
pub use services::{Half, Role, ServiceKind};
pub use settings::{BusArgs, Delivery, Launch, Settings};

/// Every flag a service takes, as `--name`: its settings' and its wake strategy's, of every
/// kind. What a check that no flag is spelled elsewhere looks for.
pub fn service_flags() -> std::collections::BTreeSet<String> {
    use clap::Args;
    use settings::*;
    let commands = [
        SimSettings::augment_args(clap::Command::new("s")),
        ReplaySettings::augment_args(clap::Command::new("s")),
        SslReceiveSettings::augment_args(clap::Command::new("s")),
        TrackerSettings::augment_args(clap::Command::new("s")),
        FeatureSettings::augment_args(clap::Command::new("s")),
        ClassifierSettings::augment_args(clap::Command::new("s")),
        RecorderSettings::augment_args(clap::Command::new("s")),
        ViewerSettings::augment_args(clap::Command::new("s")),
        BridgeSettings::augment_args(clap::Command::new("s")),
        seeker_process::wake::WakeArgs::augment_args(clap::Command::new("s")),
    ];
    commands
        .iter()
        .flat_map(|c| c.get_arguments().filter_map(|a| a.get_long()))
        .map(|long| format!("--{long}"))
        .collect()
}
