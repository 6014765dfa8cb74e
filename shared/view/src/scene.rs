//! What the view shows, made from the frames: one [`View`] turns each labelled frame (and the
//! track of the same frame) into the messages of the view's channels. The live viewer, the
//! recording player (`seeker view`) and the Foxglove export all make their messages here.

use serde_json::json;

use seeker_features::agent_catalog::AgentCatalog;
use seeker_frames::{
    ActivityFrame, ActivityLabelFrame, FrameRate, Header, LABEL_NONE, LABEL_UNKNOWN, LabelFrame,
    RefereeFrame, Stage, TEAM_BLUE, TEAM_YELLOW, TRACK_UNTRACKED, TrackFrame,
};
use seeker_report::{ClassifierStats, HOPS, hop_ns};

use crate::activities;
pub use crate::bodies::FRAME_ID;
use crate::bodies::{ROBOT_DIAMETER_M, ROBOT_HEIGHT_M, ball_entity, robot_cylinder};
use crate::foxglove::{
    ArrowPrimitive, Color, KeyValuePair, LINE_LIST, LINE_LOOP, LinePrimitive, Pose, Quaternion,
    SCENE_UPDATE_SCHEMA, SceneEntity, SceneUpdate, TextPrimitive, Time, Vector3,
};

/// One channel of the view: its topic and the JSON schema its messages follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: &'static str,
}

/// Every message is JSON, with a JSON schema (Foxglove's own for the scene).
pub const MESSAGE_ENCODING: &str = "json";
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// The channels, in the order of their ids (a message's `channel` indexes this).
pub const CHANNELS: [Channel; 7] = [
    Channel {
        topic: "/field",
        schema_name: "foxglove.SceneUpdate",
        schema: SCENE_UPDATE_SCHEMA,
    },
    Channel {
        topic: "/scene",
        schema_name: "foxglove.SceneUpdate",
        schema: SCENE_UPDATE_SCHEMA,
    },
    Channel {
        topic: "/marginals",
        schema_name: "seeker.view.Marginals",
        schema: include_str!("../schemas/seeker.view.Marginals.json"),
    },
    Channel {
        topic: "/labels",
        schema_name: "seeker.view.Labels",
        schema: include_str!("../schemas/seeker.view.Labels.json"),
    },
    Channel {
        topic: "/latency",
        schema_name: "seeker.view.Latency",
        schema: include_str!("../schemas/seeker.view.Latency.json"),
    },
    Channel {
        topic: "/stats",
        schema_name: "seeker.view.Stats",
        schema: include_str!("../schemas/seeker.view.Stats.json"),
    },
    Channel {
        topic: "/activities",
        schema_name: "seeker.view.Activities",
        schema: include_str!("../schemas/seeker.view.Activities.json"),
    },
];
pub const FIELD: usize = 0;
pub const SCENE: usize = 1;
pub const MARGINALS: usize = 2;
pub const LABELS: usize = 3;
pub const LATENCY: usize = 4;
pub const STATS: usize = 5;
pub const ACTIVITIES: usize = 6;

/// The channels a view sends, by index into [`CHANNELS`]: a model of one role's marginals and
/// labels, or an activity model's `/activities` (`activities`), beside the rest.
pub fn channels_of(activities: bool) -> Vec<usize> {
    let others: &[usize] = if activities {
        &[MARGINALS, LABELS]
    } else {
        &[ACTIVITIES]
    };
    (0..CHANNELS.len())
        .filter(|c| !others.contains(c))
        .collect()
}

/// The field is sent again this often, for clients that join late.
const FIELD_EVERY_S: f64 = 1.0;
/// The run's counters are sent this often.
const STATS_EVERY_S: f64 = 0.25;

/// Frames of `rate` in `seconds`, at least one.
fn every(rate: FrameRate, seconds: f64) -> u64 {
    rate.frames_in(seconds).max(1)
}
/// The latency histogram's fine bin edges, µs, where the pipeline lives; those below the
/// run's deadline are kept, then the deadline and twice it ([`histogram_edges_us`]).
const FINE_EDGES_US: [f64; 14] = [
    0.0, 100.0, 150.0, 200.0, 250.0, 300.0, 400.0, 500.0, 750.0, 1000.0, 1500.0, 2000.0, 5000.0,
    10000.0,
];

/// The latency histogram's bin edges at `rate`, µs: the fine edges below its deadline, the
/// deadline (a bin from it is late), and twice the deadline.
pub fn histogram_edges_us(rate: FrameRate) -> Vec<f64> {
    let deadline_us = rate.deadline_ns() as f64 / 1e3;
    FINE_EDGES_US
        .iter()
        .copied()
        .filter(|&e| e < deadline_us)
        .chain([deadline_us, 2.0 * deadline_us])
        .collect()
}

/// A velocity arrow is as long as the distance covered in this time.
const ARROW_SECONDS: f64 = 0.5;

const SEEKER: Color = Color::rgb(0.93, 0.33, 0.12);
const OTHER: Color = Color::rgb(0.25, 0.5, 0.85);
/// The others of the second team (a ball game's away side).
const OTHER_TEAM: Color = Color::rgb(0.85, 0.85, 0.8);
const TRUTH: Color = Color::rgb(0.2, 0.85, 0.3);
const LINE: Color = Color::rgb(0.9, 0.9, 0.9);
const ARROW: Color = Color::rgb(1.0, 0.85, 0.2);

/// One message on one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// Index into [`CHANNELS`].
    pub channel: usize,
    /// The frame's capture time (ns): the message's log time in a recording.
    pub log_time_ns: u64,
    pub payload: Vec<u8>,
}

/// The field's size, millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    pub length_mm: f64,
    pub width_mm: f64,
}

impl Field {
    /// Parses "LENGTHxWIDTH" in millimetres, as `--field-mm` takes it.
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad =
            || format!("expected LENGTHxWIDTH in millimetres (e.g. 4000x3500), found {text:?}");
        let (l, w) = text.split_once('x').ok_or_else(bad)?;
        let (length_mm, width_mm): (f64, f64) = (
            l.trim().parse().map_err(|_| bad())?,
            w.trim().parse().map_err(|_| bad())?,
        );
        if !(length_mm.is_finite() && width_mm.is_finite() && length_mm > 0.0 && width_mm > 0.0) {
            return Err(bad());
        }
        Ok(Self {
            length_mm,
            width_mm,
        })
    }
}

/// The rate of recorded labels, from their capture times; the simulator's where they carry
/// none (a run at maximum rate stamps none that increase).
pub fn recorded_rate(labels: &[LabelFrame]) -> FrameRate {
    rate_of(labels.iter().map(|l| &l.header))
}

/// The rate of recorded frames, from their headers' capture times (as [`recorded_rate`]).
pub fn rate_of<'a>(headers: impl IntoIterator<Item = &'a Header>) -> FrameRate {
    FrameRate::of_times(headers.into_iter().map(|h| h.t_capture_ns as f64 / 1e9))
        .unwrap_or(FrameRate::SIMULATOR)
}

/// Turns frames into the view's messages and keeps the run's counters.
pub struct View {
    field: Field,
    /// What the labels stand for (the model's task): an agent's slot, or a team.
    task: AgentCatalog,
    rate: FrameRate,
    stats: ClassifierStats,
    /// The latency histogram's edges at the run's rate, and its counts.
    edges_us: Vec<f64>,
    histogram: Vec<u64>,
    frames: u64,
    dropped: u64,
    /// The first frame this view saw: frames before it were not missed, only not watched (a
    /// viewer started, or restarted, mid-run).
    first_seq: Option<u64>,
    /// The next frame sends the field and the counters whatever the frame count (the first
    /// frame, and the first after a seek).
    refresh: bool,
    /// This frame is a refresh's: its counters are sent too.
    refresh_now: bool,
    /// An activity model's classes, in class order (empty for a model of one role).
    classes: Vec<String>,
    /// What the game controller said last, where the run has one (a live league feed).
    referee: Option<RefereeFrame>,
}

impl View {
    /// A view of a run at `rate` (its frames' deadline is one period) on `field`.
    pub fn new(field: Field, rate: FrameRate) -> Self {
        Self {
            field,
            task: AgentCatalog::Tag,
            rate,
            stats: ClassifierStats::new(rate),
            edges_us: histogram_edges_us(rate),
            histogram: vec![0; histogram_edges_us(rate).len()],
            frames: 0,
            dropped: 0,
            first_seq: None,
            refresh: true,
            refresh_now: false,
            classes: Vec::new(),
            referee: None,
        }
    }

    /// What the game controller said last: the frames after carry it.
    pub fn set_referee(&mut self, referee: Option<RefereeFrame>) {
        self.referee = referee;
    }

    /// The view of a model of `task`: a team model's label marks the team's players, an agent
    /// model's the agent.
    pub fn for_task(mut self, task: AgentCatalog) -> Self {
        self.task = task;
        self
    }

    /// The view of an activity model whose classes are `classes`, in class order: its frames
    /// come by [`View::activity_frame`].
    pub fn for_activities(mut self, classes: Vec<String>) -> Self {
        self.classes = classes;
        self
    }

    /// The channels this view sends ([`channels_of`]).
    pub fn channels(&self) -> Vec<usize> {
        channels_of(!self.classes.is_empty())
    }

    /// Counts frames or messages the viewer dropped for itself (shown in `/stats`).
    pub fn dropped(&mut self, n: u64) {
        self.dropped += n;
    }

    /// Starts the counters again (a player seeking back).
    pub fn reset(&mut self) {
        let classes = std::mem::take(&mut self.classes);
        *self = Self::new(self.field, self.rate)
            .for_task(self.task)
            .for_activities(classes);
    }

    pub fn stats(&self) -> &ClassifierStats {
        &self.stats
    }

    /// Frames missing between the first this view saw and the newest: lost by the pipeline, or
    /// dropped by the view's own buffer.
    pub fn frames_missed(&self) -> u64 {
        self.stats.lost - self.first_seq.unwrap_or(0).min(self.stats.lost)
    }

    /// The messages of one labelled frame; `track` is the same frame's track, where the view
    /// has it (the robots are drawn from it).
    pub fn frame(&mut self, track: Option<&TrackFrame>, label: &LabelFrame) -> Vec<Message> {
        let mut out = self.begin(label);
        let t = label.header.t_capture_ns;
        let mut push =
            |channel: usize, value: &dyn erased::Json| out.push(message(channel, t, value));
        if let Some(track) = track {
            push(SCENE, &scene(track, label, self.task));
        }
        let truth = (label.header.truth_label != LABEL_UNKNOWN).then_some(label.header.truth_label);
        let mut marginals = json!({
                "seq": label.header.seq,
                "p": label.marginals(),
                // What each of `p` is, and P(nobody) where the task has none.
                "names": (0..label.marginals().len())
                    .map(|k| label_name(self.task, k as u8))
                    .collect::<Vec<_>>(),
                "none": self.task.nobody().map(|_| label.marginal_none),
                "predicted": label.label,
                "truth": truth,
                "lag": label.lag,
        });
        if let Some(r) = &self.referee {
            marginals["referee"] = referee_json(r);
        }
        push(MARGINALS, &marginals);
        let task = self.task;
        let name = |r: Option<u8>| r.map_or("unknown".to_string(), |r| label_name(task, r));
        push(
            LABELS,
            &json!({
                "seq": label.header.seq,
                "predicted": name(Some(label.label)),
                "truth": name(truth),
                "correct": truth.map(|t| t == label.label),
            }),
        );
        self.finish(label, &mut out);
        out
    }

    /// The messages of one frame of an activity model's answers: every agent's activity and
    /// target drawn on the field (from `track`, where the view has it) and listed on
    /// `/activities`, with the truth beside them where `truth` is known. The classes' names
    /// are the view's ([`View::for_activities`]).
    pub fn activity_frame(
        &mut self,
        track: Option<&TrackFrame>,
        answer: &ActivityLabelFrame,
        truth: Option<&ActivityFrame>,
    ) -> Vec<Message> {
        let summary = answer.summary();
        let mut out = self.begin(&summary);
        let t = summary.header.t_capture_ns;
        let agents = activities::agents(answer, truth, track, &self.classes);
        if let Some(track) = track {
            let scene = activities::scene(track, answer.header.seq, &agents);
            out.push(message(SCENE, t, &scene));
        }
        let listed = activities::message(answer.header.seq, &self.classes, &agents);
        out.push(message(ACTIVITIES, t, &listed));
        self.finish(&summary, &mut out);
        out
    }

    /// The field (now and then) and the frame counted.
    fn begin(&mut self, label: &LabelFrame) -> Vec<Message> {
        let t = label.header.t_capture_ns;
        let mut out = Vec::with_capacity(6);
        self.refresh_now = std::mem::take(&mut self.refresh);
        if self.refresh_now || self.frames.is_multiple_of(every(self.rate, FIELD_EVERY_S)) {
            out.push(message(FIELD, t, &self.field_update(t)));
        }
        self.skip(label);
        out
    }

    /// The frame's latency, and the run's counters (now and then, and at the end).
    fn finish(&mut self, label: &LabelFrame, out: &mut Vec<Message>) {
        let t = label.header.t_capture_ns;
        let mut push =
            |channel: usize, value: &dyn erased::Json| out.push(message(channel, t, value));
        let e2e = end_to_end_ns(label);
        let hops: serde_json::Map<String, serde_json::Value> = HOPS
            .iter()
            .zip(hop_ns(&label.stamps))
            .map(|(name, ns)| (name.to_string(), json!(ns.map(|ns| ns as f64 / 1e3))))
            .collect();
        push(
            LATENCY,
            &json!({
                "seq": label.header.seq,
                "end_to_end_us": e2e.map(|ns| ns as f64 / 1e3),
                "hops_us": hops,
                "feature_compute_us": label.feature_compute_ns as f64 / 1e3,
                "deadline_missed": e2e.is_some_and(|ns| ns > self.stats.deadline_ns),
            }),
        );
        if std::mem::take(&mut self.refresh_now)
            || self.frames.is_multiple_of(every(self.rate, STATS_EVERY_S))
            || label.header.end_of_stream()
        {
            push(STATS, &self.stats_message());
        }
    }

    /// Counts a frame without showing it (a player seeking forward).
    pub fn skip(&mut self, label: &LabelFrame) {
        self.first_seq.get_or_insert(label.header.seq);
        self.frames += 1;
        self.stats.record(label);
        if let Some(ns) = end_to_end_ns(label) {
            let us = ns as f64 / 1e3;
            let bin = self.edges_us.partition_point(|&edge| edge <= us) - 1;
            self.histogram[bin] += 1;
        }
    }

    /// The `/stats` message of the run so far.
    pub fn stats_message(&self) -> serde_json::Value {
        let summary = self.stats.summary();
        let hop_p99: serde_json::Map<String, serde_json::Value> = summary
            .per_hop
            .iter()
            .map(|(name, q)| (name.clone(), json!(q.p99)))
            .collect();
        json!({
            "frames": self.stats.classified,
            "frames_missed": self.frames_missed(),
            "view_dropped": self.dropped,
            "deadline_us": self.stats.deadline_ns as f64 / 1e3,
            "deadline_misses": self.stats.deadline_misses,
            "online_error": self.stats.online_error_rate(),
            "end_to_end_us": summary.end_to_end,
            "histogram": { "edges_us": self.edges_us, "counts": self.histogram },
            "hop_p99_us": hop_p99,
        })
    }

    /// The field's outline, centre line and centre circle.
    fn field_update(&self, t: u64) -> SceneUpdate {
        let (hl, hw) = (self.field.length_mm / 2000.0, self.field.width_mm / 2000.0);
        let p = |x: f64, y: f64| Vector3 { x, y, z: 0.0 };
        let mut entity = SceneEntity::new(Time::from_ns(t), FRAME_ID, "field".into());
        entity.lines.push(line(
            LINE_LOOP,
            vec![p(-hl, -hw), p(hl, -hw), p(hl, hw), p(-hl, hw)],
            LINE,
        ));
        entity
            .lines
            .push(line(LINE_LIST, vec![p(0.0, -hw), p(0.0, hw)], LINE));
        let r = hw.min(hl) / 4.0;
        entity.lines.push(line(
            LINE_LOOP,
            (0..32)
                .map(|i| {
                    let a = i as f64 / 32.0 * std::f64::consts::TAU;
                    p(r * a.cos(), r * a.sin())
                })
                .collect(),
            LINE,
        ));
        entity.metadata.push(KeyValuePair {
            key: "size_mm".into(),
            value: format!("{}x{}", self.field.length_mm, self.field.width_mm),
        });
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![entity],
        }
    }
}

/// The game controller's state as the page shows it: the league's names for stage and command.
fn referee_json(r: &RefereeFrame) -> serde_json::Value {
    let team = match r.team {
        TEAM_BLUE => Some("blue"),
        TEAM_YELLOW => Some("yellow"),
        _ => None,
    };
    let placement = (!r.designated_x.is_nan()).then_some([r.designated_x, r.designated_y]);
    json!({
        "stage": seeker_league::messages::stage_name(r.stage),
        "command": seeker_league::messages::command_name(r.command),
        "team": team,
        "command_counter": r.command_counter,
        "designated_mm": placement,
    })
}

/// Capture to the classifier's publication, where both are known.
pub fn end_to_end_ns(label: &LabelFrame) -> Option<u64> {
    let published = label.stamps.published_ns[Stage::Classifier as usize];
    let capture = label.header.t_capture_ns;
    (capture > 0 && published >= capture).then(|| published - capture)
}

fn line(kind: u8, points: Vec<Vector3>, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind,
        pose: Pose::at(0.0, 0.0, 0.0),
        thickness: 2.0,
        scale_invariant: true,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// A label's name: a robot, a team (a team model's) or none.
fn label_name(task: AgentCatalog, label: u8) -> String {
    match label {
        LABEL_NONE => "none".to_string(),
        r if task == AgentCatalog::Team => format!("team {r}"),
        r => format!("robot {r}"),
    }
}

/// The agents of one frame: a cylinder each (the predicted seeker in orange), a green ring
/// round the true seeker, a velocity arrow, and a label with P(seeker) where the model weighs
/// that slot. Absent agents are left out. Each entity's metadata carries the frame's sequence number and its role, for
/// clients that read rather than draw (the page's tests).
fn scene(track: &TrackFrame, label: &LabelFrame, task: AgentCatalog) -> SceneUpdate {
    // A team model's label is a team (team k is class k): every player of it is marked.
    let marks = |value: u8, i: usize, team: u8| match task {
        AgentCatalog::Team => value != LABEL_NONE && value == team,
        _ => usize::from(value) == i,
    };
    let t = Time::from_ns(label.header.t_capture_ns);
    let mut entities = Vec::with_capacity(track.agents().len());
    for (i, robot) in track.agents().iter().enumerate() {
        if robot.status == TRACK_UNTRACKED {
            continue;
        }
        let (x, y) = (robot.x as f64 / 1e3, robot.y as f64 / 1e3);
        let predicted = marks(label.label, i, robot.team);
        let truth = label.header.truth_label != LABEL_UNKNOWN
            && marks(label.header.truth_label, i, robot.team);
        let mut entity = SceneEntity::new(t, FRAME_ID, format!("robot/{i}"));
        entity.cylinders.push(robot_cylinder(
            x,
            y,
            match (predicted, robot.team) {
                (true, _) => SEEKER,
                (false, 0) => OTHER,
                _ => OTHER_TEAM,
            },
        ));
        if truth {
            let r = ROBOT_DIAMETER_M * 0.85;
            entity.lines.push(line(
                LINE_LOOP,
                (0..24)
                    .map(|k| {
                        let a = k as f64 / 24.0 * std::f64::consts::TAU;
                        Vector3 {
                            x: x + r * a.cos(),
                            y: y + r * a.sin(),
                            z: 0.01,
                        }
                    })
                    .collect(),
                TRUTH,
            ));
        }
        let (vx, vy) = (robot.vx as f64 / 1e3, robot.vy as f64 / 1e3);
        let speed = vx.hypot(vy);
        if speed > 0.01 {
            entity.arrows.push(ArrowPrimitive {
                pose: Pose {
                    position: Vector3 {
                        x,
                        y,
                        z: ROBOT_HEIGHT_M,
                    },
                    orientation: Quaternion::yaw(vy.atan2(vx)),
                },
                shaft_length: speed * ARROW_SECONDS,
                shaft_diameter: 0.02,
                head_length: 0.06,
                head_diameter: 0.05,
                color: ARROW,
            });
        }
        // The probability that this agent (or its team) holds the role.
        let p = match task {
            AgentCatalog::Team => label.marginals().get(usize::from(robot.team)),
            _ => label.marginals().get(i),
        };
        let role = match task {
            AgentCatalog::Tag => "seeker",
            AgentCatalog::Holder => "holder",
            AgentCatalog::Team => "team has it",
        };
        let text = match p {
            Some(p) => format!("robot {i}  P({role}) {p:.2}"),
            None => format!("robot {i}"),
        };
        let p = p.map_or(String::new(), |p| format!("{p:.2}"));
        entity.texts.push(TextPrimitive {
            pose: Pose::at(x, y, ROBOT_HEIGHT_M + 0.12),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: LINE,
            text,
        });
        for (key, value) in [
            ("seq", label.header.seq.to_string()),
            ("robot", i.to_string()),
            ("team", robot.team.to_string()),
            ("predicted_seeker", predicted.to_string()),
            ("true_seeker", truth.to_string()),
            // P(this robot, or its team, holds the role), as the model weighs it ("" if not).
            ("p", p),
            ("vx_m_s", format!("{vx:.3}")),
            ("vy_m_s", format!("{vy:.3}")),
        ] {
            entity.metadata.push(KeyValuePair {
                key: key.into(),
                value,
            });
        }
        entities.push(entity);
    }
    entities.extend(ball_entity(track, t, label.header.seq));
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// A message on `channel` at capture time `t` (ns).
fn message(channel: usize, t: u64, value: &dyn erased::Json) -> Message {
    Message {
        channel,
        log_time_ns: t,
        payload: value.to_vec(),
    }
}

/// Serialising either a typed message or a `json!` value through one closure.
mod erased {
    pub trait Json {
        fn to_vec(&self) -> Vec<u8>;
    }

    impl<T: serde::Serialize> Json for T {
        fn to_vec(&self) -> Vec<u8> {
            // Serialising plain structs and maps of numbers and strings cannot fail.
            serde_json::to_vec(self).unwrap_or_default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::{Header, TRACK_UPDATED};

    fn frames(seq: u64, predicted: u8, truth: u8) -> (TrackFrame, LabelFrame) {
        let mut track = TrackFrame::zeroed();
        track.header = Header::new(seq, 1_000_000 + seq * 16_666_667, truth);
        track.num_agents = 3;
        for (i, r) in track.agents[..3].iter_mut().enumerate() {
            r.x = 500.0 * i as f32;
            r.y = -250.0;
            r.vx = 300.0;
            r.status = TRACK_UPDATED;
        }
        let mut label = LabelFrame::zeroed();
        label.header = track.header;
        label.label = predicted;
        label.num_labels = 3;
        label.marginals[..3].copy_from_slice(&[0.1, 0.2, 0.7]);
        label.stamps.published_ns[Stage::Classifier as usize] = label.header.t_capture_ns + 400_000;
        (track, label)
    }

    /// An entity's metadata value for `key`.
    fn meta(e: &serde_json::Value, key: &str) -> String {
        e["metadata"]
            .as_array()
            .unwrap()
            .iter()
            .find(|kv| kv["key"] == key)
            .unwrap()["value"]
            .as_str()
            .unwrap()
            .to_string()
    }

    fn decode(m: &Message) -> serde_json::Value {
        serde_json::from_slice(&m.payload).unwrap()
    }

    #[test]
    fn an_activity_frame_sends_the_field_scene_activities_and_counters_not_one_roles() {
        let classes: Vec<String> = vec!["goalie".into(), "marking".into()];
        let mut view = View::new(Field::parse("9000x6000").unwrap(), FrameRate::SIMULATOR)
            .for_activities(classes);
        let (mut track, _) = frames(4, 0, 0);
        for (i, r) in track.agents[..3].iter_mut().enumerate() {
            r.robot_id = i as u8;
        }
        let mut answer = ActivityLabelFrame::zeroed();
        answer.header = track.header;
        answer.num_agents = 3;
        answer.num_classes = 2;
        answer.activity[..3].copy_from_slice(&[0, 1, 1]);
        answer.target[..3].copy_from_slice(&[LABEL_NONE, 0, LABEL_NONE]);
        answer.stamps.published_ns[Stage::Classifier as usize] =
            answer.header.t_capture_ns + 250_000;
        let sent = |view: &mut View| {
            let messages = view.activity_frame(Some(&track), &answer, None);
            let channels: Vec<usize> = messages.iter().map(|m| m.channel).collect();
            (messages, channels)
        };
        let (messages, channels) = sent(&mut view);
        assert_eq!(channels, [FIELD, SCENE, ACTIVITIES, LATENCY, STATS]);
        let activities = decode(&messages[2]);
        assert_eq!(activities["relations"][0]["from"], "blue 1");
        assert_eq!(activities["relations"][0]["activity"], "marking");
        assert_eq!(activities["relations"][0]["to"], "blue 0");
        assert_eq!(activities["relations"].as_array().unwrap().len(), 1);
        let latency = decode(&messages[3]);
        assert_eq!(latency["end_to_end_us"], 250.0);
        // The counters count it as one frame; a reset keeps the classes' names.
        assert_eq!(decode(&messages[4])["frames"], 1);
        view.reset();
        let (messages, _) = sent(&mut view);
        let activities = decode(messages.iter().find(|m| m.channel == ACTIVITIES).unwrap());
        assert_eq!(
            activities["classes"],
            serde_json::json!(["goalie", "marking"])
        );
    }

    #[test]
    fn the_scene_marks_the_predicted_and_the_true_seeker() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        let (track, label) = frames(7, 2, 1);
        let messages = view.frame(Some(&track), &label);
        let scene = decode(messages.iter().find(|m| m.channel == SCENE).unwrap());
        let entities = scene["entities"].as_array().unwrap();
        assert_eq!(entities.len(), 3);
        for (i, e) in entities.iter().enumerate() {
            assert_eq!(meta(e, "seq"), "7");
            assert_eq!(meta(e, "predicted_seeker"), (i == 2).to_string());
            assert_eq!(meta(e, "true_seeker"), (i == 1).to_string());
            // Millimetres on the wire, metres in the scene.
            let x = e["cylinders"][0]["pose"]["position"]["x"].as_f64().unwrap();
            assert!((x - 0.5 * i as f64).abs() < 1e-9);
            // Only the true seeker has the ring.
            assert_eq!(e["lines"].as_array().unwrap().len(), usize::from(i == 1));
            assert_eq!(e["arrows"].as_array().unwrap().len(), 1);
        }
        // A seen ball is one more entity, after the robots; the second team has its colour.
        let (mut track, label) = (track, label);
        track.ball.x = 250.0;
        track.ball.status = seeker_frames::TRACK_UPDATED;
        track.agents[0].team = 1;
        let with_ball = view.frame(Some(&track), &label);
        let scene = decode(with_ball.iter().find(|m| m.channel == SCENE).unwrap());
        let entities = scene["entities"].as_array().unwrap();
        assert_eq!(entities.len(), 4);
        assert_eq!(entities[3]["id"], "ball");
        assert_eq!(entities[3]["cylinders"][0]["pose"]["position"]["x"], 0.25);
        assert_eq!(meta(&entities[0], "team"), "1");
        assert_ne!(
            entities[0]["cylinders"][0]["color"],
            entities[1]["cylinders"][0]["color"]
        );
        let marginals = decode(messages.iter().find(|m| m.channel == MARGINALS).unwrap());
        assert_eq!(marginals["predicted"], 2);
        assert_eq!(marginals["truth"], 1);
        let latency = decode(messages.iter().find(|m| m.channel == LATENCY).unwrap());
        assert_eq!(latency["end_to_end_us"], 400.0);
        assert_eq!(latency["deadline_missed"], false);
    }

    /// On a live league feed the marginals carry the game controller's last word by the
    /// league's names; without one they carry nothing of it.
    #[test]
    fn the_game_controllers_state_rides_with_the_marginals() {
        let mut view = View::new(Field::parse("12040x9020").unwrap(), FrameRate::SIMULATOR);
        let (track, label) = frames(3, 1, 0);
        let marginals = |messages: &[Message]| {
            decode(messages.iter().find(|m| m.channel == MARGINALS).unwrap())
        };
        assert!(
            marginals(&view.frame(Some(&track), &label))
                .get("referee")
                .is_none()
        );
        let mut referee: RefereeFrame = bytemuck::Zeroable::zeroed();
        use seeker_league::messages::proto::referee::{Command, Stage};
        referee.stage = Stage::NormalFirstHalf as i32;
        referee.command = Command::DirectFreeBlue as i32;
        referee.team = TEAM_BLUE;
        referee.command_counter = 12;
        (referee.designated_x, referee.designated_y) = (f32::NAN, f32::NAN);
        view.set_referee(Some(referee));
        let r = &marginals(&view.frame(Some(&track), &label))["referee"];
        assert_eq!(r["stage"], "NORMAL_FIRST_HALF");
        assert_eq!(r["command"], "DIRECT_FREE_BLUE");
        assert_eq!(r["team"], "blue");
        assert_eq!(r["command_counter"], 12);
        assert!(r["designated_mm"].is_null());
    }

    #[test]
    fn a_team_models_label_marks_every_player_of_the_team_and_none_marks_nobody() {
        let view = || {
            View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR)
                .for_task(AgentCatalog::Team)
        };
        // Robots 0 and 2 play for team 1, robot 1 for team 0; team 1 is predicted, team 0 true.
        let (mut track, mut label) = frames(3, 1, 0);
        track.agents[0].team = 1;
        track.agents[2].team = 1;
        label.num_labels = 2;
        label.marginals[..2].copy_from_slice(&[0.3, 0.6]);
        label.marginal_none = 0.1;
        let marks = |messages: &[Message], key: &str| -> Vec<bool> {
            let scene = decode(messages.iter().find(|m| m.channel == SCENE).unwrap());
            scene["entities"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|e| e["id"] != "ball")
                .map(|e| meta(e, key) == "true")
                .collect()
        };
        let messages = view().frame(Some(&track), &label);
        assert_eq!(marks(&messages, "predicted_seeker"), [true, false, true]);
        assert_eq!(marks(&messages, "true_seeker"), [false, true, false]);
        let scene = decode(messages.iter().find(|m| m.channel == SCENE).unwrap());
        assert_eq!(
            scene["entities"][1]["texts"][0]["text"],
            "robot 1  P(team has it) 0.30"
        );
        let labels = decode(messages.iter().find(|m| m.channel == LABELS).unwrap());
        assert_eq!(
            (&labels["predicted"], &labels["truth"]),
            (&"team 1".into(), &"team 0".into())
        );
        // Nobody has the ball: no player is marked, and the label says so.
        label.label = LABEL_NONE;
        track.header.truth_label = LABEL_NONE;
        label.header.truth_label = LABEL_NONE;
        let messages = view().frame(Some(&track), &label);
        assert_eq!(marks(&messages, "predicted_seeker"), [false; 3]);
        assert_eq!(marks(&messages, "true_seeker"), [false; 3]);
        let labels = decode(messages.iter().find(|m| m.channel == LABELS).unwrap());
        assert_eq!(
            (&labels["predicted"], &labels["correct"]),
            (&"none".into(), &true.into())
        );
        // A holder model's label is an agent, as the tag game's.
        let (track, label) = frames(4, 2, 2);
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR)
            .for_task(AgentCatalog::Holder);
        let messages = view.frame(Some(&track), &label);
        assert_eq!(marks(&messages, "predicted_seeker"), [false, false, true]);
    }

    #[test]
    fn the_field_comes_first_and_again_every_second() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        let mut fields = Vec::new();
        for seq in 0..130 {
            let (track, label) = frames(seq, 0, 0);
            if view
                .frame(Some(&track), &label)
                .iter()
                .any(|m| m.channel == FIELD)
            {
                fields.push(seq);
            }
        }
        assert_eq!(fields, [0, 60, 120]);
    }

    #[test]
    fn after_a_seek_the_next_frame_brings_the_field_and_the_counters_so_far() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        view.reset();
        for seq in 0..100 {
            view.skip(&frames(seq, 0, 0).1);
        }
        let (track, label) = frames(100, 0, 0);
        let messages = view.frame(Some(&track), &label);
        assert!(messages.iter().any(|m| m.channel == FIELD));
        let stats = decode(messages.iter().find(|m| m.channel == STATS).unwrap());
        assert_eq!(stats["frames"], 101);
    }

    #[test]
    fn stats_count_what_the_view_saw() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        let mut last = None;
        // Frame 3 never arrives; frame 5's label is late.
        for seq in [0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] {
            let (track, mut label) = frames(seq, (seq % 3) as u8, 0);
            if seq == 5 {
                label.stamps.published_ns[Stage::Classifier as usize] +=
                    FrameRate::SIMULATOR.deadline_ns();
            }
            for m in view.frame(Some(&track), &label) {
                if m.channel == STATS {
                    last = Some(decode(&m));
                }
            }
        }
        let stats = last.expect("stats after 15 frames");
        assert_eq!(stats["frames"], 15);
        assert_eq!(stats["frames_missed"], 1);
        assert_eq!(stats["deadline_misses"], 1);
        let counts: u64 = stats["histogram"]["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap())
            .sum();
        assert_eq!(counts, 15);
        // Predicted seq % 3 against truth 0: wrong on 10 of the 15 frames received.
        let error = stats["online_error"].as_f64().unwrap();
        assert!((error - 10.0 / 15.0).abs() < 1e-12, "{error}");
    }

    #[test]
    fn the_histogram_and_the_stats_take_the_deadline_from_the_runs_rate() {
        let at = |hz: f64| histogram_edges_us(FrameRate::new(hz).unwrap());
        let last_two = |e: &[f64]| [e[e.len() - 2], e[e.len() - 1]];
        // 60 Hz: every fine edge, then 16.667 ms and twice it.
        let sixty = at(60.0);
        assert_eq!(sixty.len(), FINE_EDGES_US.len() + 2);
        assert!((last_two(&sixty)[0] - 16_666.667).abs() < 1e-3, "{sixty:?}");
        assert!((last_two(&sixty)[1] - 33_333.334).abs() < 1e-2, "{sixty:?}");
        // 25 Hz: a 40 ms deadline; 120 Hz: 8.333 ms, the 10 ms fine edge dropped.
        assert_eq!(last_two(&at(25.0)), [40_000.0, 80_000.0]);
        let fast = at(120.0);
        assert!(fast.iter().all(|&e| e != 10_000.0), "{fast:?}");
        assert!(fast.windows(2).all(|w| w[0] < w[1]), "{fast:?}");

        // A 20 ms label is late at 60 Hz but not at 30: the bin and the count agree.
        let mut view = View::new(
            Field::parse("4000x3500").unwrap(),
            FrameRate::new(30.0).unwrap(),
        );
        let (track, mut label) = frames(0, 0, 0);
        label.stamps.published_ns[Stage::Classifier as usize] += 20_000_000;
        let stats = view
            .frame(Some(&track), &label)
            .iter()
            .find(|m| m.channel == STATS)
            .map(decode)
            .expect("the first frame sends the counters");
        assert!(
            (stats["deadline_us"].as_f64().unwrap() - 33_333.333).abs() < 1e-2,
            "{stats}"
        );
        assert_eq!(stats["deadline_misses"], 0, "{stats}");
        let edges = stats["histogram"]["edges_us"].as_array().unwrap();
        let counts = stats["histogram"]["counts"].as_array().unwrap();
        let bin = counts
            .iter()
            .position(|c| c == 1)
            .expect("the frame is counted");
        assert!(edges[bin].as_f64().unwrap() < stats["deadline_us"].as_f64().unwrap());
    }

    #[test]
    fn a_view_started_mid_run_has_missed_only_the_gaps_after_its_first_frame() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        for seq in [500, 501, 503, 504] {
            view.skip(&frames(seq, 0, 0).1);
        }
        assert_eq!(view.frames_missed(), 1);
    }

    #[test]
    fn a_frame_without_its_track_still_shows_its_label() {
        let mut view = View::new(Field::parse("4000x3500").unwrap(), FrameRate::SIMULATOR);
        let (_, label) = frames(0, 1, 1);
        let channels: Vec<usize> = view.frame(None, &label).iter().map(|m| m.channel).collect();
        assert_eq!(channels, [FIELD, MARGINALS, LABELS, LATENCY, STATS]);
    }

    #[test]
    fn bad_field_sizes_are_refused_by_name() {
        for bad in ["4000", "4000x", "x3", "-1x3", "4000xnan", "0x0"] {
            let e = Field::parse(bad).unwrap_err();
            assert!(e.contains("LENGTHxWIDTH") && e.contains(bad), "{e}");
        }
    }
}

/// The committed Foxglove layout names only what the view sends.
#[cfg(test)]
mod layout {
    use super::CHANNELS;

    const LAYOUT: &str = include_str!("../../../deploy/foxglove-layout.json");

    /// Every message path the layout's panels read (`/topic.field[i].sub`) and topic it shows.
    fn paths(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(map) => {
                for (key, value) in map {
                    match (key.as_str(), value) {
                        ("value" | "topicPath", serde_json::Value::String(s)) => {
                            out.push(s.clone())
                        }
                        ("topics", serde_json::Value::Object(topics)) => {
                            out.extend(topics.keys().cloned())
                        }
                        _ => paths(value, out),
                    }
                }
            }
            serde_json::Value::Array(items) => items.iter().for_each(|i| paths(i, out)),
            _ => {}
        }
    }

    #[test]
    fn every_path_in_the_layout_is_a_field_of_a_channel_the_view_sends() {
        let layout: serde_json::Value = serde_json::from_str(LAYOUT).unwrap();
        let mut found = Vec::new();
        paths(&layout["configById"], &mut found);
        assert!(found.len() >= 10, "{found:?}");
        let mut topics_used = std::collections::BTreeSet::new();
        for path in &found {
            let (topic, rest) = path.split_once('.').unwrap_or((path, ""));
            let channel = CHANNELS
                .iter()
                .find(|c| c.topic == topic)
                .unwrap_or_else(|| panic!("{path}: no channel {topic}"));
            topics_used.insert(topic);
            // Walk the schema along the path's field names.
            let mut schema: serde_json::Value = serde_json::from_str(channel.schema).unwrap();
            for field in rest.split('.').filter(|f| !f.is_empty()) {
                let name = field.split('[').next().unwrap();
                let next = schema["properties"][name].clone();
                assert!(
                    !next.is_null(),
                    "{path}: {name} is not in {}",
                    channel.schema_name
                );
                schema = if field.contains('[') {
                    next["items"].clone()
                } else {
                    next
                };
            }
        }
        let all: std::collections::BTreeSet<_> = CHANNELS.iter().map(|c| c.topic).collect();
        assert_eq!(topics_used, all, "the layout shows every channel");
    }
}
