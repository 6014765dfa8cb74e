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
    /// Export a recording's observations: CSV (positions, or every observation function) or
    /// CRFsuite's attribute format.
    Export(commands::export::Args),
    /// Import another system's detections (as VisionFrames) or tracks with labels (as
    /// labelled TrackFrames), CSV plain or gzipped.
    Import(commands::import::Args),
    /// A label recording's latencies window by window: capture to publication and to the
    /// recorder's receipt, and deadline misses (does a long run drift?).
    Latency(commands::latency::Args),
    /// Measure a real SSL log's vision noise and timing, beside the camera model's defaults.
    CalibrateVision(commands::calibrate::Args),
    /// List the CRF's features (the paper's seven families) with counts per family.
    Features(commands::features::Args),
    /// Train a CRF at one λ: no regularization, ℓ2, or ℓ1 (projected CG or OWL-QN).
    Train(commands::train::Args),
    /// Walk the ℓ1 regularization path, pick λ* on hold-out data (and ℓ2 over the grid).
    Path(commands::path::Args),
    /// A model's error on a labelled recording (viterbi, filter or lag:N).
    Eval(commands::eval::Args),
    /// Inspect a model file.
    #[command(subcommand)]
    Model(commands::model::Command),
    /// Reproduce the paper: six datasets, the ℓ1 path, ℓ2 and no regularization, Tables I–III,
    /// Figures 2–3 (--quick for the smoke test).
    Reproduce(commands::reproduce::Args),
    /// The learning curve: live and offline test error against minutes of training game, both
    /// likelihoods, both sources (--quick for the smoke test).
    LearningCurve(commands::learning::Args),
    /// Across team sizes: the agent model's live error on tag games of 3, 6, 11 and 22 robots,
    /// trained on each size, on three robots, and on a mix.
    Teams(commands::teams::Args),
    /// The cost–error front: test error against measured cost per frame for ℓ1, group-ℓ1 and
    /// cost-weighted group-ℓ1, both catalogs, both likelihoods, both sources (--quick).
    Frontier(commands::frontier::Args),
    /// Run the live pipeline's twin in this process (--in-process): threads instead of
    /// services, channels instead of shared memory.
    Run(commands::run::Args),
    /// Benchmarks against the methods a user would otherwise pick, on the same frames.
    #[command(subcommand)]
    Benchmark(commands::benchmark::Command),
    /// Every agent's activity and the agent it concerns: train the activity model on
    /// recordings with activities, or score one.
    #[command(subcommand)]
    Activities(commands::activities::Command),
    /// Play a league log onto the network (ssl-vision, tracker and referee feeds) at its
    /// recorded pace, as the league's ssl-log-player does: rehearse a live setup from a file.
    Play(commands::play::Args),
    /// Play a recording in the live view's page (http://127.0.0.1:8080/) and to Foxglove,
    /// with play, pause and seek.
    View(commands::view::Args),
    /// Visit a run's network as another host would: whether its doors let this one in (TLS,
    /// a certificate), and what it can see and publish there (the access list).
    Peek(commands::peek::Args),
}

fn main() -> std::process::ExitCode {
    // Like any Unix tool, stop quietly when the reader of our output goes away (`| head`).
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
        Command::Import(a) => commands::import::run(a),
        Command::Latency(a) => commands::latency::run(a),
        Command::Benchmark(c) => commands::benchmark::run(c),
        Command::Activities(c) => commands::activities::run(c),
        Command::CalibrateVision(a) => commands::calibrate::run(a),
        Command::Features(a) => commands::features::run(a),
        Command::Train(a) => commands::train::run(a),
        Command::Path(a) => commands::path::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Model(c) => commands::model::run(c),
        Command::Run(a) => commands::run::run(a),
        Command::View(a) => commands::view::run(a),
        Command::Play(a) => commands::play::run(a),
        Command::Peek(a) => commands::peek::run(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::LearningCurve(a) => commands::learning::run(a),
        Command::Teams(a) => commands::teams::run(a),
        Command::Frontier(a) => commands::frontier::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
