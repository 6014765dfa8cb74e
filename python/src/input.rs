//! Reading frames into Python: a recording or a league log, and imported tracks with their labels.

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::PyBytes;

use seeker_frames::TrackFrame;
use seeker_frontend::TrackerStage;
use seeker_imports::tracks::{Units, read_tracks};
use seeker_league::ssl_log::{self, SslLogError};
use seeker_league::ssl_stream::VisionFrames;
use seeker_record::Recording;

use crate::{check_robots, frames_bytes, value_error};

/// A recording's TrackFrames and metadata; or a league log's camera frames through the EKF
/// the pipeline runs on a replay of it (`robots`: the blue robots given the first slots).
#[pyfunction]
#[pyo3(signature = (path, robots = seeker_protocol::settings::PAPER_ROBOTS))]
pub(super) fn read(
    py: Python<'_>,
    path: PathBuf,
    robots: usize,
) -> PyResult<(Bound<'_, PyBytes>, BTreeMap<String, String>)> {
    let io = |e: std::io::Error| PyOSError::new_err(format!("cannot read {}: {e}", path.display()));
    if ssl_log::is_ssl_log(&path).map_err(io)? {
        check_robots(robots)?;
        let log = |e: SslLogError| value_error(format!("{}: {e}", path.display()));
        let (length, width) = ssl_log::field_size(ssl_log::open(&path).map_err(io)?)
            .map_err(log)?
            .unwrap_or(ssl_log::DEFAULT_FIELD_MM);
        let stream = VisionFrames::new(ssl_log::open(&path).map_err(io)?).map_err(log)?;
        let tracked: Result<Vec<TrackFrame>, SslLogError> = py.detach(|| {
            let mut stage = TrackerStage::for_ssl(length, width, robots);
            stream.map(|f| f.map(|f| stage.track(&f))).collect()
        });
        let frames = tracked.map_err(log)?;
        if frames.is_empty() {
            return Err(value_error(format!(
                "{}: the log holds no camera frames",
                path.display()
            )));
        }
        let metadata = BTreeMap::from([
            ("kind".to_string(), "ssl_log".to_string()),
            ("source".to_string(), path.display().to_string()),
            ("field_mm".to_string(), format!("{length}x{width}")),
            ("robots".to_string(), robots.to_string()),
            ("frames".to_string(), frames.len().to_string()),
        ]);
        return Ok((frames_bytes(py, &frames), metadata));
    }
    let recording = Recording::open(&path).map_err(|e| PyOSError::new_err(e.to_string()))?;
    let frames = recording
        .frames::<TrackFrame>()
        .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
    if frames.is_empty() {
        return Err(value_error(format!(
            "{}: the recording holds no TrackFrames (a recording of camera frames is tracked by \
             the pipeline first: `seeker run --source replay:FILE --record …`)",
            path.display()
        )));
    }
    Ok((frames_bytes(py, &frames), recording.metadata.clone()))
}

/// A table given from Python: a CSV file's path (plain or gzipped), or its text.
#[derive(FromPyObject)]
pub(super) enum Table {
    Text(PyBackedBytes),
    File(PathBuf),
}

impl Table {
    /// The lines, and the name errors carry: the file's path, or `what`.
    fn open(&self, what: &str) -> PyResult<(Box<dyn std::io::BufRead + Send>, String)> {
        match self {
            Table::Text(text) => Ok((
                Box::new(std::io::Cursor::new(text.to_vec())),
                what.to_string(),
            )),
            Table::File(path) => {
                let stream = ssl_log::open(path).map_err(|e| {
                    PyOSError::new_err(format!("cannot open {}: {e}", path.display()))
                })?;
                Ok((
                    Box::new(std::io::BufReader::new(stream)),
                    path.display().to_string(),
                ))
            }
        }
    }
}

/// Another system's tracks (and labels) as labelled TrackFrames: `seeker import --format
/// tracks`, whose reader this is.
#[pyfunction]
#[pyo3(signature = (tracks, units, labels = None, classes = None))]
pub(super) fn import_tracks<'py>(
    py: Python<'py>,
    tracks: Table,
    units: &str,
    labels: Option<Table>,
    classes: Option<Vec<String>>,
) -> PyResult<(Bound<'py, PyBytes>, BTreeMap<String, String>)> {
    let units: Units = units.parse().map_err(value_error)?;
    let (input, name) = tracks.open("the tracks table")?;
    let mut imported = py
        .detach(|| read_tracks(input, units))
        .map_err(|e| value_error(format!("{name}: {e}")))?;
    let summary = match labels {
        Some(labels) => {
            let (input, name) = labels.open("the labels table")?;
            Some(
                imported
                    .apply_labels(input, classes.as_deref())
                    .map_err(|e| value_error(format!("{name}: {e}")))?,
            )
        }
        None if classes.is_some() => {
            return Err(value_error("classes names the classes of labels"));
        }
        None => None,
    };
    let source = match &tracks {
        Table::Text(_) => "tracks:python".to_string(),
        Table::File(path) => format!("tracks:{}", path.display()),
    };
    let metadata = imported.metadata(&source, summary.as_ref());
    Ok((frames_bytes(py, &imported.frames), metadata))
}
