//! Per-agent activity labels for imported tracks: each agent's class in each frame, and the
//! agent it concerns where it has one. One row per agent and frame:
//!
//! ```text
//! t_s,agent,activity,target
//! 0.0,home:7,marking,away:3
//! 0.0,away:3,dribbling,
//! 0.04,home:7,,
//! ```
//!
//! `agent` and `target` name agents as the labels file does (`team:agent_id`), present in the
//! tracks' frame at `t_s`; a target is another agent, or empty. An empty activity, or no row,
//! is unknown: neither trained on nor scored. The `target` column may be left out altogether.

use std::io::Write;

use seeker_frames::{ActivityFrame, MAX_ACTIVITY_CLASSES};

use super::*;

/// The activities' columns, with and without targets.
pub const ACTIVITY_COLUMNS: [&str; 4] = ["t_s", "agent", "activity", "target"];
pub const ACTIVITY_COLUMNS_WITHOUT_TARGET: [&str; 3] = ["t_s", "agent", "activity"];

/// What an activities file said.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ActivitySummary {
    /// The class names, in the order of their values.
    pub classes: Vec<String>,
    /// Agent-frames with a class, and of those with a target.
    pub labelled: usize,
    pub with_target: usize,
    /// Agent-frames present in the tracks without a class.
    pub unknown: usize,
}

impl ImportedTracks {
    /// Every frame's per-agent activities from an activities file, one [`ActivityFrame`] per
    /// track frame. `classes`, where given, names the classes in the order of their values
    /// (a class the file names outside it is refused); otherwise they are the file's class
    /// names sorted.
    pub fn read_activities(
        &self,
        input: impl BufRead,
        classes: Option<&[String]>,
    ) -> Result<(Vec<ActivityFrame>, ActivitySummary), TracksError> {
        const FILE: &str = "activities";
        let (which, lines) = csv_rows(
            FILE,
            input,
            &[&ACTIVITY_COLUMNS, &ACTIVITY_COLUMNS_WITHOUT_TARGET],
        )?;
        let columns = if which == 0 { 4 } else { 3 };
        let index = self.frame_index();
        // (frame, slot, class name, target slot, line), read first so classes can be sorted.
        let mut read: Vec<(usize, u8, String, Option<u8>, usize)> = Vec::with_capacity(lines.len());
        let mut seen: HashMap<(usize, u8), usize> = HashMap::new();
        let mut names: Vec<String> = Vec::new();
        for (line, text) in &lines {
            let line = *line;
            let cells = Cells::row(FILE, line, text, columns)?;
            let (t_s, frame) = cells.frame(&index)?;
            let slot = self.agent_slot(&cells, 1, "agent", frame, t_s)?;
            if let Some(first) = seen.insert((frame, slot), line) {
                return Err(TracksError::Twice {
                    file: FILE,
                    line,
                    first,
                    what: format!("agent {}", cells.cells[1].trim()),
                    t_s,
                });
            }
            let activity = cells.cells[2].trim().to_string();
            if !activity.is_empty() && !word(&activity) {
                return Err(cells.bad(2, "activity", "a class name or nothing"));
            }
            let target = match cells.cells.get(3).map(|c| c.trim()) {
                None | Some("") => None,
                Some(_) => {
                    let target = self.agent_slot(&cells, 3, "target", frame, t_s)?;
                    if target == slot {
                        return Err(cells.bad(
                            3,
                            "target",
                            "another agent than the row's, or nothing",
                        ));
                    }
                    if activity.is_empty() {
                        return Err(cells.bad(
                            2,
                            "activity",
                            "the class whose target the row names",
                        ));
                    }
                    Some(target)
                }
            };
            if !activity.is_empty() && !names.contains(&activity) {
                names.push(activity.clone());
            }
            read.push((frame, slot, activity, target, line));
        }
        let classes: Vec<String> = match classes {
            Some(given) => given.to_vec(),
            None => {
                names.sort();
                names
            }
        };
        if classes.len() > MAX_ACTIVITY_CLASSES {
            return Err(TracksError::Value {
                file: FILE,
                line: 1,
                column: "activity",
                expected: format!("at most {MAX_ACTIVITY_CLASSES} classes"),
                value: format!("{} classes", classes.len()),
            });
        }
        let mut out: Vec<ActivityFrame> = self
            .frames
            .iter()
            .map(|f| {
                let mut a =
                    ActivityFrame::unknown(f.header, f.t_frame, f.agents().len(), classes.len());
                a.header.truth_label = f.header.truth_label;
                a
            })
            .collect();
        let mut summary = ActivitySummary::default();
        for (frame, slot, activity, target, line) in read {
            if activity.is_empty() {
                continue;
            }
            let Some(class) = classes.iter().position(|c| *c == activity) else {
                return Err(TracksError::Value {
                    file: FILE,
                    line,
                    column: "activity",
                    expected: format!("one of the classes {classes:?}, or nothing"),
                    value: activity,
                });
            };
            out[frame].activity[usize::from(slot)] = class as u8;
            if let Some(t) = target {
                out[frame].target[usize::from(slot)] = t;
                summary.with_target += 1;
            }
            summary.labelled += 1;
        }
        let present: usize = self
            .frames
            .iter()
            .map(|f| f.agents().iter().filter(|a| a.present()).count())
            .sum();
        summary.unknown = present - summary.labelled;
        summary.classes = classes;
        Ok((out, summary))
    }

    /// The slot of the agent a row's cell `k` names, in the row's frame.
    fn agent_slot(
        &self,
        cells: &Cells,
        k: usize,
        column: &'static str,
        frame: usize,
        t_s: f64,
    ) -> Result<u8, TracksError> {
        let text = cells.cells[k].trim();
        let Some((team, id)) = text.split_once(':').filter(|(t, i)| word(t) && word(i)) else {
            return Err(cells.bad(k, column, "an agent as team:agent_id"));
        };
        self.teams
            .iter()
            .position(|t| t == team)
            .and_then(|team| self.slots[frame].get(&(team as u8, id.to_string())))
            .copied()
            .ok_or_else(|| TracksError::Value {
                file: cells.file,
                line: cells.line,
                column,
                expected: format!("an agent in the tracks' frame at t = {t_s} s"),
                value: text.to_string(),
            })
    }
}

/// Writes `activities` (one per frame of `tracks`) as an activities file: agents named
/// `team:agent_id` by `teams` (in the order of `TrackedAgent::team`), classes by `classes`.
pub fn write_activities(
    mut out: impl Write,
    tracks: &[TrackFrame],
    activities: &[ActivityFrame],
    teams: &[&str],
    classes: &[&str],
) -> std::io::Result<()> {
    let name = |f: &TrackFrame, slot: usize| {
        let a = f.agents[slot];
        let team = teams.get(usize::from(a.team)).copied().unwrap_or("team");
        format!("{team}:{}", a.robot_id)
    };
    writeln!(out, "{}", ACTIVITY_COLUMNS.join(","))?;
    for (track, activity) in tracks.iter().zip(activities) {
        for slot in 0..track.agents().len() {
            if !track.agents[slot].present() {
                continue;
            }
            let class = activity
                .activity_of(slot)
                .and_then(|c| classes.get(c))
                .copied()
                .unwrap_or("");
            let target = activity
                .target_of(slot)
                .map(|t| name(track, t))
                .unwrap_or_default();
            writeln!(
                out,
                "{},{},{class},{target}",
                track.t_frame,
                name(track, slot)
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRACKS: &str = "t_s,team,agent_id,x,y\n\
        0.0,home,7,0,0\n0.0,away,3,1,0\n0.0,away,4,2,0\n\
        0.5,home,7,0,1\n0.5,away,3,1,1\n";

    fn tracks() -> ImportedTracks {
        read_tracks(TRACKS.as_bytes(), Units::Metres).expect("the tracks are good")
    }

    fn read(text: &str) -> Result<(Vec<ActivityFrame>, ActivitySummary), TracksError> {
        tracks().read_activities(text.as_bytes(), None)
    }

    #[test]
    fn activities_land_on_their_agents_slots_with_their_targets() {
        let (frames, summary) = read(
            "t_s,agent,activity,target\n0.0,home:7,marking,away:3\n0.0,away:3,dribbling,\n0.5,away:3,passing,home:7\n",
        )
        .expect("good rows");
        assert_eq!(summary.classes, ["dribbling", "marking", "passing"]);
        assert_eq!(
            (summary.labelled, summary.with_target, summary.unknown),
            (3, 2, 2)
        );
        assert_eq!(frames.len(), 2);
        assert_eq!(
            (frames[0].activity_of(0), frames[0].target_of(0)),
            (Some(1), Some(1))
        );
        assert_eq!(
            (frames[0].activity_of(1), frames[0].target_of(1)),
            (Some(0), None)
        );
        assert_eq!(frames[0].activity_of(2), None, "away:4 has no row: unknown");
        assert_eq!(
            (frames[1].activity_of(1), frames[1].target_of(1)),
            (Some(2), Some(0))
        );
        assert!(
            frames
                .iter()
                .all(|f| seeker_frames::Frame::validate(f).is_ok())
        );
        // Without the target column, and with the classes given in their order.
        let given: Vec<String> = ["passing", "marking", "dribbling"]
            .map(String::from)
            .to_vec();
        let (frames, _) = tracks()
            .read_activities(
                "t_s,agent,activity\n0.0,home:7,marking\n".as_bytes(),
                Some(&given),
            )
            .expect("good rows");
        assert_eq!(frames[0].activity_of(0), Some(1));
    }

    #[test]
    fn a_bad_row_is_refused_by_line_column_and_value() {
        let cases: [(&str, &str); 9] = [
            (
                "0.0,home:7,marking,away:3\nzero,home:7,marking,",
                "activities line 3, column t_s: expected a finite time in seconds, ≥ 0, found \"zero\"",
            ),
            (
                "0.25,home:7,marking,",
                "activities line 2, column t_s: expected the time of a frame in the tracks, found \"0.25\"",
            ),
            (
                "0.0,home7,marking,",
                "activities line 2, column agent: expected an agent as team:agent_id, found \"home7\"",
            ),
            (
                "0.5,away:4,marking,",
                "activities line 2, column agent: expected an agent in the tracks' frame at t = 0.5 s, found \"away:4\"",
            ),
            (
                "0.0,home:7,marking,home:7",
                "activities line 2, column target: expected another agent than the row's, or nothing, found \"home:7\"",
            ),
            (
                "0.0,home:7,,away:3",
                "activities line 2, column activity: expected the class whose target the row names, found \"\"",
            ),
            (
                "0.0,home:7,mark:ing,",
                "activities line 2, column activity: expected a class name or nothing, found \"mark:ing\"",
            ),
            (
                "0.0,home:7,marking",
                "activities line 2: expected 4 columns, found 3",
            ),
            (
                "0.0,home:7,marking,\n0.0,home:7,passing,",
                "activities line 3: agent home:7 is in the frame at t = 0 s twice (first on line 2)",
            ),
        ];
        for (rows, expected) in cases {
            let text = format!("t_s,agent,activity,target\n{rows}\n");
            let err = read(&text).expect_err(rows);
            assert_eq!(err.to_string(), expected, "{rows}");
        }
        let err = read("t_s,agent,class\n").expect_err("a bad header");
        assert!(err.to_string().contains("expected the header"), "{err}");
        let given: Vec<String> = vec!["passing".into()];
        let err = tracks()
            .read_activities(
                "t_s,agent,activity\n0.0,home:7,marking\n".as_bytes(),
                Some(&given),
            )
            .expect_err("a class outside the given ones");
        assert_eq!(
            err.to_string(),
            "activities line 2, column activity: expected one of the classes [\"passing\"], or nothing, found \"marking\""
        );
    }

    #[test]
    fn written_activities_read_back_as_they_were() {
        let text = "t_s,agent,activity,target\n0,home:7,marking,away:3\n0,away:3,dribbling,\n0,away:4,,\n0.5,home:7,passing,away:3\n0.5,away:3,,\n";
        let imported = tracks();
        let (frames, _) = imported
            .read_activities(text.as_bytes(), None)
            .expect("good rows");
        let mut written = Vec::new();
        let teams: Vec<&str> = imported.teams.iter().map(String::as_str).collect();
        write_activities(
            &mut written,
            &imported.frames,
            &frames,
            &teams,
            &["dribbling", "marking", "passing"],
        )
        .expect("writes to memory");
        assert_eq!(String::from_utf8(written.clone()).expect("utf-8"), text);
        let (again, _) = imported
            .read_activities(&written[..], None)
            .expect("reads back");
        assert_eq!(again, frames);
    }
}
