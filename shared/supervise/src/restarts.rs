//! The restart log of a run, read off what it produced: every label carries the time each
//! stage published it (CLOCK_MONOTONIC, the clock the supervisor notes crashes on), so the
//! frames a crash cost and the time until the restarted stage's first frame are in the labels.

use seeker_frames::{LabelFrame, Stage};
use seeker_report::RestartRecord;
use seeker_report::ledger::Forwarded;

use crate::policy::Ending;
use seeker_protocol::Role;

/// A crash the supervisor saw: when it reaped the process (within its 10 ms poll of the death).
#[derive(Debug, Clone, PartialEq)]
pub struct Crash {
    pub service: &'static str,
    pub role: Role,
    pub cause: Ending,
    pub at_ns: u64,
}

/// One frame as a recording segment holds it: its sequence number and capture time.
pub type Recorded = (u64, u64);

/// One entry per crash, in order. For a stage (or the source), the frames lost are those
/// missing at the classifier between the last label that stage published before the crash and
/// the first it published after; the downtime runs to that first one. A crash followed by
/// another of the same service before any frame came out gets no downtime and no frames: the
/// later crash accounts for the gap. A crash with no frame after it (the run ended) counts
/// the frames up to `frames_published`. The recorder's entries come from its segments instead
/// (`segments[k]` is what incarnation k recorded of one topic).
pub fn restart_log(
    crashes: &[Crash],
    labels: &[LabelFrame],
    frames_published: u64,
    segments: &[Vec<Recorded>],
) -> Vec<RestartRecord> {
    let mut log = RestartLog::default();
    for crash in crashes {
        log.crashed(crash.clone());
    }
    for label in labels {
        log.add(label);
    }
    log.finish(frames_published, segments)
}

/// The roles whose publication stamps the labels and forwarded frames carry.
const STAMPED: [Role; 5] = [
    Role::Source,
    Role::Stage(Stage::Tracker),
    Role::Stage(Stage::Features),
    Role::Stage(Stage::Classifier),
    Role::Forward,
];

/// [`restart_log`] one label at a time, as the run goes: a run's labels need not be in memory
/// at once, and its ledger need not outlive them. Crashes may come in as they happen, between
/// labels, provided every label added before a crash was published before it: the supervisor
/// folds only labels already written, and adds each crash it has reaped before its next fold.
#[derive(Debug, Default)]
pub struct RestartLog {
    crashes: Vec<Crash>,
    /// Per crash: when the next crash of the same service came.
    next_crash: Vec<Option<u64>>,
    /// Per crash: the last sequence number its stage published before it.
    before: Vec<Option<u64>>,
    /// Per crash: the first label its stage published after it (stamp, sequence number).
    after: Vec<Option<(u64, u64)>>,
    /// Per role in [`STAMPED`]: the newest sequence number it stamped among the labels so far.
    newest: [Option<u64>; STAMPED.len()],
}

impl RestartLog {
    /// A crash the supervisor saw. Every label added so far was published before it.
    pub fn crashed(&mut self, crash: Crash) {
        if let Some(earlier) = self
            .crashes
            .iter()
            .rposition(|c| c.service == crash.service)
        {
            self.next_crash[earlier].get_or_insert(crash.at_ns);
        }
        let before = STAMPED
            .iter()
            .position(|r| *r == crash.role)
            .and_then(|i| self.newest[i]);
        self.crashes.push(crash);
        self.next_crash.push(None);
        self.before.push(before);
        self.after.push(None);
    }

    /// How many crashes it holds.
    pub fn crashes(&self) -> usize {
        self.crashes.len()
    }

    pub fn add(&mut self, label: &LabelFrame) {
        let published = |stage: Stage| label.stamps.published_ns[stage as usize];
        self.saw(label.header.seq, |role| match role {
            Role::Source => Some(published(Stage::Source)),
            Role::Stage(stage) => Some(published(stage)),
            Role::Recorder | Role::Viewer | Role::Forward => None,
        });
    }

    /// A frame a forwarding bridge sent (its ledger): on a host that forwards its tracks and
    /// labels none, what its source's, tracker's and bridge's crashes cost.
    pub fn add_forwarded(&mut self, frame: &Forwarded) {
        self.saw(frame.seq, |role| match role {
            Role::Source => Some(frame.source_ns),
            Role::Stage(Stage::Tracker) => Some(frame.tracker_ns),
            Role::Forward => Some(frame.sent_ns),
            _ => None,
        });
    }

    /// Frame `seq`, which the service of each role published at `published(role)`, if it did.
    fn saw(&mut self, seq: u64, published: impl Fn(Role) -> Option<u64>) {
        for (newest, role) in self.newest.iter_mut().zip(STAMPED) {
            if published(role).is_some_and(|t| t > 0) {
                *newest = Some(newest.map_or(seq, |n| n.max(seq)));
            }
        }
        for (i, crash) in self.crashes.iter().enumerate() {
            let Some(t) = published(crash.role) else {
                continue;
            };
            if t > 0 && t < crash.at_ns {
                self.before[i] = Some(self.before[i].map_or(seq, |b: u64| b.max(seq)));
            } else if t > crash.at_ns
                && self.next_crash[i].is_none_or(|n| t < n)
                && self.after[i].is_none_or(|(ta, _)| t < ta)
            {
                self.after[i] = Some((t, seq));
            }
        }
    }

    pub fn finish(self, frames_published: u64, segments: &[Vec<Recorded>]) -> Vec<RestartRecord> {
        let mut recorder_crashes = 0;
        self.crashes
            .iter()
            .enumerate()
            .map(|(i, crash)| {
                let next_seq = |b: Option<u64>| b.map_or(0, |b| b + 1);
                let (downtime_ns, frames_lost) = match (crash.role, self.after[i]) {
                    // The viewer is beside the pipeline: its restart loses the pipeline nothing.
                    (Role::Viewer, _) => (None, 0),
                    (Role::Recorder, _) => {
                        recorder_crashes += 1;
                        recorder_gap(crash.at_ns, segments, recorder_crashes)
                    }
                    (_, Some((t, seq))) => (
                        Some(t - crash.at_ns),
                        seq.saturating_sub(next_seq(self.before[i])),
                    ),
                    (_, None) if self.next_crash[i].is_some() => (None, 0),
                    (_, None) => (
                        None,
                        frames_published.saturating_sub(next_seq(self.before[i])),
                    ),
                };
                RestartRecord {
                    service: crash.service.to_string(),
                    cause: crash.cause.to_string(),
                    downtime_ms: downtime_ns.map(|ns| ns as f64 / 1e6),
                    frames_lost,
                }
            })
            .collect()
    }
}

/// The recorder's `k`th crash ended segment `k − 1`; segment `k` is its restart's.
fn recorder_gap(at_ns: u64, segments: &[Vec<Recorded>], k: usize) -> (Option<u64>, u64) {
    let last_before = segments[..k.min(segments.len())]
        .iter()
        .rev()
        .find_map(|s| s.last())
        .map(|&(seq, _)| seq);
    match segments.get(k).and_then(|s| s.first()) {
        Some(&(seq, t)) => (
            Some(t.saturating_sub(at_ns)),
            seq.saturating_sub(last_before.map_or(0, |b| b + 1)),
        ),
        None => (None, 0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::Header;

    const MS: u64 = 1_000_000;

    /// Frame k is captured at k·16 ms; every stage publishes it 1 ms after the one before.
    fn label(seq: u64) -> LabelFrame {
        let mut l: LabelFrame = bytemuck::Zeroable::zeroed();
        let t = 1_000 * MS + seq * 16 * MS;
        l.header = Header::new(seq, t, 0);
        for s in 0..4 {
            l.stamps.published_ns[s] = t + s as u64 * MS;
        }
        l
    }

    fn crash(service: &'static str, role: Role, at_ms: u64) -> Crash {
        Crash {
            service,
            role,
            cause: Ending::Signalled(9),
            at_ns: 1_000 * MS + at_ms * MS,
        }
    }

    /// A host that forwards its tracks labels nothing: its bridge's ledger (frame k sent 1.5 ms
    /// after its tracker published it) tells what the crashes of its bridge and tracker cost.
    #[test]
    fn a_forwarding_host_counts_its_crashes_from_the_bridge_ledger() {
        let forwarded = |seq: u64| {
            let l = label(seq);
            Forwarded {
                seq,
                source_ns: l.stamps.published_ns[0],
                tracker_ns: l.stamps.published_ns[1],
                sent_ns: l.stamps.published_ns[1] + MS / 2,
            }
        };
        let crashes = [
            // 5 ms after frame 9's capture: frames 10–12 are never sent.
            crash("bridge", Role::Forward, 9 * 16 + 5),
            // 5 ms after frame 20's capture: frames 21 and 22 never reach the bridge.
            crash("ekf-tracker", Role::Stage(Stage::Tracker), 20 * 16 + 5),
        ];
        let mut log = RestartLog::default();
        for c in &crashes {
            log.crashed(c.clone());
        }
        for seq in (0..=9).chain(13..=20).chain(23..30) {
            log.add_forwarded(&forwarded(seq));
        }
        let records = log.finish(30, &[]);
        let summary: Vec<_> = records
            .iter()
            .map(|r| (r.service.as_str(), r.frames_lost, r.downtime_ms))
            .collect();
        // Frame 13 sent at 13·16 + 1.5 ms; frame 23's tracker stamp at 23·16 + 1 ms.
        assert_eq!(
            summary,
            [
                (
                    "bridge",
                    3,
                    Some((13 * 16) as f64 + 1.5 - (9 * 16 + 5) as f64)
                ),
                ("ekf-tracker", 2, Some((23 * 16 + 1 - (20 * 16 + 5)) as f64)),
            ]
        );
    }

    /// A pipeline of 100 frames whose `missing` frames never reached the classifier.
    fn labels_without(missing: std::ops::Range<u64>) -> Vec<LabelFrame> {
        (0..100)
            .filter(|s| !missing.contains(s))
            .map(label)
            .collect()
    }

    #[test]
    fn a_stage_crash_costs_the_gap_around_it_and_is_down_until_its_next_frame() {
        // The tracker died at 330 ms: frames 21..=30 are lost; frame 31 leaves the tracker
        // (stage 1) at 31·16 + 1 ms.
        let labels = labels_without(21..31);
        let log = restart_log(
            &[crash("ekf-tracker", Role::Stage(Stage::Tracker), 330)],
            &labels,
            100,
            &[],
        );
        assert_eq!(log.len(), 1);
        assert_eq!(log[0].frames_lost, 10);
        assert_eq!(log[0].downtime_ms, Some((31 * 16 + 1 - 330) as f64));
        assert_eq!(log[0].cause, "signal 9");
    }

    #[test]
    fn a_double_crash_counts_the_gap_once() {
        let labels = labels_without(21..41);
        let log = restart_log(
            &[
                crash("vision-sim", Role::Source, 330),
                crash("vision-sim", Role::Source, 450),
            ],
            &labels,
            100,
            &[],
        );
        assert_eq!((log[0].downtime_ms, log[0].frames_lost), (None, 0));
        assert_eq!(log[1].frames_lost, 20);
        assert_eq!(log[1].downtime_ms, Some((41 * 16 - 450) as f64));
        let total: u64 = log.iter().map(|r| r.frames_lost).sum();
        assert_eq!(total, 20);
    }

    #[test]
    fn a_crash_the_run_never_recovered_from_counts_up_to_the_end() {
        let labels = labels_without(90..100);
        let log = restart_log(
            &[crash(
                "crf-classifier",
                Role::Stage(Stage::Classifier),
                1_430,
            )],
            &labels,
            100,
            &[],
        );
        assert_eq!((log[0].downtime_ms, log[0].frames_lost), (None, 10));
    }

    #[test]
    fn the_recorder_is_judged_by_its_segments() {
        let seg = |r: std::ops::Range<u64>| r.map(|s| (s, 1_000 * MS + s * 16 * MS)).collect();
        let segments: Vec<Vec<Recorded>> = vec![seg(0..20), seg(25..100)];
        let log = restart_log(
            &[crash("recorder", Role::Recorder, 330)],
            &labels_without(0..0),
            100,
            &segments,
        );
        assert_eq!(log[0].frames_lost, 5);
        assert_eq!(log[0].downtime_ms, Some((25 * 16 - 330) as f64));
    }

    #[test]
    fn a_viewer_crash_costs_the_pipeline_nothing_and_does_not_shift_a_stage_crash() {
        // The viewer died at 200 ms, the tracker at 330 ms (frames 21..31 lost).
        let log = restart_log(
            &[
                crash("viewer", Role::Viewer, 200),
                crash("ekf-tracker", Role::Stage(Stage::Tracker), 330),
            ],
            &labels_without(21..31),
            100,
            &[],
        );
        assert_eq!((log[0].downtime_ms, log[0].frames_lost), (None, 0));
        assert_eq!(log[1].frames_lost, 10);
    }

    /// The log the supervisor keeps as the run goes (crashes added as they are reaped, labels
    /// as their segments are folded, at random moments) is the log of the whole run read at the
    /// end: 300 random runs of 400 frames with random gaps and 1–8 crashes of any stage.
    #[test]
    fn the_log_kept_as_the_run_goes_is_the_log_read_at_its_end() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move |below: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % below
        };
        let roles = [
            ("vision-sim", Role::Source),
            ("ekf-tracker", Role::Stage(Stage::Tracker)),
            ("feature-server", Role::Stage(Stage::Features)),
            ("crf-classifier", Role::Stage(Stage::Classifier)),
        ];
        for _ in 0..300 {
            let mut crashes: Vec<Crash> = (0..1 + next(8))
                .map(|_| {
                    let (service, role) = roles[next(4) as usize];
                    crash(service, role, next(400 * 16))
                })
                .collect();
            crashes.sort_by_key(|c| c.at_ns);
            let labels: Vec<LabelFrame> = (0..400).filter(|_| next(10) > 0).map(label).collect();
            let whole = restart_log(&crashes, &labels, 400, &[]);
            let mut folds: Vec<u64> = (0..next(20))
                .map(|_| label(next(400)).stamps.published_ns[3])
                .collect();
            folds.sort_unstable();
            folds.push(u64::MAX);
            let (mut live, mut pushed, mut added) = (RestartLog::default(), 0, 0);
            for fold_at in folds {
                while pushed < crashes.len() && crashes[pushed].at_ns <= fold_at {
                    live.crashed(crashes[pushed].clone());
                    pushed += 1;
                }
                while added < labels.len() && labels[added].stamps.published_ns[3] <= fold_at {
                    live.add(&labels[added]);
                    added += 1;
                }
            }
            assert_eq!(live.crashes(), crashes.len());
            assert_eq!(live.finish(400, &[]), whole, "{crashes:?}");
        }
    }
}
