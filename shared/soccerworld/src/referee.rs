//! The rules a game needs: the ball out of play, goals, the stop before a restart, kick-offs
//! and free kicks, and a forced start when play makes no progress.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::ball_motion::Crossing;
use crate::field_geometry::{BLUE, YELLOW, team_of_side};
use crate::soccer_config::SoccerConfig;

/// How play starts again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Restart {
    /// From the centre spot; the other team stays in its half and out of the centre circle.
    KickOff,
    /// A kick from where the ball was placed; the other team keeps the stop distance.
    FreeKick,
    /// No progress: the ball is in play again where it lay, for both teams.
    ForceStart,
}

/// Where the game is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "phase", rename_all = "snake_case")]
pub enum Phase {
    /// The ball lies at its restart spot; every robot keeps the stop distance from it.
    Stop {
        frames_left: u32,
        restart: Restart,
        /// The team that takes it (none for a forced start).
        team: Option<usize>,
    },
    /// The restart may be taken: the team's kicker goes to the ball and must kick it.
    Ready { restart: Restart, team: usize },
    /// The ball is in play.
    Running,
}

impl Phase {
    pub fn is_running(&self) -> bool {
        matches!(self, Phase::Running)
    }

    /// The restart being prepared or taken, and its team.
    pub fn restart(&self) -> Option<(Restart, Option<usize>)> {
        match *self {
            Phase::Stop { restart, team, .. } => Some((restart, team)),
            Phase::Ready { restart, team } => Some((restart, Some(team))),
            Phase::Running => None,
        }
    }
}

/// The team a kick from a ball last touched by `last_touch_team` goes to: the other one.
fn other(team: Option<usize>) -> usize {
    match team {
        Some(BLUE) => YELLOW,
        Some(_) => BLUE,
        None => BLUE,
    }
}

/// The restart after the ball left the field by `crossing`, last touched by a robot of
/// `last_touch_team`: who takes it, and where the ball is placed.
pub fn restart_after(
    crossing: Crossing,
    last_touch_team: Option<usize>,
    cfg: &SoccerConfig,
) -> (Restart, usize, DVec2) {
    let f = &cfg.field;
    let inset = cfg.touch_line_inset_mm;
    match crossing {
        Crossing::Goal { side } => (Restart::KickOff, team_of_side(side), DVec2::ZERO),
        Crossing::TouchLine { side, x } => {
            let x = x.clamp(-f.half_length() + inset, f.half_length() - inset);
            let y = f64::from(side) * (f.half_width() - inset);
            (Restart::FreeKick, other(last_touch_team), DVec2::new(x, y))
        }
        Crossing::GoalLine { side, y } => {
            let defenders = team_of_side(side);
            let sx = f64::from(side);
            let sy = if y < 0.0 { -1.0 } else { 1.0 };
            if last_touch_team == Some(defenders) {
                // A corner: the attackers kick from the corner, the inset from both lines.
                let spot = DVec2::new(
                    sx * (f.half_length() - inset),
                    sy * (f.half_width() - inset),
                );
                (Restart::FreeKick, other(Some(defenders)), spot)
            } else {
                // A goal kick: the defenders kick from just outside their defense area's corner.
                let spot = DVec2::new(
                    sx * (f.half_length() - f.defense_depth_mm - inset),
                    sy * (f.defense_width_mm / 2.0 + inset),
                );
                (Restart::FreeKick, defenders, spot)
            }
        }
    }
}

/// The game controller's clocks, frames: a restart not taken in this time, or a ball that no
/// one moves for this long, is started for both teams (the rules' 10 s).
pub fn no_progress_frames(cfg: &SoccerConfig) -> u64 {
    (10.0 * cfg.rate_hz).round() as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ball_over_a_line_goes_to_the_team_that_did_not_touch_it_last() {
        let cfg = SoccerConfig::division_b();
        let (restart, team, spot) =
            restart_after(Crossing::TouchLine { side: 1, x: 1234.0 }, Some(BLUE), &cfg);
        assert_eq!((restart, team), (Restart::FreeKick, YELLOW));
        assert_eq!(spot, DVec2::new(1234.0, 2800.0));
        // Over yellow's goal line: a goal kick if blue touched it, a corner if yellow did.
        let over = Crossing::GoalLine {
            side: 1,
            y: -2000.0,
        };
        let (_, team, spot) = restart_after(over, Some(BLUE), &cfg);
        assert_eq!((team, spot), (YELLOW, DVec2::new(3300.0, -1200.0)));
        let (_, team, spot) = restart_after(over, Some(YELLOW), &cfg);
        assert_eq!((team, spot), (BLUE, DVec2::new(4300.0, -2800.0)));
        let (restart, team, spot) = restart_after(Crossing::Goal { side: -1 }, Some(YELLOW), &cfg);
        assert_eq!((restart, team, spot), (Restart::KickOff, BLUE, DVec2::ZERO));
    }
}
