//! Writing a recording: frames as MCAP messages, a channel per frame type, JSON channels beside
//! them, and live files that a killed recorder leaves readable.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use seeker_frames::Frame;

use crate::{ENCODING, FrameSchema, METADATA_NAME, Metadata, RecordError, VIEW_SCHEMA_ENCODING};

/// Writes frames to an MCAP file, a channel per frame type, as they come.
pub struct RecordingWriter<W: Write + Seek = BufWriter<File>> {
    writer: mcap::Writer<W>,
    channels: BTreeMap<&'static str, u16>,
    sequence: BTreeMap<u16, u32>,
    path: PathBuf,
}

impl RecordingWriter<BufWriter<File>> {
    /// Creates `path` (replacing it) and writes the metadata record first.
    pub fn create(path: &Path, metadata: &Metadata) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::new(BufWriter::new(file), path, metadata)
    }

    /// Creates `path` for a live recording that a crash must not take with it: messages go
    /// unchunked and uncompressed, so each is on its way to the file as soon as
    /// [`flush`](Self::flush) hands it to the kernel; a killed recorder loses none it flushed,
    /// and [`Recording::recover`] reads them all back.
    pub fn create_live(path: &Path, metadata: &Metadata) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        let options = mcap::WriteOptions::new()
            .use_chunks(false)
            .compression(None)
            .profile("seeker");
        let mut w = Self::with_options(BufWriter::new(file), path, metadata, options)?;
        w.flush()?;
        Ok(w)
    }
}

impl<W: Write + Seek> RecordingWriter<W> {
    pub fn new(sink: W, path: &Path, metadata: &Metadata) -> Result<Self, RecordError> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("seeker");
        Self::with_options(sink, path, metadata, options)
    }

    fn with_options(
        sink: W,
        path: &Path,
        metadata: &Metadata,
        options: mcap::WriteOptions,
    ) -> Result<Self, RecordError> {
        let mcap_err = |source| RecordError::Mcap {
            path: path.to_owned(),
            source,
        };
        let mut writer = options.create(sink).map_err(mcap_err)?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: METADATA_NAME.to_string(),
                metadata: metadata.clone(),
            })
            .map_err(mcap_err)?;
        Ok(Self {
            writer,
            channels: BTreeMap::new(),
            sequence: BTreeMap::new(),
            path: path.to_owned(),
        })
    }

    /// Hands everything written so far to the kernel (a chunked recording closes its chunk).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.writer.flush().map_err(|source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        })
    }

    fn channel<F: Frame>(&mut self) -> Result<u16, RecordError> {
        if let Some(&id) = self.channels.get(F::TOPIC) {
            return Ok(id);
        }
        let schema = serde_json::to_vec(&FrameSchema::of::<F>()).expect("schema serialises");
        let mcap_err = |source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        };
        let schema_id = self
            .writer
            .add_schema(F::TYPE_NAME, ENCODING, &schema)
            .map_err(mcap_err)?;
        let id = self
            .writer
            .add_channel(schema_id, F::TOPIC, ENCODING, &BTreeMap::new())
            .map_err(mcap_err)?;
        self.channels.insert(F::TOPIC, id);
        Ok(id)
    }

    /// Appends one frame to its type's channel; its log time is the header's capture time.
    pub fn write<F: Frame>(&mut self, frame: &F) -> Result<(), RecordError> {
        self.write_logged(frame, frame.header().t_capture_ns)
    }

    /// Appends one frame received at `log_time_ns` (MCAP's log time: when it was recorded; the
    /// live recorder's arrival stamp, on the clock of the frames' capture times). The publish
    /// time stays the capture time.
    pub fn write_logged<F: Frame>(
        &mut self,
        frame: &F,
        log_time_ns: u64,
    ) -> Result<(), RecordError> {
        let channel_id = self.channel::<F>()?;
        let sequence = self.sequence.entry(channel_id).or_insert(0);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: *sequence,
            log_time: log_time_ns,
            publish_time: frame.header().t_capture_ns,
        };
        *sequence = sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, frame.as_bytes())
            .map_err(|source| RecordError::Mcap {
                path: self.path.clone(),
                source,
            })
    }

    /// Adds a channel of JSON messages with a JSON schema (a view's, beside the frames), and
    /// returns its id for [`Self::write_json`].
    pub fn json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
    ) -> Result<u16, RecordError> {
        let mcap_err = |source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        };
        let schema_id = self
            .writer
            .add_schema(schema_name, VIEW_SCHEMA_ENCODING, schema.as_bytes())
            .map_err(mcap_err)?;
        self.writer
            .add_channel(schema_id, topic, "json", &BTreeMap::new())
            .map_err(mcap_err)
    }

    /// Appends one JSON message to a channel from [`Self::json_channel`].
    pub fn write_json(
        &mut self,
        channel_id: u16,
        log_time_ns: u64,
        payload: &[u8],
    ) -> Result<(), RecordError> {
        let sequence = self.sequence.entry(channel_id).or_insert(0);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: *sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        *sequence = sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, payload)
            .map_err(|source| RecordError::Mcap {
                path: self.path.clone(),
                source,
            })
    }

    /// Writes the summary and footer. A recording not finished is truncated and will not open.
    pub fn finish(mut self) -> Result<(), RecordError> {
        let path = self.path.clone();
        self.writer.finish().map_err(|source| RecordError::Mcap {
            path: path.clone(),
            source,
        })?;
        let mut sink = self.writer.into_inner();
        sink.flush()
            .map_err(|source| RecordError::Io { path, source })
    }
}
