//! One supervised service: spawning it, reading what it tells us, reaping it with its CPU time.

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use crossbeam_channel::Sender;

use seeker_service::{Line, parse_line};

/// How a service is started.
#[derive(Debug, Clone)]
pub struct Spec {
    pub name: &'static str,
    pub args: Vec<String>,
    /// The source: started last, stopped first.
    pub is_source: bool,
}

/// Something a service printed, or its end.
#[derive(Debug)]
pub struct Message {
    pub service: &'static str,
    pub line: Line,
}

/// How a process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Exited(i32),
    Signalled(i32),
}

impl Ending {
    /// Killed, or a panic: worth a restart. An error exit (1) is the service's considered
    /// answer (bad input, say) and a restart would only repeat it.
    pub fn is_crash(self) -> bool {
        matches!(self, Ending::Signalled(_) | Ending::Exited(101))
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

/// A running (or ended) incarnation of a service.
pub struct Running {
    pub spec: Spec,
    pub pid: i32,
    pub incarnation: u32,
    pub ended: Option<Ending>,
    /// User + system seconds of every incarnation that ended.
    pub cpu_seconds: f64,
    _child: Child,
}

impl Running {
    pub fn spawn(
        spec: Spec,
        bin_dir: &Path,
        env: &[(String, String)],
        incarnation: u32,
        lines: Sender<Message>,
        cpu_so_far: f64,
    ) -> Result<Running> {
        let program = bin_dir.join(spec.name);
        let mut child = Command::new(&program)
            .args(&spec.args)
            .envs(env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| format!("cannot start {}", program.display()))?;
        let stdout = child.stdout.take().expect("stdout is piped");
        let service = spec.name;
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines() {
                let Ok(text) = line else { break };
                let line = parse_line(&text);
                if let Line::Other(text) = &line {
                    println!("[{service}] {text}");
                }
                if lines.send(Message { service, line }).is_err() {
                    break;
                }
            }
        });
        Ok(Running {
            pid: child.id() as i32,
            spec,
            incarnation,
            ended: None,
            cpu_seconds: cpu_so_far,
            _child: child,
        })
    }

    /// Reaps the process if it has ended, adding its CPU time.
    pub fn poll(&mut self) -> Option<Ending> {
        if self.ended.is_some() {
            return self.ended;
        }
        let mut status = 0;
        // SAFETY: an all-zero rusage is valid; wait4 only writes to our locals.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let pid = unsafe { libc::wait4(self.pid, &mut status, libc::WNOHANG, &mut usage) };
        if pid != self.pid {
            return None;
        }
        let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        self.cpu_seconds += seconds(usage.ru_utime) + seconds(usage.ru_stime);
        let ending = if libc::WIFEXITED(status) {
            Ending::Exited(libc::WEXITSTATUS(status))
        } else {
            Ending::Signalled(libc::WTERMSIG(status))
        };
        self.ended = Some(ending);
        self.ended
    }

    pub fn signal(&self, signal: i32) {
        if self.ended.is_none() {
            // SAFETY: kill(2) on our own child's pid.
            unsafe {
                libc::kill(self.pid, signal);
            }
        }
    }

    /// SIGTERM, then SIGKILL if it has not ended within `grace`.
    pub fn stop(&mut self, grace: Duration) {
        if self.poll().is_some() {
            return;
        }
        self.signal(libc::SIGTERM);
        let until = Instant::now() + grace;
        while Instant::now() < until {
            if self.poll().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        tracing::warn!(
            "{} ignored SIGTERM for {grace:?}: killing it",
            self.spec.name
        );
        self.signal(libc::SIGKILL);
        while self.poll().is_none() {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}
