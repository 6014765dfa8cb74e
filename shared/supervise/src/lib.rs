//! The supervisor's logic as a library, so it can be tested without starting a process:
//!
//! - [`config`]: `deploy/pipeline.toml`, every number checked;
//! - [`hosts`]: `[hosts]`, each host's share of a run that spans hosts;
//! - [`source`]: what `live` or `replay:FILE` means — decided here and nowhere else;
//! - [`plan`]: the run's settings, resolved and checked; its services, their settings and order;
//! - [`policy`]: which endings are crashes, the backoff, the restart limit;
//! - [`restarts`]: the restart log of a run, read off the labels it published;
//! - [`said`]: what the services said on their ready and summary lines, summed;
//! - [`account`]: the run's report, from its ledger, what was said and what each process cost;
//! - [`tally`]: the run's account as it goes, the ledgers' closed segments folded in;
//! - [`state`]: per-service state: restart counts, restarts waiting out their backoff, crashes;
//! - [`run_id`]: the names a run's files carry, so a dead run's can be found.
//!
//! `services/supervisor` is the thin shell that spawns, watches and stops the processes.
//!
//! ```
//! use seeker_supervise::source::{Source, SourceError, resolve};
//! assert_eq!(resolve("live", "vision")?, Source::Live { world: "vision".into() });
//! assert_eq!(resolve("bridge:track", "vision")?, Source::Bridge); // the run's second half
//! assert!(matches!(resolve("live", "mars"), Err(SourceError::BadWorld(_))));
//! assert!(resolve("replay:no-such.mcap", "vision").is_err()); // the file is read to decide
//! # Ok::<(), SourceError>(())
//! ```

pub mod account;
pub mod config;
pub mod hosts;
pub mod policy;
pub mod restarts;
pub mod run_plan;
pub mod said;
pub mod source;
pub mod state;
pub mod tally;

pub use config::{FileConfig, Supervision};
pub use policy::{Ending, RestartPolicy, Verdict};
pub use run_plan::{NetOverrides, Overrides, RunPlan, RunSettings};
pub use seeker_protocol::settings::{Launch, Resume};
pub use seeker_protocol::{Role, ServiceKind};
pub use source::{Source, VisionFile};
pub mod run_id;
pub use run_id::RunId;
