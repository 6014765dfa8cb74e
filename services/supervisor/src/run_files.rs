//! A run's files outside its processes: its bus, where the services' binaries are, and what
//! runs whose supervisor died left behind.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use seeker_bus::{BusArgs, Delivery, cleanup_run};
use seeker_process::wake::WakeArgs;
use seeker_supervise::{RunId, run_id};

use crate::args::Args;

/// The run's own bus: its files under the run's directory, lossless when nothing keeps time.
pub fn bus_of(id: &RunId, run_dir: &Path, lossless: bool) -> BusArgs {
    BusArgs {
        bus_prefix: id.bus_prefix(),
        bus_root: run_dir.join("iox2"),
        delivery: if lossless {
            Delivery::Lossless
        } else {
            Delivery::Realtime
        },
        wake: WakeArgs::default(),
    }
}

pub fn bin_dir(args: &Args) -> Result<PathBuf> {
    if let Some(d) = &args.bin_dir {
        return Ok(d.clone());
    }
    let exe = std::env::current_exe().context("cannot find the supervisor's own path")?;
    Ok(exe
        .parent()
        .context("the supervisor lives in no directory")?
        .to_owned())
}

/// Removes what runs whose supervisor died (a `kill -9`, a power cut) left behind.
pub fn clean_dead_runs(scratch: &Path) {
    for (id, dir) in run_id::dead_runs(scratch) {
        let removed = cleanup_run(&bus_of(&id, &dir, true)).unwrap_or(0);
        let _ = std::fs::remove_dir_all(&dir);
        eprintln!(
            "pipeline: removed {removed} iceoryx2 files of a dead run (supervisor pid {})",
            id.pid
        );
    }
}
