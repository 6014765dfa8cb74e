//! SCHED_FIFO and locked memory for a process of the live pipeline, asked for and reported,
//! never required: where the system refuses, the process runs on under the normal scheduler.
//!
//! The priorities are the plan's (`seeker_supervise::run_plan`): the source highest, each stage one
//! below the stage it waits for. A predictive stage spins while it waits; under SCHED_FIFO a
//! spinning task keeps its CPU until a higher-priority task wants it. With upstream higher, the
//! stage that holds the frame is always the highest-priority runnable task (every stage above
//! it has published and gone back to sleep), so it always gets a CPU. The other way round, a
//! spinning downstream stage holds the CPU its upstream needs, and the chain starves.

use serde::{Deserialize, Serialize};

/// What a process asked the scheduler for and got.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "state", rename_all = "lowercase")]
pub enum RealtimeStatus {
    /// Not asked for: the normal scheduler.
    Off,
    /// SCHED_FIFO at `priority`; `memory` says whether mlockall succeeded, or why not.
    Fifo { priority: u8, memory: String },
    /// Refused: the normal scheduler, and why.
    Refused { priority: u8, reason: String },
}

impl RealtimeStatus {
    pub fn is_fifo(&self) -> bool {
        matches!(self, RealtimeStatus::Fifo { .. })
    }

    /// One line for the report's table.
    pub fn describe(&self) -> String {
        match self {
            RealtimeStatus::Off => "off".into(),
            RealtimeStatus::Fifo { priority, memory } => format!("SCHED_FIFO {priority}, {memory}"),
            RealtimeStatus::Refused { priority, reason } => {
                format!("refused SCHED_FIFO {priority}: {reason}")
            }
        }
    }
}

/// Asks for SCHED_FIFO at `priority` for the calling thread (a service's one thread).
pub fn enter(priority: u8) -> RealtimeStatus {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        return RealtimeStatus::Fifo {
            priority,
            memory: "memory not locked yet".into(),
        };
    }
    let err = std::io::Error::last_os_error();
    RealtimeStatus::Refused {
        priority,
        reason: format!(
            "sched_setscheduler: {err} (RLIMIT_RTPRIO {}, CAP_SYS_NICE {})",
            rtprio_limit().map_or("unknown".into(), |l| l.to_string()),
            match has_capability(CAP_SYS_NICE) {
                Some(true) => "held",
                Some(false) => "not held",
                None => "unknown",
            }
        ),
    }
}

/// Locks the process's pages once its setup is done, so that no page fault stalls a frame.
/// `MCL_CURRENT` only: with `MCL_FUTURE` under a memlock limit, a later allocation would fail
/// instead of merely going unlocked. Does nothing unless `status` is SCHED_FIFO.
pub fn lock_memory(status: &mut RealtimeStatus) {
    if let RealtimeStatus::Fifo { memory, .. } = status {
        // SAFETY: mlockall has no memory-safety preconditions.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT) };
        *memory = if rc == 0 {
            "memory locked".into()
        } else {
            let e = std::io::Error::last_os_error();
            tracing::warn!("mlockall refused ({e}); running with unlocked memory");
            format!("memory not locked: mlockall: {e}")
        };
    }
}

/// Timer slack of the calling thread: how late the kernel may fire its timers to batch them
/// (50 µs by default; SCHED_FIFO threads have none).
pub fn set_timer_slack_ns(ns: u64) {
    // SAFETY: PR_SET_TIMERSLACK takes an unsigned long and has no other effect.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0);
    }
}

fn rtprio_limit() -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `limit` is a valid, writable rlimit.
    let rc = unsafe { libc::getrlimit(libc::RLIMIT_RTPRIO, &mut limit) };
    (rc == 0).then_some(limit.rlim_cur)
}

const CAP_SYS_NICE: u32 = 23;

/// Whether the process's effective capabilities hold `cap` (from /proc/self/status).
fn has_capability(cap: u32) -> Option<bool> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let hex = status
        .lines()
        .find_map(|l| l.strip_prefix("CapEff:"))?
        .trim();
    let bits = u64::from_str_radix(hex, 16).ok()?;
    Some(bits & (1 << cap) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This test process either gets SCHED_FIFO or is refused with the limit named; either
    /// way it ends back on the normal scheduler.
    #[test]
    fn entering_reports_what_the_scheduler_did() {
        // On a thread of its own, so the test harness's other threads are not touched.
        let status = std::thread::spawn(|| {
            let mut status = enter(10);
            lock_memory(&mut status);
            // SAFETY: sched_getscheduler has no preconditions.
            let policy = unsafe { libc::sched_getscheduler(0) };
            (status, policy)
        })
        .join()
        .unwrap();
        match status {
            (RealtimeStatus::Fifo { priority, memory }, policy) => {
                assert_eq!(priority, 10);
                assert_eq!(policy, libc::SCHED_FIFO);
                assert!(memory.contains("memory"), "{memory}");
            }
            (RealtimeStatus::Refused { reason, .. }, policy) => {
                assert_eq!(policy, libc::SCHED_OTHER);
                assert!(reason.contains("RLIMIT_RTPRIO"), "{reason}");
            }
            (other, _) => panic!("{other:?}"),
        }
    }
}
