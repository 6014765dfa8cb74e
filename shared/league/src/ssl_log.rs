//! The RoboCup Small Size League's `SSL_LOG_FILE` format: a real match's ssl-vision output.
//!
//! Layout (all integers big-endian): the ASCII magic `SSL_LOG_FILE`, an int32 version (1), then
//! records to the end of the file, each an int64 receive time (ns), an int32 message type, an
//! int32 size and `size` bytes of protobuf. Types 2 (vision 2010) and 4 (vision 2014) both hold
//! an `SSL_WrapperPacket` and repeat the same camera frames: we keep the first record of each
//! (camera id, frame number).

use prost::Message;

use crate::messages::{self as league, CameraFrame, Channel, Datagram, DecodeError, legacy, proto};

pub const MAGIC: &[u8; 12] = b"SSL_LOG_FILE";
pub const SUPPORTED_VERSION: i32 = 1;
pub const TYPE_VISION_2010: i32 = 2;
pub const TYPE_REFEREE_2013: i32 = 3;
pub const TYPE_VISION_2014: i32 = 4;
pub const TYPE_TRACKER_2020: i32 = 5;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SslLogError {
    #[error("not an SSL_LOG_FILE: expected the magic \"SSL_LOG_FILE\" at byte 0, found {found:?}")]
    BadMagic { found: String },
    #[error("SSL_LOG_FILE version {found} is not supported (expected {SUPPORTED_VERSION})")]
    UnsupportedVersion { found: i32 },
    #[error("SSL_LOG_FILE header is cut short: {len} bytes, expected at least 16")]
    ShortHeader { len: usize },
    #[error(
        "record {index} at byte {offset}: header needs 16 bytes but only {remaining} remain (file truncated?)"
    )]
    RecordHeaderPastEof {
        index: usize,
        offset: usize,
        remaining: usize,
    },
    #[error(
        "record {index} at byte {offset}: size {size} runs past the end of the file ({remaining} bytes remain; file truncated?)"
    )]
    RecordPastEof {
        index: usize,
        offset: usize,
        size: i64,
        remaining: usize,
    },
    #[error(
        "record {index} at byte {offset}: size {size} is not a record size (expected 0 to {MAX_RECORD_BYTES} bytes)"
    )]
    BadRecordSize {
        index: usize,
        offset: usize,
        size: i32,
    },
    #[error("cannot open {path}: {detail}")]
    Open { path: String, detail: String },
    #[error("record {index} at byte {offset}: cannot read: {detail}")]
    Io {
        index: usize,
        offset: usize,
        detail: String,
    },
    #[error("record {index} at byte {offset} (type {message_type}): bad protobuf: {source}")]
    Protobuf {
        index: usize,
        offset: usize,
        message_type: i32,
        source: DecodeError,
    },
}

/// One record of a log: where it starts, its type, receive time and protobuf body.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub index: usize,
    pub offset: usize,
    pub message_type: i32,
    pub receive_ns: i64,
    pub body: Vec<u8>,
}

/// Reads a log's records one at a time from any byte stream (a file, a gzip decoder), holding
/// only the current record: a 1 GB match log needs no more memory than its largest record.
pub struct Records<R: std::io::Read> {
    reader: R,
    offset: usize,
    index: usize,
    done: bool,
}

/// No record of a real log comes near this; a larger size is a corrupt header.
/// The field of a real match log whose geometry says nothing (a full-size SSL field).
pub const DEFAULT_FIELD_MM: (f64, f64) = (12_040.0, 9_020.0);

pub const MAX_RECORD_BYTES: i32 = 16 << 20;

impl<R: std::io::Read> Records<R> {
    /// Checks the file header (magic and version) and positions at the first record.
    pub fn new(mut reader: R) -> Result<Self, SslLogError> {
        let mut head = [0u8; 16];
        let n = read_up_to(&mut reader, &mut head).map_err(io_error(0, 0))?;
        let magic_len = n.min(MAGIC.len());
        if head[..magic_len] != MAGIC[..magic_len] {
            return Err(bad_magic(&head[..n]));
        }
        if n < 16 {
            return Err(SslLogError::ShortHeader { len: n });
        }
        let version = i32::from_be_bytes(head[12..16].try_into().expect("4 bytes"));
        if version != SUPPORTED_VERSION {
            return Err(SslLogError::UnsupportedVersion { found: version });
        }
        Ok(Self {
            reader,
            offset: 16,
            index: 0,
            done: false,
        })
    }

    fn read_record(&mut self) -> Result<Option<Record>, SslLogError> {
        let (index, offset) = (self.index, self.offset);
        let mut head = [0u8; 16];
        let n = read_up_to(&mut self.reader, &mut head).map_err(io_error(index, offset))?;
        if n == 0 {
            return Ok(None);
        }
        if n < 16 {
            return Err(SslLogError::RecordHeaderPastEof {
                index,
                offset,
                remaining: n,
            });
        }
        let receive_ns = i64::from_be_bytes(head[0..8].try_into().expect("8"));
        let message_type = i32::from_be_bytes(head[8..12].try_into().expect("4"));
        let size = i32::from_be_bytes(head[12..16].try_into().expect("4"));
        if !(0..=MAX_RECORD_BYTES).contains(&size) {
            return Err(SslLogError::BadRecordSize {
                index,
                offset,
                size,
            });
        }
        let mut body = vec![0u8; size as usize];
        let got = read_up_to(&mut self.reader, &mut body).map_err(io_error(index, offset))?;
        if got < body.len() {
            return Err(SslLogError::RecordPastEof {
                index,
                offset,
                size: size as i64,
                remaining: got,
            });
        }
        self.offset += 16 + body.len();
        self.index += 1;
        Ok(Some(Record {
            index,
            offset,
            message_type,
            receive_ns,
            body,
        }))
    }
}

impl<R: std::io::Read> Iterator for Records<R> {
    type Item = Result<Record, SslLogError>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let next = self.read_record().transpose();
        if !matches!(next, Some(Ok(_))) {
            self.done = true;
        }
        next
    }
}

/// Fills `buf` as far as the stream goes; fewer bytes only at its end.
fn read_up_to(reader: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match reader.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn io_error(index: usize, offset: usize) -> impl FnOnce(std::io::Error) -> SslLogError {
    move |e| SslLogError::Io {
        index,
        offset,
        detail: e.to_string(),
    }
}

/// Decodes one `SSL_WrapperPacket` (what ssl-vision sends in one UDP datagram, and what a
/// log's vision record holds): its detection frame, if it has one.
pub fn decode_packet(body: &[u8]) -> Result<Option<CameraFrame>, SslLogError> {
    let ctx = RecordContext {
        index: 0,
        offset: 0,
        message_type: TYPE_VISION_2014,
    };
    Ok(decode_wrapper(body, 0, &ctx, &mut 0)?.detection)
}

/// What starts every gzip stream.
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Opens a log file (or any file: the imports' CSV too), plain or gzipped (told by its first
/// bytes, not its name), as a buffered stream of its bytes.
pub fn open(path: &std::path::Path) -> std::io::Result<Box<dyn std::io::Read + Send>> {
    use std::io::BufRead;
    let mut file = std::io::BufReader::with_capacity(1 << 16, std::fs::File::open(path)?);
    let gzipped = file.fill_buf()?.starts_with(&GZIP_MAGIC);
    Ok(if gzipped {
        Box::new(std::io::BufReader::with_capacity(
            1 << 16,
            flate2::bufread::MultiGzDecoder::new(file),
        ))
    } else {
        Box::new(file)
    })
}

/// Whether a file is an SSL log (plain or gzipped): its bytes start with the log's magic.
pub fn is_ssl_log(path: &std::path::Path) -> std::io::Result<bool> {
    let mut head = [0u8; 12];
    let n = read_up_to(&mut open(path)?, &mut head)?;
    Ok(head[..n] == MAGIC[..])
}

/// The field size of the first geometry message, reading no further than it (the supervisor
/// tunes the tracker with it before the replay reads the whole log).
pub fn field_size(reader: impl std::io::Read) -> Result<Option<(f64, f64)>, SslLogError> {
    let mut without_id = 0;
    for record in Records::new(reader)? {
        if let Some(size) =
            decode_vision_record(&record?, &mut without_id)?.and_then(|w| w.field_size)
        {
            return Ok(Some(size));
        }
    }
    Ok(None)
}

/// A vision record's wrapper packet; `None` for the other message types.
pub(crate) fn decode_vision_record(
    record: &Record,
    without_id: &mut usize,
) -> Result<Option<Wrapper>, SslLogError> {
    if record.message_type != TYPE_VISION_2010 && record.message_type != TYPE_VISION_2014 {
        return Ok(None);
    }
    let ctx = RecordContext {
        index: record.index,
        offset: record.offset,
        message_type: record.message_type,
    };
    decode_wrapper(&record.body, record.receive_ns, &ctx, without_id).map(Some)
}

fn bad_magic(bytes: &[u8]) -> SslLogError {
    let head = &bytes[..bytes.len().min(12)];
    SslLogError::BadMagic {
        found: head.escape_ascii().to_string(),
    }
}

struct RecordContext {
    index: usize,
    offset: usize,
    message_type: i32,
}

pub(crate) struct Wrapper {
    pub(crate) detection: Option<CameraFrame>,
    pub(crate) field_size: Option<(f64, f64)>,
}

/// `SSL_WrapperPacket`, by the league's own message definitions ([`league`]).
fn decode_wrapper(
    body: &[u8],
    receive_ns: i64,
    ctx: &RecordContext,
    without_id: &mut usize,
) -> Result<Wrapper, SslLogError> {
    let wrapper = if ctx.message_type == TYPE_VISION_2010 {
        league::Wrapper::Legacy
    } else {
        league::Wrapper::Current
    };
    let packet = league::decode_vision(body, wrapper, receive_ns).map_err(|source| {
        SslLogError::Protobuf {
            index: ctx.index,
            offset: ctx.offset,
            message_type: ctx.message_type,
            source,
        }
    })?;
    *without_id += packet.detections_without_id;
    Ok(Wrapper {
        detection: packet.detection,
        field_size: packet.field_size_mm,
    })
}

/// What a log's record is on the network, as the league's log player sends it: a vision-2014
/// record as it is; a legacy vision record only in a log without 2014 records (ssl-vision sends
/// one current wrapper per camera frame; a log holds the legacy copy beside it), re-encoded as
/// the current wrapper; tracker and referee records as they are. `None`: not sent.
pub fn datagram(
    record: &Record,
    log_has_current: bool,
) -> Result<Option<Datagram<'_>>, DecodeError> {
    use std::borrow::Cow;
    Ok(match record.message_type {
        TYPE_VISION_2014 => Some((Channel::Vision, Cow::Borrowed(&record.body[..]))),
        TYPE_VISION_2010 if !log_has_current => {
            let old = legacy::wrapper::SslWrapperPacket::decode(&record.body[..])?;
            let current = proto::SslWrapperPacket {
                detection: old.detection,
                geometry: old.geometry.map(|g| proto::SslGeometryData {
                    field: proto::SslGeometryFieldSize {
                        field_length: g.field.field_length,
                        field_width: g.field.field_width,
                        goal_width: g.field.goal_width,
                        goal_depth: g.field.goal_depth,
                        boundary_width: g.field.boundary_width,
                        ..Default::default()
                    },
                    calib: g.calib,
                    models: None,
                }),
                source: None,
            };
            Some((Channel::Vision, Cow::Owned(current.encode_to_vec())))
        }
        TYPE_TRACKER_2020 => Some((Channel::Tracker, Cow::Borrowed(&record.body[..]))),
        TYPE_REFEREE_2013 => Some((Channel::Referee, Cow::Borrowed(&record.body[..]))),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ssl_stream::{parse, read};
    use seeker_frames::{MAX_DETECTIONS, TEAM_BLUE, TEAM_YELLOW};
    use std::io::Write;

    fn robot(id: u32, x: f32) -> proto::SslDetectionRobot {
        proto::SslDetectionRobot {
            confidence: 0.9,
            robot_id: Some(id),
            x,
            y: -20.0,
            orientation: Some(0.5),
            pixel_x: 1.0,
            pixel_y: 1.0,
            height: None,
        }
    }

    fn detection(
        camera: u32,
        frame: u32,
        t: f64,
        blue: &[proto::SslDetectionRobot],
    ) -> proto::SslDetectionFrame {
        proto::SslDetectionFrame {
            frame_number: frame,
            t_capture: t,
            t_sent: t + 0.01,
            camera_id: camera,
            robots_blue: blue.to_vec(),
            ..Default::default()
        }
    }

    fn wrapper(camera: u32, frame: u32, t: f64, blue: &[proto::SslDetectionRobot]) -> Vec<u8> {
        proto::SslWrapperPacket {
            detection: Some(detection(camera, frame, t, blue)),
            ..Default::default()
        }
        .encode_to_vec()
    }

    pub(crate) fn log_file(records: &[(i32, Vec<u8>)]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&1i32.to_be_bytes());
        for (i, (ty, body)) in records.iter().enumerate() {
            out.extend_from_slice(&(i as i64 * 1000).to_be_bytes());
            out.extend_from_slice(&ty.to_be_bytes());
            out.extend_from_slice(&(body.len() as i32).to_be_bytes());
            out.extend_from_slice(body);
        }
        out
    }

    #[test]
    fn reads_frames_and_drops_the_type_2_repeat_of_a_type_4_frame() {
        let a = wrapper(0, 10, 100.0, &[robot(1, 5.0), robot(2, 6.0)]);
        let b = wrapper(1, 20, 100.005, &[robot(1, 7.0)]);
        let bytes = log_file(&[
            (TYPE_VISION_2010, a.clone()),
            (TYPE_VISION_2014, a),
            (TYPE_REFEREE_2013, vec![1, 2, 3]),
            (TYPE_VISION_2014, b),
        ]);
        let log = parse(&bytes).unwrap();
        assert_eq!(log.frames.len(), 2);
        assert_eq!(log.duplicates, 1);
        assert_eq!(log.records_by_type[&TYPE_VISION_2014], 2);
        assert_eq!(log.frames[0].robots[1].x, 6.0);
        assert_eq!(log.frames[0].robots[0].team, TEAM_BLUE);
        let (vf, stats) = log.vision_frames();
        assert_eq!(stats.detections_dropped, 0);
        assert_eq!(vf.len(), 2);
        assert_eq!(vf[1].header.seq, 1);
        assert_eq!(vf[1].header.t_capture_ns, 5_000_000);
        assert_eq!(vf[1].cameras()[0].camera_id, 1);
        assert_eq!(vf[0].cameras()[0].robots().len(), 2);
        assert_eq!(vf[0].header.truth_label, seeker_frames::LABEL_UNKNOWN);
    }

    #[test]
    fn bad_magic_is_named() {
        let err = parse(b"NOT_A_LOG_FILE_AT_ALL").unwrap_err();
        assert!(matches!(err, SslLogError::BadMagic { .. }));
        assert!(err.to_string().contains("NOT_A_LOG_FI"), "{err}");
    }

    #[test]
    fn wrong_version_is_named() {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&7i32.to_be_bytes());
        assert_eq!(
            parse(&bytes).unwrap_err(),
            SslLogError::UnsupportedVersion { found: 7 }
        );
    }

    #[test]
    fn a_record_running_past_eof_is_an_error_with_its_offset() {
        let mut bytes = log_file(&[(TYPE_VISION_2014, wrapper(0, 1, 1.0, &[robot(3, 1.0)]))]);
        bytes.truncate(bytes.len() - 5);
        match parse(&bytes).unwrap_err() {
            SslLogError::RecordPastEof { index, offset, .. } => {
                assert_eq!(index, 0);
                assert_eq!(offset, 16);
            }
            other => panic!("expected RecordPastEof, got {other}"),
        }
        let mut bytes = log_file(&[(TYPE_REFEREE_2013, vec![0; 4])]);
        bytes.extend_from_slice(&[0; 7]);
        assert!(matches!(
            parse(&bytes).unwrap_err(),
            SslLogError::RecordHeaderPastEof { index: 1, .. }
        ));
    }

    #[test]
    fn a_negative_size_is_an_error() {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&1i32.to_be_bytes());
        bytes.extend_from_slice(&0i64.to_be_bytes());
        bytes.extend_from_slice(&4i32.to_be_bytes());
        bytes.extend_from_slice(&(-3i32).to_be_bytes());
        assert!(matches!(
            parse(&bytes).unwrap_err(),
            SslLogError::BadRecordSize { size: -3, .. }
        ));
        // A size no record has is refused before anything is allocated for it.
        let n = bytes.len();
        bytes[n - 4..].copy_from_slice(&i32::MAX.to_be_bytes());
        assert!(matches!(
            parse(&bytes).unwrap_err(),
            SslLogError::BadRecordSize { .. }
        ));
    }

    #[test]
    fn a_gzipped_log_reads_as_the_plain_one() {
        let bytes = log_file(&[(TYPE_VISION_2014, wrapper(0, 1, 1.0, &[robot(3, 1.0)]))]);
        let dir = tempfile::tempdir().unwrap();
        let (plain, gz) = (dir.path().join("a.log"), dir.path().join("a.log.gz"));
        std::fs::write(&plain, &bytes).unwrap();
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(&bytes).unwrap();
        std::fs::write(&gz, enc.finish().unwrap()).unwrap();
        for p in [&plain, &gz] {
            assert!(is_ssl_log(p).unwrap());
            let log = read(open(p).unwrap()).unwrap();
            assert_eq!(log.frames.len(), 1, "{}", p.display());
        }
        let mut cut = std::fs::read(&gz).unwrap();
        cut.truncate(cut.len() / 2);
        std::fs::write(&gz, cut).unwrap();
        let e = read(open(&gz).unwrap()).unwrap_err().to_string();
        assert!(e.contains("record 0"), "{e}");
    }

    #[test]
    fn the_field_size_is_read_without_reading_past_its_record() {
        let geometry = proto::SslWrapperPacket {
            geometry: Some(proto::SslGeometryData {
                field: proto::SslGeometryFieldSize {
                    field_length: 4000,
                    field_width: 3500,
                    ..Default::default()
                },
                ..Default::default()
            }),
            ..Default::default()
        }
        .encode_to_vec();
        let mut bytes = log_file(&[
            (TYPE_REFEREE_2013, vec![0; 4]),
            (TYPE_VISION_2014, geometry),
        ]);
        // Garbage after the geometry: never read.
        bytes.extend_from_slice(&[0xff; 9]);
        assert_eq!(field_size(&bytes[..]).unwrap(), Some((4000.0, 3500.0)));
        assert!(parse(&bytes).is_err());
    }

    #[test]
    fn a_legacy_record_reads_its_own_geometry_numbering() {
        // The 2010 geometry puts line_width first: field 1 is not the length there.
        let legacy = crate::messages::legacy::wrapper::SslWrapperPacket {
            detection: Some(detection(0, 1, 1.0, &[robot(3, 1.0)])),
            geometry: Some(crate::messages::legacy::geometry::SslGeometryData {
                field: crate::messages::legacy::geometry::SslGeometryFieldSize {
                    line_width: 10,
                    field_length: 4000,
                    field_width: 3500,
                    ..Default::default()
                },
                calib: Vec::new(),
            }),
        }
        .encode_to_vec();
        let log = parse(&log_file(&[(TYPE_VISION_2010, legacy)])).unwrap();
        assert_eq!(log.field_size_mm, Some((4000.0, 3500.0)));
        assert_eq!(log.frames.len(), 1);
    }

    #[test]
    fn corrupt_protobuf_is_an_error_not_a_panic() {
        let bytes = log_file(&[(TYPE_VISION_2014, vec![0x0a, 0xff, 0xff, 0x03, 0x01])]);
        assert!(matches!(
            parse(&bytes).unwrap_err(),
            SslLogError::Protobuf { .. }
        ));
    }

    #[test]
    fn a_detection_without_an_id_is_counted_and_one_without_orientation_holds_nan() {
        let mut anonymous = robot(1, 5.0);
        anonymous.robot_id = None;
        let mut unturned = robot(2, 6.0);
        unturned.orientation = None;
        let log = parse(&log_file(&[(
            TYPE_VISION_2014,
            wrapper(0, 1, 1.0, &[anonymous, unturned]),
        )]))
        .unwrap();
        assert_eq!(log.detections_without_id, 1);
        assert_eq!(log.frames[0].robots.len(), 1);
        assert!(log.frames[0].robots[0].orientation.is_nan());
    }

    #[test]
    fn yellow_and_blue_robots_keep_their_teams() {
        let mut d = detection(3, 7, 2.0, &[robot(4, 1.0)]);
        d.robots_yellow = vec![robot(9, 2.0)];
        let body = proto::SslWrapperPacket {
            detection: Some(d),
            ..Default::default()
        }
        .encode_to_vec();
        let frame = decode_packet(&body).unwrap().unwrap();
        let teams: Vec<_> = frame.robots.iter().map(|r| (r.team, r.robot_id)).collect();
        assert_eq!(teams, [(TEAM_YELLOW, 9), (TEAM_BLUE, 4)]);
        assert_eq!((frame.camera_id, frame.frame_number), (3, 7));
    }

    #[test]
    fn crowded_frames_keep_the_most_confident_detections() {
        let crowd = MAX_DETECTIONS as u32 + 6;
        let robots: Vec<_> = (0..crowd).map(|i| robot(i % 16, i as f32)).collect();
        let log = parse(&log_file(&[(
            TYPE_VISION_2014,
            wrapper(0, 1, 1.0, &robots),
        )]))
        .unwrap();
        let (vf, stats) = log.vision_frames();
        assert_eq!(stats.detections_dropped, 6);
        assert_eq!(vf[0].cameras()[0].robots().len(), MAX_DETECTIONS);
    }
}
