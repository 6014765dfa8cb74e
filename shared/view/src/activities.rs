//! An activity model's answers as the view shows them: every agent's activity on the field, an
//! arrow from each relational activity to its target (whom a defender marks, to whom a pass
//! goes), and the list of them on `/activities`, the truth beside each where it is known.

use serde::Serialize;

use seeker_frames::{
    ActivityFrame, ActivityLabelFrame, TEAM_BLUE, TEAM_YELLOW, TRACK_UNTRACKED, TrackFrame,
};

use crate::bodies::{FRAME_ID, ROBOT_HEIGHT_M, ball_entity, robot_cylinder};
use crate::foxglove::{
    ArrowPrimitive, Color, KeyValuePair, Pose, Quaternion, SceneEntity, SceneUpdate, TextPrimitive,
    Time, Vector3,
};

/// A relation's arrow, by its class's name: a mark in red, a pass in yellow, any other in white.
fn relation_color(activity: &str) -> Color {
    match activity {
        "marking" => Color::rgb(0.9, 0.25, 0.25),
        "passing" => Color::rgb(1.0, 0.85, 0.2),
        _ => Color::rgb(0.9, 0.9, 0.9),
    }
}

const BLUE: Color = Color::rgb(0.25, 0.5, 0.85);
const YELLOW: Color = Color::rgb(0.95, 0.85, 0.3);
const TEXT: Color = Color::rgb(0.9, 0.9, 0.9);

/// What one agent is doing, as the model says and as the truth says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentActivity {
    pub slot: usize,
    /// "blue 3", "yellow 0": the team and the robot's id where the track says them, else the
    /// slot ("slot 7").
    pub name: String,
    /// The class decided, or `None` while the agent is absent.
    pub activity: Option<String>,
    /// The model's probability of that class.
    pub p: Option<f64>,
    pub target: Option<usize>,
    pub target_name: Option<String>,
    /// The true class and target, where the frame's truth is known.
    pub truth: Option<Truth>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    pub activity: Option<String>,
    pub target: Option<usize>,
    pub target_name: Option<String>,
    /// The class and the target both agree with the model's.
    pub correct: bool,
}

/// A relational activity with its target: "yellow 2 marking blue 4".
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Relation {
    pub from: String,
    pub activity: String,
    pub to: String,
    pub p: Option<f64>,
    /// The truth has this relation too (`None` where the truth is unknown).
    pub in_truth: Option<bool>,
    /// What the truth says this agent does instead, where it does not ("marking blue 5",
    /// "getting_open").
    pub truth_instead: Option<String>,
}

/// A slot's name from its track.
fn slot_name(track: Option<&TrackFrame>, slot: usize) -> String {
    match track.and_then(|t| t.agents().get(slot)) {
        Some(a) if a.team == TEAM_BLUE => format!("blue {}", a.robot_id),
        Some(a) if a.team == TEAM_YELLOW => format!("yellow {}", a.robot_id),
        _ => format!("slot {slot}"),
    }
}

fn class_name(classes: &[String], class: usize) -> String {
    classes
        .get(class)
        .cloned()
        .unwrap_or_else(|| format!("class {class}"))
}

/// Every agent of `answer`, with `truth` beside it where the frame has one.
pub fn agents(
    answer: &ActivityLabelFrame,
    truth: Option<&ActivityFrame>,
    track: Option<&TrackFrame>,
    classes: &[String],
) -> Vec<AgentActivity> {
    let name = |slot: usize| slot_name(track, slot);
    (0..answer.num_agents as usize)
        .map(|slot| {
            let class = answer.activity_of(slot);
            let target = answer.target_of(slot);
            let truth = truth.map(|t| {
                let (activity, target_true) = (t.activity_of(slot), t.target_of(slot));
                Truth {
                    activity: activity.map(|c| class_name(classes, c)),
                    target: target_true,
                    target_name: target_true.map(name),
                    correct: activity.is_some() && activity == class && target_true == target,
                }
            });
            AgentActivity {
                slot,
                name: name(slot),
                activity: class.map(|c| class_name(classes, c)),
                p: class.and_then(|c| answer.marginals_of(slot).get(c).copied()),
                target,
                target_name: target.map(name),
                truth,
            }
        })
        .collect()
}

/// The relations the model names, in slot order.
pub fn relations(agents: &[AgentActivity]) -> Vec<Relation> {
    agents
        .iter()
        .filter_map(|a| {
            let (activity, to) = (a.activity.as_ref()?, a.target_name.as_ref()?);
            let in_truth = a.truth.as_ref().map(|t| {
                t.activity.as_ref() == Some(activity) && t.target_name.as_ref() == Some(to)
            });
            let truth_instead = a
                .truth
                .as_ref()
                .filter(|_| in_truth == Some(false))
                .map(|t| {
                    let doing = t.activity.as_deref().unwrap_or("unknown");
                    match &t.target_name {
                        Some(to) => format!("{doing} {to}"),
                        None => doing.to_string(),
                    }
                });
            Some(Relation {
                from: a.name.clone(),
                activity: activity.clone(),
                to: to.clone(),
                p: a.p,
                in_truth,
                truth_instead,
            })
        })
        .collect()
}

/// The `/activities` message of one frame.
pub fn message(seq: u64, classes: &[String], agents: &[AgentActivity]) -> serde_json::Value {
    let scored: Vec<bool> = agents
        .iter()
        .filter_map(|a| Some(a.truth.as_ref()?.correct))
        .collect();
    serde_json::json!({
        "seq": seq,
        "classes": classes,
        "agents": agents,
        "relations": relations(agents),
        "scored": scored.len(),
        "correct": scored.iter().filter(|&&c| c).count(),
    })
}

/// The robots in their teams' colours, each with its activity written beside it and an arrow
/// to its target; the ball. Metadata carries what a reader needs (the page's tests).
pub fn scene(track: &TrackFrame, seq: u64, agents: &[AgentActivity]) -> SceneUpdate {
    let t = Time::from_ns(track.header.t_capture_ns);
    let robots = track.agents();
    let position = |slot: usize| {
        robots
            .get(slot)
            .filter(|r| r.status != TRACK_UNTRACKED)
            .map(|r| (r.x as f64 / 1e3, r.y as f64 / 1e3))
    };
    let mut entities = Vec::with_capacity(agents.len() + 1);
    for a in agents {
        let Some((x, y)) = position(a.slot) else {
            continue;
        };
        let robot = robots[a.slot];
        let mut entity = SceneEntity::new(t, FRAME_ID, format!("robot/{}", a.slot));
        entity.cylinders.push(robot_cylinder(
            x,
            y,
            if robot.team == TEAM_YELLOW {
                YELLOW
            } else {
                BLUE
            },
        ));
        let doing = a.activity.as_deref().unwrap_or("absent");
        if let Some((tx, ty)) = a.target.and_then(position) {
            let (dx, dy) = (tx - x, ty - y);
            entity.arrows.push(ArrowPrimitive {
                pose: Pose {
                    position: Vector3 {
                        x,
                        y,
                        z: ROBOT_HEIGHT_M,
                    },
                    orientation: Quaternion::yaw(dy.atan2(dx)),
                },
                // To the target's edge, not its centre.
                shaft_length: (dx.hypot(dy) - 0.15).max(0.05),
                shaft_diameter: 0.025,
                head_length: 0.08,
                head_diameter: 0.07,
                color: relation_color(doing),
            });
        }
        let text = match (&a.target_name, a.p) {
            (Some(to), Some(p)) => format!("{} {doing} {to} {p:.2}", a.name),
            (None, Some(p)) => format!("{} {doing} {p:.2}", a.name),
            _ => format!("{} {doing}", a.name),
        };
        entity.texts.push(TextPrimitive {
            pose: Pose::at(x, y, ROBOT_HEIGHT_M + 0.12),
            billboard: true,
            font_size: 13.0,
            scale_invariant: true,
            color: TEXT,
            text,
        });
        let truth = a.truth.as_ref();
        for (key, value) in [
            ("seq", seq.to_string()),
            ("robot", robot.robot_id.to_string()),
            ("slot", a.slot.to_string()),
            ("team", robot.team.to_string()),
            ("activity", doing.to_string()),
            ("target", a.target.map_or(String::new(), |s| s.to_string())),
            ("p", a.p.map_or(String::new(), |p| format!("{p:.2}"))),
            (
                "true_activity",
                truth.and_then(|t| t.activity.clone()).unwrap_or_default(),
            ),
            (
                "true_target",
                truth
                    .and_then(|t| t.target)
                    .map_or(String::new(), |s| s.to_string()),
            ),
            ("vx_m_s", format!("{:.3}", robot.vx as f64 / 1e3)),
            ("vy_m_s", format!("{:.3}", robot.vy as f64 / 1e3)),
        ] {
            entity.metadata.push(KeyValuePair {
                key: key.into(),
                value,
            });
        }
        entities.push(entity);
    }
    entities.extend(ball_entity(track, t, seq));
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::{Header, LABEL_NONE, TRACK_UPDATED};

    const CLASSES: [&str; 3] = ["defending", "marking", "passing"];

    fn classes() -> Vec<String> {
        CLASSES.iter().map(|c| c.to_string()).collect()
    }

    /// Four robots, two a team: yellow 0 marks blue 1 (slot 1), blue 0 passes to blue 1.
    fn frame() -> (TrackFrame, ActivityLabelFrame, ActivityFrame) {
        let mut track = TrackFrame::zeroed();
        track.header = Header::new(9, 1_000, LABEL_NONE);
        track.num_agents = 4;
        for (i, r) in track.agents[..4].iter_mut().enumerate() {
            r.x = 1000.0 * i as f32;
            r.y = 0.0;
            r.team = if i < 2 { TEAM_BLUE } else { TEAM_YELLOW };
            r.robot_id = (i % 2) as u8;
            r.status = TRACK_UPDATED;
        }
        let mut answer = ActivityLabelFrame::zeroed();
        answer.header = track.header;
        answer.num_agents = 4;
        answer.num_classes = 3;
        answer.activity[..4].copy_from_slice(&[2, 0, 1, 0]);
        answer.target[..4].copy_from_slice(&[1, LABEL_NONE, 1, LABEL_NONE]);
        for i in 0..4 {
            let c = answer.activity[i] as usize;
            answer.marginals_of_mut(i)[c] = 0.8;
        }
        let mut truth = ActivityFrame::unknown(track.header, 0.0, 4, 3);
        truth.activity[..4].copy_from_slice(&[2, 0, 1, 1]);
        // The truth has yellow 0 marking blue 0, not blue 1.
        truth.target[..4].copy_from_slice(&[1, LABEL_NONE, 0, 0]);
        (track, answer, truth)
    }

    #[test]
    fn a_relation_names_both_agents_by_team_and_id_and_is_checked_against_the_truth() {
        let (track, answer, truth) = frame();
        let agents = agents(&answer, Some(&truth), Some(&track), &classes());
        let relations = relations(&agents);
        assert_eq!(relations.len(), 2);
        assert_eq!(
            (
                relations[0].from.as_str(),
                relations[0].activity.as_str(),
                relations[0].to.as_str()
            ),
            ("blue 0", "passing", "blue 1")
        );
        assert_eq!(relations[0].in_truth, Some(true));
        assert_eq!(
            (relations[1].from.as_str(), relations[1].to.as_str()),
            ("yellow 0", "blue 1")
        );
        assert_eq!(relations[1].in_truth, Some(false), "the truth marks blue 0");
        assert_eq!(
            relations[1].truth_instead.as_deref(),
            Some("marking blue 0")
        );
        assert_eq!(relations[0].truth_instead, None);
        // Per agent: the class right and the target wrong is not correct.
        let correct: Vec<bool> = agents
            .iter()
            .map(|a| a.truth.as_ref().unwrap().correct)
            .collect();
        assert_eq!(correct, [true, true, false, false]);
        let m = message(9, &classes(), &agents);
        assert_eq!(
            (m["scored"].as_u64(), m["correct"].as_u64()),
            (Some(4), Some(2))
        );
        // Without a track the slots are named.
        let bare = super::agents(&answer, None, None, &classes());
        assert_eq!(bare[2].target_name.as_deref(), Some("slot 1"));
        assert!(bare.iter().all(|a| a.truth.is_none()));
    }

    #[test]
    fn each_relation_is_an_arrow_from_its_agent_towards_its_target() {
        let (mut track, answer, _) = frame();
        // Blue 1 stands above yellow 0: the mark points up and left.
        track.agents[1].x = 1000.0;
        track.agents[1].y = 1000.0;
        let agents = agents(&answer, None, Some(&track), &classes());
        let scene = scene(&track, 9, &agents);
        assert_eq!(scene.entities.len(), 4, "no ball is seen");
        let arrows: Vec<usize> = scene.entities.iter().map(|e| e.arrows.len()).collect();
        assert_eq!(arrows, [1, 0, 1, 0]);
        let mark = &scene.entities[2].arrows[0];
        let (dx, dy): (f64, f64) = (1.0 - 2.0, 1.0 - 0.0);
        let yaw = dy.atan2(dx);
        assert!((mark.pose.orientation.z - (yaw / 2.0).sin()).abs() < 1e-9);
        assert!((mark.shaft_length - (2f64.sqrt() - 0.15)).abs() < 1e-9);
        assert!(
            scene.entities[2].texts[0]
                .text
                .starts_with("yellow 0 marking blue 1")
        );
        // A target that is not tracked gets no arrow.
        track.agents[1].status = TRACK_UNTRACKED;
        let scene = super::scene(&track, 9, &agents);
        assert_eq!(scene.entities.len(), 3);
        assert!(scene.entities.iter().all(|e| e.arrows.is_empty()));
    }
}
