//! `seeker`, the offline tool: one subcommand per job, each a thin layer over the library
//! crates that the live services use too.

use clap::{Parser, Subcommand};

mod commands;
mod progress;

#[derive(Parser)]
#[command(
    name = "seeker",
    version,
    about = "Seeker: real-time activity recognition for multi-robot tag — offline tool"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a labelled dataset (sim or vision source) as an MCAP recording.
    Dataset(commands::dataset::Args),
    /// Summarize an MCAP recording or a real SSL_LOG_FILE.
    Info(commands::info::Args),
    /// Export a recording's positions and labels (CSV).
    Export(commands::export::Args),
    /// Measure a real SSL log's vision noise and timing, beside the camera model's defaults.
    CalibrateVision(commands::calibrate::Args),
}

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dataset(a) => commands::dataset::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Export(a) => commands::export::run(a),
        Command::CalibrateVision(a) => commands::calibrate::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
