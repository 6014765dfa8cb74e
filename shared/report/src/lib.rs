//! What a run measured: latency histograms per hop and end to end, the deadline (one period of
//! the run's rate), frames lost, the online error, feature cost — and the JSON report whose
//! field names tools may rely on.
//!
//! ```
//! use seeker_frames::{FrameRate, Header, LabelFrame, Stage};
//! let mut stats = seeker_report::ClassifierStats::new(FrameRate::new(30.0)?);
//! for seq in [0, 1, 3] {
//!     let mut label: LabelFrame = bytemuck::Zeroable::zeroed();
//!     label.header = Header::new(seq, 1_000_000, 0); // truth: agent 0
//!     label.label = u8::from(seq == 3); // wrong on the last
//!     label.stamps.published_ns[Stage::Classifier as usize] = 1_000_000 + 20_000_000; // 20 ms
//!     stats.record(&label);
//! }
//! let summary = stats.summary();
//! assert_eq!((summary.frames_lost_in_gaps, summary.deadline_misses), (1, 0)); // 33.3 ms at 30 Hz
//! assert!((stats.online_error_rate().unwrap() - 1.0 / 3.0).abs() < 1e-12);
//! # Ok::<(), String>(())
//! ```

use std::collections::BTreeMap;

pub mod ledger;

use serde::{Deserialize, Serialize};

use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::metrics::Scores;
use seeker_frames::FrameRate;
use seeker_process::wake::{Wake, WakeStats};

mod classifier;
pub use classifier::{ClassifierReport, ClassifierStats, ClassifierSummary, Outcomes};

mod latency;
pub use latency::{
    ComputeQuantiles, HOPS, Latencies, LatencyHistogram, LatencyWindow, Quantiles, ReceiptLatency,
    hop_ns, latency_windows,
};

/// One restart of a crashed service, as the report lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestartRecord {
    pub service: String,
    /// How the incarnation ended: "signal 9", "exit code 101".
    pub cause: String,
    /// From the supervisor seeing the crash to the first frame out of the new incarnation
    /// (`None`: no frame came out again before the run ended).
    pub downtime_ms: Option<f64>,
    /// Frames missing at the classifier between the last frame it labelled before the crash and
    /// the first after it (the recorder: frames missing from the recording over its outage).
    pub frames_lost: u64,
}

/// How the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Ok,
    Failed,
}

/// The run's report. Field names are fixed: tools read them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PipelineReport {
    /// `ok`, or `failed` with the reason in `error`: the report is written either way.
    pub status: RunStatus,
    pub error: Option<String>,
    pub frames_published: u64,
    pub frames_classified: u64,
    pub frames_lost: u64,
    /// The run's frame rate, where it came from the source or `--rate`.
    pub frame_rate_hz: f64,
    /// A label later than this after its frame's capture missed its deadline: one frame period.
    pub deadline_ms: f64,
    pub deadline_misses: u64,
    pub online_error_rate: Option<f64>,
    /// Per class of the model's task: precision, recall and F1, and macro-F1, beside the
    /// error rate (a rare class hides behind a low error); none without ground truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub classes: Option<Scores>,
    pub restarts: u64,
    pub latency_us: Latencies,
    pub feature_compute_ns: ComputeQuantiles,
    pub observation_functions_computed: u32,
    pub cpu_seconds: BTreeMap<String, f64>,
    /// Context: what ran.
    pub source: String,
    pub model: String,
    pub decoder: String,
    pub rate: String,
    /// From the source's ready line to the run's end; on a host whose source is a bridge, from
    /// its first label to its last (its bridge is ready long before the other host sends).
    pub wall_seconds: f64,
    /// Frames classified (on a forwarding host: sent) per wall-clock second.
    pub frames_per_second: f64,
    /// Restarts per service.
    pub restarts_by_service: BTreeMap<String, u64>,
    /// One entry per restart, in order.
    pub restart_log: Vec<RestartRecord>,
    /// Frames a stage dropped as malformed (bad counts, non-finite values), per service.
    pub malformed_frames: BTreeMap<String, u64>,
    /// The largest resident set of each service over its incarnations, MiB.
    pub peak_rss_mib: BTreeMap<String, f64>,
    /// How each service waited for its frames, what the spinning cost, how the predictions did.
    #[serde(default)]
    pub wake: BTreeMap<String, ServiceWake>,
    /// What each service got from the scheduler: `SCHED_FIFO 52, memory locked`, `off`, or
    /// `refused …` with the reason.
    #[serde(default)]
    pub realtime: BTreeMap<String, String>,
    /// What the viewer showed, where one ran (summed over its incarnations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<ViewSummary>,
    /// On a host that sends its tracks on to another (`--forward`): the frames its bridges
    /// handed to the network, from their ledger (a killed bridge's too). It labels none;
    /// `frames_lost` is then what it published and did not send.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames_forwarded: Option<u64>,
    /// On a host that takes its tracks from another (`--source bridge:track`): the network
    /// hop, timed by the receiving bridge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network_hop: Option<NetworkHop>,
    /// Where the source is a live league feed (`--source ssl-vision` or `ssl-tracker`): what
    /// its datagrams were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live_feed: Option<FeedReport>,
    /// Segments of the run's ledgers the supervisor folded into this account as the run went
    /// and deleted (the ledger holds a segment or two whatever the run's length).
    #[serde(default)]
    pub ledger_segments_folded: u64,
}

/// A live league feed's account: what its datagrams were, summed over the source's
/// incarnations that ended (one killed cannot say its own; the run's lost frames count what
/// it cost).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedReport {
    /// `vision` or `tracker`.
    pub feed: String,
    pub group: String,
    pub interface: Option<String>,
    /// The tracker followed (its uuid), or the ssl-vision host.
    pub followed: Option<String>,
    /// Datagrams the kernel dropped because the socket's buffer was full.
    pub socket_drops: u64,
    /// Whether arrivals were stamped by the kernel (`SO_TIMESTAMPNS`) or at `recv`.
    pub kernel_stamps: bool,
    pub counts: seeker_league::live::FeedCounts,
    /// The game controller's messages, where the feed took them.
    pub referee: Option<seeker_league::live::FeedCounts>,
}

impl FeedReport {
    /// Another incarnation's account added to this one.
    pub fn add(&mut self, other: &FeedReport) {
        self.socket_drops += other.socket_drops;
        self.kernel_stamps &= other.kernel_stamps;
        self.followed = other.followed.clone().or(self.followed.take());
        self.counts.add(&other.counts);
        match (&mut self.referee, &other.referee) {
            (Some(mine), Some(theirs)) => mine.add(theirs),
            (None, Some(theirs)) => self.referee = Some(theirs.clone()),
            _ => {}
        }
    }
}

/// The hop between hosts. The two hosts' clocks differ, so it is timed on the receiving host:
/// `method` says how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkHop {
    #[serde(rename = "network_us")]
    pub one_way_us: Quantiles,
    #[serde(rename = "network_method")]
    pub method: String,
    /// The shortest recent ping round trip, µs.
    pub round_trip_us: Option<f64>,
    /// The sending host's clock minus this one's, µs.
    pub clock_offset_us: Option<f64>,
}

/// The viewer's account of a run: every labelled frame while it ran was shown or missed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ViewSummary {
    pub frames_shown: u64,
    /// Gaps after each incarnation's first frame: lost by the pipeline or dropped by the
    /// viewer's own buffer when it fell behind.
    pub frames_missed: u64,
    /// Frames shown without their track (it was dropped, or came too late): no robots drawn.
    pub frames_without_track: u64,
    /// Messages dropped for clients too slow to take them.
    pub messages_dropped_for_clients: u64,
}

impl ViewSummary {
    pub fn add(&mut self, other: &ViewSummary) {
        self.frames_shown += other.frames_shown;
        self.frames_missed += other.frames_missed;
        self.frames_without_track += other.frames_without_track;
        self.messages_dropped_for_clients += other.messages_dropped_for_clients;
    }
}

/// One service's waiting, over its incarnations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServiceWake {
    /// The strategy in effect (`auto` resolved).
    pub strategy: Wake,
    /// Spin time per frame, µs.
    pub spin_us_per_frame: f64,
    #[serde(flatten)]
    pub stats: WakeStats,
}

impl ServiceWake {
    pub fn new(strategy: Wake, stats: WakeStats) -> Self {
        Self {
            strategy,
            spin_us_per_frame: stats.spin_us_per_frame(),
            stats,
        }
    }
}

impl PipelineReport {
    pub fn new(
        classifier: &ClassifierSummary,
        frames_published: u64,
        restarts_by_service: BTreeMap<String, u64>,
        cpu_seconds: BTreeMap<String, f64>,
        context: ReportContext,
    ) -> Self {
        Self {
            status: RunStatus::Ok,
            error: None,
            frames_published,
            frames_classified: classifier.frames_classified,
            frames_lost: frames_published.saturating_sub(classifier.frames_classified),
            frame_rate_hz: context.frame_rate.hz(),
            deadline_ms: classifier.deadline_ms,
            deadline_misses: classifier.deadline_misses,
            online_error_rate: classifier.online_error_rate,
            classes: (!classifier.outcomes.is_empty())
                .then(|| Outcomes::scores(context.task, &classifier.outcomes)),
            restarts: restarts_by_service.values().sum(),
            latency_us: Latencies {
                end_to_end: classifier.end_to_end,
                per_hop: classifier.per_hop.clone(),
                to_receipt: None,
                publish_to_receipt: None,
            },
            feature_compute_ns: classifier.feature_compute_ns,
            observation_functions_computed: classifier.observation_functions_computed,
            cpu_seconds,
            source: context.source,
            model: context.model,
            decoder: context.decoder,
            rate: context.rate,
            wall_seconds: context.wall_seconds,
            frames_per_second: classifier.frames_classified as f64 / context.wall_seconds.max(1e-9),
            restarts_by_service,
            restart_log: Vec::new(),
            malformed_frames: BTreeMap::new(),
            peak_rss_mib: BTreeMap::new(),
            wake: BTreeMap::new(),
            realtime: BTreeMap::new(),
            view: None,
            frames_forwarded: None,
            ledger_segments_folded: 0,
            network_hop: None,
            live_feed: None,
        }
    }

    /// Marks the run failed, with its reason.
    pub fn failed(mut self, error: String) -> Self {
        self.status = RunStatus::Failed;
        self.error = Some(error);
        self
    }

    /// The short human-readable table the supervisor prints.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        if let Some(e) = &self.error {
            let _ = writeln!(s, "RUN FAILED: {e}");
        }
        let _ = writeln!(
            s,
            "source {} · model {} · decoder {} · rate {} · {:.1} s",
            self.source, self.model, self.decoder, self.rate, self.wall_seconds
        );
        let _ = writeln!(
            s,
            "frames: {} published, {} classified, {} lost, {} deadline misses (> {:.2} ms at {} Hz), {} restarts; {:.0} frames/s",
            self.frames_published,
            self.frames_classified,
            self.frames_lost,
            self.deadline_misses,
            self.deadline_ms,
            seeker_frames::format_hz(self.frame_rate_hz),
            self.restarts,
            self.frames_per_second
        );
        match self.online_error_rate {
            Some(e) => {
                let _ = writeln!(s, "online error rate: {:.2} %", 100.0 * e);
                if let Some(c) = &self.classes {
                    let classes: Vec<String> = c
                        .classes
                        .iter()
                        .map(|k| {
                            format!(
                                "{} P {:.3} R {:.3} F1 {:.3} ({})",
                                k.class, k.precision, k.recall, k.f1, k.support
                            )
                        })
                        .collect();
                    let _ = writeln!(
                        s,
                        "per class: macro-F1 {:.3}; {}",
                        c.macro_f1,
                        classes.join("; ")
                    );
                }
            }
            None => {
                let _ = writeln!(s, "online error rate: no ground truth");
            }
        }
        let _ = writeln!(
            s,
            "{:<24} {:>10} {:>10} {:>10} {:>10}",
            "latency (µs)", "p50", "p99", "p99.9", "max"
        );
        let row = |s: &mut String, name: &str, q: &Quantiles| {
            let _ = writeln!(
                s,
                "{name:<24} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
                q.p50, q.p99, q.p999, q.max
            );
        };
        row(&mut s, "end to end", &self.latency_us.end_to_end);
        if let (Some(e2e), Some(hop)) = (
            &self.latency_us.to_receipt,
            &self.latency_us.publish_to_receipt,
        ) {
            row(&mut s, "end to end, to receipt", e2e);
            row(&mut s, "classifier→recorder", hop);
        }
        for hop in HOPS {
            // A hop no frame crossed (no tracker between a source of tracks and the features)
            // has no row: its zeros would read as a free stage.
            if let Some(q) = self.latency_us.per_hop.get(hop).filter(|q| q.max > 0.0) {
                row(&mut s, hop, q);
            }
        }
        let f = &self.feature_compute_ns;
        let _ = writeln!(
            s,
            "feature compute: p50 {:.0} ns, p99 {:.0} ns, max {:.0} ns; {} observation functions",
            f.p50, f.p99, f.max, self.observation_functions_computed
        );
        // One line per per-service map, its entries in name order.
        let mut line = |label: &str, entries: Vec<String>, separator: &str| {
            if !entries.is_empty() {
                let _ = writeln!(s, "{label}: {}", entries.join(separator));
            }
        };
        line(
            "cpu seconds",
            self.cpu_seconds
                .iter()
                .map(|(k, v)| format!("{k} {v:.2}"))
                .collect(),
            ", ",
        );
        line(
            "wake",
            self.wake
                .iter()
                .map(|(k, w)| {
                    format!(
                        "{k} {} ({:.0} µs spin/frame)",
                        w.strategy, w.spin_us_per_frame
                    )
                })
                .collect(),
            ", ",
        );
        line(
            "realtime",
            self.realtime
                .iter()
                .map(|(k, r)| format!("{k} {r}"))
                .collect(),
            "; ",
        );
        for r in &self.restart_log {
            let downtime = r.downtime_ms.map_or("no frame out again".to_string(), |d| {
                format!("down {d:.0} ms")
            });
            let _ = writeln!(
                s,
                "restart: {} ({}), {downtime}, {} frames lost",
                r.service, r.cause, r.frames_lost
            );
        }
        for (service, n) in &self.malformed_frames {
            let _ = writeln!(s, "malformed frames dropped by {service}: {n}");
        }
        if let Some(f) = &self.live_feed {
            let c = &f.counts;
            let _ = writeln!(
                s,
                "live {} feed {}{}: {} datagrams, {} frames; refused: {} malformed, {} foreign, \
                 {} oversized, {} implausible, {} from another sender, {} duplicates; {} late; \
                 socket drops {}; arrival stamped {}",
                f.feed,
                f.group,
                f.interface
                    .as_deref()
                    .map(|i| format!(" on {i}"))
                    .unwrap_or_default(),
                c.datagrams,
                c.frames,
                c.malformed,
                c.foreign,
                c.oversized,
                c.implausible,
                c.other_sender,
                c.duplicates,
                c.late,
                f.socket_drops,
                if f.kernel_stamps {
                    "by the kernel"
                } else {
                    "at recv"
                },
            );
            for (id, cam) in &c.cameras {
                let _ = writeln!(
                    s,
                    "  camera {id}: {} frames, {} frame numbers missing, {} reordered, {} pauses{}",
                    cam.frames,
                    cam.missing,
                    cam.reordered,
                    cam.pauses,
                    if cam.stopped { ", stopped" } else { "" }
                );
            }
            if let Some(r) = &f.referee {
                let _ = writeln!(
                    s,
                    "  referee: {} datagrams, {} messages, {} malformed, {} repeats",
                    r.datagrams, r.frames, r.malformed, r.duplicates
                );
            }
        }
        s
    }
}

/// What the report says about the run besides the classifier's numbers.
#[derive(Debug, Clone)]
pub struct ReportContext {
    pub source: String,
    pub model: String,
    pub decoder: String,
    /// The source's pace: `source`, a rate, or `max`.
    pub rate: String,
    pub frame_rate: FrameRate,
    pub wall_seconds: f64,
    /// The model's task: what its labels' classes are.
    pub task: AgentCatalog,
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::{LabelFrame, Stage, StageStamps};

    /// Windows by publication time: each holds its own labels' latencies and misses.
    #[test]
    fn latency_windows_cut_by_publication_time() {
        let mut labels = Vec::new();
        let mut arrived = Vec::new();
        // 10 labels a second for 3 s: 100 µs to publish in the first second, 200 µs then,
        // and one label 20 ms late in the last; each arrives 50 µs after its publication.
        for k in 0..30u64 {
            let mut l = LabelFrame::zeroed();
            let capture = 1_000_000_000 + k * 100_000_000;
            l.header = seeker_frames::Header::new(k, capture, 0);
            let e2e = if k == 25 {
                20_000_000
            } else if k < 10 {
                100_000
            } else {
                200_000
            };
            l.stamps.published_ns[Stage::Classifier as usize] = capture + e2e;
            labels.push(l);
            arrived.push(capture + e2e + 50_000);
        }
        let w = latency_windows(&labels, &arrived, 1_000_000_000, 16_666_667);
        assert_eq!(w.len(), 3, "{w:?}");
        assert_eq!(
            w.iter().map(|w| w.labels).sum::<u64>(),
            30,
            "every label in one window"
        );
        assert_eq!(w[0].start_s, 0.0);
        assert!((w[0].to_publish.p50 - 100.0).abs() < 0.1, "{w:?}");
        assert!((w[0].to_receipt.p50 - 150.0).abs() < 0.2, "{w:?}");
        assert!((w[1].to_publish.p50 - 200.0).abs() < 0.2, "{w:?}");
        assert_eq!(
            w.iter().map(|w| w.deadline_misses).collect::<Vec<_>>(),
            [0, 0, 1]
        );
        assert!(latency_windows(&[], &[], 1, 1).is_empty());
    }
    use seeker_frames::Header;

    #[test]
    fn the_classifiers_report_keeps_its_statistics_at_the_top_and_reads_back() {
        let mut s = ClassifierStats::new(FrameRate::SIMULATOR);
        for seq in [0, 1, 3] {
            s.saw_seq(seq);
        }
        let report = ClassifierReport {
            stats: s.summary(),
            end_of_stream_seq: Some(3),
            malformed: 2,
            repeated: 1,
            wake: WakeStats::default(),
            decoder: "lag:30".into(),
        };
        let v = serde_json::to_value(&report).unwrap();
        // One level: the summary's keys beside how the run went, as readers take them.
        assert_eq!(v["frames_lost_in_gaps"], 1, "{v}");
        assert_eq!(v["end_of_stream_seq"], 3, "{v}");
        assert_eq!(v["decoder"], "lag:30", "{v}");
        assert!(v.get("stats").is_none(), "{v}");
        let back: ClassifierReport = serde_json::from_value(v).unwrap();
        assert_eq!(back, report);
    }

    #[test]
    fn gaps_in_sequence_numbers_are_lost_frames() {
        let mut s = ClassifierStats::new(FrameRate::SIMULATOR);
        for seq in [0, 1, 2, 5, 6, 10] {
            s.saw_seq(seq);
        }
        assert_eq!(s.lost, 2 + 3);
        let mut late = ClassifierStats::new(FrameRate::SIMULATOR);
        late.saw_seq(3);
        assert_eq!(late.lost, 3, "frames before the first seen count too");
    }

    /// Labels 50 µs, 20 ms and 40 ms after their capture: at 60 Hz the last two missed their
    /// 16.7 ms deadline, at 30 Hz only the last its 33.3 ms one.
    #[test]
    fn a_label_past_the_frame_period_is_a_deadline_miss() {
        for (hz, deadline_ms, misses) in [(60.0, 16.666_667, 2), (30.0, 33.333_333, 1)] {
            let mut s = ClassifierStats::new(FrameRate::new(hz).unwrap());
            let mut label: LabelFrame = bytemuck::Zeroable::zeroed();
            for (seq, after_ns) in [50_000, 20_000_000, 40_000_000].into_iter().enumerate() {
                label.header = Header::new(seq as u64, 1_000, 1);
                label.label = if seq == 0 { 1 } else { 2 };
                label.stamps.published_ns[Stage::Classifier as usize] = 1_000 + after_ns;
                s.record(&label);
            }
            assert_eq!(s.deadline_misses, misses, "at {hz} Hz");
            let summary = s.summary();
            assert!(
                (summary.deadline_ms - deadline_ms).abs() < 1e-6,
                "{summary:?}"
            );
            assert!((s.online_error_rate().unwrap() - 2.0 / 3.0).abs() < 1e-12);
            assert!((s.end_to_end.quantiles_us().p50 - 20_000.0).abs() < 100.0);
        }
    }

    #[test]
    fn hops_are_differences_of_consecutive_stamps() {
        let st = StageStamps {
            published_ns: [100, 300, 700, 1_500],
            received_ns: [0, 150, 400, 900],
        };
        let hops = hop_ns(&st);
        assert_eq!(
            hops,
            [
                Some(50),
                Some(150),
                Some(100),
                Some(300),
                Some(200),
                Some(600)
            ]
        );
        assert_eq!(hop_ns(&StageStamps::default())[0], None);
    }
}
