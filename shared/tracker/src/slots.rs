//! Which agent each [`TrackFrame`](seeker_frames::TrackFrame) slot holds.
//!
//! A recognizer learns "slot i holds the role", so a slot must hold the same agent for the
//! whole stream. Slots are declared up front (the simulator's robots, blue 0..N, whose truth
//! labels are their ids), and open slots also admit each other (team, id) to the next free
//! slot the first time it is tracked, in (team, id) order among those first tracked together:
//! a real log's robots all travel, the declared ones where a simulated game has them.

use serde::{Deserialize, Serialize};

use seeker_frames::MAX_AGENTS;

/// A robot's identity as ssl-vision reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RobotKey {
    pub team: u8,
    pub id: u8,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Slots {
    keys: Vec<RobotKey>,
    /// New robots get slots as they appear.
    open: bool,
    /// Robots seen after every slot was taken (they are tracked, but carried by no slot).
    overflow: Vec<RobotKey>,
}

impl Slots {
    /// Exactly these robots, in this order (at most [`MAX_AGENTS`]; the rest are dropped).
    pub fn fixed(keys: impl IntoIterator<Item = RobotKey>) -> Self {
        let mut keys: Vec<RobotKey> = keys.into_iter().collect();
        keys.truncate(MAX_AGENTS);
        Self {
            keys,
            open: false,
            overflow: Vec::new(),
        }
    }

    /// One team's robots 0..n (the simulator's) first, then anyone else who appears.
    pub fn team(team: u8, n: usize) -> Self {
        Self::open((0..n.min(MAX_AGENTS)).map(|id| RobotKey { team, id: id as u8 }))
    }

    /// The `declared` robots first, then every other robot as it appears.
    pub fn open(declared: impl IntoIterator<Item = RobotKey>) -> Self {
        Self {
            open: true,
            ..Self::fixed(declared)
        }
    }

    pub fn keys(&self) -> &[RobotKey] {
        &self.keys
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Robots that found every slot taken.
    pub fn overflow(&self) -> &[RobotKey] {
        &self.overflow
    }

    /// Gives each robot of `tracked` (in (team, id) order) that has no slot the next one, if
    /// the slots are open.
    pub fn admit(&mut self, tracked: impl IntoIterator<Item = RobotKey>) {
        if !self.open {
            return;
        }
        for key in tracked {
            if self.keys.contains(&key) || self.overflow.contains(&key) {
                continue;
            }
            if self.keys.len() < MAX_AGENTS {
                self.keys.push(key);
            } else {
                self.overflow.push(key);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::{TEAM_BLUE, TEAM_YELLOW};

    fn key(team: u8, id: u8) -> RobotKey {
        RobotKey { team, id }
    }

    #[test]
    fn fixed_slots_admit_no_one() {
        let mut s = Slots::fixed([key(TEAM_BLUE, 2), key(TEAM_BLUE, 0)]);
        s.admit([key(TEAM_YELLOW, 4), key(TEAM_BLUE, 1)]);
        assert_eq!(s.keys(), &[key(0, 2), key(0, 0)]);
    }

    #[test]
    fn open_slots_keep_their_robots_and_append_new_ones_in_order() {
        let mut s = Slots::team(TEAM_BLUE, 3);
        s.admit([key(TEAM_BLUE, 1), key(TEAM_YELLOW, 0), key(TEAM_BLUE, 7)]);
        s.admit([key(TEAM_BLUE, 7), key(TEAM_YELLOW, 0), key(TEAM_YELLOW, 3)]);
        assert_eq!(
            s.keys(),
            &[
                key(0, 0),
                key(0, 1),
                key(0, 2),
                key(TEAM_YELLOW, 0),
                key(TEAM_BLUE, 7),
                key(TEAM_YELLOW, 3)
            ]
        );
    }

    #[test]
    fn robots_beyond_the_last_slot_are_counted_not_carried() {
        let mut s = Slots::open([]);
        s.admit((0..40).map(|id| key(TEAM_BLUE, id)));
        assert_eq!(s.len(), MAX_AGENTS);
        assert_eq!(s.overflow().len(), 40 - MAX_AGENTS);
        assert_eq!(s.overflow()[0], key(TEAM_BLUE, MAX_AGENTS as u8));
    }
}
