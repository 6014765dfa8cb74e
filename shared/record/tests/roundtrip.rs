//! Recordings round-trip, and every way a file can be wrong is an error naming both sides.

use std::collections::BTreeMap;
use std::path::Path;

use bytemuck::Zeroable;
use seeker_frames::{Frame, Header, LabelFrame, TrackFrame, VisionFrame};
use seeker_record::{
    ENCODING, FrameSchema, Metadata, RecordError, Recording, RecordingWriter, write_frames,
};

fn metadata() -> Metadata {
    BTreeMap::from([
        ("source".to_string(), "test".to_string()),
        ("seed".to_string(), "7".to_string()),
    ])
}

fn track_frames(n: u64) -> Vec<TrackFrame> {
    (0..n)
        .map(|i| {
            let mut f = TrackFrame::zeroed();
            f.header = Header::new(i, i * 16_666_667, (i % 3) as u8);
            f.num_agents = 3;
            f.agents[0].x = i as f32;
            f.agents[2].vy = -(i as f32);
            f
        })
        .collect()
}

#[test]
fn frames_and_metadata_come_back_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    let frames = track_frames(5000);
    let mut w = RecordingWriter::create(&path, &metadata()).unwrap();
    for f in &frames {
        w.write(f).unwrap();
    }
    let mut v = VisionFrame::zeroed();
    v.header.seq = 3;
    w.write(&v).unwrap();
    w.finish().unwrap();

    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.metadata, metadata());
    assert_eq!(rec.frames::<TrackFrame>().unwrap(), frames);
    assert_eq!(rec.frames::<VisionFrame>().unwrap(), vec![v]);
    let track = rec.channels().iter().find(|c| c.topic == "track").unwrap();
    assert_eq!(track.messages, 5000);
    assert_eq!(track.schema, FrameSchema::of::<TrackFrame>());
    assert_eq!(track.last_log_time_ns, Some(4999 * 16_666_667));
}

#[test]
fn a_views_json_channels_beside_the_frames_are_stepped_over() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    let frames = track_frames(50);
    let mut w = RecordingWriter::create(&path, &metadata()).unwrap();
    let scene = w
        .json_channel("/scene", "foxglove.SceneUpdate", "{}")
        .unwrap();
    for f in &frames {
        w.write(f).unwrap();
        w.write_json(scene, f.header.t_capture_ns, br#"{"entities":[]}"#)
            .unwrap();
    }
    w.finish().unwrap();
    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.frames::<TrackFrame>().unwrap(), frames);
    let topics: Vec<_> = rec.channels().iter().map(|c| c.topic.as_str()).collect();
    assert_eq!(topics, ["track"]);
}

#[test]
fn the_same_frames_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    write_frames(&a, &metadata(), &track_frames(3000)).unwrap();
    write_frames(&b, &metadata(), &track_frames(3000)).unwrap();
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn a_missing_channel_names_what_was_wanted_and_what_is_there() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    write_frames(&path, &metadata(), &track_frames(10)).unwrap();
    let err = Recording::open(&path)
        .unwrap()
        .frames::<LabelFrame>()
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, RecordError::MissingChannel { .. }), "{msg}");
    assert!(
        msg.contains("seeker.LabelFrame.v4") && msg.contains("seeker.TrackFrame.v3"),
        "{msg}"
    );
}

#[test]
fn truncation_anywhere_is_an_error_never_a_short_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    write_frames(&path, &metadata(), &track_frames(2000)).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    for cut in [
        9,
        100,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 30,
        bytes.len() - 1,
    ] {
        let err = Recording::from_bytes(&bytes[..cut], Path::new("cut.mcap"))
            .map(|r| r.frames::<TrackFrame>().map(|f| f.len()))
            .expect_err(&format!(
                "a file cut at {cut} of {} bytes opened",
                bytes.len()
            ));
        assert!(err.to_string().contains("cut.mcap"), "{err}");
    }
}

/// The offset of the middle of the first chunk record (MCAP: 8 magic bytes, then records of
/// opcode u8, length u64 LE and content; a chunk's opcode is 0x06).
fn chunk_middle(bytes: &[u8]) -> usize {
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            return at + 9 + length / 2;
        }
        at += 9 + length;
    }
    panic!("the recording has no chunk");
}

#[test]
fn a_flipped_byte_inside_the_data_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    write_frames(&path, &metadata(), &track_frames(2000)).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    // Into a chunk's compressed frames, not the message indexes after it (which a reader
    // does not need, and which are most of a file of well-compressed frames).
    let mid = chunk_middle(&bytes);
    bytes[mid] ^= 0x5a;
    assert!(Recording::from_bytes(&bytes, &path).is_err());
}

#[test]
fn something_that_is_not_mcap_says_what_it_found() {
    let err = Recording::from_bytes(b"SSL_LOG_FILE\0\0\0\x01", Path::new("x.log")).unwrap_err();
    assert!(matches!(err, RecordError::NotMcap { .. }));
    assert!(err.to_string().contains("SSL_LOG_"), "{err}");
}

/// Writes a channel by hand, as another program (or an older Seeker) might.
fn hand_written(path: &Path, schema: &FrameSchema, payload: &[u8], with_metadata: bool) {
    hand_written_on(path, TrackFrame::TOPIC, schema, payload, with_metadata)
}

fn hand_written_on(
    path: &Path,
    topic: &str,
    schema: &FrameSchema,
    payload: &[u8],
    with_metadata: bool,
) {
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(path).unwrap(),
    ))
    .unwrap();
    if with_metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: "seeker".into(),
            metadata: metadata(),
        })
        .unwrap();
    }
    let sid = w
        .add_schema(
            &schema.type_name,
            ENCODING,
            &serde_json::to_vec(schema).unwrap(),
        )
        .unwrap();
    let cid = w
        .add_channel(sid, topic, ENCODING, &BTreeMap::new())
        .unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: cid,
        sequence: 0,
        log_time: 0,
        publish_time: 0,
    };
    w.write_to_known_channel(&header, payload).unwrap();
    w.finish().unwrap();
}

#[test]
fn another_layout_version_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v2.mcap");
    let mut schema = FrameSchema::of::<TrackFrame>();
    schema.layout_version = 2;
    hand_written(&path, &schema, TrackFrame::zeroed().as_bytes(), true);
    let err = Recording::open(&path)
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{msg}");
    assert!(msg.contains("v3") && msg.contains("v2"), "{msg}");
}

#[test]
fn a_recording_of_version_3_vision_frames_reads_as_before() {
    use seeker_frames::legacy::VisionFrameV3;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("vision-v3.mcap");
    let mut old = VisionFrameV3::zeroed();
    old.header.seq = 9;
    old.t_frame = 1.5;
    old.num_cameras = 1;
    old.cameras[0].num_robots = 1;
    old.cameras[0].robots[0].x = 250.0;
    let schema = FrameSchema {
        type_name: "seeker.VisionFrame.v3".into(),
        layout_version: 3,
        size: std::mem::size_of::<VisionFrameV3>(),
        byte_order: "little".into(),
    };
    hand_written_on(
        &path,
        VisionFrame::TOPIC,
        &schema,
        bytemuck::bytes_of(&old),
        true,
    );
    let frames = Recording::open(&path)
        .unwrap()
        .frames::<VisionFrame>()
        .unwrap();
    assert_eq!(frames.len(), 1);
    assert_eq!((frames[0].header.seq, frames[0].t_frame), (9, 1.5));
    assert_eq!(frames[0].cameras()[0].robots()[0].x, 250.0);
    assert!(frames[0].cameras()[0].balls().is_empty());
}

#[test]
fn a_message_of_the_wrong_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.mcap");
    hand_written(&path, &FrameSchema::of::<TrackFrame>(), &[0u8; 100], true);
    let err = Recording::open(&path).unwrap_err();
    assert!(
        matches!(
            err,
            RecordError::MessageSize {
                expected: 1936,
                found: 100,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn a_frame_with_impossible_counts_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.mcap");
    let mut f = TrackFrame::zeroed();
    f.header.truth_label = 40;
    write_frames(&path, &metadata(), &[f]).unwrap();
    let err = Recording::open(&path)
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap_err();
    assert!(
        matches!(err, RecordError::BadFrame { index: 0, .. }),
        "{err}"
    );
}

#[test]
fn a_file_without_seeker_metadata_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foreign.mcap");
    hand_written(
        &path,
        &FrameSchema::of::<TrackFrame>(),
        TrackFrame::zeroed().as_bytes(),
        false,
    );
    assert!(matches!(
        Recording::open(&path).unwrap_err(),
        RecordError::MissingMetadata { .. }
    ));
}

/// A live recording killed at any byte gives back every message written whole before that byte,
/// and says it was cut short; a finished one reads as complete.
#[test]
fn a_live_recording_cut_at_any_byte_recovers_every_whole_message() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("live.mcap");
    let frames = track_frames(40);
    let mut w = RecordingWriter::create_live(&path, &metadata()).unwrap();
    // The file's length after each message: what a kill at that moment leaves.
    let mut ends = vec![std::fs::metadata(&path).unwrap().len() as usize];
    for f in &frames {
        w.write(f).unwrap();
        w.flush().unwrap();
        ends.push(std::fs::metadata(&path).unwrap().len() as usize);
    }
    w.finish().unwrap();
    let (rec, recovery) = Recording::recover(&path).unwrap();
    assert!(recovery.complete && recovery.stopped_by.is_none());
    assert_eq!(rec.frames::<TrackFrame>().unwrap(), frames);
    assert!(Recording::open(&path).is_ok());

    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    for len in (ends[0]..=*ends.last().unwrap()).step_by(37) {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        let whole = ends.iter().skip(1).filter(|&&e| e <= len).count();
        let (rec, recovery) = Recording::recover(&cut).unwrap();
        assert!(!recovery.complete, "cut at {len}");
        assert_eq!(recovery.messages, whole, "cut at {len}");
        let got = if whole == 0 {
            Vec::new()
        } else {
            rec.frames::<TrackFrame>().unwrap()
        };
        assert_eq!(got, frames[..whole], "cut at {len}");
        assert!(Recording::open(&cut).is_err(), "a strict open refuses it");
    }
}

#[test]
fn segments_are_numbered_beside_the_first() {
    use seeker_record::segment_path;
    let p = Path::new("out/run.mcap");
    assert_eq!(segment_path(p, 0), Path::new("out/run.mcap"));
    assert_eq!(segment_path(p, 2), Path::new("out/run.2.mcap"));
}
