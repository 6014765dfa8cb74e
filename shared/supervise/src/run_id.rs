//! A run's identity, and the names derived from it: its scratch directory and its iceoryx2
//! prefix. Both carry the supervisor's pid, so a later run can tell a dead run's leftovers
//! (its supervisor killed before it could clean up) from a live run's, and remove them.

use std::path::{Path, PathBuf};

/// What every run directory's name starts with.
const DIR_PREFIX: &str = "seeker-run-";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId {
    pub pid: u32,
    pub nonce: u32,
}

impl RunId {
    /// This process's run, made distinct from an earlier one of a reused pid by the clock.
    pub fn new() -> Self {
        Self {
            pid: std::process::id(),
            nonce: (seeker_frames::monotonic_ns() % 1_000_000_000) as u32,
        }
    }

    pub fn dir_name(&self) -> String {
        format!("{DIR_PREFIX}{}x{}", self.pid, self.nonce)
    }

    /// The prefix of the run's iceoryx2 files (shared memory and bookkeeping).
    pub fn bus_prefix(&self) -> String {
        format!("sk{}x{}_", self.pid, self.nonce)
    }

    pub fn parse(dir_name: &str) -> Option<Self> {
        let (pid, nonce) = dir_name.strip_prefix(DIR_PREFIX)?.split_once('x')?;
        Some(Self {
            pid: pid.parse().ok()?,
            nonce: nonce.parse().ok()?,
        })
    }

    /// Whether the run's supervisor still lives.
    pub fn is_alive(&self) -> bool {
        Path::new(&format!("/proc/{}", self.pid)).exists()
    }
}

impl Default for RunId {
    fn default() -> Self {
        Self::new()
    }
}

/// The runs under `dir` whose supervisor is gone, with their directories.
pub fn dead_runs(dir: &Path) -> Vec<(RunId, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<_> = entries
        .flatten()
        .filter_map(|e| {
            let id = RunId::parse(&e.file_name().to_string_lossy())?;
            (!id.is_alive()).then(|| (id, e.path()))
        })
        .collect();
    out.sort_by_key(|(id, _)| (id.pid, id.nonce));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_only_dead_runs_are_found() {
        let me = RunId::new();
        assert_eq!(RunId::parse(&me.dir_name()), Some(me));
        assert!(me.bus_prefix().starts_with(&format!("sk{}x", me.pid)));
        assert_eq!(RunId::parse("seeker-run-12"), None);
        assert_eq!(RunId::parse("other-1x2"), None);
        let dir = tempfile::tempdir().unwrap();
        // pid_max is at most 2^22: this pid cannot be alive.
        let dead = RunId {
            pid: 4_194_305,
            nonce: 7,
        };
        for id in [me, dead] {
            std::fs::create_dir(dir.path().join(id.dir_name())).unwrap();
        }
        std::fs::create_dir(dir.path().join("unrelated")).unwrap();
        let found = dead_runs(dir.path());
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].0, dead);
    }
}
