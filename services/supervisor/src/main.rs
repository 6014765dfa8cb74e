//! `supervisor`: runs the live pipeline and writes its report, whether the run succeeded or
//! not. The decisions (the plan, the restart policy, what the services said, the report) are
//! `seeker_supervise`'s; `pipeline` spawns, watches and stops the processes; this file ties
//! them to one run's files: its id, its bus, its ledger and recording, and what it leaves.

mod args;
mod child;
mod pipeline;
mod recording;
mod run_files;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, anyhow};
use clap::Parser;

use seeker_bus::{cleanup_run, leftover_files};
use seeker_supervise::account::{self, Ingredients};
use seeker_supervise::tally::Tally;
use seeker_supervise::{RunId, RunPlan, ServiceKind, config};

use args::Args;
use pipeline::{Launcher, Pipeline};
use run_files::{bin_dir, bus_of, clean_dead_runs};

fn main() -> std::process::ExitCode {
    seeker_process::main("pipeline", || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    let scratch = std::env::temp_dir();
    clean_dead_runs(&scratch);
    let id = RunId::new();
    let run_dir = scratch.join(id.dir_name());
    let config = config::load(&args.config)?;
    let plan = RunPlan::new(config, args.overrides(), run_dir.clone())?;
    let bins = bin_dir(&args)?;
    std::fs::create_dir_all(&run_dir)
        .with_context(|| format!("cannot create {}", run_dir.display()))?;
    let bus = bus_of(&id, &run_dir, plan.run.pace.is_max());
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
            .context("cannot handle Ctrl-C")?;
    }
    eprintln!(
        "pipeline: {} · model {} · rate {} ({} Hz frames) · {} s{}",
        plan.run.source.describe(),
        plan.run.model.display(),
        plan.run.pace,
        seeker_frames::format_hz(plan.run.frame_rate.hz()),
        plan.run.seconds,
        if plan.run.latency.realtime {
            " · realtime"
        } else {
            ""
        }
    );
    let mut p = Pipeline::new(plan.run.frame_rate);
    let env = bus.env();
    let launcher = Launcher {
        bins: &bins,
        env: &env,
    };
    let outcome = p.supervise(&plan, &launcher, &interrupted);
    // Whatever happened, leave nothing behind and write the report.
    let cleaned = cleanup_run(&bus);
    let leftovers = leftover_files(&bus);
    // What the ledgers still hold, after the segments folded as the run went (a long run's
    // labels never sit in memory at once). A forwarding host labels nothing: what it sent, and
    // what each crash there cost, are in its bridges' ledger (a killed bridge's frames too).
    let read = p.tally.finish(&p.services.crashes, &plan);
    let tally = std::mem::replace(&mut p.tally, Tally::new(plan.run.frame_rate));
    let _ = std::fs::remove_dir_all(&run_dir);
    if let Err(e) = cleaned {
        tracing::warn!("cleaning the run's files: {e}");
    }
    let mut failure = outcome.err().map(|e| format!("{e:#}"));
    if !leftovers.is_empty() && failure.is_none() {
        failure = Some(format!("the run left files behind: {leftovers:?}"));
    }
    if let Err(e) = read {
        failure.get_or_insert(format!("{e}"));
    }
    let gathered = match &plan.run.record {
        Some(out) => recording::gather(out, p.services.restarts(ServiceKind::Recorder.binary()))
            .unwrap_or_else(|e| {
                failure.get_or_insert(format!("{e:#}"));
                recording::Gathered {
                    segments: Vec::new(),
                    receipt: None,
                }
            }),
        None => recording::Gathered {
            segments: Vec::new(),
            receipt: None,
        },
    };
    let report = account::report(Ingredients {
        plan: &plan,
        labels: &tally.labels,
        restarts: tally.restarts,
        segments: &gathered.segments,
        receipt: gathered.receipt.as_ref(),
        said: &p.said,
        restarts_by_service: p.services.restarts_by_service(),
        costs: p.costs(),
        since_source_ready_s: p.source_ready_at.map(|t| t.elapsed().as_secs_f64()),
        forwarded: tally.forwarded,
        ledger_segments_folded: tally.segments_folded,
        failure: failure.clone(),
    });
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &plan.run.report {
        std::fs::write(path, &json)
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", report.table());
    }
    failure.map_or(Ok(()), |f| Err(anyhow!(f)))
}
