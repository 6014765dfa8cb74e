//! Seeing the game: what the classifier thinks, the truth beside it, and the pipeline's
//! latency, as Foxglove messages and on a page of its own.
//!
//! A frame's way to the screen: [`scene::View::frame`] turns a [`LabelFrame`] (and the
//! [`TrackFrame`] of the same frame) into JSON messages on the view's channels
//! ([`scene::CHANNELS`]: the field and robots as `foxglove.SceneUpdate`, the marginals, the
//! label timeline, per-hop latency, the run's counters); [`server::Hub::publish`] queues them
//! for every client of the Foxglove WebSocket ([`server::start`]), which also serves the page
//! (`page/`). The live `viewer` service feeds it from the bus, `seeker view` from a recording
//! ([`playback`]), and `seeker export --format foxglove` writes the same messages to MCAP
//! ([`export`]).
//!
//! ```
//! use seeker_frames::{FrameRate, LabelFrame, TrackFrame};
//! use seeker_view::{CHANNELS, Field, View};
//! let mut view = View::new(Field::parse("9000x6000")?, FrameRate::new(25.0)?);
//! let (track, label): (TrackFrame, LabelFrame) = (bytemuck::Zeroable::zeroed(), bytemuck::Zeroable::zeroed());
//! let messages = view.frame(Some(&track), &label);
//! let stats = messages.iter().find(|m| CHANNELS[m.channel].topic == "/stats").expect("the first frame sends the counters");
//! let stats: serde_json::Value = serde_json::from_slice(&stats.payload).unwrap();
//! assert_eq!(stats["deadline_us"], 40_000.0); // one period at 25 Hz
//! # Ok::<(), String>(())
//! ```
//!
//! [`LabelFrame`]: seeker_frames::LabelFrame
//! [`TrackFrame`]: seeker_frames::TrackFrame

pub mod activities;
mod bodies;
pub mod export;
pub mod foxglove;
pub mod live;
pub mod playback;
pub mod recent_tracks;
pub mod scene;
pub mod server;

pub use scene::{CHANNELS, Field, Message, View};
pub use server::{Control, Hub, Server, ServerConfig};

/// The field the live world plays on (`--field-mm` where it is another).
pub fn default_field() -> Field {
    let world = seeker_tagworld::WorldConfig::ideal();
    Field {
        length_mm: world.field_length_mm,
        width_mm: world.field_width_mm,
    }
}
