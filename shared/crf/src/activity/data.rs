//! Labelled activity recordings as training reads them: the table of every agent-frame, each
//! one's class, the chains' runs of labelled frames, and the relations' items with their true
//! targets.

use std::ops::Range;

use seeker_features::space::Field;
use seeker_features::space::activity::{ActivitySpace, ActivityTable};
use seeker_frames::{ActivityFrame, LABEL_UNKNOWN, TrackFrame};

/// One recording: the field it was played on, its tracks and, frame for frame, every agent's
/// activity.
#[derive(Debug, Clone, Copy)]
pub struct Labelled<'a> {
    pub field: Field,
    pub frames: &'a [TrackFrame],
    pub activities: &'a [ActivityFrame],
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActivityDataError {
    #[error(transparent)]
    Live(#[from] super::LiveActivityError),
    #[error("recording {recording}: {frames} track frames but {activities} activity frames")]
    Lengths {
        recording: usize,
        frames: usize,
        activities: usize,
    },
    #[error(
        "recording {recording}, frame {index}: the activities have {found} classes, the model {expected}"
    )]
    Classes {
        recording: usize,
        index: usize,
        found: u32,
        expected: usize,
    },
    #[error(
        "recording {recording}, frame {index}: the activities are at t = {activity_t} s, the tracks at {track_t} s"
    )]
    Instant {
        recording: usize,
        index: usize,
        track_t: f64,
        activity_t: f64,
    },
    #[error("recording {recording}, frame {index}: agent {agent}'s activity names itself")]
    SelfTarget {
        recording: usize,
        index: usize,
        agent: usize,
    },
    #[error("no agent-frame has a known activity")]
    NoLabels,
}

/// Activity recordings in one space.
#[derive(Debug, Clone)]
pub struct ActivityData {
    pub space: ActivitySpace,
    pub classes: Vec<String>,
    pub relational: Vec<bool>,
    pub table: ActivityTable,
    /// Per row of the table: its class, or [`LABEL_UNKNOWN`] (absent, or not labelled).
    pub labels: Vec<u8>,
    /// Per relation item: its relational class (index among the relational classes).
    pub item_class: Vec<u8>,
    /// Per relation item: where its true target is among its others, or `None` for none.
    pub item_target: Vec<Option<usize>>,
    /// Relation items whose true target was not tracked at that frame (left out).
    pub unseen_targets: usize,
    /// Per class: it names targets, and no frame of the recordings has two agents of it name
    /// the same one (the decoder then decides a frame's targets together).
    pub exclusive: Vec<bool>,
    /// The runs of labelled frames, cut into sequences of at most the training length.
    pub sequences: Vec<Range<usize>>,
}

impl ActivityData {
    /// The table of `recordings` in `space`; every `pair_stride`th frame of a relational
    /// agent-frame becomes a relation item. Chains are cut into sequences of at most `length`
    /// frames.
    pub fn new(
        space: ActivitySpace,
        classes: Vec<String>,
        relational: Vec<bool>,
        recordings: &[Labelled],
        length: usize,
        pair_stride: usize,
    ) -> Result<Self, ActivityDataError> {
        let mut table = ActivityTable::new(&space);
        let (mut labels, mut item_class, mut item_target) = (Vec::new(), Vec::new(), Vec::new());
        let mut sequences = Vec::new();
        let mut unseen_targets = 0;
        let rank: Vec<u8> = relational
            .iter()
            .scan(0u8, |next, &r| {
                let here = *next;
                *next += u8::from(r);
                Some(if r { here } else { u8::MAX })
            })
            .collect();
        for (recording, rec) in recordings.iter().enumerate() {
            check(recording, rec, classes.len())?;
            let stride = pair_stride.max(1);
            let items_before = table.items.len();
            let streams = table.append_recording(&space, rec.field, rec.frames, &mut |t, i| {
                t % stride == 0
                    && rec.activities[t]
                        .activity_of(i)
                        .is_some_and(|c| relational[c])
            });
            for item in &table.items[items_before..] {
                let truth = &rec.activities[item.frame];
                let c = truth
                    .activity_of(item.agent)
                    .expect("asked of known classes");
                let target = truth.target_of(item.agent);
                let place = item
                    .others
                    .clone()
                    .find(|&k| Some(table.other(k)) == target);
                if target.is_some() && place.is_none() {
                    unseen_targets += 1;
                    item_class.push(u8::MAX);
                    item_target.push(None);
                    continue;
                }
                item_class.push(rank[c]);
                item_target.push(place.map(|k| k - item.others.start));
            }
            for s in streams {
                let stream = table.streams[s].clone();
                let mut run: Option<usize> = None;
                for (t, r) in stream.rows.clone().enumerate() {
                    let label = if table.present(r) {
                        rec.activities[t]
                            .activity_of(stream.agent)
                            .map_or(LABEL_UNKNOWN, |c| c as u8)
                    } else {
                        LABEL_UNKNOWN
                    };
                    labels.push(label);
                    match (label != LABEL_UNKNOWN, run) {
                        (true, None) => run = Some(r),
                        (false, Some(first)) => {
                            sequences.extend(crate::space::cut(first..r, length));
                            run = None;
                        }
                        _ => {}
                    }
                }
                if let Some(first) = run {
                    sequences.extend(crate::space::cut(first..stream.rows.end, length));
                }
            }
        }
        if sequences.is_empty() {
            return Err(ActivityDataError::NoLabels);
        }
        let exclusive = exclusive_of(&relational, recordings);
        Ok(Self {
            exclusive,
            space,
            classes,
            relational,
            table,
            labels,
            item_class,
            item_target,
            unseen_targets,
            sequences,
        })
    }

    /// Agent-frames with a known class.
    pub fn labelled(&self) -> usize {
        self.sequences.iter().map(|s| s.len()).sum()
    }

    /// Relation items trained on (their target tracked).
    pub fn items(&self) -> usize {
        self.item_class.iter().filter(|c| **c != u8::MAX).count()
    }
}

/// Per class: relational, and never two agents of it naming one target in a frame.
pub fn exclusive_of(relational: &[bool], recordings: &[Labelled]) -> Vec<bool> {
    let mut exclusive = relational.to_vec();
    let mut named = Vec::new();
    for a in recordings.iter().flat_map(|r| r.activities) {
        named.clear();
        for i in 0..a.num_agents as usize {
            if let (Some(c), Some(t)) = (a.activity_of(i), a.target_of(i))
                && c < exclusive.len()
            {
                if named.contains(&(c, t)) {
                    exclusive[c] = false;
                }
                named.push((c, t));
            }
        }
    }
    exclusive
}

fn check(recording: usize, rec: &Labelled, classes: usize) -> Result<(), ActivityDataError> {
    if rec.frames.len() != rec.activities.len() {
        return Err(ActivityDataError::Lengths {
            recording,
            frames: rec.frames.len(),
            activities: rec.activities.len(),
        });
    }
    for (index, (f, a)) in rec.frames.iter().zip(rec.activities).enumerate() {
        if a.num_classes as usize != classes {
            return Err(ActivityDataError::Classes {
                recording,
                index,
                found: a.num_classes,
                expected: classes,
            });
        }
        if (f.t_frame - a.t_frame).abs() > 1e-9 {
            return Err(ActivityDataError::Instant {
                recording,
                index,
                track_t: f.t_frame,
                activity_t: a.t_frame,
            });
        }
        for agent in 0..a.num_agents as usize {
            if a.target_of(agent) == Some(agent) {
                return Err(ActivityDataError::SelfTarget {
                    recording,
                    index,
                    agent,
                });
            }
        }
    }
    Ok(())
}
