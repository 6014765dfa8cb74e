//! The run's report, assembled from what the run left: the classifier's ledger (its labels'
//! statistics and the restart log read off them), what the services said, what each process
//! cost, and whether the run failed. A pure function: the shell gathers, this decides.

use std::collections::BTreeMap;

use seeker_report::{ClassifierStats, PipelineReport, ReceiptLatency, ReportContext, ServiceWake};

use crate::restarts::{Recorded, RestartLog};
use crate::run_plan::RunPlan;
use crate::said::Said;
use crate::source::Source;

/// What one service's processes cost, over its incarnations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    pub cpu_seconds: f64,
    pub peak_rss_mib: f64,
}

/// Everything the report is made of.
pub struct Ingredients<'a> {
    pub plan: &'a RunPlan,
    /// The labels the ledger holds.
    pub labels: &'a ClassifierStats,
    /// The restart log, fed the ledger's labels (and a forwarding host's forwarded frames).
    pub restarts: RestartLog,
    /// What each incarnation of the recorder recorded.
    pub segments: &'a [Vec<Recorded>],
    /// Where the recorded labels arrived (a run that recorded its labels).
    pub receipt: Option<&'a ReceiptLatency>,
    pub said: &'a Said,
    pub restarts_by_service: BTreeMap<String, u64>,
    pub costs: BTreeMap<String, Cost>,
    /// Seconds from the source's ready line to the end.
    pub since_source_ready_s: Option<f64>,
    /// On a host that forwards its tracks: the frames its bridges handed to the network.
    pub forwarded: Option<u64>,
    /// Ledger segments folded into the account as the run went.
    pub ledger_segments_folded: u64,
    pub failure: Option<String>,
}

/// The run's report.
pub fn report(i: Ingredients) -> PipelineReport {
    let plan = i.plan;
    // The source may have died before it said how far it got; the ledger knows too.
    let published = i
        .said
        .frames_published
        .max(i.labels.end_of_stream_seq.map_or(0, |s| s + 1))
        .max(i.labels.seqs_seen());
    let wall = match plan.run.source {
        // A bridge is ready long before the other host sends: this host's run is its labels'.
        Source::Bridge => i.labels.labelling_seconds().unwrap_or(0.0),
        _ => i.since_source_ready_s.unwrap_or(0.0),
    };
    let mut report = PipelineReport::new(
        &i.labels.summary(),
        published,
        i.restarts_by_service,
        i.costs
            .iter()
            .map(|(name, c)| (name.clone(), c.cpu_seconds))
            .collect(),
        ReportContext {
            source: plan.run.source.describe(),
            model: plan.run.model.display().to_string(),
            decoder: plan.run.decoder.clone(),
            rate: plan.run.pace.to_string(),
            frame_rate: plan.run.frame_rate,
            wall_seconds: wall,
            task: crate::run_plan::model_task(&plan.run.model),
        },
    );
    report.restart_log = i.restarts.finish(published, i.segments);
    report.ledger_segments_folded = i.ledger_segments_folded;
    if let Some(r) = i.receipt.filter(|r| !r.to_receipt.is_empty()) {
        report.latency_us.to_receipt = Some(r.to_receipt.quantiles_us());
        report.latency_us.publish_to_receipt = Some(r.publish_to_receipt.quantiles_us());
    }
    report.peak_rss_mib = i
        .costs
        .iter()
        .map(|(name, c)| (name.clone(), c.peak_rss_mib))
        .collect();
    report.malformed_frames = i
        .said
        .malformed
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    report.wake = i
        .said
        .scheduling
        .iter()
        .map(|(name, s)| {
            let stats = i.said.wake.get(name).copied().unwrap_or_default();
            (name.to_string(), ServiceWake::new(s.wake, stats))
        })
        .collect();
    report.realtime = i
        .said
        .scheduling
        .iter()
        .map(|(name, s)| (name.to_string(), s.realtime.describe()))
        .collect();
    report.view = i.said.view;
    report.network_hop = i.said.network.clone();
    report.live_feed = i.said.feed.clone();
    if let Some(n) = i.forwarded {
        // This host labels nothing: what it did not forward is what it lost.
        report.frames_forwarded = Some(n);
        report.frames_per_second = n as f64 / wall.max(1e-9);
        report.frames_lost = published.saturating_sub(n);
    }
    match i.failure {
        Some(f) => report.failed(f),
        None => report,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    use bytemuck::Zeroable;
    use seeker_frames::{FLAG_END_OF_STREAM, Header, LabelFrame, Stage};
    use seeker_process::realtime::RealtimeStatus;
    use seeker_process::wake::Wake;
    use seeker_protocol::lines::Scheduling;
    use seeker_report::RunStatus;

    use crate::config;
    use crate::restarts::Crash;
    use crate::run_plan::Overrides;
    use crate::{Ending, Role};

    fn plan(over: Overrides) -> RunPlan {
        let file = config::parse(
            include_str!("../../../deploy/pipeline.toml"),
            Path::new("pipeline.toml"),
        )
        .unwrap();
        let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default.model");
        let over = Overrides {
            model: Some(model),
            ..over
        };
        RunPlan::new(file, over, PathBuf::from("/tmp/run")).unwrap()
    }

    fn label(seq: u64, classifier_ns: u64) -> LabelFrame {
        let mut l = LabelFrame::zeroed();
        l.header = Header::new(seq, 1_000 + seq, 0);
        l.stamps.published_ns[Stage::Source as usize] = classifier_ns - 3;
        l.stamps.published_ns[Stage::Classifier as usize] = classifier_ns;
        l
    }

    fn ingredients<'a>(
        plan: &'a RunPlan,
        labels: &'a ClassifierStats,
        restarts: RestartLog,
        said: &'a Said,
    ) -> Ingredients<'a> {
        Ingredients {
            plan,
            labels,
            restarts,
            segments: &[],
            receipt: None,
            said,
            restarts_by_service: BTreeMap::new(),
            costs: BTreeMap::from([(
                "vision-sim".to_string(),
                Cost {
                    cpu_seconds: 1.5,
                    peak_rss_mib: 20.0,
                },
            )]),
            since_source_ready_s: Some(10.0),
            forwarded: None,
            ledger_segments_folded: 0,
            failure: None,
        }
    }

    /// Published is the most any account gives: the source's word, the end of stream, the
    /// labels seen. A crash is in the log with the frames it cost, read off the labels.
    #[test]
    fn the_labels_and_the_services_words_make_the_report() {
        let p = plan(Overrides::default());
        let mut labels = ClassifierStats::new(p.run.frame_rate);
        let crashes = [Crash {
            service: "ekf-tracker",
            role: Role::Stage(Stage::Tracker),
            cause: Ending::Signalled(9),
            at_ns: 10_095,
        }];
        let mut restarts = RestartLog::default();
        for c in crashes {
            restarts.crashed(c);
        }
        for seq in (0..10).chain(13..20) {
            let mut l = label(seq, 10_000 + seq * 10);
            l.stamps.published_ns[Stage::Tracker as usize] = 10_000 + seq * 10 - 1;
            if seq == 19 {
                l.header.flags |= FLAG_END_OF_STREAM;
            }
            labels.record(&l);
            restarts.add(&l);
        }
        let said = Said {
            frames_published: 15,
            scheduling: BTreeMap::from([(
                "ekf-tracker",
                Scheduling {
                    wake: Wake::Predictive,
                    realtime: RealtimeStatus::Off,
                },
            )]),
            malformed: BTreeMap::from([("feature-server", 2)]),
            ..Said::default()
        };
        let r = report(ingredients(&p, &labels, restarts, &said));
        assert_eq!(r.status, RunStatus::Ok);
        assert_eq!(r.frames_published, 20, "the end of stream was frame 19");
        assert_eq!(r.frames_classified, 17);
        assert_eq!(r.frames_lost, 3);
        assert_eq!(r.restart_log.len(), 1);
        assert_eq!(r.restart_log[0].frames_lost, 3);
        assert_eq!(r.malformed_frames["feature-server"], 2);
        assert_eq!(r.wake["ekf-tracker"].strategy, Wake::Predictive);
        assert_eq!(r.realtime["ekf-tracker"], "off");
        assert_eq!(r.cpu_seconds["vision-sim"], 1.5);
        assert_eq!(r.peak_rss_mib["vision-sim"], 20.0);
        assert_eq!(r.wall_seconds, 10.0);
    }

    /// Where the labels were recorded, the report gives the latency to their arrival beside
    /// the latency to their publication; a run without a label recording gives none.
    #[test]
    fn the_recorders_arrival_stamps_give_the_latency_to_receipt() {
        let p = plan(Overrides::default());
        let mut labels = ClassifierStats::new(p.run.frame_rate);
        let mut receipt = ReceiptLatency::default();
        for seq in 0..100 {
            // Captured at 1,000 + seq ns, published 100 µs later, received 40 µs after that.
            let l = label(seq, 1_000 + seq + 100_000);
            labels.record(&l);
            receipt.record(&l, 1_000 + seq + 140_000);
        }
        let said = Said::default();
        let r = report(Ingredients {
            receipt: Some(&receipt),
            ..ingredients(&p, &labels, RestartLog::default(), &said)
        });
        let near = |a: f64, b: f64| (a - b).abs() <= b * 1e-3;
        assert!(
            near(r.latency_us.end_to_end.p50, 100.0),
            "{:?}",
            r.latency_us
        );
        let to_receipt = r.latency_us.to_receipt.expect("recorded labels");
        let hop = r.latency_us.publish_to_receipt.expect("recorded labels");
        assert!(
            near(to_receipt.p50, 140.0) && near(to_receipt.max, 140.0),
            "{to_receipt:?}"
        );
        assert!(near(hop.p50, 40.0), "{hop:?}");
        let table = r.table();
        assert!(table.contains("end to end, to receipt"), "{table}");
        let none = report(ingredients(&p, &labels, RestartLog::default(), &said));
        assert_eq!(none.latency_us.to_receipt, None);
        assert!(!none.table().contains("to receipt"));
    }

    /// A forwarding host labels nothing: what it did not forward is what it lost; a failure
    /// is the report's status, with its reason.
    #[test]
    fn a_forwarding_host_counts_what_it_sent_and_a_failure_says_why() {
        let p = plan(Overrides {
            host: Some("vision-pc".into()),
            ..Overrides::default()
        });
        let labels = ClassifierStats::new(p.run.frame_rate);
        let said = Said {
            frames_published: 600,
            ..Said::default()
        };
        let r = report(Ingredients {
            forwarded: Some(590),
            failure: Some("feature-server crashed".into()),
            ..ingredients(&p, &labels, RestartLog::default(), &said)
        });
        assert_eq!(r.frames_forwarded, Some(590));
        assert_eq!(r.frames_lost, 10);
        assert_eq!(r.frames_per_second, 59.0);
        assert_eq!(r.status, RunStatus::Failed);
        assert_eq!(r.error.as_deref(), Some("feature-server crashed"));
    }
}
