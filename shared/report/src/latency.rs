//! Latency: the hops' histograms and quantiles, and a label recording's latencies and their
//! windows.

use std::collections::BTreeMap;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

use seeker_frames::{LabelFrame, NUM_STAGES, Stage, StageStamps};

/// The pipeline's hops, in order: transport between stages and each stage's own work.
pub const HOPS: [&str; 6] = [
    "source_to_tracker",
    "tracker",
    "tracker_to_features",
    "features",
    "features_to_classifier",
    "classifier",
];

/// p50 / p99 / p99.9 / max of a histogram.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

/// p50 / p99 / max (the feature cost's fixed fields).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputeQuantiles {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

/// Nanosecond samples from 1 ns to 100 s, 3 significant digits.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    histogram: Histogram<u64>,
    /// The newest sample: the next is likely to fall in its bucket.
    newest: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self {
            histogram: Histogram::new_with_bounds(1, 100_000_000_000, 3).expect("valid bounds"),
            newest: 1,
        }
    }
}

impl LatencyHistogram {
    pub fn record_ns(&mut self, ns: u64) {
        self.newest = ns.max(1);
        self.histogram.saturating_record(self.newest);
    }

    /// Reads the newest sample's bucket, changing nothing: a rehearsal brings it into the
    /// cache before the next sample.
    pub fn touch(&self) {
        std::hint::black_box(self.histogram.count_at(self.newest));
    }

    pub fn len(&self) -> u64 {
        self.histogram.len()
    }

    pub fn is_empty(&self) -> bool {
        self.histogram.is_empty()
    }

    /// Quantiles in microseconds.
    pub fn quantiles_us(&self) -> Quantiles {
        let q = |p: f64| self.histogram.value_at_quantile(p) as f64 / 1e3;
        if self.is_empty() {
            return Quantiles::default();
        }
        Quantiles {
            p50: q(0.5),
            p99: q(0.99),
            p999: q(0.999),
            max: self.histogram.max() as f64 / 1e3,
        }
    }

    /// Quantiles in nanoseconds.
    pub fn compute_quantiles_ns(&self) -> ComputeQuantiles {
        if self.is_empty() {
            return ComputeQuantiles::default();
        }
        let q = |p: f64| self.histogram.value_at_quantile(p) as f64;
        ComputeQuantiles {
            p50: q(0.5),
            p99: q(0.99),
            max: self.histogram.max() as f64,
        }
    }

    pub fn add(&mut self, other: &LatencyHistogram) {
        self.histogram.add(&other.histogram).expect("same bounds");
    }
}

/// The time each hop took for one frame, from its stage stamps (None where a stamp is missing).
pub fn hop_ns(stamps: &StageStamps) -> [Option<u64>; HOPS.len()] {
    let r = |s: Stage| stamps.received_ns[s as usize];
    let p = |s: Stage| stamps.published_ns[s as usize];
    let span = |a: u64, b: u64| (a > 0 && b >= a).then(|| b - a);
    [
        span(p(Stage::Source), r(Stage::Tracker)),
        span(r(Stage::Tracker), p(Stage::Tracker)),
        span(p(Stage::Tracker), r(Stage::Features)),
        span(r(Stage::Features), p(Stage::Features)),
        span(p(Stage::Features), r(Stage::Classifier)),
        span(r(Stage::Classifier), p(Stage::Classifier)),
    ]
}

const _: () = assert!(NUM_STAGES == 4);
/// Latencies, microseconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Latencies {
    /// From capture to the label's publication (the classifier's stamp).
    pub end_to_end: Quantiles,
    pub per_hop: BTreeMap<String, Quantiles>,
    /// From capture to the label's arrival where it is read (the recorder's arrival stamp),
    /// where the run recorded its labels; `None` otherwise.
    #[serde(default)]
    pub to_receipt: Option<Quantiles>,
    /// From the label's publication to its arrival at the recorder.
    #[serde(default)]
    pub publish_to_receipt: Option<Quantiles>,
}

/// Where the labels arrived: each recorded label's arrival stamp (its log time in the
/// recording) against its capture and its publication.
#[derive(Debug, Clone, Default)]
pub struct ReceiptLatency {
    pub to_receipt: LatencyHistogram,
    pub publish_to_receipt: LatencyHistogram,
}

impl ReceiptLatency {
    /// Takes in a label that arrived at `arrived_ns` (the clock of its stamps).
    pub fn record(&mut self, label: &LabelFrame, arrived_ns: u64) {
        let capture = label.header.t_capture_ns;
        if capture > 0 && arrived_ns >= capture {
            self.to_receipt.record_ns(arrived_ns - capture);
        }
        let published = label.stamps.published_ns[Stage::Classifier as usize];
        if published > 0 && arrived_ns >= published {
            self.publish_to_receipt.record_ns(arrived_ns - published);
        }
    }
}

/// One window of a label recording's latencies: whether they drift over a long run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyWindow {
    /// Seconds from the first label's publication to the window's start.
    pub start_s: f64,
    pub labels: u64,
    /// Labels published later than `deadline_ns` after capture.
    pub deadline_misses: u64,
    /// Capture to publication, µs.
    pub to_publish: Quantiles,
    /// Capture to the recorder's arrival stamp, µs.
    pub to_receipt: Quantiles,
}

/// Cuts recorded labels (with their arrival stamps, `arrived_ns[i]` for `labels[i]`) into
/// windows of `window_ns` by publication time, each with its latencies, as the report figures
/// them for the whole run. Labels without a classifier stamp are left out.
pub fn latency_windows(
    labels: &[LabelFrame],
    arrived_ns: &[u64],
    window_ns: u64,
    deadline_ns: u64,
) -> Vec<LatencyWindow> {
    let published = |l: &LabelFrame| l.stamps.published_ns[Stage::Classifier as usize];
    let Some(first) = labels.iter().map(published).filter(|&p| p > 0).min() else {
        return Vec::new();
    };
    let window_ns = window_ns.max(1);
    let mut windows: BTreeMap<u64, (u64, u64, LatencyHistogram, ReceiptLatency)> = BTreeMap::new();
    for (label, &arrived) in labels.iter().zip(arrived_ns) {
        let at = published(label);
        if at == 0 {
            continue;
        }
        let w = windows.entry((at - first) / window_ns).or_default();
        w.0 += 1;
        let capture = label.header.t_capture_ns;
        if capture > 0 && at >= capture {
            w.2.record_ns(at - capture);
            w.1 += u64::from(at - capture > deadline_ns);
        }
        w.3.record(label, arrived);
    }
    windows
        .into_iter()
        .map(|(k, (n, misses, publish, receipt))| LatencyWindow {
            start_s: (k * window_ns) as f64 / 1e9,
            labels: n,
            deadline_misses: misses,
            to_publish: publish.quantiles_us(),
            to_receipt: receipt.to_receipt.quantiles_us(),
        })
        .collect()
}
