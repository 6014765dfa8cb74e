//! The classifier's ledger: every label it publishes, stored as raw bytes into a shared mapping
//! of a file the moment before it leaves. The kernel keeps what a killed process stored in a
//! `MAP_SHARED` mapping, so the ledger survives a `kill -9` whole, and a store costs the label's
//! path no system call (a `write(2)` per label did). A restarted classifier resumes from it,
//! and the supervisor builds the run's report from it however the run ended.
//!
//! Each segment starts with the count of records committed, stored after the record it counts:
//! a kill between the two leaves a record that is not in the ledger and was never sent, never
//! a torn one. The next segment is made, sized and touched page by page by a helper thread
//! while the current one fills, so moving on costs the path nothing either.
//!
//! A ledger is a directory of segments (`00000000.seg`, `00000001.seg`, …) of a fixed number of
//! records each, so a long run's ledger stays bounded: the supervisor folds every closed
//! segment into the run's account as the run goes ([`fold_closed_labels`]) and deletes it. A
//! segment is closed once a later one holds a whole record: the writer moves on only from a
//! full segment, and the newest label (which a restart resumes after) is always still there.
//! What the ledger holds at any moment is the segment being written and, for at most one fold
//! interval, the one before it.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender};

use memmap2::MmapMut;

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
    #[error("ledger {dir}: expected only segments named like 00000000.seg, found {found:?}")]
    Stray { dir: PathBuf, found: String },
}

/// Records per segment unless told otherwise: 16,384 labels are 4.6 minutes at 60 Hz and
/// 6.2 MB, so a ledger never holds more than three segments, about 19 MB, however long the run
/// (the one being written, the next one made ready, and for at most a fold interval the one
/// before).
pub const SEGMENT_RECORDS: u64 = 16_384;

/// A segment's header: the count of records committed (a native-endian u64), padded to a cache
/// line. The records follow it.
const HEADER: usize = 64;

const PAGE: usize = 4096;

const SEGMENT_SUFFIX: &str = ".seg";

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> LedgerError + '_ {
    move |source| LedgerError::Io {
        path: path.to_owned(),
        source,
    }
}

fn segment_path(dir: &Path, index: u64) -> PathBuf {
    dir.join(format!("{index:08}{SEGMENT_SUFFIX}"))
}

/// The ledger's segments, oldest first (none if the directory does not exist yet).
fn segments(dir: &Path) -> Result<Vec<(u64, PathBuf)>, LedgerError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_error(dir)(e)),
    };
    let mut found = Vec::new();
    for entry in entries {
        let entry = entry.map_err(io_error(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let index = name
            .strip_suffix(SEGMENT_SUFFIX)
            .filter(|stem| stem.len() == 8)
            .and_then(|stem| stem.parse::<u64>().ok())
            .ok_or_else(|| LedgerError::Stray {
                dir: dir.to_owned(),
                found: name.clone(),
            })?;
        found.push((index, entry.path()));
    }
    found.sort_unstable();
    Ok(found)
}

/// The segment at `path`, opened and read past its header, and how many records of type `T`
/// it has committed; `None` if it is gone (folded) or too short to hold its header (a crash
/// while it was made).
fn open_segment<T>(path: &Path) -> Result<Option<(File, u64)>, LedgerError> {
    let io = io_error(path);
    let mut file = match File::open(path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(e)),
    };
    let len = file.metadata().map_err(&io)?.len();
    if len < HEADER as u64 {
        return Ok(None);
    }
    let mut header = [0u8; HEADER];
    file.read_exact(&mut header).map_err(&io)?;
    let count = u64::from_ne_bytes(header[..8].try_into().expect("8 bytes"));
    let capacity = (len - HEADER as u64) / size_of::<T>() as u64;
    Ok(Some((file, count.min(capacity))))
}

/// How many records the segment at `path` has committed (none if it is gone).
fn committed<T>(path: &Path) -> Result<u64, LedgerError> {
    Ok(open_segment::<T>(path)?.map_or(0, |(_, count)| count))
}

/// Where the segments still being written start: the newest segment with a record committed
/// (the next one, made ready and empty, after it). Every segment before it is closed.
fn first_open<T>(list: &[(u64, PathBuf)]) -> Result<usize, LedgerError> {
    for (i, (_, path)) in list.iter().enumerate().rev() {
        if committed::<T>(path)? > 0 {
            return Ok(i);
        }
    }
    Ok(0)
}

/// Calls `f` with every committed record of type `T` in the segment at `path`, in order, and
/// its index, reading it with `read(2)` as a stream (a segment never sits in memory). Returns
/// how many there were; none if the segment is gone (a supervisor folded it while a restarted
/// writer was reading).
fn for_each_in_segment<T: bytemuck::Pod>(
    path: &Path,
    f: &mut impl FnMut(&Path, usize, T) -> Result<(), LedgerError>,
) -> Result<u64, LedgerError> {
    let Some((file, count)) = open_segment::<T>(path)? else {
        return Ok(0);
    };
    let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
    let mut record = vec![0u8; size_of::<T>()];
    for index in 0..count as usize {
        reader.read_exact(&mut record).map_err(io_error(path))?;
        f(path, index, bytemuck::pod_read_unaligned(&record))?;
    }
    Ok(count)
}

/// Calls `f` with every whole record still in the ledger at `dir`, oldest first; returns how
/// many there were.
fn for_each_record<T: bytemuck::Pod>(
    dir: &Path,
    mut f: impl FnMut(&Path, usize, T) -> Result<(), LedgerError>,
) -> Result<u64, LedgerError> {
    let mut count = 0;
    for (_, path) in segments(dir)? {
        count += for_each_in_segment(&path, &mut f)?;
    }
    Ok(count)
}

/// What a fold took in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Folded {
    pub records: u64,
    pub segments: u64,
}

/// Hands every record of the ledger's closed segments to `f`, oldest first, and deletes each
/// segment once it has been read whole.
fn fold_closed<T: bytemuck::Pod>(
    dir: &Path,
    mut f: impl FnMut(&Path, usize, T) -> Result<(), LedgerError>,
) -> Result<Folded, LedgerError> {
    let list = segments(dir)?;
    let open = first_open::<T>(&list)?;
    let mut folded = Folded::default();
    for (_, path) in &list[..open] {
        folded.records += for_each_in_segment(path, &mut f)?;
        folded.segments += 1;
        std::fs::remove_file(path).map_err(io_error(path))?;
    }
    Ok(folded)
}

/// Hands the newest whole record in the ledger, if any, to `f`.
fn last_record<T: bytemuck::Pod>(
    dir: &Path,
    mut f: impl FnMut(&Path, usize, T) -> Result<(), LedgerError>,
) -> Result<bool, LedgerError> {
    let list = segments(dir)?;
    let Some((_, path)) = list.get(first_open::<T>(&list)?) else {
        return Ok(false);
    };
    let Some((mut file, records)) = open_segment::<T>(path)? else {
        return Ok(false);
    };
    if records == 0 {
        return Ok(false);
    }
    let mut record = vec![0u8; size_of::<T>()];
    let index = records - 1;
    file.seek(SeekFrom::Start(
        HEADER as u64 + index * size_of::<T>() as u64,
    ))
    .and_then(|_| file.read_exact(&mut record))
    .map_err(io_error(path))?;
    f(path, index as usize, bytemuck::pod_read_unaligned(&record))?;
    Ok(true)
}

/// Maps the segment at `path` for `capacity` records, making it (or growing one a crash left
/// short) first. A new segment's pages are touched, so that no store into it waits for the
/// file system to find it a page.
fn map_segment<T>(path: &Path, capacity: u64, new: bool) -> Result<MmapMut, LedgerError> {
    let io = io_error(path);
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(&io)?;
    let len = HEADER as u64 + capacity * size_of::<T>() as u64;
    if file.metadata().map_err(&io)?.len() < len {
        file.set_len(len).map_err(&io)?;
    }
    // SAFETY: the file is a segment of this writer's ledger, which no other process changes:
    // readers read it with read(2), and the supervisor deletes a segment only once it is closed
    // (a later one holds a record), and unlinking leaves the mapping valid.
    let mut map = unsafe { MmapMut::map_mut(&file) }.map_err(&io)?;
    if new {
        for page in (0..map.len()).step_by(PAGE) {
            // A store the compiler may not elide: it is what makes the kernel back the page.
            // SAFETY: `page` is within the mapping, which is all zeros, as a new file is.
            unsafe { std::ptr::write_volatile(map.as_mut_ptr().add(page), 0) };
        }
    }
    Ok(map)
}

/// Makes the segments a writer asks for, on a thread of its own under the normal scheduler (a
/// real-time writer's thread would otherwise lend it its priority).
struct SegmentMaker {
    ask: Option<Sender<(PathBuf, u64)>>,
    made: Receiver<Result<MmapMut, LedgerError>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SegmentMaker {
    fn start<T>() -> Self {
        let (ask, asked) = std::sync::mpsc::channel::<(PathBuf, u64)>();
        let (made, take) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("ledger-segments".into())
            .spawn(move || {
                let normal = libc::sched_param { sched_priority: 0 };
                // SAFETY: sched_setscheduler reads the parameter only; 0 is this thread.
                unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &normal) };
                for (path, capacity) in asked {
                    if made.send(map_segment::<T>(&path, capacity, true)).is_err() {
                        break;
                    }
                }
            })
            .expect("a thread for the ledger's segments");
        Self {
            ask: Some(ask),
            made: take,
            thread: Some(thread),
        }
    }

    /// Asks for segment `path` of `capacity` records.
    fn ask(&self, path: PathBuf, capacity: u64) {
        if let Some(ask) = &self.ask {
            // The thread lives as long as this.
            let _ = ask.send((path, capacity));
        }
    }

    /// The segment asked for, waiting for it if it is not made yet.
    fn take(&self, path: &Path) -> Result<MmapMut, LedgerError> {
        self.made.recv().map_err(|_| LedgerError::Io {
            path: path.to_owned(),
            source: std::io::Error::other("the thread making segments ended"),
        })?
    }
}

impl Drop for SegmentMaker {
    /// Waits for a segment being made: the ledger is whole when its writer is gone.
    fn drop(&mut self) {
        drop(self.ask.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Stores records of type `T` into a segmented ledger, moving on to the next segment when one
/// is full.
struct SegmentedWriter<T> {
    dir: PathBuf,
    per_segment: u64,
    segment: u64,
    map: MmapMut,
    capacity: u64,
    in_segment: u64,
    /// Whether the next segment has been asked for.
    asked: bool,
    maker: SegmentMaker,
    record: PhantomData<T>,
}

impl<T: bytemuck::Pod> SegmentedWriter<T> {
    /// Opens the ledger at `dir` (made if it does not exist) for appending, after handing every
    /// record still in it to `earlier`; it carries on in its newest segment. Returns the writer
    /// and how many records were there.
    fn resume(
        dir: &Path,
        per_segment: u64,
        mut earlier: impl FnMut(&Path, usize, T) -> Result<(), LedgerError>,
    ) -> Result<(Self, u64), LedgerError> {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        let list = segments(dir)?;
        let mut count = 0;
        for (_, path) in &list {
            count += for_each_in_segment(path, &mut earlier)?;
        }
        let per_segment = per_segment.max(1);
        let (segment, new) = list.last().map_or((0, true), |(index, _)| (*index, false));
        let path = segment_path(dir, segment);
        let in_segment = committed::<T>(&path)?;
        let map = map_segment::<T>(&path, per_segment.max(in_segment), new)?;
        let capacity = ((map.len() - HEADER) / size_of::<T>()) as u64;

        Ok((
            Self {
                dir: dir.to_owned(),
                per_segment,
                segment,
                map,
                capacity,
                in_segment,
                asked: false,
                maker: SegmentMaker::start::<T>(),
                record: PhantomData,
            },
            count,
        ))
    }

    /// One store into the mapping, then the count: the record is the kernel's when this
    /// returns, and no system call was made (but once a segment, to wake the helper).
    fn append(&mut self, record: &T) -> Result<(), LedgerError> {
        if !self.asked && self.in_segment >= self.capacity / 2 {
            let next = segment_path(&self.dir, self.segment + 1);
            self.maker.ask(next, self.per_segment);
            self.asked = true;
        }
        if self.in_segment >= self.capacity {
            let path = segment_path(&self.dir, self.segment + 1);
            self.map = self.maker.take(&path)?;
            self.segment += 1;
            self.capacity = ((self.map.len() - HEADER) / size_of::<T>()) as u64;
            (self.in_segment, self.asked) = (0, false);
        }
        let size = size_of::<T>();
        let at = HEADER + self.in_segment as usize * size;
        self.map[at..at + size].copy_from_slice(bytemuck::bytes_of(record));
        self.in_segment += 1;
        // SAFETY: the mapping starts on a page, so its first 8 bytes are an aligned u64, and
        // only this writer changes them while it lives.
        let count = unsafe { AtomicU64::from_ptr(self.map.as_mut_ptr().cast::<u64>()) };
        count.store(self.in_segment, Ordering::Release);
        Ok(())
    }
}

/// A label read back, checked as a frame from the bus would be.
fn checked(
    mut f: impl FnMut(&LabelFrame),
) -> impl FnMut(&Path, usize, LabelFrame) -> Result<(), LedgerError> {
    move |path, index, label| {
        label.validate().map_err(|source| LedgerError::BadLabel {
            path: path.to_owned(),
            index,
            source,
        })?;
        f(&label);
        Ok(())
    }
}

/// Calls `f` with every whole label still in the ledger, in order; returns how many there were
/// (none if the ledger does not exist yet).
pub fn for_each(dir: &Path, f: impl FnMut(&LabelFrame)) -> Result<usize, LedgerError> {
    for_each_record(dir, checked(f)).map(|n| n as usize)
}

/// Reads every whole label still in the ledger (none if it does not exist yet).
pub fn read(dir: &Path) -> Result<Vec<LabelFrame>, LedgerError> {
    let mut labels = Vec::new();
    for_each(dir, |l| labels.push(*l))?;
    Ok(labels)
}

/// Hands every label of the ledger's closed segments to `f`, in order, and deletes those
/// segments.
pub fn fold_closed_labels(dir: &Path, f: impl FnMut(&LabelFrame)) -> Result<Folded, LedgerError> {
    fold_closed(dir, checked(f))
}

/// The newest label in the ledger, if any.
pub fn last_label(dir: &Path) -> Result<Option<LabelFrame>, LedgerError> {
    let mut last = None;
    last_record(dir, checked(|l| last = Some(*l)))?;
    Ok(last)
}

/// Appends labels to a ledger.
pub struct LedgerWriter(SegmentedWriter<LabelFrame>);

impl LedgerWriter {
    /// Opens the ledger at `dir` for appending, `per_segment` labels to a segment, after handing
    /// every label still in it to `earlier` (under a supervisor, the labels of the segments it
    /// has not folded yet). Returns the writer and how many labels were there.
    pub fn resume(
        dir: &Path,
        per_segment: u64,
        earlier: impl FnMut(&LabelFrame),
    ) -> Result<(Self, usize), LedgerError> {
        let (writer, count) = SegmentedWriter::resume(dir, per_segment, checked(earlier))?;
        Ok((Self(writer), count as usize))
    }

    /// One store into the ledger's mapping: it is in the kernel's hands when this returns.
    pub fn append(&mut self, label: &LabelFrame) -> Result<(), LedgerError> {
        self.0.append(label)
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

/// A forwarding bridge's ledger: every frame it handed to the network, appended the moment it
/// is handed over. As with the labels, the kernel keeps what a killed bridge wrote, so the
/// frames a host forwarded are counted exactly across restarts.
pub struct ForwardLedger(SegmentedWriter<Forwarded>);

impl ForwardLedger {
    /// Opens the ledger at `dir` for appending, `per_segment` frames to a segment (a restarted
    /// bridge continues its predecessor's).
    pub fn resume(dir: &Path, per_segment: u64) -> Result<Self, LedgerError> {
        let (writer, _) = SegmentedWriter::resume(dir, per_segment, |_, _, _: Forwarded| Ok(()))?;
        Ok(Self(writer))
    }

    /// One store into the ledger's mapping.
    pub fn append(&mut self, frame: &Forwarded) -> Result<(), LedgerError> {
        self.0.append(frame)
    }
}

/// Calls `f` with every whole record still in a [`ForwardLedger`], in order; returns how many
/// there were (none if it does not exist yet).
pub fn for_each_forwarded(dir: &Path, mut f: impl FnMut(&Forwarded)) -> Result<u64, LedgerError> {
    for_each_record(dir, |_, _, frame: Forwarded| {
        f(&frame);
        Ok(())
    })
}

/// Hands every record of a [`ForwardLedger`]'s closed segments to `f`, in order, and deletes
/// those segments.
pub fn fold_closed_forwarded(
    dir: &Path,
    mut f: impl FnMut(&Forwarded),
) -> Result<Folded, LedgerError> {
    fold_closed(dir, |_, _, frame: Forwarded| {
        f(&frame);
        Ok(())
    })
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

    fn seqs(dir: &Path) -> Vec<u64> {
        read(dir).unwrap().iter().map(|l| l.header.seq).collect()
    }

    fn segment_names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// What a kill between a record's store and its count's leaves: bytes after the last
    /// record counted.
    fn store_uncounted(path: &Path, count: u64, bytes: &[u8]) {
        use std::os::unix::fs::FileExt;
        let at = HEADER as u64 + count * bytes.len() as u64;
        let file = OpenOptions::new().write(true).open(path).unwrap();
        file.write_all_at(bytes, at).unwrap();
    }

    fn committed_in(dir: &Path, segment: u64) -> u64 {
        committed::<LabelFrame>(&segment_path(dir, segment)).unwrap()
    }

    #[test]
    fn a_resumed_forward_ledger_keeps_every_committed_record_and_not_an_uncounted_one() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("forwarded.ledger");
        let read = |dir: &Path| {
            let mut seqs = Vec::new();
            let n = for_each_forwarded(dir, |f| seqs.push(f.seq)).unwrap();
            assert_eq!(n as usize, seqs.len());
            seqs
        };
        assert!(read(&ledger).is_empty());
        let frame = |seq| Forwarded {
            seq,
            source_ns: 10 * seq,
            tracker_ns: 10 * seq + 1,
            sent_ns: 10 * seq + 2,
        };
        let mut first = ForwardLedger::resume(&ledger, 100).unwrap();
        for seq in 0..5 {
            first.append(&frame(seq)).unwrap();
        }
        drop(first);
        // A kill after a sixth record's store, before its count.
        store_uncounted(&segment_path(&ledger, 0), 5, bytemuck::bytes_of(&frame(5)));
        assert_eq!(read(&ledger), [0, 1, 2, 3, 4]);
        let mut second = ForwardLedger::resume(&ledger, 100).unwrap();
        second.append(&frame(7)).unwrap();
        assert_eq!(read(&ledger), [0, 1, 2, 3, 4, 7]);
        let mut last = None;
        for_each_forwarded(&ledger, |f| last = Some(*f)).unwrap();
        assert_eq!(last, Some(frame(7)));
    }

    #[test]
    fn a_resumed_ledger_keeps_every_committed_label_and_not_an_uncounted_one() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("labels.ledger");
        assert!(read(&ledger).unwrap().is_empty());
        assert_eq!(last_label(&ledger).unwrap(), None);
        let (mut w, old) = LedgerWriter::resume(&ledger, 100, |_| {}).unwrap();
        assert_eq!(old, 0);
        for seq in 0..5 {
            w.append(&label(seq)).unwrap();
        }
        drop(w);
        // A kill after the sixth label's store, before its count.
        store_uncounted(&segment_path(&ledger, 0), 5, label(5).as_bytes());
        assert_eq!(last_label(&ledger).unwrap().map(|l| l.header.seq), Some(4));
        let mut old = Vec::new();
        let (mut w, n) = LedgerWriter::resume(&ledger, 100, |l| old.push(l.header.seq)).unwrap();
        assert_eq!((n, old), (5, vec![0, 1, 2, 3, 4]));
        w.append(&label(9)).unwrap();
        assert_eq!(seqs(&ledger), [0, 1, 2, 3, 4, 9]);
        // What a reader sees while the writer lives: its mapping and read(2) share the pages.
        w.append(&label(10)).unwrap();
        assert_eq!(last_label(&ledger).unwrap().map(|l| l.header.seq), Some(10));
    }

    /// Four labels to a segment: ten labels fill two segments and start a third; folding takes
    /// the two closed ones whole and deletes them, the newest label stays, and a writer resumed
    /// after the fold carries on in the open segment and across the next boundary.
    #[test]
    fn closed_segments_are_folded_away_and_the_open_one_carries_on() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("labels.ledger");
        let (mut w, _) = LedgerWriter::resume(&ledger, 4, |_| {}).unwrap();
        for seq in 0..10 {
            w.append(&label(seq)).unwrap();
        }
        // The third segment is half full: the next label asks for the fourth.
        assert_eq!(
            (0..3).map(|k| committed_in(&ledger, k)).collect::<Vec<_>>(),
            [4, 4, 2]
        );
        assert_eq!(seqs(&ledger), (0..10).collect::<Vec<_>>());
        let mut folded = Vec::new();
        let n = fold_closed_labels(&ledger, |l| folded.push(l.header.seq)).unwrap();
        assert_eq!(
            (n, folded),
            (
                Folded {
                    records: 8,
                    segments: 2
                },
                (0..8).collect::<Vec<_>>()
            )
        );
        assert!(!segment_path(&ledger, 0).exists() && !segment_path(&ledger, 1).exists());
        assert_eq!(seqs(&ledger), [8, 9]);
        // Nothing more is closed.
        let again = fold_closed_labels(&ledger, |_| panic!("folded twice")).unwrap();
        assert_eq!(again, Folded::default());
        assert_eq!(last_label(&ledger).unwrap().map(|l| l.header.seq), Some(9));
        drop(w);
        // A writer resumed carries on in its newest segment.
        let mut old = Vec::new();
        let (mut w, n) = LedgerWriter::resume(&ledger, 4, |l| old.push(l.header.seq)).unwrap();
        assert_eq!((n, old), (2, vec![8, 9]));
        for seq in 10..16 {
            w.append(&label(seq)).unwrap();
        }
        drop(w);
        // The fifth was made ready once the fourth was half full.
        assert_eq!(
            (2..5).map(|k| committed_in(&ledger, k)).collect::<Vec<_>>(),
            [4, 4, 0]
        );
        assert!(segment_path(&ledger, 4).exists());
        assert_eq!(seqs(&ledger), (8..16).collect::<Vec<_>>());
        let mut folded = Vec::new();
        fold_closed_labels(&ledger, |l| folded.push(l.header.seq)).unwrap();
        assert_eq!(folded, (8..12).collect::<Vec<_>>());
        assert_eq!(seqs(&ledger), (12..16).collect::<Vec<_>>());
    }

    /// A kill leaves the next segment made ready and empty, or half made (shorter than its
    /// header): the full segment before it is not folded yet (it holds the newest label), and
    /// the resumed writer carries on in the empty one.
    #[test]
    fn an_empty_segment_left_by_a_kill_keeps_the_one_before_it() {
        for half_made in [false, true] {
            let dir = tempfile::tempdir().unwrap();
            let ledger = dir.path().join("labels.ledger");
            let (mut w, _) = LedgerWriter::resume(&ledger, 4, |_| {}).unwrap();
            for seq in 0..4 {
                w.append(&label(seq)).unwrap();
            }
            drop(w);
            if half_made {
                std::fs::write(segment_path(&ledger, 1), [0u8; 10]).unwrap();
            } else {
                // The helper made it ready once the first segment was half full.
                assert_eq!(segment_names(&ledger), ["00000000.seg", "00000001.seg"]);
            }
            assert_eq!(committed_in(&ledger, 1), 0);
            assert_eq!(fold_closed_labels(&ledger, |_| {}).unwrap().records, 0);
            assert_eq!(last_label(&ledger).unwrap().map(|l| l.header.seq), Some(3));
            let (mut w, n) = LedgerWriter::resume(&ledger, 4, |_| {}).unwrap();
            assert_eq!(n, 4);
            w.append(&label(4)).unwrap();
            assert_eq!(committed_in(&ledger, 1), 1);
            assert_eq!(fold_closed_labels(&ledger, |_| {}).unwrap().records, 4);
            assert_eq!(seqs(&ledger), [4]);
        }
    }

    /// A segment folded away while a restarted writer reads the ledger is simply not there: its
    /// labels are already in the run's account.
    #[test]
    fn a_segment_gone_while_reading_is_skipped() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("labels.ledger");
        let (mut w, _) = LedgerWriter::resume(&ledger, 2, |_| {}).unwrap();
        for seq in 0..5 {
            w.append(&label(seq)).unwrap();
        }
        let mut seen = Vec::new();
        let n = for_each(&ledger, |l| {
            seen.push(l.header.seq);
            if l.header.seq == 0 {
                std::fs::remove_file(segment_path(&ledger, 1)).unwrap();
            }
        })
        .unwrap();
        assert_eq!((n, seen), (3, vec![0, 1, 4]));
    }

    #[test]
    fn a_corrupt_label_is_an_error_naming_its_segment_and_record() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("labels.ledger");
        std::fs::create_dir(&ledger).unwrap();
        let mut bad = label(0);
        bad.label = 7;
        let mut header = [0u8; HEADER];
        header[..8].copy_from_slice(&2u64.to_ne_bytes());
        std::fs::write(
            segment_path(&ledger, 0),
            [&header[..], label(0).as_bytes(), bad.as_bytes()].concat(),
        )
        .unwrap();
        let e = read(&ledger).unwrap_err().to_string();
        assert!(e.contains("00000000.seg: record 1"), "{e}");
        let e = last_label(&ledger).unwrap_err().to_string();
        assert!(e.contains("record 1"), "{e}");
    }

    #[test]
    fn a_stray_file_in_a_ledger_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let ledger = dir.path().join("labels.ledger");
        std::fs::create_dir(&ledger).unwrap();
        std::fs::write(ledger.join("notes.txt"), "").unwrap();
        let e = read(&ledger).unwrap_err().to_string();
        assert!(
            e.contains("expected only segments named like 00000000.seg, found \"notes.txt\""),
            "{e}"
        );
        assert!(LedgerWriter::resume(&ledger, 4, |_| {}).is_err());
    }
}
