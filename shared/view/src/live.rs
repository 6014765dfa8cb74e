//! The live viewer's loop body: each frame from the bus shown with its track, the game
//! controller's word and the view's own drops, and counted.

use std::sync::Mutex;
use std::time::Duration;

use seeker_frames::{RefereeFrame, TrackFrame};
use seeker_report::ViewSummary;

use crate::recent_tracks::RecentTracks;
use crate::scene::{Message, View};
use crate::server::Server;

/// A frame's track (or truth) was published before it, but its thread may not have taken it
/// yet: the frame waits this long for it (the viewer's time, never the pipeline's).
pub const TRACK_WAIT: Duration = Duration::from_millis(5);

/// What the viewer shows and counts, frame by frame.
pub struct LiveView<'a> {
    pub view: View,
    tracks: &'a RecentTracks,
    referee: &'a Mutex<Option<RefereeFrame>>,
    server: &'a Server,
    /// Frames shown, and those shown without their track.
    pub shown: u64,
    pub without_track: u64,
    client_drops: u64,
}

impl<'a> LiveView<'a> {
    pub fn new(
        view: View,
        tracks: &'a RecentTracks,
        referee: &'a Mutex<Option<RefereeFrame>>,
        server: &'a Server,
    ) -> Self {
        Self {
            view,
            tracks,
            referee,
            server,
            shown: 0,
            without_track: 0,
            client_drops: 0,
        }
    }

    /// Shows frame `seq` by `messages` (the view's messages of it, given its track where it
    /// came in time) to every client.
    pub fn show(
        &mut self,
        seq: u64,
        messages: impl FnOnce(&mut View, Option<&TrackFrame>) -> Vec<Message>,
    ) {
        let track = self.tracks.take(seq, TRACK_WAIT);
        self.view
            .set_referee(*self.referee.lock().unwrap_or_else(|e| e.into_inner()));
        self.without_track += u64::from(track.is_none());
        let dropped = self.server.hub.dropped();
        self.view.dropped(dropped - self.client_drops);
        self.client_drops = dropped;
        self.server
            .hub
            .publish(messages(&mut self.view, track.as_ref()));
        self.shown += 1;
    }

    /// What the viewer saw, for its summary.
    pub fn summary(&self) -> ViewSummary {
        ViewSummary {
            frames_shown: self.shown,
            frames_missed: self.view.frames_missed(),
            frames_without_track: self.without_track,
            messages_dropped_for_clients: self.server.hub.dropped(),
        }
    }
}
