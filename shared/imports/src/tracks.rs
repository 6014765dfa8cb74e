//! Tracks from another system (a lab's motion capture, a sports provider's tracking) as
//! [`TrackFrame`]s, with the labels a model trains and is scored on. The input is two CSV
//! files, plain or gzipped:
//!
//! ```text
//! t_s,team,agent_id,x,y            t_s,label
//! 0.0,home,7,-12.5,3.1             0.0,home:7
//! 0.0,away,k2,4.0,-1.0             0.1,none
//! 0.0,ball,,-12.0,3.0              0.2,
//! ```
//!
//! - Tracks: one row per agent and frame; `team` is any word, `ball` names the ball (its
//!   `agent_id` is empty); `vx,vy` may follow as two more columns (empty: worked out from the
//!   previous frame). The rows of one `t_s` make one frame; frames are put in time order.
//!   Positions are in the declared [`Units`].
//! - Labels: `team:agent_id` (that agent holds the role in that frame), a class name (the
//!   frame is of that class: `home`, `attack`, …), `none` (nobody holds it), or empty
//!   (unknown: neither trained on nor scored). A label names a frame the tracks have.
//!
//! An agent not in a frame's rows is absent from it, not at zero. Slots are given as agents
//! appear: an agent keeps its slot while it is seen, and a slot passes to another agent only
//! after a frame in which it was empty, so a model's belief in one agent never flows to the
//! next (an absent agent holds no probability).

use std::collections::{BTreeMap, HashMap};
use std::io::BufRead;

use bytemuck::Zeroable;
use seeker_frames::{
    FrameRate, GroundTruth, Header, LABEL_NONE, LABEL_UNKNOWN, MAX_AGENTS, TRACK_UPDATED,
    TrackFrame,
};

pub mod activities;
mod labels;
mod writer;
pub use activities::{ActivitySummary, write_activities};
pub use labels::LabelSummary;
pub use writer::write_tracks;

/// The tracks' columns, without and with velocities.
pub const TRACK_COLUMNS: [&str; 5] = ["t_s", "team", "agent_id", "x", "y"];
pub const TRACK_COLUMNS_WITH_VELOCITY: [&str; 7] =
    ["t_s", "team", "agent_id", "x", "y", "vx", "vy"];
/// The labels' columns.
pub const LABEL_COLUMNS: [&str; 2] = ["t_s", "label"];
/// The `team` of the ball's rows.
pub const BALL: &str = "ball";
/// The label "nobody holds the role".
pub const NONE: &str = "none";
/// Velocities are worked out from a previous frame at most this long before, s.
const MAX_DIFFERENCE_S: f64 = 1.0;
/// Room around the tracks when the field is taken from them, mm.
const FIELD_MARGIN_MM: f64 = 2000.0;

/// The unit of the positions (and velocities, per second).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    Metres,
    Millimetres,
}

impl std::str::FromStr for Units {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "m" => Ok(Units::Metres),
            "mm" => Ok(Units::Millimetres),
            _ => Err(format!(
                "unknown units {text:?}: expected \"m\" (metres) or \"mm\" (millimetres)"
            )),
        }
    }
}

impl Units {
    fn to_mm(self) -> f64 {
        match self {
            Units::Metres => 1000.0,
            Units::Millimetres => 1.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TracksError {
    #[error("{file} line {line}: cannot read: {detail}")]
    Read {
        file: &'static str,
        line: usize,
        detail: String,
    },
    #[error("{file} line 1: expected the header {expected:?}, found {found:?}")]
    Header {
        file: &'static str,
        expected: String,
        found: String,
    },
    #[error("{file} line {line}: expected {expected} columns, found {found}")]
    Columns {
        file: &'static str,
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("{file} line {line}, column {column}: expected {expected}, found {value:?}")]
    Value {
        file: &'static str,
        line: usize,
        column: &'static str,
        expected: String,
        value: String,
    },
    #[error(
        "{file} line {line}: {what} is in the frame at t = {t_s} s twice (first on line {first})"
    )]
    Twice {
        file: &'static str,
        line: usize,
        first: usize,
        what: String,
        t_s: f64,
    },
    #[error(
        "tracks line {line}: the frame at t = {t_s} s has more than {MAX_AGENTS} agents, the most a frame holds"
    )]
    Crowded { line: usize, t_s: f64 },
    #[error(
        "the frame at t = {t_s} s: {agents} agents there and in the frame before need more than {MAX_AGENTS} slots (a slot passes to another agent only after a frame empty)"
    )]
    NoSlot { t_s: f64, agents: usize },
    #[error("the tracks hold no agent")]
    Empty,
    #[error("labels line {line}, column label: {label:?} is not in the frame at t = {t_s} s")]
    AgentAbsent {
        line: usize,
        label: String,
        t_s: f64,
    },
    #[error(
        "labels line {line}, column label: expected agent labels (team:agent_id) or class names throughout, found {found:?} after {first:?} on line {first_line}"
    )]
    MixedLabels {
        line: usize,
        found: String,
        first: String,
        first_line: usize,
    },
}

/// The tracks as frames, with what the import found.
#[derive(Debug, Clone)]
pub struct ImportedTracks {
    pub frames: Vec<TrackFrame>,
    /// The data's own rate (the median spacing of its frames), where it has two frames or more.
    pub rate: Option<FrameRate>,
    /// Length × width, mm, centred on the origin: the tracks' reach and a margin.
    pub field_mm: (f64, f64),
    /// Team names, in the order of `TrackedAgent::team`.
    pub teams: Vec<String>,
    /// Distinct agents.
    pub agents: usize,
    /// Rows read (agents and ball).
    pub rows: usize,
    /// Frames with the ball.
    pub ball_frames: usize,
    /// Per frame, the slot of each agent present (team index, agent id): to resolve labels.
    slots: Vec<HashMap<(u8, String), u8>>,
}

struct Cells<'a> {
    file: &'static str,
    line: usize,
    cells: Vec<&'a str>,
}

impl<'a> Cells<'a> {
    fn number(
        &self,
        k: usize,
        column: &'static str,
        expected: &str,
        ok: impl Fn(f64) -> bool,
    ) -> Result<f64, TracksError> {
        let text = self.cells[k].trim();
        text.parse::<f64>()
            .ok()
            .filter(|v| ok(*v))
            .ok_or_else(|| self.bad(k, column, expected))
    }

    fn bad(&self, k: usize, column: &'static str, expected: &str) -> TracksError {
        TracksError::Value {
            file: self.file,
            line: self.line,
            column,
            expected: expected.to_string(),
            value: self.cells[k].to_string(),
        }
    }

    /// A row of a file that has `columns` columns, or the error naming its line.
    fn row(
        file: &'static str,
        line: usize,
        text: &'a str,
        columns: usize,
    ) -> Result<Self, TracksError> {
        let cells: Vec<&str> = text.split(',').collect();
        if cells.len() != columns {
            return Err(TracksError::Columns {
                file,
                line,
                expected: columns,
                found: cells.len(),
            });
        }
        Ok(Self { file, line, cells })
    }

    /// The row's time (its first cell) and the tracks' frame at it, by `index`
    /// ([`ImportedTracks::frame_index`]).
    fn frame(&self, index: &HashMap<u64, usize>) -> Result<(f64, usize), TracksError> {
        let t_s = self.time()?;
        match index.get(&time_key(t_s)) {
            Some(&frame) => Ok((t_s, frame)),
            None => Err(self.bad(0, "t_s", "the time of a frame in the tracks")),
        }
    }

    fn time(&self) -> Result<f64, TracksError> {
        self.number(0, "t_s", "a finite time in seconds, ≥ 0", |v| {
            v.is_finite() && v >= 0.0
        })
    }
}

/// A word for a team or an id: no comma (the split), no colon (a label's separator), no
/// surrounding space.
fn word(text: &str) -> bool {
    !text.is_empty() && !text.contains(':') && text.trim() == text
}

/// The lines of a CSV after its header, which must be one of `headers`; returns the header's
/// index and the rows as (line number, text).
fn csv_rows(
    file: &'static str,
    input: impl BufRead,
    headers: &[&[&str]],
) -> Result<(usize, Vec<(usize, String)>), TracksError> {
    let mut lines = input.lines().enumerate();
    let header = match lines.next() {
        Some((_, text)) => text.map_err(|e| TracksError::Read {
            file,
            line: 1,
            detail: e.to_string(),
        })?,
        None => String::new(),
    };
    let found: Vec<&str> = header
        .trim_end_matches('\r')
        .split(',')
        .map(str::trim)
        .collect();
    let which = headers
        .iter()
        .position(|h| *h == found.as_slice())
        .ok_or_else(|| TracksError::Header {
            file,
            expected: headers
                .iter()
                .map(|h| h.join(","))
                .collect::<Vec<_>>()
                .join(" or "),
            found: header.clone(),
        })?;
    let mut out = Vec::new();
    for (index, text) in lines {
        let line = index + 1;
        let text = text.map_err(|e| TracksError::Read {
            file,
            line,
            detail: e.to_string(),
        })?;
        let text = text.trim_end_matches('\r');
        if text.trim().is_empty() {
            continue;
        }
        out.push((line, text.to_string()));
    }
    Ok((which, out))
}

/// One agent's row.
struct AgentRow {
    line: usize,
    team: u8,
    id: String,
    pos: [f64; 2],
    vel: Option<[f64; 2]>,
}

#[derive(Default)]
struct RawFrame {
    t_s: f64,
    agents: Vec<AgentRow>,
    ball: Option<(usize, [f64; 2], Option<[f64; 2]>)>,
}

/// Reads the tracks and makes the frames.
pub fn read_tracks(input: impl BufRead, units: Units) -> Result<ImportedTracks, TracksError> {
    let (which, lines) = csv_rows(
        "tracks",
        input,
        &[&TRACK_COLUMNS, &TRACK_COLUMNS_WITH_VELOCITY],
    )?;
    let columns = if which == 0 { 5 } else { 7 };
    let scale = units.to_mm();
    let mut teams: Vec<String> = Vec::new();
    // Frames by their time in ns: exact for the same text, and the labels find them so.
    let mut frames: BTreeMap<u64, RawFrame> = BTreeMap::new();
    let finite = |v: f64| v.is_finite();
    let rows = lines.len();
    for (line, text) in &lines {
        let line = *line;
        let cells = Cells {
            file: "tracks",
            line,
            cells: text.split(',').collect(),
        };
        if cells.cells.len() != columns {
            return Err(TracksError::Columns {
                file: "tracks",
                line,
                expected: columns,
                found: cells.cells.len(),
            });
        }
        let t_s = cells.time()?;
        let team = cells.cells[1].trim();
        if !word(team) {
            return Err(cells.bad(1, "team", "a team's name (a word without ':'), or ball"));
        }
        let id = cells.cells[2].trim();
        let is_ball = team == BALL;
        if is_ball && !id.is_empty() {
            return Err(cells.bad(2, "agent_id", "nothing on the ball's row"));
        }
        if !is_ball && !word(id) {
            return Err(cells.bad(2, "agent_id", "the agent's id (a word without ':')"));
        }
        let x = cells.number(3, "x", "a finite position", finite)? * scale;
        let y = cells.number(4, "y", "a finite position", finite)? * scale;
        let vel = if columns == 7 {
            let empty = |k: usize| cells.cells[k].trim().is_empty();
            match (empty(5), empty(6)) {
                (true, true) => None,
                _ => Some([
                    cells.number(5, "vx", "a finite velocity, or nothing", finite)? * scale,
                    cells.number(6, "vy", "a finite velocity, or nothing", finite)? * scale,
                ]),
            }
        } else {
            None
        };
        let frame = frames.entry(time_key(t_s)).or_insert_with(|| RawFrame {
            t_s,
            ..RawFrame::default()
        });
        if is_ball {
            if let Some((first, ..)) = frame.ball {
                return Err(TracksError::Twice {
                    file: "tracks",
                    line,
                    first,
                    what: "the ball".into(),
                    t_s,
                });
            }
            frame.ball = Some((line, [x, y], vel));
            continue;
        }
        let team = match teams.iter().position(|t| t == team) {
            Some(k) => k as u8,
            None if teams.len() < usize::from(u8::MAX) => {
                teams.push(team.to_string());
                (teams.len() - 1) as u8
            }
            None => return Err(cells.bad(1, "team", "at most 255 teams")),
        };
        if let Some(first) = frame.agents.iter().find(|a| a.team == team && a.id == id) {
            return Err(TracksError::Twice {
                file: "tracks",
                line,
                first: first.line,
                what: format!("{}:{id}", teams[usize::from(team)]),
                t_s,
            });
        }
        if frame.agents.len() == MAX_AGENTS {
            return Err(TracksError::Crowded { line, t_s });
        }
        frame.agents.push(AgentRow {
            line,
            team,
            id: id.to_string(),
            pos: [x, y],
            vel,
        });
    }
    if frames.values().all(|f| f.agents.is_empty()) {
        return Err(TracksError::Empty);
    }
    build(frames, teams, rows)
}

fn time_key(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn build(
    frames: BTreeMap<u64, RawFrame>,
    teams: Vec<String>,
    rows: usize,
) -> Result<ImportedTracks, TracksError> {
    let t0 = frames.values().next().map_or(0.0, |f| f.t_s);
    let rate = FrameRate::of_times(frames.values().map(|f| f.t_s));
    let mut out = Vec::with_capacity(frames.len());
    let mut slots_of: Vec<HashMap<(u8, String), u8>> = Vec::with_capacity(frames.len());
    // The slot each agent last had, and per slot whether it was taken in the previous frame.
    let mut last_slot: HashMap<(u8, String), u8> = HashMap::new();
    let mut previous: HashMap<(u8, String), (u8, [f64; 2])> = HashMap::new();
    let mut previous_ball: Option<[f64; 2]> = None;
    let mut previous_t: Option<f64> = None;
    let mut used = 0usize;
    let (mut reach_x, mut reach_y, mut ball_frames) = (0.0f64, 0.0f64, 0usize);
    let mut distinct = std::collections::HashSet::new();
    for (seq, raw) in frames.into_values().enumerate() {
        let dt = previous_t
            .map(|t| raw.t_s - t)
            .filter(|dt| *dt <= MAX_DIFFERENCE_S);
        previous_t = Some(raw.t_s);
        let taken_before: u32 = previous.values().fold(0, |m, (s, _)| m | 1 << s);
        let mut taken: u32 = 0;
        let mut slot_of: HashMap<(u8, String), u8> = HashMap::new();
        // Agents seen in the previous frame keep their slots; then the newcomers.
        let (staying, arriving): (Vec<&AgentRow>, Vec<&AgentRow>) = raw
            .agents
            .iter()
            .partition(|a| previous.contains_key(&(a.team, a.id.clone())));
        for a in &staying {
            let key = (a.team, a.id.clone());
            let slot = previous[&key].0;
            taken |= 1 << slot;
            slot_of.insert(key, slot);
        }
        for a in &arriving {
            let key = (a.team, a.id.clone());
            let free = |s: u8| (taken | taken_before) >> s & 1 == 0;
            let slot = match last_slot.get(&key) {
                Some(&s) if free(s) => s,
                _ => (0..MAX_AGENTS as u8)
                    .find(|&s| free(s))
                    .ok_or(TracksError::NoSlot {
                        t_s: raw.t_s,
                        agents: (taken | taken_before).count_ones() as usize,
                    })?,
            };
            taken |= 1 << slot;
            slot_of.insert(key, slot);
        }
        let mut f = TrackFrame::zeroed();
        let t_capture_ns = ((raw.t_s - t0) * 1e9).round().max(0.0) as u64;
        f.header = Header::new(seq as u64, t_capture_ns, LABEL_UNKNOWN);
        f.t_frame = raw.t_s;
        f.truth = GroundTruth::UNKNOWN;
        let mut now: HashMap<(u8, String), (u8, [f64; 2])> = HashMap::new();
        for a in &raw.agents {
            let key = (a.team, a.id.clone());
            let slot = slot_of[&key];
            used = used.max(usize::from(slot) + 1);
            let vel = a.vel.unwrap_or_else(|| {
                match (previous.get(&key), dt) {
                    (Some((_, p)), Some(dt)) if dt > 0.0 => {
                        [(a.pos[0] - p[0]) / dt, (a.pos[1] - p[1]) / dt]
                    }
                    // The first frame of an appearance: no motion known yet.
                    _ => [0.0, 0.0],
                }
            });
            let s = &mut f.agents[usize::from(slot)];
            s.x = a.pos[0] as f32;
            s.y = a.pos[1] as f32;
            s.vx = vel[0] as f32;
            s.vy = vel[1] as f32;
            s.team = a.team;
            s.robot_id =
                a.id.parse::<u8>()
                    .ok()
                    .filter(|&r| r < u8::MAX)
                    .unwrap_or(u8::MAX);
            s.status = TRACK_UPDATED;
            reach_x = reach_x.max(a.pos[0].abs());
            reach_y = reach_y.max(a.pos[1].abs());
            distinct.insert(key.clone());
            last_slot.insert(key.clone(), slot);
            now.insert(key, (slot, a.pos));
        }
        if let Some((_, pos, vel)) = raw.ball {
            let vel = vel.unwrap_or_else(|| match (previous_ball, dt) {
                (Some(p), Some(dt)) if dt > 0.0 => [(pos[0] - p[0]) / dt, (pos[1] - p[1]) / dt],
                _ => [0.0, 0.0],
            });
            f.ball.x = pos[0] as f32;
            f.ball.y = pos[1] as f32;
            f.ball.vx = vel[0] as f32;
            f.ball.vy = vel[1] as f32;
            f.ball.status = TRACK_UPDATED;
            ball_frames += 1;
        }
        previous_ball = raw.ball.map(|(_, p, _)| p);
        f.num_agents = used as u32;
        previous = now;
        out.push(f);
        slots_of.push(slot_of);
    }
    Ok(ImportedTracks {
        frames: out,
        rate,
        field_mm: (
            2.0 * (reach_x + FIELD_MARGIN_MM),
            2.0 * (reach_y + FIELD_MARGIN_MM),
        ),
        teams,
        agents: distinct.len(),
        rows,
        ball_frames,
        slots: slots_of,
    })
}

impl ImportedTracks {
    /// The recording's metadata, as `seeker import --format tracks` writes it: where the
    /// tracks came from (`source`), the field, teams, agents, the rate and what the labels said.
    /// The frames by their time, as a labels or activities row names them.
    fn frame_index(&self) -> HashMap<u64, usize> {
        self.frames
            .iter()
            .enumerate()
            .map(|(k, f)| (time_key(f.t_frame), k))
            .collect()
    }

    pub fn metadata(
        &self,
        source: &str,
        labels: Option<&LabelSummary>,
    ) -> BTreeMap<String, String> {
        let (length, width) = self.field_mm;
        let mut metadata = BTreeMap::from([
            ("kind".to_string(), "import".to_string()),
            ("source".to_string(), source.to_string()),
            ("frames".to_string(), self.frames.len().to_string()),
            ("field_mm".to_string(), format!("{length}x{width}")),
            ("teams".to_string(), self.teams.join(",")),
            ("agents".to_string(), self.agents.to_string()),
            (
                "seeker_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
        ]);
        if let Some(rate) = self.rate {
            metadata.insert("rate_hz".to_string(), rate.hz().to_string());
        }
        if let Some(l) = labels {
            metadata.insert("labels".to_string(), l.kind.clone());
            if !l.classes.is_empty() {
                metadata.insert("classes".to_string(), l.classes.join(","));
            }
        }
        metadata
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::TRACK_UNTRACKED;

    fn tracks(text: &str) -> Result<ImportedTracks, TracksError> {
        read_tracks(text.as_bytes(), Units::Metres)
    }

    const GAME: &str = "t_s,team,agent_id,x,y\n\
        0.0,home,7,1.0,2.0\n\
        0.0,away,k2,-1.0,0.5\n\
        0.0,ball,,1.1,2.0\n\
        0.1,away,k2,-1.2,0.5\n\
        0.1,home,7,1.5,2.0\n\
        0.2,away,k2,-1.4,0.5\n\
        0.3,home,7,2.0,2.0\n\
        0.3,away,k2,-1.6,0.5\n\
        0.3,ball,,2.0,2.1\n";

    #[test]
    fn rows_become_frames_in_millimetres_with_velocities_from_the_frame_before() {
        let t = tracks(GAME).unwrap();
        assert_eq!(t.frames.len(), 4);
        assert_eq!(t.teams, ["home", "away"]);
        assert_eq!((t.agents, t.rows, t.ball_frames), (2, 9, 2));
        assert!((t.rate.unwrap().hz() - 10.0).abs() < 1e-9);
        let f = &t.frames[1];
        assert_eq!(f.num_agents, 2);
        let home = &f.agents[0];
        assert_eq!(
            (home.x, home.y, home.team, home.robot_id),
            (1500.0, 2000.0, 0, 7)
        );
        assert!((home.vx - 5000.0).abs() < 1e-2 && home.vy.abs() < 1e-3);
        let away = &f.agents[1];
        assert_eq!((away.team, away.robot_id), (1, u8::MAX), "k2 is no number");
        assert!((away.vx + 2000.0).abs() < 1e-2);
        // The first frame knows no motion; a frame without the ball has none.
        assert_eq!(
            (t.frames[0].agents[0].vx, t.frames[1].ball.status),
            (0.0, TRACK_UNTRACKED)
        );
        assert_eq!(t.frames[3].header.t_capture_ns, 300_000_000);
        assert_eq!(t.frames[3].header.seq, 3);
    }

    #[test]
    fn an_absent_agent_is_an_absent_slot_and_its_slot_waits_a_frame() {
        let t = tracks(GAME).unwrap();
        // Home 7 is not in the frame at 0.2 s: its slot is absent, not at zero.
        assert_eq!(t.frames[2].agents[0].status, TRACK_UNTRACKED);
        assert_eq!(t.frames[2].num_agents, 2);
        // It comes back to its own slot, with no motion known (the frame before lacked it).
        assert_eq!(t.frames[3].agents[0].status, TRACK_UPDATED);
        assert_eq!(t.frames[3].agents[0].vx, 0.0);
        // A newcomer in the frame after someone leaves does not take the leaver's slot.
        let swap = tracks(
            "t_s,team,agent_id,x,y\n0,a,1,0,0\n0,a,2,1,1\n1,a,2,1,1\n1,a,3,5,5\n2,a,3,5,5\n2,a,4,6,6\n",
        )
        .unwrap();
        let slot = |k: usize| {
            let f = &swap.frames[k];
            (0..f.num_agents as usize)
                .filter(|&s| f.agents[s].present())
                .collect::<Vec<_>>()
        };
        assert_eq!(slot(0), [0, 1]);
        assert_eq!(
            slot(1),
            [1, 2],
            "agent 3 waits for slot 0 to be empty a frame"
        );
        assert_eq!(slot(2), [0, 2], "agent 4 takes slot 0, empty in frame 1");
    }

    #[test]
    fn labels_name_agents_classes_none_or_nothing() {
        let mut t = tracks(GAME).unwrap();
        let s = t
            .apply_labels(
                "t_s,label\n0.0,home:7\n0.1,away:k2\n0.2,none\n".as_bytes(),
                None,
            )
            .unwrap();
        let labels: Vec<u8> = t.frames.iter().map(|f| f.header.truth_label).collect();
        assert_eq!(labels, [0, 1, LABEL_NONE, LABEL_UNKNOWN]);
        assert_eq!(
            (s.kind.as_str(), s.labelled, s.none, s.unknown),
            ("agents", 2, 1, 1)
        );
        let s = t
            .apply_labels(
                "t_s,label\n0.0,home\n0.1,away\n0.2,\n0.3,home\n".as_bytes(),
                None,
            )
            .unwrap();
        let labels: Vec<u8> = t.frames.iter().map(|f| f.header.truth_label).collect();
        assert_eq!(
            labels,
            [1, 0, LABEL_UNKNOWN, 1],
            "classes sorted: away, home"
        );
        assert_eq!(s.classes, ["away", "home"]);
        // Classes that name the teams number them too: team k is class k (slot 1 is away's
        // k2), in every frame.
        assert_eq!(t.teams, ["away", "home"]);
        assert!(t.frames.iter().all(|f| f.agents[1].team == 0));
        assert_eq!(t.frames[0].agents[0].team, 1);
        let given = ["home".to_string(), "away".to_string()];
        t.apply_labels("t_s,label\n0.0,home\n".as_bytes(), Some(&given))
            .unwrap();
        assert_eq!(t.frames[0].header.truth_label, 0);
        assert_eq!(t.teams, ["home", "away"]);
        assert_eq!(
            (t.frames[0].agents[0].team, t.frames[0].agents[1].team),
            (0, 1)
        );
        // An agent's label still finds its agent after the teams moved.
        t.apply_labels("t_s,label\n0.1,away:k2\n".as_bytes(), None)
            .unwrap();
        assert_eq!(t.frames[1].header.truth_label, 1);
    }

    fn error(text: &str) -> String {
        tracks(text).unwrap_err().to_string()
    }

    #[test]
    fn a_bad_track_row_names_its_line_column_and_value() {
        let head = "t_s,team,agent_id,x,y\n0,a,1,0,0\n";
        for (row, want) in [
            (
                "-1,a,1,0,0",
                "line 3, column t_s: expected a finite time in seconds, ≥ 0, found \"-1\"",
            ),
            ("x,a,1,0,0", "line 3, column t_s"),
            (",a,1,0,0", "line 3, column t_s"),
            ("1,,1,0,0", "line 3, column team: expected a team's name"),
            ("1,a:b,1,0,0", "line 3, column team"),
            (
                "1,a,,0,0",
                "line 3, column agent_id: expected the agent's id",
            ),
            (
                "1,ball,3,0,0",
                "line 3, column agent_id: expected nothing on the ball's row, found \"3\"",
            ),
            (
                "1,a,1,NaN,0",
                "line 3, column x: expected a finite position, found \"NaN\"",
            ),
            (
                "1,a,1,0,inf",
                "line 3, column y: expected a finite position, found \"inf\"",
            ),
            ("1,a,1,0", "line 3: expected 5 columns, found 4"),
            (
                "0,a,1,2,2",
                "line 3: a:1 is in the frame at t = 0 s twice (first on line 2)",
            ),
        ] {
            let e = error(&format!("{head}{row}\n"));
            assert!(e.contains(want), "{row}: {e}");
        }
        let e = error("t_s,team,agent_id,x,y,vx,vy\n0,a,1,0,0,1,\n");
        assert!(
            e.contains("line 2, column vy: expected a finite velocity, or nothing"),
            "{e}"
        );
        let e = error("t_s,team,id,x,y\n");
        assert!(e.contains("line 1: expected the header \"t_s,team,agent_id,x,y or t_s,team,agent_id,x,y,vx,vy\""), "{e}");
        assert!(error("t_s,team,agent_id,x,y\n0,ball,,0,0\n").contains("no agent"));
        let crowded: String = (0..=MAX_AGENTS).map(|k| format!("0,a,{k},0,0\n")).collect();
        assert!(
            error(&format!("t_s,team,agent_id,x,y\n{crowded}")).contains("more than 32 agents")
        );
    }

    #[test]
    fn a_bad_label_names_its_line_column_and_value() {
        let mut t = tracks(GAME).unwrap();
        let mut bad = |text: &str| {
            t.apply_labels(format!("t_s,label\n{text}\n").as_bytes(), None)
                .unwrap_err()
                .to_string()
        };
        for (row, want) in [
            (
                "0.05,home:7",
                "labels line 2, column t_s: expected the time of a frame in the tracks, found \"0.05\"",
            ),
            (
                "-3,home:7",
                "labels line 2, column t_s: expected a finite time",
            ),
            (
                "0.2,home:7",
                "labels line 2, column label: \"home:7\" is not in the frame at t = 0.2 s",
            ),
            ("0.0,home:8", "\"home:8\" is not in the frame at t = 0 s"),
            ("0.0,referee:7", "\"referee:7\" is not in the frame"),
            (
                "0.0,home:",
                "labels line 2, column label: expected team:agent_id, a class, none or nothing, found \"home:\"",
            ),
            ("0.0,home:7,x", "labels line 2: expected 2 columns, found 3"),
            (
                "0.0,home:7\n0.0,none",
                "labels line 3: a label is in the frame at t = 0 s twice (first on line 2)",
            ),
            (
                "0.0,home:7\n0.1,attack",
                "labels line 3, column label: expected agent labels (team:agent_id) or class names throughout, found \"attack\" after \"home:7\" on line 2",
            ),
        ] {
            let e = bad(row);
            assert!(e.contains(want), "{row}: {e}");
        }
        let given = ["home".to_string()];
        let e = t
            .apply_labels("t_s,label\n0.0,away\n".as_bytes(), Some(&given))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected one of the classes [\"home\"], none or nothing, found \"away\""),
            "{e}"
        );
        let many: Vec<String> = (0..=MAX_AGENTS).map(|k| format!("c{k}")).collect();
        let e = t
            .apply_labels("t_s,label\n0.0,c1\n".as_bytes(), Some(&many))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected at most 32 classes, found \"33 classes\""),
            "{e}"
        );
    }

    #[test]
    fn rows_in_any_order_give_the_same_frames() {
        let mut lines: Vec<&str> = GAME.lines().skip(1).collect();
        lines.reverse();
        let reversed = format!("t_s,team,agent_id,x,y\n{}\n", lines.join("\n"));
        let (a, b) = (tracks(GAME).unwrap(), tracks(&reversed).unwrap());
        // Slots and team numbers follow arrival, so compare by the agents' names.
        let by_name = |t: &ImportedTracks, f: &TrackFrame| {
            let mut v: Vec<_> = f
                .agents()
                .iter()
                .filter(|s| s.present())
                .map(|s| {
                    let team = t.teams[usize::from(s.team)].clone();
                    (
                        team,
                        s.robot_id,
                        s.x.to_bits(),
                        s.y.to_bits(),
                        s.vx.to_bits(),
                    )
                })
                .collect();
            v.sort();
            v
        };
        assert_eq!(a.frames.len(), b.frames.len());
        for (fa, fb) in a.frames.iter().zip(&b.frames) {
            assert_eq!(fa.t_frame, fb.t_frame);
            assert_eq!(fa.ball, fb.ball);
            assert_eq!(by_name(&a, fa), by_name(&b, fb));
        }
    }
}
