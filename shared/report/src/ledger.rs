//! The classifier's ledger: every label it publishes, appended to a file as raw bytes the
//! moment it leaves. The kernel keeps what a killed process wrote, so the ledger survives a
//! `kill -9` whole: a restarted classifier resumes its statistics from it, and the supervisor
//! builds the run's report from it however the run ended. A write cut short by a crash leaves a
//! partial record at the end, which is dropped on reading.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};

use std::path::{Path, PathBuf};

use seeker_frames::{Frame, LabelFrame, Stage};

#[derive(Debug, thiserror::Error)]
pub enum LedgerError {
    #[error("ledger {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("label ledger {path}: record {index}: {source}")]
    BadLabel {
        path: PathBuf,
        index: usize,
        source: seeker_frames::FrameError,
    },
}

const RECORD: usize = std::mem::size_of::<LabelFrame>();

/// Calls `f` with every whole record of type `T` in the file at `path`, in order, and its
/// index, reading it as a stream (a long run's ledger never sits in memory). A record a crash
/// left partial at the end is not one. Returns how many there were; none if the file does not
/// exist yet.
fn for_each_record<T: bytemuck::Pod>(
    path: &Path,
    mut f: impl FnMut(usize, T) -> Result<(), LedgerError>,
) -> Result<usize, LedgerError> {
    let io = |source| LedgerError::Io {
        path: path.to_owned(),
        source,
    };
    let file = match File::open(path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(io(e)),
    };
    let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
    let mut record = vec![0u8; std::mem::size_of::<T>()];
    let mut index = 0;
    loop {
        match reader.read_exact(&mut record) {
            Ok(()) => {}
            // The end, or a record a crash left partial.
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(index),
            Err(e) => return Err(io(e)),
        }
        f(index, bytemuck::pod_read_unaligned(&record))?;
        index += 1;
    }
}

/// Calls `f` with every whole label in the ledger, in order; returns how many there were
/// (none if the ledger does not exist yet).
pub fn for_each(path: &Path, mut f: impl FnMut(&LabelFrame)) -> Result<usize, LedgerError> {
    for_each_record(path, |index, label: LabelFrame| {
        label.validate().map_err(|source| LedgerError::BadLabel {
            path: path.to_owned(),
            index,
            source,
        })?;
        f(&label);
        Ok(())
    })
}

/// Reads every whole label in the ledger (none if it does not exist yet).
pub fn read(path: &Path) -> Result<Vec<LabelFrame>, LedgerError> {
    let mut labels = Vec::new();
    for_each(path, |l| labels.push(*l))?;
    Ok(labels)
}

/// Appends labels to a ledger.
pub struct LedgerWriter {
    file: File,
    path: PathBuf,
}

impl LedgerWriter {
    /// Opens `path` for appending, after handing every label already in it to `earlier`. A
    /// partial record a crash left at the end is cut off first, so the next record starts on
    /// a boundary. Returns the writer and how many labels were there.
    pub fn resume(
        path: &Path,
        earlier: impl FnMut(&LabelFrame),
    ) -> Result<(Self, usize), LedgerError> {
        let io = |source| LedgerError::Io {
            path: path.to_owned(),
            source,
        };
        let count = for_each(path, earlier)?;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        file.set_len((count * RECORD) as u64).map_err(io)?;
        Ok((
            Self {
                file,
                path: path.to_owned(),
            },
            count,
        ))
    }

    /// One write(2) per label: it is in the kernel's hands when this returns.
    pub fn append(&mut self, label: &LabelFrame) -> Result<(), LedgerError> {
        self.file
            .write_all(label.as_bytes())
            .map_err(|source| LedgerError::Io {
                path: self.path.clone(),
                source,
            })
    }
}

/// One frame a forwarding bridge handed to the network, with the times host A's services
/// published it (CLOCK_MONOTONIC ns), so the supervisor of a host that labels nothing can
/// still tell what each crash there cost.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Forwarded {
    pub seq: u64,
    pub source_ns: u64,
    pub tracker_ns: u64,
    pub sent_ns: u64,
}

impl Forwarded {
    /// `frame`, handed to the network at `sent_ns`.
    pub fn of<F: Frame>(frame: &F, sent_ns: u64) -> Self {
        let published = |stage: Stage| frame.stamps().published_ns[stage as usize];
        Self {
            seq: frame.header().seq,
            source_ns: published(Stage::Source),
            tracker_ns: published(Stage::Tracker),
            sent_ns,
        }
    }
}

const FORWARDED: usize = std::mem::size_of::<Forwarded>();

/// A forwarding bridge's ledger: every frame it handed to the network, appended the moment it
/// is handed over. As with the labels, the kernel keeps what a killed bridge wrote, so the
/// frames a host forwarded are counted exactly across restarts.
pub struct ForwardLedger {
    file: File,
    path: PathBuf,
}

impl ForwardLedger {
    /// Opens `path` for appending (a restarted bridge continues its predecessor's), cutting off
    /// a partial record a crash left at the end.
    pub fn resume(path: &Path) -> Result<Self, LedgerError> {
        let io = |source| LedgerError::Io {
            path: path.to_owned(),
            source,
        };
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        let record = FORWARDED as u64;
        let whole = file.metadata().map_err(io)?.len() / record * record;
        file.set_len(whole).map_err(io)?;
        Ok(Self {
            file,
            path: path.to_owned(),
        })
    }

    /// One write(2) per frame.
    pub fn append(&mut self, frame: &Forwarded) -> Result<(), LedgerError> {
        self.file
            .write_all(bytemuck::bytes_of(frame))
            .map_err(|source| LedgerError::Io {
                path: self.path.clone(),
                source,
            })
    }
}

/// Calls `f` with every whole record of a [`ForwardLedger`], in order; returns how many
/// there were (none if it does not exist yet).
pub fn for_each_forwarded(path: &Path, mut f: impl FnMut(&Forwarded)) -> Result<u64, LedgerError> {
    for_each_record(path, |_, frame: Forwarded| {
        f(&frame);
        Ok(())
    })
    .map(|n| n as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::Header;

    fn label(seq: u64) -> LabelFrame {
        let mut l: LabelFrame = bytemuck::Zeroable::zeroed();
        l.header = Header::new(seq, 1, 0);
        l.num_labels = 3;
        l
    }

    #[test]
    fn a_resumed_forward_ledger_keeps_every_whole_record_and_drops_a_torn_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("forwarded.ledger");
        let read = |path: &Path| {
            let mut seqs = Vec::new();
            let n = for_each_forwarded(path, |f| seqs.push(f.seq)).unwrap();
            assert_eq!(n as usize, seqs.len());
            seqs
        };
        assert!(read(&path).is_empty());
        let frame = |seq| Forwarded {
            seq,
            source_ns: 10 * seq,
            tracker_ns: 10 * seq + 1,
            sent_ns: 10 * seq + 2,
        };
        let mut first = ForwardLedger::resume(&path).unwrap();
        for seq in 0..5 {
            first.append(&frame(seq)).unwrap();
        }
        drop(first);
        // A crash mid-write leaves 3 bytes of a sixth record.
        std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap()
            .write_all(&[1, 2, 3])
            .unwrap();
        assert_eq!(read(&path), [0, 1, 2, 3, 4]);
        let mut second = ForwardLedger::resume(&path).unwrap();
        second.append(&frame(7)).unwrap();
        assert_eq!(read(&path), [0, 1, 2, 3, 4, 7]);
        let mut last = None;
        for_each_forwarded(&path, |f| last = Some(*f)).unwrap();
        assert_eq!(last, Some(frame(7)));
    }

    #[test]
    fn a_resumed_ledger_keeps_every_whole_label_and_drops_a_torn_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("labels.ledger");
        assert!(read(&path).unwrap().is_empty());
        let (mut w, old) = LedgerWriter::resume(&path, |_| {}).unwrap();
        assert_eq!(old, 0);
        for seq in 0..5 {
            w.append(&label(seq)).unwrap();
        }
        drop(w);
        // A crash in the middle of the sixth write.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&label(5).as_bytes()[..40]).unwrap();
        drop(f);
        let mut old = Vec::new();
        let (mut w, n) = LedgerWriter::resume(&path, |l| old.push(l.header.seq)).unwrap();
        assert_eq!((n, old), (5, vec![0, 1, 2, 3, 4]));
        w.append(&label(9)).unwrap();
        let all = read(&path).unwrap();
        assert_eq!(all.len(), 6);
        assert_eq!(all[5].header.seq, 9);
    }

    #[test]
    fn a_corrupt_label_is_an_error_naming_its_record() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("labels.ledger");
        let mut bad = label(0);
        bad.label = 7;
        std::fs::write(&path, [label(0).as_bytes(), bad.as_bytes()].concat()).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("record 1"), "{e}");
    }
}
