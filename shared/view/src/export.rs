//! `seeker export --format foxglove`: a recording with the view's channels (Foxglove's
//! `SceneUpdate` and the view's own JSON messages) written beside its raw frames, so it opens
//! in Foxglove or Lichtblick with `deploy/foxglove-layout.json` and still reads as a Seeker
//! recording (readers step over the JSON channels).

use seeker_features::agent_catalog::AgentCatalog;
use std::path::Path;

use seeker_frames::{FeatureFrame, LabelFrame, TrackFrame, VisionFrame};
use seeker_record::{Metadata, RecordError, Recording, RecordingWriter};

use crate::scene::{CHANNELS, Field, View};

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct Exported {
    pub raw_frames: u64,
    pub view_messages: u64,
}

/// Writes `out`: every frame of `recording`, `labels` (the recording's own, or made for it)
/// where the recording has none, and the view's messages of every label.
pub fn foxglove(
    recording: &Recording,
    labels: &[LabelFrame],
    task: AgentCatalog,
    field: Field,
    out: &Path,
    metadata: &Metadata,
) -> Result<Exported, RecordError> {
    let mut writer = RecordingWriter::create(out, metadata)?;
    let mut exported = Exported::default();
    let mut copy = |n: Result<u64, RecordError>| -> Result<(), RecordError> {
        exported.raw_frames += n?;
        Ok(())
    };
    copy(copy_frames::<VisionFrame>(recording, &mut writer))?;
    copy(copy_frames::<TrackFrame>(recording, &mut writer))?;
    copy(copy_frames::<FeatureFrame>(recording, &mut writer))?;
    if recording.has::<LabelFrame>() {
        copy(copy_frames::<LabelFrame>(recording, &mut writer))?;
    } else {
        for l in labels {
            writer.write(l)?;
        }
        exported.raw_frames += labels.len() as u64;
    }
    let mut tracks = if recording.has::<TrackFrame>() {
        recording.frames::<TrackFrame>()?
    } else {
        Vec::new()
    };
    tracks.sort_by_key(|t| t.header.seq);
    let mut view = View::new(field, crate::scene::recorded_rate(labels)).for_task(task);
    // Channel index → its id in the file, for the channels the view sends.
    let mut ids = vec![None; CHANNELS.len()];
    for c in view.channels() {
        let ch = &CHANNELS[c];
        ids[c] = Some(writer.json_channel(ch.topic, ch.schema_name, ch.schema)?);
    }
    for label in labels {
        let track = tracks
            .binary_search_by_key(&label.header.seq, |t| t.header.seq)
            .ok()
            .map(|i| &tracks[i]);
        for m in view.frame(track, label) {
            if let Some(id) = ids[m.channel] {
                writer.write_json(id, m.log_time_ns, &m.payload)?;
                exported.view_messages += 1;
            }
        }
    }
    writer.finish()?;
    Ok(exported)
}

fn copy_frames<F: seeker_frames::Frame>(
    recording: &Recording,
    writer: &mut RecordingWriter,
) -> Result<u64, RecordError> {
    if !recording.has::<F>() {
        return Ok(0);
    }
    let frames = recording.frames::<F>()?;
    for f in &frames {
        writer.write(f)?;
    }
    Ok(frames.len() as u64)
}
