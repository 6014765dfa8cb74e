//! The run's recording: a recorder that was restarted continued in new segments
//! (`rec.mcap`, `rec.1.mcap`, …). At the end they are read back — each recovered up to
//! whatever its crash left whole — merged into the one file asked for, and their frames'
//! sequence numbers returned for the restart log.

use std::path::Path;

use anyhow::{Context, Result};

use seeker_frames::{FeatureFrame, Frame, LabelFrame, TrackFrame, VisionFrame};
use seeker_record::{Recording, RecordingWriter, segment_path};
use seeker_report::ReceiptLatency;
use seeker_supervise::restarts::Recorded;

/// What the recording says about the run.
pub struct Gathered {
    /// Per segment, the (seq, capture time) of the frames of its first topic (labels if
    /// recorded).
    pub segments: Vec<Vec<Recorded>>,
    /// Where labels were recorded: when each arrived at the recorder.
    pub receipt: Option<ReceiptLatency>,
}

/// Reads segments `0..=restarts` of `out`; with more than one, merges them into `out`.
pub fn gather(out: &Path, restarts: u32) -> Result<Gathered> {
    let mut segments = Vec::new();
    for n in 0..=restarts {
        let path = segment_path(out, n);
        if !path.exists() {
            // A recorder killed before it created its file.
            segments.push(None);
            continue;
        }
        let (rec, recovery) = Recording::recover(&path)
            .with_context(|| format!("reading back the recording {}", path.display()))?;
        if !recovery.complete {
            eprintln!(
                "pipeline: recording segment {} was cut short ({}); {} messages recovered",
                path.display(),
                recovery.stopped_by.as_deref().unwrap_or("?"),
                recovery.messages
            );
        }
        segments.push(Some(rec));
    }
    let topic = |rec: &Recording| {
        let topics: Vec<&str> = rec.channels().iter().map(|c| c.topic.as_str()).collect();
        let labels = topics.contains(&LabelFrame::TOPIC);
        (if labels {
            Some(LabelFrame::TOPIC)
        } else {
            topics.first().copied()
        })
        .map(str::to_string)
    };
    let primary = segments.iter().flatten().find_map(topic);
    let mut seqs = Vec::new();
    for rec in &segments {
        seqs.push(match (rec, &primary) {
            (Some(rec), Some(t)) => sequence(rec, t)?,
            _ => Vec::new(),
        });
    }
    let mut receipt = None;
    for rec in segments.iter().flatten().filter(|r| r.has::<LabelFrame>()) {
        let r: &mut ReceiptLatency = receipt.get_or_insert_with(ReceiptLatency::default);
        for (label, arrived_ns) in rec
            .frames::<LabelFrame>()?
            .iter()
            .zip(rec.log_times::<LabelFrame>())
        {
            r.record(label, *arrived_ns);
        }
    }
    if restarts > 0 {
        merge(out, &segments)?;
    }
    Ok(Gathered {
        segments: seqs,
        receipt,
    })
}

fn sequence(rec: &Recording, topic: &str) -> Result<Vec<Recorded>> {
    fn of<F: Frame>(rec: &Recording) -> Result<Vec<Recorded>> {
        if !rec.has::<F>() {
            return Ok(Vec::new());
        }
        Ok(rec
            .frames::<F>()?
            .iter()
            .map(|f| (f.header().seq, f.header().t_capture_ns))
            .collect())
    }
    match topic {
        "vision" => of::<VisionFrame>(rec),
        "track" => of::<TrackFrame>(rec),
        "features" => of::<FeatureFrame>(rec),
        _ => of::<LabelFrame>(rec),
    }
}

/// Writes every segment's frames, in order, into `out` (through a temporary file), then
/// removes the later segments.
fn merge(out: &Path, segments: &[Option<Recording>]) -> Result<()> {
    let Some(first) = segments.iter().flatten().next() else {
        return Ok(());
    };
    let mut metadata = first.metadata.clone();
    metadata.insert("segments".to_string(), segments.len().to_string());
    let partial = out.with_extension("mcap.merging");
    let mut w = RecordingWriter::create(&partial, &metadata)?;
    fn copy<F: Frame>(rec: &Recording, w: &mut RecordingWriter) -> Result<()> {
        if rec.has::<F>() {
            for (f, logged_ns) in rec.frames::<F>()?.iter().zip(rec.log_times::<F>()) {
                w.write_logged(f, *logged_ns)?;
            }
        }
        Ok(())
    }
    for rec in segments.iter().flatten() {
        copy::<VisionFrame>(rec, &mut w)?;
        copy::<TrackFrame>(rec, &mut w)?;
        copy::<FeatureFrame>(rec, &mut w)?;
        copy::<LabelFrame>(rec, &mut w)?;
    }
    w.finish()?;
    std::fs::rename(&partial, out)
        .with_context(|| format!("cannot move the merged recording to {}", out.display()))?;
    for n in 1..segments.len() as u32 {
        let _ = std::fs::remove_file(segment_path(out, n));
    }
    eprintln!(
        "pipeline: merged {} recording segments into {}",
        segments.len(),
        out.display()
    );
    Ok(())
}
