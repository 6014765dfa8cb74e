//! What the run's services said on their ready and summary lines, summed over their
//! incarnations: the supervisor's side of `seeker_protocol::lines`.

use std::collections::BTreeMap;

use seeker_process::wake::WakeStats;
use seeker_protocol::lines::Scheduling;
use seeker_protocol::{Line, Role, ServiceKind};
use seeker_report::{FeedReport, NetworkHop, ViewSummary};

use crate::run_plan::Resume;

/// Everything the services said that the run needs.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Said {
    /// Frames the source (or a receiving bridge) said it published: its last sequence number
    /// plus one, the largest any incarnation said.
    pub frames_published: u64,
    /// What a restarted source resumes on: the epoch its first incarnation said.
    pub resume: Resume,
    /// Frames each service dropped as malformed, over its incarnations.
    pub malformed: BTreeMap<&'static str, u64>,
    /// Each service's wake strategy in effect and its scheduling, as its last incarnation said.
    pub scheduling: BTreeMap<&'static str, Scheduling>,
    /// Each service's waiting, summed over its incarnations.
    pub wake: BTreeMap<&'static str, WakeStats>,
    /// The viewer's account, summed over its incarnations.
    pub view: Option<ViewSummary>,
    /// The network hop, as the receiving bridge's last incarnation timed it.
    pub network: Option<NetworkHop>,
    /// A live feed's datagrams, summed over the source's incarnations.
    pub feed: Option<FeedReport>,
}

/// What taking a line meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Took {
    /// A source said it is ready: the run's clock has started.
    SourceReady,
    Ready,
    Summary,
    /// The service's own output.
    Other,
}

impl Said {
    /// Takes in a line service `kind` printed.
    pub fn take(&mut self, kind: ServiceKind, line: Line) -> Took {
        let name = kind.binary();
        match line {
            Line::Ready(ready) => {
                if let Some(clock) = ready.clock {
                    self.resume.epoch_ns = Some(clock.epoch_ns);
                }
                if let Some(scheduling) = ready.scheduling {
                    self.scheduling.insert(name, scheduling);
                }
                if kind.role() == Role::Source {
                    Took::SourceReady
                } else {
                    Took::Ready
                }
            }
            Line::Summary(summary) => {
                if let Some(last) = summary.last_seq {
                    self.frames_published = self.frames_published.max(last + 1);
                }
                if summary.malformed > 0 {
                    *self.malformed.entry(name).or_insert(0) += summary.malformed;
                }
                if let Some(stats) = summary.wake {
                    self.wake.entry(name).or_default().add(&stats);
                }
                if let Some(view) = summary.view {
                    self.view.get_or_insert_default().add(&view);
                }
                if let Some(network) = summary.network {
                    self.network = Some(network.hop);
                }
                if let Some(feed) = summary.feed {
                    match &mut self.feed {
                        Some(sum) => sum.add(&feed),
                        None => self.feed = Some(*feed),
                    }
                }
                Took::Summary
            }
            Line::Other(_) => Took::Other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_process::realtime::RealtimeStatus;
    use seeker_process::wake::Wake;
    use seeker_protocol::lines::{NetworkSummary, SourceClock};
    use seeker_protocol::{Ready, Summary};

    fn ready(clock: Option<SourceClock>) -> Line {
        Line::Ready(Ready {
            scheduling: Some(Scheduling {
                wake: Wake::Block,
                realtime: RealtimeStatus::Off,
            }),
            clock,
        })
    }

    #[test]
    fn a_source_starts_the_clock_and_its_incarnations_add_up() {
        let mut said = Said::default();
        let clock = SourceClock {
            epoch_ns: 77,
            first_seq: 0,
        };
        assert_eq!(
            said.take(ServiceKind::VisionSim, ready(Some(clock))),
            Took::SourceReady
        );
        assert_eq!(said.take(ServiceKind::Tracker, ready(None)), Took::Ready);
        assert_eq!(said.resume.epoch_ns, Some(77));
        assert_eq!(said.scheduling.len(), 2);
        let wake = WakeStats {
            frames: 10,
            ..WakeStats::default()
        };
        for last in [299, 599] {
            said.take(
                ServiceKind::VisionSim,
                Line::Summary(Summary {
                    last_seq: Some(last),
                    ..Summary::new(300, 0, Some(wake))
                }),
            );
        }
        assert_eq!(said.frames_published, 600);
        assert_eq!(said.wake["vision-sim"].frames, 20);
        said.take(
            ServiceKind::Features,
            Line::Summary(Summary::new(10, 5, None)),
        );
        said.take(
            ServiceKind::Features,
            Line::Summary(Summary::new(10, 0, None)),
        );
        assert_eq!(said.malformed["feature-server"], 5);
        assert!(!said.wake.contains_key("feature-server"));
    }

    #[test]
    fn the_viewer_adds_up_and_the_bridge_times_the_network() {
        let mut said = Said::default();
        for shown in [100, 20] {
            said.take(
                ServiceKind::Viewer,
                Line::Summary(Summary {
                    view: Some(ViewSummary {
                        frames_shown: shown,
                        frames_missed: 3,
                        ..ViewSummary::default()
                    }),
                    ..Summary::new(shown, 0, None)
                }),
            );
        }
        assert_eq!(said.view.unwrap().frames_shown, 120);
        assert_eq!(said.view.unwrap().frames_missed, 6);
        let hop = NetworkHop {
            one_way_us: Default::default(),
            method: "pings".into(),
            round_trip_us: Some(80.0),
            clock_offset_us: None,
        };
        said.take(
            ServiceKind::BridgeReceive,
            Line::Summary(Summary {
                last_seq: Some(9),
                network: Some(NetworkSummary {
                    hop: hop.clone(),
                    refused: 0,
                    before_the_clock: 1,
                }),
                ..Summary::new(10, 0, None)
            }),
        );
        assert_eq!(said.network, Some(hop));
        assert_eq!(said.frames_published, 10);
        assert_eq!(
            said.take(ServiceKind::Recorder, Line::Other("hi".into())),
            Took::Other
        );
    }
}
