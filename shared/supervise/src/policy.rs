//! What to do when a service ends: which endings are crashes worth a restart, how long to
//! wait before one, and when to give up.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How a process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Exited(i32),
    Signalled(i32),
}

/// A Rust panic's exit code.
pub const PANIC_EXIT: i32 = 101;

impl Ending {
    /// Killed by a signal, or a panic: worth a restart. An error exit (1, or clap's 2 for a bad
    /// argument) is the service's considered answer — bad input, say — and a restart would
    /// only repeat it.
    pub fn is_crash(self) -> bool {
        matches!(self, Ending::Signalled(_) | Ending::Exited(PANIC_EXIT))
    }

    pub fn is_clean(self) -> bool {
        self == Ending::Exited(0)
    }
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ending::Exited(c) => write!(f, "exit code {c}"),
            Ending::Signalled(s) => write!(f, "signal {s}"),
        }
    }
}

/// Restarts of a crashed service, as a rate: at most `max_restarts` within any
/// `restart_window` (Erlang/OTP's MaxR in MaxT, systemd's `StartLimitBurst` within
/// `StartLimitIntervalSec`), so a week-long run survives the crashes a week brings while a
/// crash loop still fails the run. The first restart waits `backoff`, each further one twice as
/// long (capped at 2¹⁰ × `backoff`); once the service has run `stable_after` without a crash,
/// the backoff starts over (as Kubernetes forgets a CrashLoopBackOff).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RestartPolicy {
    pub max_restarts: u32,
    pub restart_window: Duration,
    pub backoff: Duration,
    pub stable_after: Duration,
}

/// What the policy remembers of one service: its recent restarts and the backoff's step.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RestartHistory {
    /// When each restart still within the window was granted.
    recent: VecDeque<Instant>,
    /// Restarts since the service last ran `stable_after` without a crash.
    step: u32,
    /// When the service was last restarted (its first start needs no record: the step is 0).
    started: Option<Instant>,
}

impl RestartHistory {
    /// The service was (re)started at `now`.
    pub fn started(&mut self, now: Instant) {
        self.started = Some(now);
    }

    /// Restarts granted within the window before the last crash.
    pub fn recent(&self) -> usize {
        self.recent.len()
    }
}

/// What the supervisor does about a service that ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// It finished its work (exit 0).
    Finished,
    /// Start it again after this wait.
    Restart { after: Duration },
    /// The run fails, for this reason.
    Fail(String),
}

impl RestartPolicy {
    /// The wait before a restart at backoff step `step` (0 for the first after a stable run).
    pub fn backoff(&self, step: u32) -> Duration {
        self.backoff * (1u32 << step.min(10))
    }

    /// The verdict on `service` ending with `ending` at `now`; a granted restart is entered in
    /// `history`.
    pub fn verdict(
        &self,
        service: &str,
        ending: Ending,
        history: &mut RestartHistory,
        now: Instant,
    ) -> Verdict {
        if ending.is_clean() {
            return Verdict::Finished;
        }
        if !ending.is_crash() {
            return Verdict::Fail(format!("{service} failed ({ending})"));
        }
        if history
            .started
            .is_some_and(|s| now.saturating_duration_since(s) >= self.stable_after)
        {
            history.step = 0;
        }
        while history
            .recent
            .front()
            .is_some_and(|&t| now.saturating_duration_since(t) >= self.restart_window)
        {
            history.recent.pop_front();
        }
        if history.recent.len() >= self.max_restarts as usize {
            return Verdict::Fail(format!(
                "{service} crashed ({ending}) after {} restarts within {:?}; giving up \
                 (supervise.max_restarts = {} within supervise.restart_window_s)",
                history.recent.len(),
                self.restart_window,
                self.max_restarts
            ));
        }
        let after = self.backoff(history.step);
        history.step += 1;
        history.recent.push_back(now);
        Verdict::Restart { after }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const POLICY: RestartPolicy = RestartPolicy {
        max_restarts: 3,
        restart_window: Duration::from_secs(10),
        backoff: Duration::from_millis(100),
        stable_after: Duration::from_secs(5),
    };
    const KILL: Ending = Ending::Signalled(9);

    /// The clock the tests control: `ms` after an origin.
    fn at(origin: Instant, ms: u64) -> Instant {
        origin + Duration::from_millis(ms)
    }

    fn restart(ms: u64) -> Verdict {
        Verdict::Restart {
            after: Duration::from_millis(ms),
        }
    }

    #[test]
    fn crashes_are_signals_and_panics_only() {
        let rows = [
            (Ending::Signalled(9), true),
            (Ending::Signalled(15), true),
            (Ending::Exited(PANIC_EXIT), true),
            (Ending::Exited(0), false),
            (Ending::Exited(1), false),
            (Ending::Exited(2), false),
        ];
        for (ending, crash) in rows {
            assert_eq!(ending.is_crash(), crash, "{ending}");
        }
    }

    #[test]
    fn backoff_doubles_and_is_capped() {
        let ms = |n| POLICY.backoff(n).as_millis();
        assert_eq!([ms(0), ms(1), ms(2), ms(3)], [100, 200, 400, 800]);
        assert_eq!(ms(10), ms(40), "capped at 2^10");
        assert_eq!(ms(10), 102_400);
    }

    #[test]
    fn endings_that_are_not_crashes_finish_or_fail_without_a_restart() {
        let (t0, mut h) = (Instant::now(), RestartHistory::default());
        assert_eq!(
            POLICY.verdict("a", Ending::Exited(0), &mut h, t0),
            Verdict::Finished
        );
        assert_eq!(
            POLICY.verdict("replay", Ending::Exited(1), &mut h, t0),
            Verdict::Fail("replay failed (exit code 1)".into())
        );
        assert_eq!(h, RestartHistory::default(), "nothing entered");
        let never = RestartPolicy {
            max_restarts: 0,
            ..POLICY
        };
        assert!(matches!(
            never.verdict("a", KILL, &mut h, t0),
            Verdict::Fail(_)
        ));
    }

    /// A crash loop fails the run: the fourth crash within 10 s, each restarted at once.
    #[test]
    fn more_crashes_than_the_window_allows_fail_the_run() {
        let (t0, mut h) = (Instant::now(), RestartHistory::default());
        let mut now = t0;
        for expected in [100, 200, 400] {
            assert_eq!(POLICY.verdict("a", KILL, &mut h, now), restart(expected));
            now += Duration::from_millis(expected + 50);
            h.started(now);
        }
        match POLICY.verdict("a", KILL, &mut h, now) {
            Verdict::Fail(why) => assert_eq!(
                why,
                "a crashed (signal 9) after 3 restarts within 10s; giving up \
                 (supervise.max_restarts = 3 within supervise.restart_window_s)"
            ),
            other => panic!("{other:?}"),
        }
    }

    /// Crashes spread wider than the window never fail the run, however many: 100 crashes, one
    /// every 4 s, at most 3 in any 10 s.
    #[test]
    fn crashes_spread_over_time_are_restarted_forever() {
        let (t0, mut h) = (Instant::now(), RestartHistory::default());
        for k in 0..100 {
            let now = at(t0, 4_000 * k);
            let verdict = POLICY.verdict("a", KILL, &mut h, now);
            assert!(
                matches!(verdict, Verdict::Restart { .. }),
                "crash {k}: {verdict:?}"
            );
            assert!(h.recent() <= 3, "crash {k}");
            h.started(now + Duration::from_millis(100));
        }
    }

    /// The window slides: a restart older than the window no longer counts.
    #[test]
    fn a_restart_leaves_the_count_when_the_window_has_passed_it() {
        let (t0, mut h) = (Instant::now(), RestartHistory::default());
        for ms in [0, 1_000, 2_000] {
            assert!(matches!(
                POLICY.verdict("a", KILL, &mut h, at(t0, ms)),
                Verdict::Restart { .. }
            ));
        }
        // 9.999 s after the first: still three in the window.
        assert!(matches!(
            POLICY.verdict("a", KILL, &mut h, at(t0, 9_999)),
            Verdict::Fail(_)
        ));
        // 10 s after the first, it has left: two in the window, one more allowed.
        assert!(matches!(
            POLICY.verdict("a", KILL, &mut h, at(t0, 10_000)),
            Verdict::Restart { .. }
        ));
        assert_eq!(h.recent(), 3);
    }

    /// The backoff doubles while the service keeps crashing, and starts over once it has run
    /// `stable_after` without a crash.
    #[test]
    fn the_backoff_starts_over_after_a_stable_run() {
        let policy = RestartPolicy {
            max_restarts: 100,
            ..POLICY
        };
        let (t0, mut h) = (Instant::now(), RestartHistory::default());
        // (crash at ms, the backoff expected, restarted at ms): ran 4.9 s, then 0.8 s, both
        // short of 5 s, so it doubles; then exactly 5 s: the first step again.
        let crashes = [
            (0, 100, 100),
            (5_000, 200, 5_200),
            (6_000, 400, 6_400),
            (11_400, 100, 11_500),
            (11_600, 200, 11_800),
        ];
        for (crash_ms, backoff_ms, restarted_ms) in crashes {
            assert_eq!(
                policy.verdict("a", KILL, &mut h, at(t0, crash_ms)),
                restart(backoff_ms),
                "the crash at {crash_ms} ms"
            );
            h.started(at(t0, restarted_ms));
        }
    }
}
