//! The run's account kept as it goes: the supervisor folds each closed segment of the
//! classifier's ledger (and of a forwarding bridge's) into the labels' statistics and the
//! restart log, and deletes it, so a day-long run's ledger stays a segment or two. The labels
//! are counted once each, whenever they are folded; the report at the end is the same as if
//! the whole ledger had been read then.

use seeker_frames::FrameRate;
use seeker_report::ClassifierStats;
use seeker_report::ledger::{self, LedgerError};

use crate::restarts::{Crash, RestartLog};
use crate::run_plan::RunPlan;

pub struct Tally {
    pub labels: ClassifierStats,
    pub restarts: RestartLog,
    /// Frames a forwarding host's bridges handed to the network (on such a host).
    pub forwarded: Option<u64>,
    /// Ledger segments folded and deleted so far.
    pub segments_folded: u64,
}

impl Tally {
    pub fn new(rate: FrameRate) -> Self {
        Self {
            labels: ClassifierStats::new(rate),
            restarts: RestartLog::default(),
            forwarded: None,
            segments_folded: 0,
        }
    }

    /// Takes in the crashes reaped since the last call (`crashes` is every crash of the run so
    /// far), then folds the ledgers' closed segments. Every label folded from now on was
    /// written after the crashes it has been told of, and before those it has not.
    pub fn fold(&mut self, crashes: &[Crash], plan: &RunPlan) -> Result<(), LedgerError> {
        self.take_crashes(crashes);
        let (labels, restarts) = (&mut self.labels, &mut self.restarts);
        let folded = ledger::fold_closed_labels(&plan.ledger(), |l| {
            labels.record(l);
            restarts.add(l);
        })?;
        self.segments_folded += folded.segments;
        if let Some(path) = plan.forward_ledger() {
            let folded = ledger::fold_closed_forwarded(&path, |f| restarts.add_forwarded(f))?;
            *self.forwarded.get_or_insert(0) += folded.records;
            self.segments_folded += folded.segments;
        }
        Ok(())
    }

    /// At the run's end, with every process reaped: the crashes not yet taken in, then
    /// everything still in the ledgers.
    pub fn finish(&mut self, crashes: &[Crash], plan: &RunPlan) -> Result<(), LedgerError> {
        self.take_crashes(crashes);
        let (labels, restarts) = (&mut self.labels, &mut self.restarts);
        ledger::for_each(&plan.ledger(), |l| {
            labels.record(l);
            restarts.add(l);
        })?;
        if let Some(path) = plan.forward_ledger() {
            let rest = ledger::for_each_forwarded(&path, |f| restarts.add_forwarded(f))?;
            *self.forwarded.get_or_insert(0) += rest;
        }
        Ok(())
    }

    fn take_crashes(&mut self, crashes: &[Crash]) {
        for crash in &crashes[self.restarts.crashes().min(crashes.len())..] {
            self.restarts.crashed(crash.clone());
        }
    }
}
