//! `seeker view FILE.mcap`: a recording played into the same servers and page as a live run,
//! at its recorded pace, with play, pause and seek from the page.

use seeker_features::agent_catalog::AgentCatalog;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError};
use serde::Serialize;

use seeker_frames::{ActivityFrame, ActivityLabelFrame, FrameRate, Header, LabelFrame, TrackFrame};

use crate::scene::{Field, Message, View, rate_of};
use crate::server::{Control, Hub};

/// What a tape's frames answer, in order: one role's labels, or every agent's activity (with
/// the truth by sequence number where the recording has it, and the classes' names).
enum Answers {
    Roles(Vec<LabelFrame>),
    Activities {
        answers: Vec<ActivityLabelFrame>,
        truth: Vec<ActivityFrame>,
        classes: Vec<String>,
    },
}

/// A recording's frames, ready to play: its answers in order, and its tracks by sequence number.
pub struct Tape {
    answers: Answers,
    tracks: Vec<TrackFrame>,
    /// Seconds from the first label, per label.
    times: Vec<f64>,
    /// The labels' rate, from their capture times.
    rate: FrameRate,
    /// What the labels stand for.
    task: AgentCatalog,
}

#[derive(Debug, thiserror::Error)]
pub enum TapeError {
    #[error("the recording has no labelled frames to play")]
    NoLabels,
}

impl Tape {
    /// `tracks` may be empty (a labels-only recording: the page shows the marginals, no robots).
    pub fn new(labels: Vec<LabelFrame>, tracks: Vec<TrackFrame>) -> Result<Self, TapeError> {
        let headers: Vec<Header> = labels.iter().map(|l| l.header).collect();
        Self::timed(Answers::Roles(labels), &headers, tracks)
    }

    /// A tape of an activity model's answers, whose classes are `classes`; `truth` may be
    /// empty (a live recording: no truth to show beside them).
    pub fn of_activities(
        answers: Vec<ActivityLabelFrame>,
        mut truth: Vec<ActivityFrame>,
        classes: Vec<String>,
        tracks: Vec<TrackFrame>,
    ) -> Result<Self, TapeError> {
        let headers: Vec<Header> = answers.iter().map(|a| a.header).collect();
        truth.sort_by_key(|t| t.header.seq);
        let answers = Answers::Activities {
            answers,
            truth,
            classes,
        };
        Self::timed(answers, &headers, tracks)
    }

    fn timed(
        answers: Answers,
        headers: &[Header],
        mut tracks: Vec<TrackFrame>,
    ) -> Result<Self, TapeError> {
        let (Some(first), Some(last)) = (headers.first(), headers.last()) else {
            return Err(TapeError::NoLabels);
        };
        tracks.sort_by_key(|t| t.header.seq);
        let (t0, s0) = (first.t_capture_ns, first.seq);
        let rate = rate_of(headers);
        // Capture times where they increase; the rate by sequence number where they do not.
        let timed = last.t_capture_ns > t0;
        let times = headers
            .iter()
            .map(|h| {
                if timed {
                    h.t_capture_ns.saturating_sub(t0) as f64 / 1e9
                } else {
                    rate.seconds_at(h.seq.saturating_sub(s0))
                }
            })
            .collect();
        Ok(Self {
            answers,
            tracks,
            times,
            rate,
            task: AgentCatalog::Tag,
        })
    }

    /// The tape of a model of `task` (what its labels stand for).
    pub fn for_task(mut self, task: AgentCatalog) -> Self {
        self.task = task;
        self
    }

    pub fn duration_s(&self) -> f64 {
        *self.times.last().unwrap_or(&0.0)
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn track(&self, seq: u64) -> Option<&TrackFrame> {
        self.tracks
            .binary_search_by_key(&seq, |t| t.header.seq)
            .ok()
            .map(|i| &self.tracks[i])
    }

    /// The channels its view sends.
    pub fn channels(&self) -> Vec<usize> {
        crate::scene::channels_of(matches!(self.answers, Answers::Activities { .. }))
    }

    /// A view of this tape's answers on `field`.
    pub(crate) fn view(&self, field: Field) -> View {
        let view = View::new(field, self.rate).for_task(self.task);
        match &self.answers {
            Answers::Roles(_) => view,
            Answers::Activities { classes, .. } => view.for_activities(classes.clone()),
        }
    }

    /// Writes its answers (labels, or an activity model's) to `writer`; how many.
    pub(crate) fn write_answers(
        &self,
        writer: &mut seeker_record::RecordingWriter,
    ) -> Result<u64, seeker_record::RecordError> {
        match &self.answers {
            Answers::Roles(labels) => labels.iter().try_for_each(|l| writer.write(l))?,
            Answers::Activities { answers, .. } => {
                answers.iter().try_for_each(|a| writer.write(a))?
            }
        }
        Ok(self.len() as u64)
    }

    /// Frame `index`'s messages.
    pub(crate) fn show(&self, view: &mut View, index: usize) -> Vec<Message> {
        match &self.answers {
            Answers::Roles(labels) => {
                let label = &labels[index];
                view.frame(self.track(label.header.seq), label)
            }
            Answers::Activities { answers, truth, .. } => {
                let answer = &answers[index];
                let seq = answer.header.seq;
                let truth = truth
                    .binary_search_by_key(&seq, |t| t.header.seq)
                    .ok()
                    .map(|i| &truth[i]);
                view.activity_frame(self.track(seq), answer, truth)
            }
        }
    }

    /// Counts frame `index` without showing it.
    fn skip(&self, view: &mut View, index: usize) {
        match &self.answers {
            Answers::Roles(labels) => view.skip(&labels[index]),
            Answers::Activities { answers, .. } => view.skip(&answers[index].summary()),
        }
    }

    /// The first label at or after `seconds`.
    fn index_at(&self, seconds: f64) -> usize {
        self.times
            .partition_point(|&t| t < seconds)
            .min(self.len() - 1)
    }
}

/// Where the player is, for the page (`GET /info`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct PlayState {
    pub playing: bool,
    pub position_s: f64,
    pub duration_s: f64,
    pub frame: usize,
    pub frames: usize,
}

/// Plays `tape` into `hub` until `control` is closed; starts playing at once.
pub fn play(
    tape: &Tape,
    field: Field,
    hub: &Hub,
    control: &Receiver<Control>,
    state: &Arc<Mutex<PlayState>>,
) {
    let mut view = tape.view(field);
    let mut index = 0;
    let mut playing = true;
    // The wall-clock instant at which the tape's time `anchor_s` is shown.
    let mut anchor = (Instant::now(), 0.0);
    let show = |view: &mut View, index: usize| hub.publish(tape.show(view, index));
    loop {
        {
            let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
            *s = PlayState {
                playing,
                position_s: tape.times[index.min(tape.len() - 1)],
                duration_s: tape.duration_s(),
                frame: index,
                frames: tape.len(),
            };
        }
        let wait = if playing && index < tape.len() {
            let due = anchor.0 + Duration::from_secs_f64((tape.times[index] - anchor.1).max(0.0));
            due.saturating_duration_since(Instant::now())
        } else {
            Duration::from_millis(200)
        };
        match control.recv_timeout(wait) {
            Ok(Control::Play) => {
                if index >= tape.len() {
                    index = 0;
                    view.reset();
                }
                playing = true;
                anchor = (Instant::now(), tape.times[index]);
            }
            Ok(Control::Pause) => playing = false,
            Ok(Control::Seek(seconds)) => {
                let target = tape.index_at(seconds);
                // The counters are the run's up to the frame shown.
                view.reset();
                for i in 0..target {
                    tape.skip(&mut view, i);
                }
                show(&mut view, target);
                index = target + 1;
                anchor = (Instant::now(), tape.times[target]);
            }
            Err(RecvTimeoutError::Timeout) => {
                if playing && index < tape.len() {
                    show(&mut view, index);
                    index += 1;
                    if index == tape.len() {
                        playing = false;
                    }
                }
            }
            Err(RecvTimeoutError::Disconnected) => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::Header;

    fn label(seq: u64, t_ns: u64) -> LabelFrame {
        let mut l = LabelFrame::zeroed();
        l.header = Header::new(seq, t_ns, 0);
        l
    }

    #[test]
    fn a_tape_is_timed_by_capture_or_else_by_sequence() {
        let timed = Tape::new(
            (0..5).map(|i| label(i, 1_000 + i * 500_000_000)).collect(),
            vec![],
        )
        .unwrap();
        assert_eq!(timed.duration_s(), 2.0);
        assert_eq!(timed.index_at(1.2), 3);
        assert_eq!(timed.index_at(99.0), 4);
        let untimed = Tape::new((0..61).map(|i| label(i, 0)).collect(), vec![]).unwrap();
        assert!((untimed.duration_s() - 1.0).abs() < 1e-12);
        assert!(matches!(
            Tape::new(vec![], vec![]),
            Err(TapeError::NoLabels)
        ));
    }

    #[test]
    fn seek_shows_the_frame_sought_and_pause_holds_it() {
        let labels: Vec<_> = (0..600).map(|i| label(i, i * 16_666_667)).collect();
        let tape = Tape::new(labels, vec![]).unwrap();
        let hub = Arc::new(Hub::default());
        let (tx, rx) = crossbeam_channel::unbounded();
        let state = Arc::new(Mutex::new(PlayState::default()));
        let (h, s) = (hub.clone(), state.clone());
        let field = Field::parse("4000x3500").unwrap();
        let player = std::thread::spawn(move || play(&tape, field, &h, &rx, &s));
        // Waits for the player to get there (a loaded machine only takes longer).
        let await_state = |what: &str, done: &dyn Fn(&PlayState) -> bool| {
            let until = Instant::now() + Duration::from_secs(60);
            loop {
                let now = state.lock().unwrap().clone();
                if done(&now) {
                    return now;
                }
                assert!(Instant::now() < until, "never {what}: {now:?}");
                std::thread::sleep(Duration::from_millis(10));
            }
        };
        tx.send(Control::Pause).unwrap();
        tx.send(Control::Seek(5.0)).unwrap();
        // Frame 300 (5 s) shown, 301 next.
        await_state("paused at frame 301", &|s| !s.playing && s.frame == 301);
        std::thread::sleep(Duration::from_millis(300));
        assert_eq!(state.lock().unwrap().frame, 301, "paused: no frame moves");
        tx.send(Control::Play).unwrap();
        await_state("playing on", &|s| s.playing && s.frame > 301);
        drop(tx);
        player.join().unwrap();
    }
}
