//! The classifier's ledger: every label it publishes, appended to a file as raw bytes the
//! moment it leaves. The kernel keeps what a killed process wrote, so the ledger survives a
//! `kill -9` whole: a restarted classifier resumes its statistics from it, and the supervisor
//! builds the run's report from it however the run ended. A write cut short by a crash leaves a
//! partial record at the end, which is dropped on reading.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use seeker_frames::{Frame, LabelFrame};

#[derive(Debug, thiserror::Error)]
pub enum LedgerError {
    #[error("label ledger {path}: {source}")]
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

/// Reads every whole label in the ledger (none if it does not exist yet).
pub fn read(path: &Path) -> Result<Vec<LabelFrame>, LedgerError> {
    let io = |source| LedgerError::Io {
        path: path.to_owned(),
        source,
    };
    let mut bytes = Vec::new();
    match File::open(path) {
        Ok(mut f) => {
            f.read_to_end(&mut bytes).map_err(io)?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io(e)),
    }
    bytes
        .chunks_exact(RECORD)
        .enumerate()
        .map(|(index, chunk)| {
            let label: LabelFrame = bytemuck::pod_read_unaligned(chunk);
            label.validate().map_err(|source| LedgerError::BadLabel {
                path: path.to_owned(),
                index,
                source,
            })?;
            Ok(label)
        })
        .collect()
}

/// Appends labels to a ledger.
pub struct LedgerWriter {
    file: File,
    path: PathBuf,
}

impl LedgerWriter {
    /// Opens `path` for appending and returns the labels already in it. A partial record a
    /// crash left at the end is cut off first, so the next record starts on a boundary.
    pub fn resume(path: &Path) -> Result<(Self, Vec<LabelFrame>), LedgerError> {
        let io = |source| LedgerError::Io {
            path: path.to_owned(),
            source,
        };
        let labels = read(path)?;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        file.set_len((labels.len() * RECORD) as u64).map_err(io)?;
        Ok((
            Self {
                file,
                path: path.to_owned(),
            },
            labels,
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

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::Header;

    fn label(seq: u64) -> LabelFrame {
        let mut l: LabelFrame = bytemuck::Zeroable::zeroed();
        l.header = Header::new(seq, 1, 0);
        l
    }

    #[test]
    fn a_resumed_ledger_keeps_every_whole_label_and_drops_a_torn_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("labels.ledger");
        assert!(read(&path).unwrap().is_empty());
        let (mut w, old) = LedgerWriter::resume(&path).unwrap();
        assert!(old.is_empty());
        for seq in 0..5 {
            w.append(&label(seq)).unwrap();
        }
        drop(w);
        // A crash in the middle of the sixth write.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&label(5).as_bytes()[..40]).unwrap();
        drop(f);
        let (mut w, old) = LedgerWriter::resume(&path).unwrap();
        assert_eq!(
            old.iter().map(|l| l.header.seq).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4]
        );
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
