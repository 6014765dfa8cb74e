//! What to do when a service ends: which endings are crashes worth a restart, how long to
//! wait before one, and when to give up.

use std::time::Duration;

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

/// Restarts of a crashed service: the first after `backoff`, each further one twice as long
/// (capped at 2¹⁰ × `backoff`), at most `max_restarts` of one service in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RestartPolicy {
    pub max_restarts: u32,
    pub backoff: Duration,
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
    /// The wait before restart number `restarts_so_far + 1`.
    pub fn backoff(&self, restarts_so_far: u32) -> Duration {
        self.backoff * (1u32 << restarts_so_far.min(10))
    }

    pub fn verdict(&self, service: &str, ending: Ending, restarts_so_far: u32) -> Verdict {
        if ending.is_clean() {
            Verdict::Finished
        } else if !ending.is_crash() {
            Verdict::Fail(format!("{service} failed ({ending})"))
        } else if restarts_so_far >= self.max_restarts {
            Verdict::Fail(format!(
                "{service} crashed ({ending}) after {restarts_so_far} restarts; giving up"
            ))
        } else {
            Verdict::Restart {
                after: self.backoff(restarts_so_far),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const POLICY: RestartPolicy = RestartPolicy {
        max_restarts: 3,
        backoff: Duration::from_millis(100),
    };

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
    fn the_verdict_follows_the_ending_and_the_restart_limit() {
        let kill = Ending::Signalled(9);
        assert_eq!(POLICY.verdict("a", Ending::Exited(0), 0), Verdict::Finished);
        assert_eq!(
            POLICY.verdict("a", kill, 0),
            Verdict::Restart {
                after: Duration::from_millis(100)
            }
        );
        assert_eq!(
            POLICY.verdict("a", kill, 2),
            Verdict::Restart {
                after: Duration::from_millis(400)
            }
        );
        match POLICY.verdict("a", kill, 3) {
            Verdict::Fail(why) => assert!(why.contains("after 3 restarts"), "{why}"),
            other => panic!("{other:?}"),
        }
        match POLICY.verdict("replay", Ending::Exited(1), 0) {
            Verdict::Fail(why) => assert_eq!(why, "replay failed (exit code 1)"),
            other => panic!("{other:?}"),
        }
        let never = RestartPolicy {
            max_restarts: 0,
            ..POLICY
        };
        assert!(matches!(never.verdict("a", kill, 0), Verdict::Fail(_)));
    }
}
