//! Other systems' data as Seeker's frames, so a lab's own recordings go through the tracker and
//! the classifier like a real league log: [`detections`] (motion capture, another vision
//! system: `VisionFrame`s, through the EKF) and [`tracks`] (a lab's or a sports provider's
//! tracks with the labels a model trains and is scored on: `TrackFrame`s).
//!
//! Two frames of two players and a ball, in metres:
//!
//! ```
//! use seeker_imports::tracks::{Units, read_tracks};
//! let csv = "t_s,team,agent_id,x,y\n0.0,home,7,-12.5,3.1\n0.0,away,k2,4.0,-1.0\n0.0,ball,,-12.0,3.0\n\
//!            0.04,home,7,-12.4,3.1\n0.04,away,k2,4.1,-1.0\n0.04,ball,,-11.9,3.0\n";
//! let imported = read_tracks(csv.as_bytes(), Units::Metres)?;
//! assert_eq!((imported.frames.len(), imported.agents, imported.teams.len()), (2, 2, 2));
//! assert_eq!(imported.rate.map(|r| r.hz().round()), Some(25.0)); // the data's own rate
//! # Ok::<(), seeker_imports::tracks::TracksError>(())
//! ```

pub mod detections;
pub mod tracks;

/// The real RoboCup log the repository carries (`tests/data/ssl/`), for the unit tests.
#[cfg(test)]
pub(crate) const REAL_LOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log"
);
