//! The newest frames of a topic by sequence number, shared between one of the viewer's
//! threads and its label loop: a label's track (or the truth of its frame) was published before
//! it, but the thread may not have taken it yet, so the label waits a little for it (the
//! viewer's time, never the pipeline's).

use std::sync::{Condvar, Mutex};
use std::time::Duration;

use seeker_frames::{Frame, TrackFrame};

/// Frames waiting for their labels: a lagged decoder labels a frame up to 600 frames later.
pub const TRACK_SLOTS: usize = 1024;

pub struct RecentFrames<F> {
    slots: Mutex<Vec<Option<F>>>,
    arrived: Condvar,
}

/// The tracks, for the labels.
pub type RecentTracks = RecentFrames<TrackFrame>;

impl<F: Frame> Default for RecentFrames<F> {
    fn default() -> Self {
        Self {
            slots: Mutex::new(vec![None; TRACK_SLOTS]),
            arrived: Condvar::new(),
        }
    }
}

impl<F: Frame> RecentFrames<F> {
    pub fn put(&self, frame: &F) {
        let mut slots = self.slots.lock().unwrap_or_else(|p| p.into_inner());
        slots[frame.header().seq as usize % TRACK_SLOTS] = Some(*frame);
        self.arrived.notify_all();
    }

    /// Frame `seq`, waiting up to `wait` for it; `None` if it has not come, or was
    /// overwritten by one `TRACK_SLOTS` later.
    pub fn take(&self, seq: u64, wait: Duration) -> Option<F> {
        let slot = |slots: &Vec<Option<F>>| {
            slots[seq as usize % TRACK_SLOTS].filter(|t| t.header().seq == seq)
        };
        let slots = self.slots.lock().unwrap_or_else(|p| p.into_inner());
        let (slots, _) = self
            .arrived
            .wait_timeout_while(slots, wait, |s| slot(s).is_none())
            .unwrap_or_else(|p| p.into_inner());
        slot(&slots)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::Header;
    use std::sync::Arc;

    fn track(seq: u64) -> TrackFrame {
        let mut t = TrackFrame::zeroed();
        t.header = Header::new(seq, seq * 10, 0);
        t.num_agents = 3;
        t
    }

    #[test]
    fn a_label_finds_its_own_track_and_never_another_frames() {
        let tracks = RecentTracks::default();
        tracks.put(&track(5));
        assert_eq!(tracks.take(5, Duration::ZERO).unwrap().header.seq, 5);
        assert!(tracks.take(6, Duration::ZERO).is_none());
        // The slot of 5 taken by 5 + TRACK_SLOTS: 5's track is gone, not replaced by it.
        tracks.put(&track(5 + TRACK_SLOTS as u64));
        assert!(tracks.take(5, Duration::ZERO).is_none());
    }

    #[test]
    fn a_label_waits_for_a_track_that_comes_while_it_waits() {
        let tracks = Arc::new(RecentTracks::default());
        let putter = {
            let tracks = tracks.clone();
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(20));
                tracks.put(&track(9));
            })
        };
        // Generous: the condition, not the time, ends the wait.
        let found = tracks.take(9, Duration::from_secs(60));
        putter.join().unwrap();
        assert_eq!(found.map(|t| t.header.seq), Some(9));
    }
}
