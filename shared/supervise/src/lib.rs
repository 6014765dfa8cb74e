//! The supervisor's logic as a library, so it can be tested without starting a process:
//!
//! - [`config`]: `deploy/pipeline.toml`, every number checked;
//! - [`hosts`]: `[hosts]`, each host's share of a run that spans hosts;
//! - [`source`]: what `live` or `replay:FILE` means — decided here and nowhere else;
//! - [`plan`]: the services of a run, their arguments and order, and each restart's command;
//! - [`policy`]: which endings are crashes, the backoff, the restart limit;
//! - [`restarts`]: the restart log of a run, read off the labels it published;
//! - [`state`]: per-service state: restart counts, restarts waiting out their backoff, crashes;
//! - [`run_id`]: the names a run's files carry, so a dead run's can be found.
//!
//! `services/supervisor` is the thin shell that spawns, watches and stops the processes.

pub mod config;
pub mod hosts;
pub mod plan;
pub mod policy;
pub mod restarts;
pub mod source;
pub mod state;

pub use config::{FileConfig, Supervision};
pub use plan::{Overrides, Resume, Role, RunPlan, ServiceSpec};
pub use policy::{Ending, RestartPolicy, Verdict};
pub use source::{Source, VisionFile};
pub mod run_id;
pub use run_id::RunId;
