//! What every Seeker process shares: its `main` ([`main`]: logging to stderr under `RUST_LOG`,
//! an error as `NAME: error: …` and exit code 1), rates, checked numbers, wake strategies and
//! real-time scheduling. What a service tells its supervisor is `seeker_protocol`'s.
//!
//! A service's `main` is one line over its `run`; a source's `--rate` is a rate or "max":
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     seeker_process::main("my-stage", || Ok(())) // logs under RUST_LOG; an error exits 1
//! }
//! ```
//!
//! ```
//! use seeker_process::SendingRate;
//! let rate: SendingRate = "30".parse()?;
//! assert_eq!(rate.period(), Some(std::time::Duration::from_secs_f64(1.0 / 30.0)));
//! assert_eq!("max".parse::<SendingRate>()?.period(), None); // as fast as the pipeline takes frames
//! assert!("fast".parse::<SendingRate>().unwrap_err().contains("or \"max\""));
//! # Ok::<(), String>(())
//! ```

use std::process::ExitCode;

pub mod bounds;
pub mod realtime;
mod sending_rate;
pub mod stage;
pub mod wake;
pub use sending_rate::SendingRate;

/// Logs to stderr, filtered by `RUST_LOG` (default: warnings), each line starting with the
/// process's name (its services share the supervisor's stderr).
pub fn init_logging(service: &'static str) {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .event_format(Named {
            name: service,
            format: tracing_subscriber::fmt::format().with_target(false),
        })
        .try_init();
    tracing::info!("starting");
}

/// The default line, after the process's name.
struct Named<F> {
    name: &'static str,
    format: F,
}

impl<S, N, F> tracing_subscriber::fmt::FormatEvent<S, N> for Named<F>
where
    S: tracing::Subscriber + for<'a> tracing_subscriber::registry::LookupSpan<'a>,
    N: for<'a> tracing_subscriber::fmt::FormatFields<'a> + 'static,
    F: tracing_subscriber::fmt::FormatEvent<S, N>,
{
    fn format_event(
        &self,
        ctx: &tracing_subscriber::fmt::FmtContext<'_, S, N>,
        mut writer: tracing_subscriber::fmt::format::Writer<'_>,
        event: &tracing::Event<'_>,
    ) -> std::fmt::Result {
        write!(writer, "{}: ", self.name)?;
        self.format.format_event(ctx, writer, event)
    }
}

/// A process's `main`: logging, then `run`. An error ends it with `NAME: error: …` (the whole
/// chain of causes) on stderr and exit code 1.
pub fn main(name: &'static str, run: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    init_logging(name);
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
