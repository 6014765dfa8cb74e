//! One supervised service: spawning it, reading what it tells us, reaping it with its CPU time.

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use crossbeam_channel::Sender;

use seeker_protocol::lines::LineError;
use seeker_protocol::{Line, ServiceKind, parse_line};
use seeker_supervise::{Ending, Launch};

/// Something a service printed.
#[derive(Debug)]
pub struct Message {
    pub kind: ServiceKind,
    pub line: Result<Line, LineError>,
}

/// A running (or ended) incarnation of a service.
pub struct Running {
    pub kind: ServiceKind,
    pub pid: i32,
    pub incarnation: u32,
    pub ended: Option<Ending>,
    /// User + system seconds of every incarnation that ended.
    pub cpu_seconds: f64,
    /// The largest resident set of any incarnation that ended, MiB.
    pub peak_rss_mib: f64,
    _child: Child,
}

impl Running {
    /// Starts incarnation `incarnation` of a service, as `launch` says.
    pub fn spawn(
        launch: &Launch,
        bin_dir: &Path,
        env: &[(&'static str, String)],
        incarnation: u32,
        lines: Sender<Message>,
        cpu_so_far: f64,
    ) -> Result<Running> {
        use std::os::unix::process::CommandExt;
        let kind = launch.kind();
        let program = bin_dir.join(kind.binary());
        let mut command = Command::new(&program);
        command
            .args(launch.to_args())
            .envs(env.iter().map(|(k, v)| (*k, v.as_str())));
        // SAFETY: prctl in the forked child before exec, async-signal-safe. A supervisor that
        // dies (even by SIGKILL) takes its services with it: they get SIGTERM and end.
        unsafe {
            command.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| format!("cannot start {}", program.display()))?;
        let stdout = child.stdout.take().expect("stdout is piped");
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines() {
                let Ok(text) = line else { break };
                let line = parse_line(&text);
                if let Ok(Line::Other(text)) = &line {
                    println!("[{kind}] {text}");
                }
                if lines.send(Message { kind, line }).is_err() {
                    break;
                }
            }
        });
        Ok(Running {
            pid: child.id() as i32,
            kind,
            incarnation,
            ended: None,
            cpu_seconds: cpu_so_far,
            peak_rss_mib: 0.0,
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
        // Linux reports ru_maxrss in KiB.
        self.peak_rss_mib = self.peak_rss_mib.max(usage.ru_maxrss as f64 / 1024.0);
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
        tracing::warn!("{} ignored SIGTERM for {grace:?}: killing it", self.kind);
        self.signal(libc::SIGKILL);
        while self.poll().is_none() {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}
