//! What a robot is doing: the class the team's AI gave it this frame, and whom it concerns.

use serde::{Deserialize, Serialize};

/// Every robot's activity, as its team's plays assign it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// Keeps the goal: on the goal's line between the ball and the goal's centre, or out to a
    /// ball at rest in its defense area.
    Goalie,
    /// Guards the defense area's edge between the ball and the goal, marking no one.
    Defending,
    /// Stays between one opponent (the target) and its own goal.
    Marking,
    /// Drives to catch a loose ball, or presses the ball's holder.
    GoingForBall,
    /// Carries the ball on its dribbler.
    Dribbling,
    /// Aims and kicks a pass to a teammate (the target), and follows it through.
    Passing,
    /// Aims and kicks at the opponents' goal, and follows it through.
    Shooting,
    /// Meets a pass kicked to it (the target is the passer).
    Receiving,
    /// Moves to an open spot ahead of the ball, away from opponents and in a passing lane.
    GettingOpen,
}

impl Activity {
    /// Every class, in label order.
    pub const ALL: [Activity; 9] = [
        Activity::Goalie,
        Activity::Defending,
        Activity::Marking,
        Activity::GoingForBall,
        Activity::Dribbling,
        Activity::Passing,
        Activity::Shooting,
        Activity::Receiving,
        Activity::GettingOpen,
    ];

    /// The class's name, as recordings, imports and tables write it.
    pub fn name(self) -> &'static str {
        match self {
            Activity::Goalie => "goalie",
            Activity::Defending => "defending",
            Activity::Marking => "marking",
            Activity::GoingForBall => "going_for_ball",
            Activity::Dribbling => "dribbling",
            Activity::Passing => "passing",
            Activity::Shooting => "shooting",
            Activity::Receiving => "receiving",
            Activity::GettingOpen => "getting_open",
        }
    }

    /// The class's label number: its place in [`Activity::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the class names a target agent (marks whom, passes to whom, receives from whom).
    pub fn has_target(self) -> bool {
        matches!(
            self,
            Activity::Marking | Activity::Passing | Activity::Receiving
        )
    }
}

impl std::fmt::Display for Activity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Activity {
    type Err = UnknownActivity;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Activity::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| UnknownActivity(s.to_owned()))
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown activity {0:?}: expected one of goalie, defending, marking, going_for_ball, dribbling, passing, shooting, receiving, getting_open"
)]
pub struct UnknownActivity(pub String);

/// One robot's activity in one frame, with the agent it concerns where the class has one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentActivity {
    pub activity: Activity,
    /// The other agent's index among the world's robots.
    pub target: Option<usize>,
}

impl AgentActivity {
    pub fn new(activity: Activity) -> Self {
        Self {
            activity,
            target: None,
        }
    }

    pub fn at(activity: Activity, target: usize) -> Self {
        Self {
            activity,
            target: Some(target),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_to_its_class_and_an_unknown_one_is_refused() {
        for (i, a) in Activity::ALL.into_iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(a.name().parse::<Activity>(), Ok(a));
        }
        let err = "tackling".parse::<Activity>().unwrap_err();
        assert!(err.to_string().contains("\"tackling\""), "{err}");
    }
}
