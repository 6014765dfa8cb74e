//! The run's processes, from the first start to the last reap: start them downstream first,
//! wait for each to be ready, restart a crashed one after its backoff, end the run by the
//! source's end of stream (or Ctrl-C: stop the source, let the rest drain), stop stragglers.
//! What each ending means is `seeker_supervise::state`'s; what the lines say, `said`'s.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use crossbeam_channel::Receiver;

use seeker_frames::{FrameRate, monotonic_ns};
use seeker_report::ledger;
use seeker_supervise::account::Cost;
use seeker_supervise::said::{Said, Took};
use seeker_supervise::state::{Outcome, Services};
use seeker_supervise::tally::Tally;
use seeker_supervise::{Role, RunPlan};

use crate::child::{Message, Running};

/// How often the ledgers' closed segments are folded into the run's account.
const FOLD_EVERY: Duration = Duration::from_secs(1);

/// The run's processes, what they have said, and the account of their labels so far.
pub struct Pipeline {
    pub running: Vec<Running>,
    pub services: Services,
    pub said: Said,
    pub source_ready_at: Option<Instant>,
    pub tally: Tally,
}

/// Where the services' binaries are, their environment, where their lines go.
pub struct Launcher<'a> {
    pub bins: &'a Path,
    pub env: &'a [(&'static str, String)],
}

impl Pipeline {
    pub fn new(rate: FrameRate) -> Self {
        Self {
            running: Vec::new(),
            services: Services::default(),
            said: Said::default(),
            source_ready_at: None,
            tally: Tally::new(rate),
        }
    }

    /// What each service's processes cost, over their incarnations.
    pub fn costs(&self) -> BTreeMap<String, Cost> {
        self.running
            .iter()
            .map(|r| {
                let cost = Cost {
                    cpu_seconds: r.cpu_seconds,
                    peak_rss_mib: r.peak_rss_mib,
                };
                (r.kind.binary().to_string(), cost)
            })
            .collect()
    }

    /// Takes in a line. A line that claims to be a ready or summary line and is not one fails
    /// the run: a field renamed on one side is an error, never a silent `None`.
    fn take(&mut self, m: Message) -> Result<Took> {
        let line = m
            .line
            .map_err(|e| anyhow!("{} said something the supervisor cannot read: {e}", m.kind))?;
        let took = self.said.take(m.kind, line);
        if took == Took::SourceReady && self.source_ready_at.is_none() {
            self.source_ready_at = Some(Instant::now());
        }
        Ok(took)
    }

    fn drain(&mut self, rx: &Receiver<Message>) -> Result<()> {
        while let Ok(m) = rx.try_recv() {
            self.take(m)?;
        }
        Ok(())
    }

    fn wait_ready(
        &mut self,
        index: usize,
        rx: &Receiver<Message>,
        timeout: Duration,
    ) -> Result<()> {
        let kind = self.running[index].kind;
        let until = Instant::now() + timeout;
        loop {
            if let Some(ending) = self.running[index].poll() {
                return Err(anyhow!("{kind} ended before it was ready ({ending})"));
            }
            match rx.recv_timeout(Duration::from_millis(20)) {
                Ok(m) => {
                    let from = m.kind;
                    let took = self.take(m)?;
                    if from == kind && matches!(took, Took::Ready | Took::SourceReady) {
                        return Ok(());
                    }
                }
                Err(_) if Instant::now() > until => {
                    return Err(anyhow!("{kind} was not ready within {timeout:?}"));
                }
                Err(_) => {}
            }
        }
    }

    /// Starts incarnation `incarnation` of service `index`: a restarted source resumes on the
    /// run's clock, after the last frame the classifier labelled.
    fn spawn(
        &self,
        launcher: &Launcher,
        lines: &crossbeam_channel::Sender<Message>,
        plan: &RunPlan,
        index: usize,
        incarnation: u32,
        cpu: f64,
    ) -> Result<Running> {
        let launch = &plan.services[index];
        let mut resume = self.said.resume;
        if incarnation > 0 && launch.kind().role() == Role::Source {
            resume.labelled_through = ledger::last_label(&plan.ledger())?.map(|l| l.header.seq);
        }
        Running::spawn(
            &launch.incarnation(incarnation, resume),
            launcher.bins,
            launcher.env,
            incarnation,
            lines.clone(),
            cpu,
        )
    }

    /// Runs the pipeline to its end; an error is why the run failed (its services are stopped
    /// either way).
    pub fn supervise(
        &mut self,
        plan: &RunPlan,
        launcher: &Launcher,
        interrupted: &AtomicBool,
    ) -> Result<()> {
        let (tx, rx) = crossbeam_channel::unbounded::<Message>();
        let grace = plan.run.supervision.stop_timeout;
        let started = (|| -> Result<()> {
            for index in 0..plan.services.len() {
                let r = self.spawn(launcher, &tx, plan, index, 0, 0.0)?;
                self.running.push(r);
                self.wait_ready(index, &rx, plan.run.supervision.ready_timeout)?;
                eprintln!("pipeline: {} ready", plan.services[index].kind());
            }
            Ok(())
        })();
        let ran = started.and_then(|()| self.watch(plan, launcher, &tx, &rx, interrupted));
        // After the end of stream the other services end by themselves; stragglers are stopped.
        let until = Instant::now() + grace;
        while Instant::now() < until && self.running.iter_mut().any(|r| r.poll().is_none()) {
            std::thread::sleep(Duration::from_millis(10));
        }
        self.stop_all(grace);
        // Every process has ended; each reader still delivers what its process printed last
        // (its summary), then hangs up.
        drop(tx);
        let until = Instant::now() + grace;
        let drained = loop {
            match rx.recv_deadline(until) {
                Ok(m) => {
                    if let Err(e) = self.take(m) {
                        break Err(e);
                    }
                }
                Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break Ok(()),
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                    tracing::warn!("a service's output was still open {grace:?} after it ended");
                    break Ok(());
                }
            }
        };
        ran.and(drained)
    }

    /// From every service ready to the run's end.
    fn watch(
        &mut self,
        plan: &RunPlan,
        launcher: &Launcher,
        tx: &crossbeam_channel::Sender<Message>,
        rx: &Receiver<Message>,
        interrupted: &AtomicBool,
    ) -> Result<()> {
        let grace = plan.run.supervision.stop_timeout;
        let safety = (plan.run.seconds > 0.0 && !plan.run.source.is_replay())
            .then(|| Instant::now() + Duration::from_secs_f64(plan.run.seconds * 1.5 + 30.0));
        let mut folded_at = Instant::now();
        loop {
            self.drain(rx)?;
            for i in 0..self.running.len() {
                let was_running = self.running[i].ended.is_none();
                let Some(ending) = self.running[i].poll() else {
                    continue;
                };
                if !was_running || self.services.is_pending(i) {
                    continue;
                }
                let kind = plan.services[i].kind();
                let policy = &plan.run.supervision.restart;
                match (self.services).ended(i, kind, ending, policy, Instant::now(), monotonic_ns())
                {
                    Outcome::Finished { run_done: true } => return Ok(()),
                    Outcome::Finished { run_done: false } => {}
                    Outcome::Failed(why) => return Err(anyhow!(why)),
                    Outcome::Restarting { after } => {
                        eprintln!("pipeline: {kind} crashed ({ending}); restarting in {after:?}")
                    }
                }
            }
            for i in self.services.due(Instant::now()) {
                let kind = plan.services[i].kind();
                let old = &self.running[i];
                let (incarnation, cpu, rss) =
                    (old.incarnation + 1, old.cpu_seconds, old.peak_rss_mib);
                let mut r = self
                    .spawn(launcher, tx, plan, i, incarnation, cpu)
                    .map_err(|e| anyhow!("cannot restart {kind}: {e:#}"))?;
                r.peak_rss_mib = rss;
                self.running[i] = r;
                self.services.restarted(kind.binary(), Instant::now());
            }
            if folded_at.elapsed() >= FOLD_EVERY {
                self.tally.fold(&self.services.crashes, plan)?;
                folded_at = Instant::now();
            }
            let out_of_time = safety.is_some_and(|t| Instant::now() > t);
            if interrupted.load(Ordering::SeqCst) || out_of_time {
                eprintln!(
                    "pipeline: stopping{}",
                    if out_of_time { " (out of time)" } else { "" }
                );
                return self.stop_source_and_drain(rx, grace);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Stops the source first: it sends its end of stream, and the rest drain and end.
    fn stop_source_and_drain(&mut self, rx: &Receiver<Message>, grace: Duration) -> Result<()> {
        if let Some(source) = self.running.iter().find(|r| r.kind.role() == Role::Source) {
            source.signal(libc::SIGTERM);
        }
        let until = Instant::now() + grace * 2;
        while Instant::now() < until
            && !self
                .running
                .iter()
                .any(|r| r.kind.ends_run() && r.ended.is_some())
        {
            for r in &mut self.running {
                r.poll();
            }
            self.drain(rx)?;
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(())
    }

    /// Stops every service still running: the source first, the run's end and the recorder
    /// last.
    fn stop_all(&mut self, grace: Duration) {
        let mut order: Vec<usize> = (0..self.running.len()).collect();
        order.sort_by_key(|&i| {
            let kind = self.running[i].kind;
            (
                kind.role() != Role::Source,
                kind.ends_run() || kind.role() == Role::Recorder,
            )
        });
        for i in order {
            self.running[i].stop(grace);
        }
    }
}
