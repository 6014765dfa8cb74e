//! What the supervisor knows of its services between their start and the end of the run:
//! how often each was restarted, which restarts are waiting out their backoff, and every crash
//! (for the restart log). The shell feeds it endings and asks it which restarts are due.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use seeker_protocol::ServiceKind;

use crate::policy::{Ending, RestartHistory, RestartPolicy, Verdict};
use crate::restarts::Crash;

/// What an ending means for the run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// The service finished its work; `run_done` when its end is the run's
    /// ([`ServiceKind::ends_run`]).
    Finished { run_done: bool },
    /// A restart is scheduled after this backoff.
    Restarting { after: Duration },
    /// The run fails.
    Failed(String),
}

/// Per-service state of a run.
#[derive(Debug, Default)]
pub struct Services {
    restarts: BTreeMap<&'static str, u32>,
    /// What the restart policy remembers of each service.
    histories: BTreeMap<&'static str, RestartHistory>,
    /// Services (by index in the plan) waiting for their restart, and when it is due.
    pending: Vec<(usize, Instant)>,
    pub crashes: Vec<Crash>,
}

impl Services {
    /// Takes in that service `index` (of `kind`) ended with `ending`, seen at `now` (`now_ns`
    /// on the monotonic clock the frames' stamps use).
    pub fn ended(
        &mut self,
        index: usize,
        kind: ServiceKind,
        ending: Ending,
        policy: &RestartPolicy,
        now: Instant,
        now_ns: u64,
    ) -> Outcome {
        let name = kind.binary();
        let history = self.histories.entry(name).or_default();
        match policy.verdict(name, ending, history, now) {
            Verdict::Finished => Outcome::Finished {
                run_done: kind.ends_run(),
            },
            Verdict::Fail(why) => Outcome::Failed(why),
            Verdict::Restart { after } => {
                self.crashes.push(Crash {
                    service: name,
                    role: kind.role(),
                    cause: ending,
                    at_ns: now_ns,
                });
                self.pending.push((index, now + after));
                Outcome::Restarting { after }
            }
        }
    }

    /// Whether service `index` is waiting for its restart.
    pub fn is_pending(&self, index: usize) -> bool {
        self.pending.iter().any(|(i, _)| *i == index)
    }

    /// The services whose restart is due at `now`; they are no longer pending.
    pub fn due(&mut self, now: Instant) -> Vec<usize> {
        let due = self
            .pending
            .iter()
            .filter(|(_, at)| *at <= now)
            .map(|(i, _)| *i)
            .collect();
        self.pending.retain(|(_, at)| *at > now);
        due
    }

    /// Counts a restart that has been started at `now`.
    pub fn restarted(&mut self, name: &'static str, now: Instant) {
        *self.restarts.entry(name).or_insert(0) += 1;
        self.histories.entry(name).or_default().started(now);
    }

    pub fn restarts(&self, name: &str) -> u32 {
        self.restarts.get(name).copied().unwrap_or(0)
    }

    /// Restarts per service, for the report.
    pub fn restarts_by_service(&self) -> BTreeMap<String, u64> {
        self.restarts
            .iter()
            .map(|(k, v)| (k.to_string(), u64::from(*v)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const POLICY: RestartPolicy = RestartPolicy {
        max_restarts: 2,
        restart_window: Duration::from_secs(60),
        backoff: Duration::from_millis(20),
        stable_after: Duration::from_secs(10),
    };

    #[test]
    fn a_crash_waits_out_its_backoff_then_is_due_once() {
        let mut s = Services::default();
        let t0 = Instant::now();
        let tracker = ServiceKind::Tracker;
        let out = s.ended(2, tracker, Ending::Signalled(9), &POLICY, t0, 1_000);
        assert_eq!(
            out,
            Outcome::Restarting {
                after: Duration::from_millis(20)
            }
        );
        assert!(s.is_pending(2));
        assert!(s.due(t0 + Duration::from_millis(19)).is_empty());
        assert_eq!(s.due(t0 + Duration::from_millis(20)), [2]);
        assert!(!s.is_pending(2) && s.due(t0 + Duration::from_secs(1)).is_empty());
        s.restarted("ekf-tracker", t0 + Duration::from_millis(20));
        assert_eq!(s.restarts("ekf-tracker"), 1);
        assert_eq!(s.crashes.len(), 1);
        assert_eq!(s.crashes[0].at_ns, 1_000);
    }

    #[test]
    fn the_restart_intensity_fails_the_run_and_a_clean_classifier_ends_it() {
        let mut s = Services::default();
        let t0 = Instant::now();
        let tracker = ServiceKind::Tracker;
        for n in 0..2 {
            let out = s.ended(2, tracker, Ending::Signalled(9), &POLICY, t0, 0);
            assert_eq!(
                out,
                Outcome::Restarting {
                    after: POLICY.backoff(n)
                }
            );
            s.due(t0 + Duration::from_secs(1));
            s.restarted("ekf-tracker", t0 + Duration::from_secs(1));
        }
        assert!(matches!(
            s.ended(2, tracker, Ending::Signalled(9), &POLICY, t0, 0),
            Outcome::Failed(_)
        ));
        assert_eq!(
            s.crashes.len(),
            2,
            "the refused restart is no crash of the log"
        );
        assert_eq!(
            s.ended(
                0,
                ServiceKind::Classifier,
                Ending::Exited(0),
                &POLICY,
                t0,
                0
            ),
            Outcome::Finished { run_done: true }
        );
        assert_eq!(
            s.ended(1, ServiceKind::Features, Ending::Exited(0), &POLICY, t0, 0),
            Outcome::Finished { run_done: false }
        );
        assert_eq!(s.restarts_by_service()["ekf-tracker"], 2);
    }
}
