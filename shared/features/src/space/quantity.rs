//! The quantities a generated space thresholds: per agent, per team, per frame (what "nobody"
//! and every change of holder see) and per ordered pair of agents. Each has a name, a grid, a
//! direction, what the recording must have for it to exist (a ball, two teams), and the shared
//! parts of a frame's geometry it reads ([`Parts`]), so a plan computes only those.

use serde::{Deserialize, Serialize};

use super::grid::{Direction, Grid};

/// What a recording must have for a quantity to mean anything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requires {
    Nothing,
    /// A tracked ball.
    Ball,
    /// Two teams.
    Teams,
    /// A ball and two teams, one attacking +x (a ball game with sides and goals).
    Sides,
}

/// The shared work of a frame, computed once for every quantity that reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Parts(pub u32);

impl Parts {
    /// Every pair's distance.
    pub const DISTANCES: Parts = Parts(1);
    /// Each agent's three nearest others (reads the distances).
    pub const NEIGHBOURS: Parts = Parts(1 << 1);
    /// Each agent's nearest teammate and opponent (reads the distances).
    pub const MATES: Parts = Parts(1 << 2);
    /// The fastest closing speed of any other on each agent (reads the distances).
    pub const APPROACH: Parts = Parts(1 << 3);
    /// Each agent's distance to the ball, the ball's heading to it, its closing speed.
    pub const BALL: Parts = Parts(1 << 4);
    /// The agents' order by distance to the ball (reads the ball's distances).
    pub const BALL_RANKS: Parts = Parts(1 << 5);
    /// Per team: its players' aggregates (reads the ball's ranks).
    pub const TEAMS: Parts = Parts(1 << 6);
    /// How long each agent has been still.
    pub const STILL_MEMORY: Parts = Parts(1 << 7);
    /// How long since each agent was in contact with another, and its decayed share of contact.
    pub const CONTACT_MEMORY: Parts = Parts(1 << 8);
    /// The ball's last sighting, who was nearest it, since when.
    pub const BALL_MEMORY: Parts = Parts(1 << 9);
    /// Per team: since when it had the nearest, its decayed share of it.
    pub const TEAM_MEMORY: Parts = Parts(1 << 10);
    pub const ALL: Parts = Parts((1 << 11) - 1);

    pub const NAMES: [&'static str; 11] = [
        "distances",
        "neighbours",
        "mates",
        "approach",
        "ball",
        "ball_ranks",
        "teams",
        "still_memory",
        "contact_memory",
        "ball_memory",
        "team_memory",
    ];

    pub fn contains(self, other: Parts) -> bool {
        self.0 & other.0 == other.0
    }

    pub fn union(self, other: Parts) -> Parts {
        Parts(self.0 | other.0)
    }

    /// With every part these read.
    pub fn closed(self) -> Parts {
        let mut p = self;
        loop {
            let mut next = p;
            if next.contains(Parts::NEIGHBOURS)
                || next.contains(Parts::MATES)
                || next.contains(Parts::APPROACH)
            {
                next = next.union(Parts::DISTANCES);
            }
            if next.contains(Parts::CONTACT_MEMORY) {
                next = next.union(Parts::NEIGHBOURS);
            }
            if next.contains(Parts::BALL_RANKS) {
                next = next.union(Parts::BALL);
            }
            if next.contains(Parts::TEAMS) || next.contains(Parts::BALL_MEMORY) {
                next = next.union(Parts::BALL_RANKS);
            }
            // A team's distance to the ball's last sighting reads the ball's memory.
            if next.contains(Parts::TEAM_MEMORY) {
                next = next.union(Parts::TEAMS).union(Parts::BALL_MEMORY);
            }
            if next == p {
                return p;
            }
            p = next;
        }
    }

    /// The parts' names.
    pub fn names(self) -> Vec<&'static str> {
        (0..Self::NAMES.len())
            .filter(|k| self.0 >> k & 1 == 1)
            .map(|k| Self::NAMES[k])
            .collect()
    }
}

/// One quantity's description.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    pub name: &'static str,
    pub grid: Grid,
    pub direction: Direction,
    pub requires: Requires,
    pub parts: Parts,
    /// What it says, for `seeker model show` and the docs.
    pub about: &'static str,
}

macro_rules! quantities {
    ($(#[$doc:meta])* $enum:ident { $($variant:ident => ($name:expr, $grid:ident, $dir:ident, $req:ident, $parts:expr, $about:expr)),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $enum { $($variant),+ }

        impl $enum {
            pub const ALL: &'static [$enum] = &[$($enum::$variant),+];
            pub const COUNT: usize = Self::ALL.len();

            pub fn spec(self) -> Spec {
                match self {
                    $($enum::$variant => Spec {
                        name: $name,
                        grid: Grid::$grid,
                        direction: Direction::$dir,
                        requires: Requires::$req,
                        parts: $parts,
                        about: $about,
                    }),+
                }
            }

            pub fn index(self) -> usize {
                self as usize
            }
        }
    };
}

const NONE: Parts = Parts(0);

quantities! {
    /// A quantity of one agent.
    AgentQ {
        Speed => ("speed", Speed, AtMost, Nothing, NONE, "the agent's speed"),
        Nearest => ("nearest", Distance, AtMost, Nothing, Parts::NEIGHBOURS, "distance to the nearest other agent"),
        SecondNearest => ("second_nearest", Distance, AtMost, Nothing, Parts::NEIGHBOURS, "distance to the second nearest other agent"),
        NearestMate => ("nearest_mate", Distance, AtMost, Teams, Parts::MATES, "distance to the nearest teammate"),
        NearestOpponent => ("nearest_opponent", Distance, AtMost, Teams, Parts::MATES, "distance to the nearest opponent"),
        ChasesNearest => ("chases_nearest", Cosine, Above, Nothing, Parts::NEIGHBOURS, "cosine of the agent's heading and the way to its nearest other (while it moves)"),
        NearestHeadsHere => ("nearest_heads_here", Cosine, Above, Nothing, Parts::NEIGHBOURS, "cosine of the nearest other's heading and the way to this agent (while it moves)"),
        ClosingNearest => ("closing_nearest", SignedSpeed, Above, Nothing, Parts::NEIGHBOURS, "how fast the agent and its nearest other close in"),
        FastestApproach => ("fastest_approach", SignedSpeed, Above, Nothing, Parts::APPROACH, "the fastest any other agent closes in on this one"),
        StillFor => ("still_for", Time, Above, Nothing, Parts::STILL_MEMORY, "how long the agent has been still (below a 32nd of the top speed)"),
        SinceContact => ("since_contact", Time, AtMost, Nothing, Parts::CONTACT_MEMORY, "time since another agent was within three radii of it"),
        ContactShareShort => ("contact_share_short", Share, Above, Nothing, Parts::CONTACT_MEMORY, "its share of contact with another, decayed over a 16th of a field crossing"),
        ContactShare => ("contact_share", Share, Above, Nothing, Parts::CONTACT_MEMORY, "its share of contact, decayed over a quarter of a field crossing"),
        ContactShareLong => ("contact_share_long", Share, Above, Nothing, Parts::CONTACT_MEMORY, "its share of contact, decayed over a field crossing"),
        LineDistance => ("line_distance", Distance, AtMost, Nothing, NONE, "distance to the nearest edge of the field"),
        AlongAttack => ("along_attack", SignedDistance, Above, Sides, NONE, "how far up the field it stands, along its team's attack"),
        BallDistance => ("ball_distance", Distance, AtMost, Ball, Parts::BALL, "distance to the ball (unknown while the ball is unseen)"),
        BallRank => ("ball_rank", Rank, AtMost, Ball, Parts::BALL_RANKS, "its place in the order of distance to the ball (0: the nearest)"),
        BallHeadsHere => ("ball_heads_here", Cosine, Above, Ball, Parts::BALL, "cosine of the ball's heading and the way to the agent (while the ball moves)"),
        BallClosing => ("ball_closing", SignedSpeed, Above, Ball, Parts::BALL, "how fast the agent and the ball close in"),
        SinceNearestToBall => ("since_nearest_to_ball", Time, AtMost, Ball, Parts::BALL_MEMORY, "time since it was the nearest to the ball"),
        SinceAtBall => ("since_at_ball", Time, AtMost, Ball, Parts::BALL_MEMORY, "time since it was within three radii of the ball"),
        LastBallDistance => ("last_ball_distance", Distance, AtMost, Ball, Parts::BALL_MEMORY, "distance to where the ball was last seen"),
        RankAtLastSighting => ("rank_at_last_sighting", Rank, AtMost, Ball, Parts::BALL_MEMORY, "its place by distance to the ball when the ball was last seen"),
        BallShareShort => ("ball_share_short", Share, Above, Ball, Parts::BALL_MEMORY, "its share of being nearest to the ball, decayed over a 16th of a field crossing"),
        BallShare => ("ball_share", Share, Above, Ball, Parts::BALL_MEMORY, "its share of being nearest to the ball, decayed over a quarter of a field crossing"),
        BallShareLong => ("ball_share_long", Share, Above, Ball, Parts::BALL_MEMORY, "its share of being nearest to the ball, decayed over a field crossing"),
        OwnGoal => ("own_goal", Distance, AtMost, Sides, NONE, "distance to the middle of its own goal line"),
        OpponentGoal => ("opponent_goal", Distance, AtMost, Sides, NONE, "distance to the middle of the goal line it attacks"),
    }
}

quantities! {
    /// A quantity of one team (the team task's slots).
    TeamQ {
        BallDistance => ("ball_distance", Distance, AtMost, Ball, Parts::TEAMS, "its nearest player's distance to the ball"),
        HasNearest => ("has_nearest", Binary, Above, Ball, Parts::TEAMS, "its player is the nearest to the ball"),
        AmongThreeNearest => ("among_three_nearest", Rank, Above, Ball, Parts::TEAMS, "how many of the three nearest to the ball are its players"),
        BallDistanceGap => ("ball_distance_gap", SignedDistance, AtMost, Ball, Parts::TEAMS, "its nearest player's distance to the ball less the other team's"),
        NearestSpeed => ("nearest_speed", Speed, AtMost, Ball, Parts::TEAMS, "the speed of its player nearest the ball"),
        MaxClosing => ("max_closing", SignedSpeed, Above, Ball, Parts::TEAMS, "the fastest any of its players closes in on the ball"),
        BallHeadsToNearest => ("ball_heads_to_nearest", Cosine, Above, Ball, Parts::TEAMS, "cosine of the ball's heading and the way to its nearest player"),
        Forward => ("forward", SignedSpeed, Above, Sides, Parts::TEAMS, "its players' mean velocity along its attack"),
        Centroid => ("centroid", SignedDistance, Above, Sides, Parts::TEAMS, "how far up the field its players stand on average"),
        BackLine => ("back_line", SignedDistance, Above, Sides, Parts::TEAMS, "how far up the field its second-rearmost player stands"),
        BallAlongAttack => ("ball_along_attack", SignedDistance, Above, Sides, Parts::TEAMS, "how far up the field, along its attack, the ball is"),
        PlayersMore => ("players_more", Count, Above, Ball, Parts::TEAMS, "how many more of its players are seen than of the other team's"),
        Spread => ("spread", Distance, AtMost, Ball, Parts::TEAMS, "root mean square distance of its players to their centroid"),
        SinceHadNearest => ("since_had_nearest", Time, AtMost, Ball, Parts::TEAM_MEMORY, "time since its player was the nearest to the ball"),
        HadNearestAtLastSighting => ("had_nearest_at_last_sighting", Binary, Above, Ball, Parts::TEAM_MEMORY, "its player was the nearest when the ball was last seen"),
        LastBallDistance => ("last_ball_distance", Distance, AtMost, Ball, Parts::TEAM_MEMORY, "its nearest player's distance to where the ball was last seen"),
        NearestShareShort => ("nearest_share_short", Share, Above, Ball, Parts::TEAM_MEMORY, "its share of having the nearest player, decayed over a 16th of a field crossing"),
        NearestShare => ("nearest_share", Share, Above, Ball, Parts::TEAM_MEMORY, "its share of having the nearest player, decayed over a quarter of a field crossing"),
        NearestShareLong => ("nearest_share_long", Share, Above, Ball, Parts::TEAM_MEMORY, "its share of having the nearest player, decayed over a field crossing"),
    }
}

quantities! {
    /// A quantity of the whole frame: what the "nobody" slot is, and what every change of
    /// holder sees.
    GlobalQ {
        Bias => ("bias", Binary, Above, Nothing, NONE, "always 1"),
        ClosestPair => ("closest_pair", Distance, AtMost, Nothing, Parts::NEIGHBOURS, "the distance of the two closest agents"),
        BallUnseen => ("ball_unseen", Binary, Above, Ball, NONE, "the ball is not seen this frame"),
        SinceBallSeen => ("since_ball_seen", Time, Above, Ball, Parts::BALL_MEMORY, "time since the ball was last seen"),
        BallSpeed => ("ball_speed", BallSpeed, Above, Ball, NONE, "the ball's speed"),
        NearestToBall => ("nearest_to_ball", Distance, Above, Ball, Parts::BALL_RANKS, "the nearest agent's distance to the ball"),
        BallGap => ("ball_gap", Distance, Above, Ball, Parts::BALL_RANKS, "how much further the second nearest is from the ball than the nearest"),
        BallLineDistance => ("ball_line_distance", Distance, AtMost, Ball, NONE, "the ball's distance to the nearest edge of the field"),
    }
}

quantities! {
    /// A quantity of an ordered pair of agents j → i: the old holder and the new one.
    RelQ {
        Distance => ("distance", Distance, AtMost, Nothing, Parts::DISTANCES, "distance between the old holder and the new"),
        NewRankForOld => ("new_rank_for_old", Rank, AtMost, Nothing, Parts::NEIGHBOURS, "the new holder's place among the old holder's nearest (0: its nearest; 3: further than the third)"),
        OldRankForNew => ("old_rank_for_new", Rank, AtMost, Nothing, Parts::NEIGHBOURS, "the old holder's place among the new holder's nearest"),
        SameTeam => ("same_team", Binary, Above, Teams, NONE, "the two are teammates"),
        Closing => ("closing", SignedSpeed, Above, Nothing, Parts::DISTANCES, "how fast the two close in"),
        OldHeadsToNew => ("old_heads_to_new", Cosine, Above, Nothing, Parts::DISTANCES, "cosine of the old holder's heading and the way to the new (while it moves)"),
        NewHeadsToOld => ("new_heads_to_old", Cosine, Above, Nothing, Parts::DISTANCES, "cosine of the new holder's heading and the way to the old (while it moves)"),
        BallFromOldToNew => ("ball_from_old_to_new", Cosine, Above, Ball, Parts::DISTANCES, "cosine of the ball's heading and the way from the old holder to the new (while the ball moves)"),
    }
}

quantities! {
    /// A quantity of one agent that only the activity space reads (the way it faces).
    ActorQ {
        FacesBall => ("faces_ball", Cosine, Above, Ball, Parts::BALL, "cosine of the way the agent faces and the way to the ball"),
        FacesOpponentGoal => ("faces_opponent_goal", Cosine, Above, Sides, NONE, "cosine of the way the agent faces and the way to the goal it attacks"),
        FacesMate => ("faces_mate", Cosine, Above, Teams, Parts::DISTANCES, "the best cosine of the way the agent faces and the way to a teammate beyond contact"),
    }
}

quantities! {
    /// A quantity of an ordered pair: an agent i and another j it may concern (whom it marks,
    /// to whom it passes, from whom it receives): the activity space's relations.
    PairQ {
        Distance => ("distance", Distance, AtMost, Nothing, Parts::DISTANCES, "distance between the two"),
        SameTeam => ("same_team", Binary, Above, Teams, NONE, "the two are teammates"),
        GoalSide => ("goal_side", Cosine, Above, Sides, Parts::DISTANCES, "cosine of the way from the other to the agent and from the other to the agent's own goal: the agent stands between them"),
        OtherToOwnGoal => ("other_to_own_goal", Distance, AtMost, Sides, NONE, "the other's distance to the agent's own goal"),
        ThreatRank => ("threat_rank", Rank, AtMost, Sides, NONE, "the other's place among its team by distance to the agent's own goal (0: the nearest)"),
        OtherRank => ("other_rank", Rank, AtMost, Nothing, Parts::DISTANCES, "the other's place among its team by distance to the agent (0: the nearest)"),
        AgentRank => ("agent_rank", Rank, AtMost, Nothing, Parts::DISTANCES, "the agent's place among its team by distance to the other"),
        Closing => ("closing", SignedSpeed, Above, Nothing, Parts::DISTANCES, "how fast the two close in"),
        HeadsToOther => ("heads_to_other", Cosine, Above, Nothing, Parts::DISTANCES, "cosine of the agent's heading and the way to the other (while it moves)"),
        FacesOther => ("faces_other", Cosine, Above, Nothing, Parts::DISTANCES, "cosine of the way the agent faces and the way to the other"),
        OtherFacesAgent => ("other_faces_agent", Cosine, Above, Nothing, Parts::DISTANCES, "cosine of the way the other faces and the way to the agent"),
        BallToOther => ("ball_to_other", Cosine, Above, Ball, Parts::BALL, "cosine of the ball's heading and the way from the ball to the other (while the ball moves)"),
        BallFromOther => ("ball_from_other", Cosine, Above, Ball, Parts::BALL, "cosine of the ball's heading and the way from the other to the ball (while the ball moves)"),
        OtherBallDistance => ("other_ball_distance", Distance, AtMost, Ball, Parts::BALL, "the other's distance to the ball"),
        OtherBallRank => ("other_ball_rank", Rank, AtMost, Ball, Parts::BALL_RANKS, "the other's place in the order of distance to the ball"),
        NearestShare => ("nearest_share", Share, Above, Nothing, Parts::DISTANCES, "the share of frames the other was the nearest of its team to the agent, decayed over a quarter of a field crossing"),
        OtherSinceAtBall => ("other_since_at_ball", Time, AtMost, Ball, Parts::BALL_MEMORY, "time since the other was within three radii of the ball (who last had it)"),
        OtherNearestOpponent => ("other_nearest_opponent", Distance, AtMost, Teams, Parts::MATES, "the other's distance to its nearest opponent (how open it is)"),
    }
}

impl PairQ {
    /// Whether its value for present i ≠ j is a function of i's team and j alone (not of i
    /// itself): the live feature server measures it once per team and other, not per pair.
    pub fn of_team_and_other(self) -> bool {
        matches!(
            self,
            PairQ::SameTeam
                | PairQ::OtherToOwnGoal
                | PairQ::ThreatRank
                | PairQ::OtherBallDistance
                | PairQ::OtherBallRank
                | PairQ::OtherSinceAtBall
                | PairQ::OtherNearestOpponent
        )
    }

    /// Whether its value for (i, j) is its value for (j, i), bit for bit: measured once per
    /// unordered pair.
    pub fn symmetric(self) -> bool {
        matches!(self, PairQ::Distance | PairQ::SameTeam | PairQ::Closing)
    }
}

/// A quantity of any kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    Agent(AgentQ),
    Team(TeamQ),
    Global(GlobalQ),
    Rel(RelQ),
}

impl Quantity {
    pub fn spec(self) -> Spec {
        match self {
            Quantity::Agent(q) => q.spec(),
            Quantity::Team(q) => q.spec(),
            Quantity::Global(q) => q.spec(),
            Quantity::Rel(q) => q.spec(),
        }
    }

    /// `agent:speed`, `team:has_nearest`, `frame:ball_unseen`, `pair:distance`.
    pub fn name(self) -> String {
        let kind = match self {
            Quantity::Agent(_) => "agent",
            Quantity::Team(_) => "team",
            Quantity::Global(_) => "frame",
            Quantity::Rel(_) => "pair",
        };
        format!("{kind}:{}", self.spec().name)
    }

    /// Every quantity of every kind.
    pub fn all() -> Vec<Quantity> {
        AgentQ::ALL
            .iter()
            .map(|&q| Quantity::Agent(q))
            .chain(TeamQ::ALL.iter().map(|&q| Quantity::Team(q)))
            .chain(GlobalQ::ALL.iter().map(|&q| Quantity::Global(q)))
            .chain(RelQ::ALL.iter().map(|&q| Quantity::Rel(q)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_within_a_kind_and_the_tables_are_in_order() {
        let names: Vec<String> = Quantity::all().iter().map(|q| q.name()).collect();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        for (k, q) in AgentQ::ALL.iter().enumerate() {
            assert_eq!(q.index(), k);
        }
        for (k, q) in RelQ::ALL.iter().enumerate() {
            assert_eq!(q.index(), k);
        }
    }

    #[test]
    fn parts_close_over_what_they_read() {
        let p = Parts::TEAM_MEMORY.closed();
        for part in [Parts::TEAMS, Parts::BALL_RANKS, Parts::BALL] {
            assert!(p.contains(part));
        }
        assert!(!p.contains(Parts::DISTANCES));
        assert!(Parts::CONTACT_MEMORY.closed().contains(Parts::DISTANCES));
        assert_eq!(Parts::ALL.names().len(), Parts::NAMES.len());
    }
}
