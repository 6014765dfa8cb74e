//! A robot-soccer world at the scale of the RoboCup Small Size League, whose every robot's
//! activity is known frame by frame: the labelled data no real game gives.
//!
//! Two teams play on a division B field (6 against 6, 9 × 6 m) or a division A field (11
//! against 11, 12 × 9 m). The robots are holonomic, 180 mm across, and move under the tag
//! game's motion limits ([`seeker_tagworld::physics`]). The 43 mm ball rolls with constant
//! deceleration, is kicked at up to 6.5 m/s, is held by a dribbler at a robot's front and
//! bounces off the rest of it. Each team runs plays in the style of STP: every frame it gives
//! each robot a role (goalie, wall, marker, the robot on the ball, receiver, supporter), and
//! that role is the robot's [`Activity`], with its target agent where it has one (whom a
//! marker marks, to whom a pass goes, from whom a receiver takes it). The referee knows the
//! rules a game needs: the ball out over a line, goals, the stop before a restart, kick-offs,
//! free kicks, the dribbling limit and a forced start when play makes no progress.
//!
//! Everything is drawn from one seeded PRNG: a seed gives a bit-identical game.
//!
//! ```
//! use seeker_soccerworld::{Activity, SoccerConfig, SoccerWorld};
//! let mut world = SoccerWorld::new(SoccerConfig::division_b(), 3)?;
//! let game = world.run(1200); // twenty seconds at 60 Hz
//! for frame in &game {
//!     // One goalie a team, every frame.
//!     let goalies = frame.activities.iter().filter(|a| a.activity == Activity::Goalie).count();
//!     assert_eq!(goalies, 2);
//! }
//! assert_eq!(SoccerWorld::new(SoccerConfig::division_b(), 3)?.run(1200), game, "a seed gives the same game");
//! # Ok::<(), seeker_soccerworld::SoccerConfigError>(())
//! ```

mod activity;
pub mod ball_motion;
pub mod field_geometry;
pub mod referee;
pub mod skills;
mod soccer_config;
mod soccer_game;
pub mod tactics;

pub use activity::{Activity, AgentActivity, UnknownActivity};
pub use ball_motion::{BallState, Crossing};
pub use referee::{Phase, Restart};
pub use soccer_config::{Division, FieldGeometry, SoccerConfig, SoccerConfigError};
pub use soccer_game::{GameEvent, SoccerSnapshot, SoccerWorld};
pub use tactics::KickKind;
