//! The tag game of the paper's §II, simulated frame by frame at 60 Hz.
//!
//! Three holonomic robots of 100 mm radius play on a 4.0 × 3.5 m field (origin at the centre,
//! millimetres). The seeker chases its closest neighbour; a centre distance of at most 240 mm
//! is a tag; the tagged robot becomes seeker and pauses in place for 300 frames; the others
//! drive to targets drawn uniformly over the field, rejecting any within 1 m of the seeker, and
//! draw a new one on arrival. Robots never overlap and never leave the field.
//!
//! The same rules hold for N robots, one seeker among them ([`WorldConfig::with_robots`], on a
//! field that keeps the paper's area per robot); three robots play the paper's game, draw for
//! draw.
//!
//! [`Dynamics::Ideal`] moves robots exactly as commanded (the paper's "Simulation");
//! [`Dynamics::Real`] adds command latency, weaker and noisier motors (standing in for the
//! paper's real robots). Everything is drawn from one seeded PRNG: a seed gives a bit-identical
//! game.
//!
//! ```
//! use seeker_tagworld::{World, WorldConfig};
//! let mut world = World::new(WorldConfig::ideal(), 3)?;
//! let seconds = world.run(600); // ten seconds at the simulator's 60 Hz
//! assert_eq!(seconds.len(), 600);
//! assert!(seconds.iter().all(|s| s.seeker < s.robots.len()), "one robot is \"it\" on every frame");
//! assert_eq!(World::new(WorldConfig::ideal(), 3)?.run(600), seconds, "a seed gives the same game");
//! # Ok::<(), seeker_tagworld::ConfigError>(())
//! ```

pub mod physics;
mod world;
mod world_config;

pub use physics::{Bounds, MotionLimits, Motors, RobotState};
pub use world::{Snapshot, Tag, World};
pub use world_config::{
    ConfigError, Dynamics, MAX_ROBOTS, PAPER_ROBOTS, RealDynamics, WorldConfig,
};
