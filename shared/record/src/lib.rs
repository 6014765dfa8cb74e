//! Recordings: MCAP files of Seeker frames.
//!
//! One channel per frame type (its [`Frame::TOPIC`]); each message is the frame's raw
//! little-endian bytes; each channel's schema names the frame type and carries its layout
//! version and size as JSON; a metadata record named [`METADATA_NAME`] holds the source, seed
//! and parameters. Readers check type, version and size before they trust a byte, and fail
//! with an error that names what was expected and what was found.
//!
//! ```
//! use seeker_frames::{Header, TrackFrame};
//! use seeker_record::{Metadata, Recording, write_frames};
//! let path = std::env::temp_dir().join(format!("seeker-doc-{}.mcap", std::process::id()));
//! let mut frames = vec![bytemuck::Zeroable::zeroed(); 3];
//! for (k, f) in frames.iter_mut().enumerate() {
//!     let f: &mut TrackFrame = f;
//!     f.header = Header::new(k as u64, 16_666_667 * k as u64, 0);
//! }
//! write_frames(&path, &Metadata::from([("source".into(), "doc".into())]), &frames)?;
//! let read: Vec<TrackFrame> = Recording::open(&path)?.frames()?;
//! assert_eq!(read.iter().map(|f| f.header.seq).collect::<Vec<_>>(), [0, 1, 2]);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), seeker_record::RecordError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use seeker_frames::{Frame, FrameError};

mod writer;
pub use writer::RecordingWriter;

/// The metadata record's name.
pub const METADATA_NAME: &str = "seeker";
/// Schema and message encoding of every Seeker channel.
pub const ENCODING: &str = "seeker-frame";
/// The schema encoding of the derived channels a Foxglove export adds beside the frames (JSON
/// messages for viewers): a reader of frames steps over them.
pub const VIEW_SCHEMA_ENCODING: &str = "jsonschema";
/// What every MCAP file starts with.
pub const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// A channel's schema data: what a reader checks before it casts a byte.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameSchema {
    pub type_name: String,
    pub layout_version: u32,
    pub size: usize,
    pub byte_order: String,
}

impl FrameSchema {
    pub fn of<F: Frame>() -> Self {
        Self {
            type_name: F::TYPE_NAME.to_string(),
            layout_version: F::LAYOUT_VERSION,
            size: std::mem::size_of::<F>(),
            byte_order: "little".to_string(),
        }
    }

    fn describe(&self) -> String {
        format!(
            "{} v{} ({} bytes)",
            self.type_name, self.layout_version, self.size
        )
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not an MCAP recording: expected the MCAP magic, found {found:?}")]
    NotMcap { path: PathBuf, found: String },
    #[error("{path}: corrupt or truncated MCAP recording: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("{path}: channel {topic:?} has schema {found:?}, which is not Seeker's: {detail}")]
    ForeignSchema {
        path: PathBuf,
        topic: String,
        found: String,
        detail: String,
    },
    #[error("{path}: no {expected} channel {topic:?} in the recording (it has: {found})")]
    MissingChannel {
        path: PathBuf,
        topic: &'static str,
        expected: String,
        found: String,
    },
    #[error("{path}: channel {topic:?} holds {found}, expected {expected}")]
    SchemaMismatch {
        path: PathBuf,
        topic: String,
        expected: String,
        found: String,
    },
    #[error("{path}: message {index} on {topic:?} is {found} bytes, expected {expected}")]
    MessageSize {
        path: PathBuf,
        topic: String,
        index: usize,
        expected: usize,
        found: usize,
    },
    #[error("{path}: message {index} on {topic:?}: {source}")]
    BadFrame {
        path: PathBuf,
        topic: String,
        index: usize,
        source: FrameError,
    },
    #[error("{path}: no {METADATA_NAME:?} metadata record: not a recording Seeker wrote")]
    MissingMetadata { path: PathBuf },
}

/// What a recording says about itself (its metadata record), key by key.
pub type Metadata = BTreeMap<String, String>;

/// A channel as found in a recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema: FrameSchema,
    pub messages: usize,
    pub first_log_time_ns: Option<u64>,
    pub last_log_time_ns: Option<u64>,
}

/// The longest record a reader takes: a message, or a whole chunk. mcap's chunk flattener
/// sets no limit, and reserves what a corrupt length inside a chunk claims before it reads (a
/// fuzzer found a 3 KB file claiming 2⁵⁶ bytes: the allocation aborts the process), so the
/// records are read here through its sans-io reader, which checks every length against this.
/// Seeker's own chunks are about 1 MiB.
pub const MAX_RECORD_BYTES: usize = 64 << 20;

/// Every record of an MCAP file, chunks decompressed (their CRCs checked), lengths limited.
fn records(
    bytes: &[u8],
    recovering: bool,
) -> impl Iterator<Item = Result<mcap::records::Record<'static>, mcap::McapError>> + '_ {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(recovering)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut rest = bytes;
    std::iter::from_fn(move || {
        loop {
            match reader.next_event()? {
                Ok(LinearReadEvent::ReadRequest(n)) => {
                    let n = n.min(rest.len());
                    reader.insert(n).copy_from_slice(&rest[..n]);
                    reader.notify_read(n);
                    rest = &rest[n..];
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    return Some(mcap::parse_record(opcode, data).map(|r| r.into_owned()));
                }
                Err(e) => return Some(Err(e)),
            }
        }
    })
}

/// What [`Recording::recover`] found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Recovery {
    /// The file ended as a finished recording does.
    pub complete: bool,
    /// Messages read back.
    pub messages: usize,
    /// Why reading stopped early, when it did.
    pub stopped_by: Option<String>,
}

/// The file the `n`th segment of a recording goes to: `rec.mcap`, then `rec.1.mcap`,
/// `rec.2.mcap`, … (a restarted recorder continues in the next one and never truncates).
pub fn segment_path(path: &Path, n: u32) -> PathBuf {
    if n == 0 {
        return path.to_owned();
    }
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = match path.extension() {
        Some(ext) => format!("{stem}.{n}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{n}"),
    };
    path.with_file_name(name)
}

/// A whole recording in memory, checked on the way in.
#[derive(Debug, Clone)]
pub struct Recording {
    pub path: PathBuf,
    pub metadata: Metadata,
    channels: Vec<ChannelInfo>,
    /// Each channel's messages, back to back (all messages of a channel have its schema's size).
    payloads: Vec<Vec<u8>>,
    /// Each channel's messages' log times, in order.
    log_times: Vec<Vec<u64>>,
}

impl Recording {
    /// Reads and checks `path`: MCAP framing and CRCs, Seeker schemas, message sizes.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, RecordError> {
        Self::read_bytes(bytes, path, false).map(|(rec, _)| rec)
    }

    /// Reads what a recording cut short by a crash still holds, as `mcap recover` does: every
    /// record up to the first one that is incomplete or fails its check. What it found beyond
    /// the framing (a foreign schema, a frame of the wrong size) is still an error.
    pub fn recover(path: &Path) -> Result<(Self, Recovery), RecordError> {
        let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::read_bytes(&bytes, path, true)
    }

    /// [`Recording::recover`] of bytes in memory.
    pub fn recover_bytes(bytes: &[u8], path: &Path) -> Result<(Self, Recovery), RecordError> {
        Self::read_bytes(bytes, path, true)
    }

    fn read_bytes(
        bytes: &[u8],
        path: &Path,
        recovering: bool,
    ) -> Result<(Self, Recovery), RecordError> {
        if !bytes.starts_with(MCAP_MAGIC) {
            let head = &bytes[..bytes.len().min(MCAP_MAGIC.len())];
            return Err(RecordError::NotMcap {
                path: path.to_owned(),
                found: head.escape_ascii().to_string(),
            });
        }
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_owned(),
            source,
        };
        let records = records(bytes, recovering);
        let mut recovery = Recovery {
            complete: true,
            messages: 0,
            stopped_by: None,
        };

        let mut schemas: BTreeMap<u16, FrameSchema> = BTreeMap::new();
        // A Foxglove export's JSON channels: not frames, stepped over.
        let mut view_schemas = std::collections::BTreeSet::new();
        let mut view_channels = std::collections::BTreeSet::new();
        // MCAP channel id → our index.
        let mut by_id: BTreeMap<u16, usize> = BTreeMap::new();
        let mut channels: Vec<ChannelInfo> = Vec::new();
        let mut payloads: Vec<Vec<u8>> = Vec::new();
        let mut log_times: Vec<Vec<u64>> = Vec::new();
        let mut metadata = None;
        for record in records {
            let record = match record {
                Ok(r) => r,
                Err(e) if recovering => {
                    recovery.complete = false;
                    recovery.stopped_by = Some(e.to_string());
                    break;
                }
                Err(e) => return Err(mcap_err(e)),
            };
            match record {
                mcap::records::Record::Schema { header, .. }
                    if header.encoding == VIEW_SCHEMA_ENCODING =>
                {
                    view_schemas.insert(header.id);
                }
                mcap::records::Record::Channel(ch) if view_schemas.contains(&ch.schema_id) => {
                    view_channels.insert(ch.id);
                }
                mcap::records::Record::Message { header, .. }
                    if view_channels.contains(&header.channel_id) => {}
                mcap::records::Record::Schema { header, data } => {
                    let parsed = parse_schema(&header.name, &header.encoding, &data);
                    match parsed {
                        Ok(schema) => {
                            schemas.insert(header.id, schema);
                        }
                        Err(detail) => {
                            return Err(RecordError::ForeignSchema {
                                path: path.to_owned(),
                                topic: String::new(),
                                found: header.name,
                                detail,
                            });
                        }
                    }
                }
                mcap::records::Record::Channel(ch) => {
                    if by_id.contains_key(&ch.id) {
                        continue; // the summary repeats channels
                    }
                    let Some(schema) = schemas.get(&ch.schema_id).cloned() else {
                        return Err(RecordError::ForeignSchema {
                            path: path.to_owned(),
                            topic: ch.topic,
                            found: format!("schema id {}", ch.schema_id),
                            detail: "the channel's schema is missing".to_string(),
                        });
                    };
                    by_id.insert(ch.id, channels.len());
                    channels.push(ChannelInfo {
                        topic: ch.topic,
                        schema,
                        messages: 0,
                        first_log_time_ns: None,
                        last_log_time_ns: None,
                    });
                    payloads.push(Vec::new());
                    log_times.push(Vec::new());
                }
                mcap::records::Record::Message { header, data } => {
                    let Some(&index) = by_id.get(&header.channel_id) else {
                        return Err(mcap_err(mcap::McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        )));
                    };
                    let info = &mut channels[index];
                    if data.len() != info.schema.size {
                        return Err(RecordError::MessageSize {
                            path: path.to_owned(),
                            topic: info.topic.clone(),
                            index: info.messages,
                            expected: info.schema.size,
                            found: data.len(),
                        });
                    }
                    info.messages += 1;
                    info.first_log_time_ns.get_or_insert(header.log_time);
                    info.last_log_time_ns = Some(header.log_time);
                    payloads[index].extend_from_slice(&data);
                    log_times[index].push(header.log_time);
                }
                mcap::records::Record::Metadata(m) if m.name == METADATA_NAME => {
                    metadata = Some(m.metadata);
                }
                // A cut-short file has no footer: nothing after the data section is needed.
                mcap::records::Record::Footer(_) if recovering => break,
                _ => {}
            }
        }
        if recovering && recovery.complete && !bytes.ends_with(MCAP_MAGIC) {
            recovery.complete = false;
            recovery.stopped_by = Some("the file ends without the MCAP footer".to_string());
        }
        recovery.messages = channels.iter().map(|c| c.messages).sum();
        let metadata = metadata.ok_or_else(|| RecordError::MissingMetadata {
            path: path.to_owned(),
        })?;
        Ok((
            Self {
                path: path.to_owned(),
                metadata,
                channels,
                payloads,
                log_times,
            },
            recovery,
        ))
    }

    pub fn channels(&self) -> &[ChannelInfo] {
        &self.channels
    }

    /// The log times of `F`'s messages, in the order of [`Recording::frames`] (none without
    /// its channel): when the live recorder received each, or the capture time where the
    /// recording was written offline.
    pub fn log_times<F: Frame>(&self) -> &[u64] {
        self.channels
            .iter()
            .position(|c| c.topic == F::TOPIC)
            .map_or(&[], |index| &self.log_times[index])
    }

    /// Whether the recording has a channel for `F`.
    pub fn has<F: Frame>(&self) -> bool {
        self.channels.iter().any(|c| c.topic == F::TOPIC)
    }

    /// Every frame of type `F`, after checking the channel's type, version and size and each
    /// frame's counts.
    pub fn frames<F: Frame>(&self) -> Result<Vec<F>, RecordError> {
        let Some(index) = self.channels.iter().position(|c| c.topic == F::TOPIC) else {
            let found = if self.channels.is_empty() {
                "no channels".to_string()
            } else {
                self.channels
                    .iter()
                    .map(|c| format!("{:?} ({})", c.topic, c.schema.type_name))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            return Err(RecordError::MissingChannel {
                path: self.path.clone(),
                topic: F::TOPIC,
                expected: FrameSchema::of::<F>().describe(),
                found,
            });
        };
        let info = &self.channels[index];
        let expected = FrameSchema::of::<F>();
        // Today's layout is cast; an older one the type still knows is read into today's.
        let read: fn(&[u8]) -> F = if info.schema == expected {
            bytemuck::pod_read_unaligned
        } else {
            let schema = &info.schema;
            match (schema.byte_order == expected.byte_order)
                .then(|| F::older_layout(&schema.type_name, schema.layout_version, schema.size))
                .flatten()
            {
                Some(read) => read,
                None => {
                    return Err(RecordError::SchemaMismatch {
                        path: self.path.clone(),
                        topic: info.topic.clone(),
                        expected: expected.describe(),
                        found: info.schema.describe(),
                    });
                }
            }
        };
        let size = info.schema.size;
        let mut out = Vec::with_capacity(info.messages);
        for (i, bytes) in self.payloads[index].chunks_exact(size).enumerate() {
            let frame: F = read(bytes);
            frame.validate().map_err(|source| RecordError::BadFrame {
                path: self.path.clone(),
                topic: info.topic.clone(),
                index: i,
                source,
            })?;
            out.push(frame);
        }
        Ok(out)
    }
}

fn parse_schema(name: &str, encoding: &str, data: &[u8]) -> Result<FrameSchema, String> {
    if encoding != ENCODING {
        return Err(format!("encoding {encoding:?}, expected {ENCODING:?}"));
    }
    let schema: FrameSchema =
        serde_json::from_slice(data).map_err(|e| format!("schema data is not Seeker's: {e}"))?;
    if schema.type_name != name {
        return Err(format!(
            "schema named {name:?} describes {:?}",
            schema.type_name
        ));
    }
    if schema.byte_order != "little" {
        return Err(format!(
            "byte order {:?}, expected \"little\"",
            schema.byte_order
        ));
    }
    Ok(schema)
}

/// Writes a whole recording of one frame type at once.
pub fn write_frames<F: Frame>(
    path: &Path,
    metadata: &Metadata,
    frames: &[F],
) -> Result<(), RecordError> {
    let mut w = RecordingWriter::create(path, metadata)?;
    for f in frames {
        w.write(f)?;
    }
    w.finish()
}
