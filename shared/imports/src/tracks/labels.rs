//! A labels file applied to imported tracks: each frame's class or agent, the teams in the classes'
//! order.

use super::*;

/// What the labels said.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LabelSummary {
    /// "agents" or "classes" (or "none" where every label is none or unknown).
    pub kind: String,
    /// The class names, in the order of their label values (classes only).
    pub classes: Vec<String>,
    /// Frames labelled with an agent or a class.
    pub labelled: usize,
    /// Frames labelled none.
    pub none: usize,
    /// Frames without a label (empty, or no row).
    pub unknown: usize,
}
impl ImportedTracks {
    /// Sets every frame's label from a labels file. `classes`, where given, names the classes in
    /// the order of their label values; otherwise they are the labels' class names sorted.
    pub fn apply_labels(
        &mut self,
        input: impl BufRead,
        classes: Option<&[String]>,
    ) -> Result<LabelSummary, TracksError> {
        let (_, lines) = csv_rows("labels", input, &[&LABEL_COLUMNS])?;
        let index = self.frame_index();
        // (frame, line, label text): read first, so classes can be sorted before they are given.
        let mut read: Vec<(usize, usize, String)> = Vec::with_capacity(lines.len());
        let mut labelled_line: HashMap<usize, usize> = HashMap::new();
        let mut first_kind: Option<(bool, String, usize)> = None;
        let mut names: Vec<String> = Vec::new();
        for (line, text) in &lines {
            let line = *line;
            let cells = Cells::row("labels", line, text, 2)?;
            let (t_s, frame) = cells.frame(&index)?;
            if let Some(first) = labelled_line.insert(frame, line) {
                return Err(TracksError::Twice {
                    file: "labels",
                    line,
                    first,
                    what: "a label".into(),
                    t_s,
                });
            }
            let label = cells.cells[1].trim().to_string();
            if !label.is_empty() && label != NONE {
                let is_agent = label.contains(':');
                if is_agent {
                    let (team, id) = label.split_once(':').unwrap_or_default();
                    if !word(team) || !word(id) {
                        return Err(cells.bad(
                            1,
                            "label",
                            "team:agent_id, a class, none or nothing",
                        ));
                    }
                } else if !word(&label) {
                    return Err(cells.bad(1, "label", "team:agent_id, a class, none or nothing"));
                }
                match &first_kind {
                    None => first_kind = Some((is_agent, label.clone(), line)),
                    Some((agent, first, first_line)) if *agent != is_agent => {
                        return Err(TracksError::MixedLabels {
                            line,
                            found: label,
                            first: first.clone(),
                            first_line: *first_line,
                        });
                    }
                    _ => {}
                }
                if !is_agent && !names.contains(&label) {
                    names.push(label.clone());
                }
            }
            read.push((frame, line, label));
        }
        let classes: Vec<String> = match classes {
            Some(given) => given.to_vec(),
            None => {
                names.sort();
                names
            }
        };
        // A label is a byte of the frame, below MAX_AGENTS whether slot or class.
        if classes.len() > MAX_AGENTS {
            return Err(TracksError::Value {
                file: "labels",
                line: 1,
                column: "label",
                expected: format!("at most {MAX_AGENTS} classes"),
                value: format!("{} classes", classes.len()),
            });
        }
        let mut summary = LabelSummary {
            kind: match &first_kind {
                Some((true, ..)) => "agents",
                Some((false, ..)) => "classes",
                None => "none",
            }
            .to_string(),
            ..LabelSummary::default()
        };
        for f in &mut self.frames {
            f.header.truth_label = LABEL_UNKNOWN;
        }
        for (frame, line, label) in read {
            let t_s = self.frames[frame].t_frame;
            let value = if label.is_empty() {
                LABEL_UNKNOWN
            } else if label == NONE {
                LABEL_NONE
            } else if let Some((team, id)) = label.split_once(':') {
                let slot = self
                    .teams
                    .iter()
                    .position(|t| t == team)
                    .and_then(|team| self.slots[frame].get(&(team as u8, id.to_string())));
                match slot {
                    Some(&slot) => slot,
                    None => return Err(TracksError::AgentAbsent { line, label, t_s }),
                }
            } else {
                match classes.iter().position(|c| *c == label) {
                    Some(k) => k as u8,
                    None => {
                        return Err(TracksError::Value {
                            file: "labels",
                            line,
                            column: "label",
                            expected: format!("one of the classes {classes:?}, none or nothing"),
                            value: label,
                        });
                    }
                }
            };
            self.frames[frame].header.truth_label = value;
        }
        for f in &self.frames {
            match f.header.truth_label {
                LABEL_UNKNOWN => summary.unknown += 1,
                LABEL_NONE => summary.none += 1,
                _ => summary.labelled += 1,
            }
        }
        if summary.kind == "classes" {
            self.order_teams_as(&classes);
            summary.classes = classes;
        }
        Ok(summary)
    }

    /// Where classes name teams (home, away), team k becomes the team of class k, so that a
    /// team task's class is the frames' own team index (what the live feature server reads);
    /// teams no class names follow in their order.
    fn order_teams_as(&mut self, classes: &[String]) {
        let mut order: Vec<usize> = classes
            .iter()
            .filter_map(|c| self.teams.iter().position(|t| t == c))
            .collect();
        let unnamed: Vec<usize> = (0..self.teams.len())
            .filter(|t| !order.contains(t))
            .collect();
        order.extend(unnamed);
        if order.iter().enumerate().all(|(new, &old)| new == old) {
            return;
        }
        let mut new_index = vec![0u8; self.teams.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new as u8;
        }
        self.teams = order.iter().map(|&old| self.teams[old].clone()).collect();
        for f in &mut self.frames {
            let n = f.agents().len();
            for a in f.agents[..n].iter_mut().filter(|a| a.present()) {
                a.team = new_index[usize::from(a.team)];
            }
        }
        for slots in &mut self.slots {
            *slots = std::mem::take(slots)
                .into_iter()
                .map(|((team, id), slot)| ((new_index[usize::from(team)], id), slot))
                .collect();
        }
    }
}
