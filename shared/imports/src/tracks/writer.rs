//! TrackFrames as a tracks file, in the format [`read_tracks`](super::read_tracks) reads: so a
//! dataset leaves Seeker for another tool, or comes back with a lab's own labels.

use std::io::Write;

use seeker_frames::{TRACK_UNTRACKED, TrackFrame};

use super::{BALL, TRACK_COLUMNS_WITH_VELOCITY};

/// Writes every present agent and the ball of `frames`, one row each, in millimetres (read
/// back with `Units::Millimetres`); agents are named by `teams` (in the order of
/// `TrackedAgent::team`) and their robot ids. Every number is written as it was.
pub fn write_tracks(
    mut out: impl Write,
    frames: &[TrackFrame],
    teams: &[&str],
) -> std::io::Result<usize> {
    writeln!(out, "{}", TRACK_COLUMNS_WITH_VELOCITY.join(","))?;
    let mut rows = 0;
    for f in frames {
        for a in f.agents().iter().filter(|a| a.present()) {
            let team = teams.get(usize::from(a.team)).copied().unwrap_or("team");
            writeln!(
                out,
                "{},{team},{},{},{},{},{}",
                f.t_frame, a.robot_id, a.x, a.y, a.vx, a.vy
            )?;
            rows += 1;
        }
        if f.ball.status != TRACK_UNTRACKED {
            let b = f.ball;
            writeln!(
                out,
                "{},{BALL},,{},{},{},{}",
                f.t_frame, b.x, b.y, b.vx, b.vy
            )?;
            rows += 1;
        }
    }
    Ok(rows)
}
