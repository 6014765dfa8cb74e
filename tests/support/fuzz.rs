//! The fuzz targets' bodies, one per parser of outside input. `fuzz/` runs them under
//! libFuzzer (nightly, `fuzz/run.sh`); `tests/fuzz_corpus.rs` replays every corpus and
//! regression input through the same functions on stable, so a crash once found stays fixed.
//! Each returns normally on any input: an error is an answer, a panic is the bug.

use std::io::Read;
use std::path::Path;

use seeker_imports::detections as import;
use seeker_league::ssl_log;
use seeker_league::ssl_stream;

/// A target's body: any bytes in, an answer or an error out, never a panic.
pub type Target = fn(&[u8]);

/// The targets, by name (the corpus folders are named so).
pub const TARGETS: [(&str, Target); 9] = [
    ("ssl_log", ssl_log_plain),
    ("ssl_log_gz", ssl_log_gz),
    ("protobuf", protobuf),
    ("vision_feed", vision_feed),
    ("tracker_feed", tracker_feed),
    ("mcap", mcap),
    ("model", model),
    ("csv_import", csv_import),
    ("toml_config", toml_config),
];

/// A log: every camera frame read becomes one VisionFrame, numbered in order.
pub fn ssl_log_plain(data: &[u8]) {
    if let Ok(log) = ssl_stream::parse(data) {
        let (frames, _) = log.vision_frames();
        assert_eq!(frames.len(), log.frames.len());
        assert!(
            frames
                .iter()
                .enumerate()
                .all(|(k, f)| f.header.seq == k as u64)
        );
        let _ = log.summary();
    }
}

/// A gzipped log: whatever the decoder makes of the bytes goes to the reader.
pub fn ssl_log_gz(data: &[u8]) {
    let mut decoder = flate2::read::MultiGzDecoder::new(data);
    let mut plain = Vec::new();
    // Cap what a tiny input may inflate to.
    let _ = decoder.by_ref().take(1 << 22).read_to_end(&mut plain);
    let _ = ssl_stream::read(flate2::read::MultiGzDecoder::new(data).take(1 << 22));
    ssl_log_plain(&plain);
}

/// One `SSL_WrapperPacket`, as a UDP datagram would bring it: decoded alone, and as the one
/// record of a log, it must say the same.
pub fn protobuf(data: &[u8]) {
    let alone = ssl_log::decode_packet(data);
    let mut log = ssl_log::MAGIC.to_vec();
    log.extend_from_slice(&1i32.to_be_bytes());
    log.extend_from_slice(&0i64.to_be_bytes());
    log.extend_from_slice(&ssl_log::TYPE_VISION_2014.to_be_bytes());
    log.extend_from_slice(&(data.len() as i32).to_be_bytes());
    log.extend_from_slice(data);
    match (alone, ssl_stream::parse(&log)) {
        // Compared as printed: a detection without orientation holds NaN.
        (Ok(Some(frame)), Ok(parsed)) => {
            assert_eq!(format!("{:?}", parsed.frames), format!("{:?}", [frame]))
        }
        (Ok(None), Ok(parsed)) => assert!(parsed.frames.is_empty()),
        (Err(_), Err(_)) => {}
        (a, b) => panic!("alone {a:?}, in a log {:?}", b.map(|l| l.frames.len())),
    }
}

/// The datagrams of a feed target's input: each a 2-byte big-endian length and that many bytes
/// (the last takes what is left), as the corpus seeds are written.
fn datagrams(mut data: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    while data.len() >= 2 {
        let len = usize::from(u16::from_be_bytes([data[0], data[1]]));
        let end = (2 + len).min(data.len());
        out.push(&data[2..end]);
        data = &data[end..];
    }
    out
}

/// Live ssl-vision datagrams ([`datagrams`]), from two senders by turns. Each is one thing in
/// the feed's account, and every frame it lets go is a valid VisionFrame.
pub fn vision_feed(data: &[u8]) {
    use seeker_frames::Frame;
    let mut feed = seeker_league::live::VisionFeed::new(2, 0);
    let mut frames = 0;
    let datagrams = datagrams(data);
    for (k, datagram) in datagrams.iter().enumerate() {
        let from = Some(std::net::Ipv4Addr::new(10, 0, 0, (k % 2) as u8 + 1));
        if let Some(frame) = feed.take(datagram, false, from, k as u64) {
            assert!(frame.validate().is_ok());
            frames += 1;
        }
    }
    while let Some(frame) = feed.flush() {
        assert!(frame.validate().is_ok());
        frames += 1;
    }
    feed.finish(u64::MAX);
    let c = &feed.counts;
    assert_eq!(c.frames, frames);
    assert_eq!(c.datagrams, datagrams.len() as u64);
    assert!(c.refused() + c.frames + c.geometry >= c.datagrams);
}

/// Live tracker and referee datagrams ([`datagrams`]), through the tracker feed and the stage
/// that stands in for the EKF, and the referee's decoder: no panic, every TrackFrame valid.
pub fn tracker_feed(data: &[u8]) {
    use seeker_frames::Frame;
    let mut feed = seeker_league::live::TrackerFeed::new(None);
    let mut stage = seeker_frontend::TrackedFeedStage::new(seeker_tracker::Slots::team(0, 3));
    for (k, datagram) in datagrams(data).into_iter().enumerate() {
        if let Some(packet) = feed.take(datagram, false, k as u64) {
            let frame = stage.process(&packet, k as u64);
            if let Err(e) = frame.validate() {
                panic!("{e}: {packet:?}");
            }
        }
        let _ = seeker_league::messages::decode_referee(datagram);
    }
}

/// A recording: strict and recovering reads, and every frame type on what they take.
pub fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let strict = seeker_record::Recording::from_bytes(data, path);
    if let Ok((rec, recovery)) = seeker_record::Recording::recover_bytes(data, path) {
        if strict.is_ok() {
            assert!(
                recovery.complete,
                "a file the strict reader takes is complete"
            );
        }
        let _ = rec.frames::<seeker_frames::VisionFrame>();
        let _ = rec.frames::<seeker_frames::TrackFrame>();
        let _ = rec.frames::<seeker_frames::FeatureFrame>();
        let _ = rec.frames::<seeker_frames::LabelFrame>();
    }
}

/// A model file.
pub fn model(data: &[u8]) {
    if let Ok(model) = seeker_crf::file::from_bytes(data, "fuzz.model") {
        let _ = seeker_stages::ClassifierStage::new(&model, 0, seeker_frames::FrameRate::SIMULATOR);
    }
}

pub fn csv_import(data: &[u8]) {
    if let Ok(imported) = import::read_csv(data) {
        assert!(!imported.frames.is_empty());
        assert!(
            imported
                .frames
                .windows(2)
                .all(|w| w[0].t_frame <= w[1].t_frame)
        );
    }
}

/// The pipeline's TOML config, checked as the supervisor checks it.
pub fn toml_config(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(config) = seeker_supervise::config::parse(text, Path::new("fuzz.toml"))
    {
        let _ = seeker_supervise::RunPlan::new(
            config,
            seeker_supervise::Overrides::default(),
            std::path::PathBuf::from("/nonexistent/run"),
        );
    }
}
