//! The classifier's account: what it counts as labels leave it, and the summary and report it
//! writes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::metrics::Scores;
use seeker_frames::{FrameRate, LABEL_UNKNOWN, LabelFrame, Stage};
use seeker_process::wake::WakeStats;

use crate::{ComputeQuantiles, HOPS, LatencyHistogram, Quantiles, hop_ns};

/// What the classifier accumulates as labels leave it. Everything it counts is read off the
/// labels themselves, so the same statistics can be rebuilt from the labels a run published
/// (its [`ledger`]), across restarts of the classifier.
#[derive(Debug, Clone)]
pub struct ClassifierStats {
    /// A label later than this after its frame's capture missed its deadline: the run's frame
    /// period.
    pub deadline_ns: u64,
    pub classified: u64,
    /// Frames missing from the sequence numbers seen (before the first, between, and after the
    /// last up to the end-of-stream frame).
    pub lost: u64,
    pub deadline_misses: u64,
    pub labelled: u64,
    pub correct: u64,
    pub end_to_end: LatencyHistogram,
    pub hops: [LatencyHistogram; HOPS.len()],
    pub feature_compute: LatencyHistogram,
    pub observation_functions: u32,
    /// How often each true label was given each label: the per-class figures' counts.
    pub outcomes: Outcomes,
    /// The end-of-stream frame's sequence number, once it has been labelled.
    pub end_of_stream_seq: Option<u64>,
    next_seq: Option<u64>,
    /// The first and last label's publication time, ns.
    published_span_ns: Option<(u64, u64)>,
}

impl ClassifierStats {
    /// Nothing counted yet, for a run at `rate`.
    pub fn new(rate: FrameRate) -> Self {
        Self {
            deadline_ns: rate.deadline_ns(),
            classified: 0,
            lost: 0,
            deadline_misses: 0,
            labelled: 0,
            correct: 0,
            end_to_end: LatencyHistogram::default(),
            hops: Default::default(),
            feature_compute: LatencyHistogram::default(),
            observation_functions: 0,
            outcomes: Outcomes::default(),
            end_of_stream_seq: None,
            next_seq: None,
            published_span_ns: None,
        }
    }

    /// The statistics of labels already published (a restarted classifier resumes from them).
    pub fn from_labels<'a>(
        rate: FrameRate,
        labels: impl IntoIterator<Item = &'a LabelFrame>,
    ) -> Self {
        let mut stats = Self::new(rate);
        for label in labels {
            stats.record(label);
        }
        stats
    }

    /// One past the highest sequence number seen: the frames the labels account for.
    pub fn seqs_seen(&self) -> u64 {
        self.next_seq.unwrap_or(0)
    }

    /// Counts the sequence number of a labelled frame: gaps are lost frames.
    pub fn saw_seq(&mut self, seq: u64) {
        let expected = self.next_seq.unwrap_or(0);
        if seq > expected {
            self.lost += seq - expected;
        }
        self.next_seq = Some(seq.max(expected.saturating_sub(1)) + 1);
    }

    /// Records a label as it is published (its classifier stamp is its publication time).
    pub fn record(&mut self, label: &LabelFrame) {
        self.saw_seq(label.header.seq);
        self.classified += 1;
        self.feature_compute.record_ns(label.feature_compute_ns);
        self.observation_functions = label.observation_functions;
        if label.header.end_of_stream() {
            self.end_of_stream_seq = Some(label.header.seq);
        }
        let now_ns = label.stamps.published_ns[Stage::Classifier as usize];
        self.published_span_ns = Some(match self.published_span_ns {
            Some((first, last)) => (first.min(now_ns), last.max(now_ns)),
            None => (now_ns, now_ns),
        });
        let capture = label.header.t_capture_ns;
        if capture > 0 && now_ns >= capture {
            let e2e = now_ns - capture;
            self.end_to_end.record_ns(e2e);
            if e2e > self.deadline_ns {
                self.deadline_misses += 1;
            }
        }
        for (rec, ns) in self.hops.iter_mut().zip(hop_ns(&label.stamps)) {
            if let Some(ns) = ns {
                rec.record_ns(ns);
            }
        }
        if label.header.truth_label != LABEL_UNKNOWN {
            self.labelled += 1;
            self.correct += u64::from(label.header.truth_label == label.label);
            self.outcomes.add(label.header.truth_label, label.label);
        }
    }

    /// Reads what the next label's counting will write, changing nothing (a classifier's
    /// rehearsal while it waits for its frame).
    pub fn touch(&self) {
        self.end_to_end.touch();
        self.feature_compute.touch();
        for hop in &self.hops {
            hop.touch();
        }
    }

    /// Seconds from the first label published to the last (none before the second label).
    pub fn labelling_seconds(&self) -> Option<f64> {
        self.published_span_ns
            .filter(|(first, last)| last > first)
            .map(|(first, last)| (last - first) as f64 / 1e9)
    }

    pub fn online_error_rate(&self) -> Option<f64> {
        (self.labelled > 0).then(|| 1.0 - self.correct as f64 / self.labelled as f64)
    }

    pub fn summary(&self) -> ClassifierSummary {
        ClassifierSummary {
            frames_classified: self.classified,
            frames_lost_in_gaps: self.lost,
            deadline_ms: self.deadline_ns as f64 / 1e6,
            deadline_misses: self.deadline_misses,
            online_error_rate: self.online_error_rate(),
            labelled: self.labelled,
            end_to_end: self.end_to_end.quantiles_us(),
            per_hop: HOPS
                .iter()
                .zip(&self.hops)
                .map(|(name, r)| (name.to_string(), r.quantiles_us()))
                .collect(),
            feature_compute_ns: self.feature_compute.compute_quantiles_ns(),
            observation_functions_computed: self.observation_functions,
            outcomes: self.outcomes.triples(),
        }
    }
}

/// Frame labels the outcomes count: every agent slot, and "nobody".
pub(super) const OUTCOME_LABELS: usize = seeker_frames::MAX_AGENTS + 1;

/// How often each true label was given each label (agent slots, classes, "nobody"): a fixed
/// table, so counting a label costs one add.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcomes(Box<[[u64; OUTCOME_LABELS]; OUTCOME_LABELS]>);

impl Default for Outcomes {
    fn default() -> Self {
        Self(Box::new([[0; OUTCOME_LABELS]; OUTCOME_LABELS]))
    }
}

pub(super) fn outcome_index(label: u8) -> Option<usize> {
    match label {
        seeker_frames::LABEL_NONE => Some(OUTCOME_LABELS - 1),
        l if usize::from(l) < seeker_frames::MAX_AGENTS => Some(usize::from(l)),
        _ => None,
    }
}

pub(super) fn outcome_label(index: usize) -> u8 {
    if index == OUTCOME_LABELS - 1 {
        seeker_frames::LABEL_NONE
    } else {
        index as u8
    }
}

impl Outcomes {
    pub fn add(&mut self, truth: u8, predicted: u8) {
        if let (Some(t), Some(p)) = (outcome_index(truth), outcome_index(predicted)) {
            self.0[t][p] += 1;
        }
    }

    /// (true label, given label, frames) for every pair that occurred.
    pub fn triples(&self) -> Vec<(u8, u8, u64)> {
        let mut out = Vec::new();
        for (t, row) in self.0.iter().enumerate() {
            for (p, &n) in row.iter().enumerate() {
                if n > 0 {
                    out.push((outcome_label(t), outcome_label(p), n));
                }
            }
        }
        out
    }

    /// The per-class figures of `task` over the triples.
    pub fn scores(task: AgentCatalog, triples: &[(u8, u8, u64)]) -> Scores {
        let (mut truth, mut predicted) = (Vec::new(), Vec::new());
        for &(t, p, n) in triples {
            for _ in 0..n {
                truth.push(t);
                predicted.push(p);
            }
        }
        seeker_features::metrics::score(task, &truth, &predicted)
    }
}

/// The classifier's part of the report, as it writes it on exit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassifierSummary {
    pub frames_classified: u64,
    pub frames_lost_in_gaps: u64,
    /// The deadline the misses are counted against: one frame period.
    pub deadline_ms: f64,
    pub deadline_misses: u64,
    pub online_error_rate: Option<f64>,
    pub labelled: u64,
    pub end_to_end: Quantiles,
    pub per_hop: BTreeMap<String, Quantiles>,
    pub feature_compute_ns: ComputeQuantiles,
    pub observation_functions_computed: u32,
    /// (true label, given label, frames) for every pair that occurred.
    #[serde(default)]
    pub outcomes: Vec<(u8, u8, u64)>,
}

/// What `crf-classifier --report` writes when its run ends: its statistics, and how the run
/// went from where it stood.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassifierReport {
    #[serde(flatten)]
    pub stats: ClassifierSummary,
    /// The end-of-stream frame's sequence number, where the stream ended with one.
    pub end_of_stream_seq: Option<u64>,
    /// Frames refused as malformed on arrival.
    pub malformed: u64,
    /// Frames that came again (a restarted upstream's replay), labelled once.
    pub repeated: u64,
    pub wake: WakeStats,
    /// The decoder it ran (`filter`, `lag:N`).
    pub decoder: String,
}
