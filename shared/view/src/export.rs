//! `seeker export --format foxglove`: a recording with the view's channels (Foxglove's
//! `SceneUpdate` and the view's own JSON messages) written beside its raw frames, so it opens
//! in Foxglove or Lichtblick with `deploy/foxglove-layout.json` and still reads as a Seeker
//! recording (readers step over the JSON channels).

use std::path::Path;

use seeker_frames::{
    ActivityFrame, ActivityLabelFrame, FeatureFrame, LabelFrame, TrackFrame, VisionFrame,
};
use seeker_record::{Metadata, RecordError, Recording, RecordingWriter};

use crate::playback::Tape;
use crate::scene::{CHANNELS, Field};

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct Exported {
    pub raw_frames: u64,
    pub view_messages: u64,
}

/// Writes `out`: every frame of `recording`, the tape's answers (labels, or an activity
/// model's) where the recording has none of its own, and the view's messages of every frame
/// of the tape.
pub fn foxglove(
    recording: &Recording,
    tape: &Tape,
    field: Field,
    out: &Path,
    metadata: &Metadata,
) -> Result<Exported, RecordError> {
    let mut writer = RecordingWriter::create(out, metadata)?;
    let mut exported = Exported::default();
    for copied in [
        copy_frames::<VisionFrame>(recording, &mut writer),
        copy_frames::<TrackFrame>(recording, &mut writer),
        copy_frames::<FeatureFrame>(recording, &mut writer),
        copy_frames::<LabelFrame>(recording, &mut writer),
        copy_frames::<ActivityFrame>(recording, &mut writer),
        copy_frames::<ActivityLabelFrame>(recording, &mut writer),
    ] {
        exported.raw_frames += copied?;
    }
    if !recording.has::<LabelFrame>() && !recording.has::<ActivityLabelFrame>() {
        exported.raw_frames += tape.write_answers(&mut writer)?;
    }
    let mut view = tape.view(field);
    // Channel index → its id in the file, for the channels the view sends.
    let mut ids = vec![None; CHANNELS.len()];
    for c in view.channels() {
        let ch = &CHANNELS[c];
        ids[c] = Some(writer.json_channel(ch.topic, ch.schema_name, ch.schema)?);
    }
    for index in 0..tape.len() {
        for m in tape.show(&mut view, index) {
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
