//! Detections from another tracking system (motion capture, another vision system) as
//! [`VisionFrame`]s, so a lab's own data goes through the EKF and the classifier like a real
//! SSL log. The input is CSV, one detection per row:
//!
//! ```text
//! t_capture_s,camera,team,robot_id,x_mm,y_mm,theta_rad,confidence
//! 0.000,0,blue,3,-1200.5,310.0,0.12,0.95
//! ```
//!
//! `team` is `blue`/`yellow` (or 0/1); `theta_rad` may be empty (no orientation). The rows of
//! one camera at one capture time form one camera frame; every camera frame becomes one
//! VisionFrame, in capture-time order, as the SSL log reader makes them. The fields are plain
//! numbers and words, so a line is split on commas; a quoted field is refused.

use std::collections::BTreeMap;
use std::io::BufRead;

use seeker_frames::{MAX_DETECTIONS, TEAM_BLUE, TEAM_YELLOW, VisionFrame};

use seeker_league::messages::{CameraFrame, RobotDetection};
use seeker_league::ssl_stream::ConversionStats;
use seeker_league::ssl_stream::to_vision_frame;

/// The columns, in order.
pub const COLUMNS: [&str; 8] = [
    "t_capture_s",
    "camera",
    "team",
    "robot_id",
    "x_mm",
    "y_mm",
    "theta_rad",
    "confidence",
];

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    #[error("line {line}: cannot read: {detail}")]
    Read { line: usize, detail: String },
    #[error("line 1: expected the header {expected:?}, found {found:?}")]
    Header { expected: String, found: String },
    #[error("line {line}: expected {expected} columns, found {found}")]
    Columns {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}, column {column}: expected {expected}, found {value:?}")]
    Value {
        line: usize,
        column: &'static str,
        expected: &'static str,
        value: String,
    },
    #[error("the file holds no detections")]
    Empty,
    #[error("line {line}: camera {camera} at t = {t} s has more than {MAX_DETECTIONS} detections")]
    Crowded { line: usize, camera: u32, t: f64 },
}

/// Writes `frames`' detections in the format [`read_csv`] reads: one row per detection, each
/// value as printed by Rust's shortest round trip, so reading it back gives the same numbers.
pub fn write_csv(out: &mut impl std::io::Write, frames: &[VisionFrame]) -> std::io::Result<u64> {
    writeln!(out, "{}", COLUMNS.join(","))?;
    let mut rows = 0;
    for frame in frames {
        for cam in frame.cameras() {
            for d in cam.robots() {
                let team = if d.team == TEAM_YELLOW {
                    "yellow"
                } else {
                    "blue"
                };
                let theta = if d.orientation.is_nan() {
                    String::new()
                } else {
                    d.orientation.to_string()
                };
                writeln!(
                    out,
                    "{},{},{team},{},{},{},{theta},{}",
                    cam.t_capture, cam.camera_id, d.robot_id, d.x, d.y, d.confidence
                )?;
                rows += 1;
            }
        }
    }
    Ok(rows)
}

/// What an import made.
#[derive(Debug, Clone)]
pub struct Imported {
    pub frames: Vec<VisionFrame>,
    pub detections: usize,
    pub cameras: usize,
    /// The field the detections fit in (mm, length × width, centred on the origin): the
    /// tracker's bounds for them.
    pub field_mm: (f64, f64),
}

/// Room around the detections when the field is taken from them.
const FIELD_MARGIN_MM: f64 = 500.0;

fn value<T: std::str::FromStr>(
    text: &str,
    line: usize,
    column: &'static str,
    expected: &'static str,
    ok: impl Fn(&T) -> bool,
) -> Result<T, ImportError> {
    text.trim()
        .parse::<T>()
        .ok()
        .filter(|v| ok(v))
        .ok_or_else(|| ImportError::Value {
            line,
            column,
            expected,
            value: text.to_string(),
        })
}

/// Reads the CSV and makes the frames.
pub fn read_csv(input: impl BufRead) -> Result<Imported, ImportError> {
    // (capture time, camera) → the camera frame, the line that started it.
    let mut frames: BTreeMap<(u64, u32), (CameraFrame, usize)> = BTreeMap::new();
    let mut frame_numbers: BTreeMap<u32, u32> = BTreeMap::new();
    let (mut detections, mut reach_x, mut reach_y) = (0, 0.0f64, 0.0f64);
    for (index, text) in input.lines().enumerate() {
        let line = index + 1;
        let text = text.map_err(|e| ImportError::Read {
            line,
            detail: e.to_string(),
        })?;
        let text = text.trim_end_matches('\r');
        if line == 1 {
            let found: Vec<&str> = text.split(',').map(str::trim).collect();
            if found != COLUMNS {
                return Err(ImportError::Header {
                    expected: COLUMNS.join(","),
                    found: text.to_string(),
                });
            }
            continue;
        }
        if text.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = text.split(',').collect();
        if cells.len() != COLUMNS.len() {
            return Err(ImportError::Columns {
                line,
                expected: COLUMNS.len(),
                found: cells.len(),
            });
        }
        let finite = |v: &f64| v.is_finite();
        let t: f64 = value(
            cells[0],
            line,
            "t_capture_s",
            "a finite time in seconds, ≥ 0",
            |v: &f64| v.is_finite() && *v >= 0.0,
        )?;
        let camera: u32 = value(cells[1], line, "camera", "a camera id 0..=255", |v| {
            *v < 256
        })?;
        let team = match cells[2].trim() {
            "blue" | "0" => TEAM_BLUE,
            "yellow" | "1" => TEAM_YELLOW,
            _ => {
                return Err(ImportError::Value {
                    line,
                    column: "team",
                    expected: "blue or yellow (or 0 or 1)",
                    value: cells[2].to_string(),
                });
            }
        };
        let robot_id: u8 = value(cells[3], line, "robot_id", "a robot id 0..=255", |_| true)?;
        let x: f64 = value(cells[4], line, "x_mm", "a finite position in mm", finite)?;
        let y: f64 = value(cells[5], line, "y_mm", "a finite position in mm", finite)?;
        let theta = if cells[6].trim().is_empty() {
            f64::NAN
        } else {
            value(
                cells[6],
                line,
                "theta_rad",
                "a finite angle in radians, or nothing",
                finite,
            )?
        };
        let confidence: f64 = value(
            cells[7],
            line,
            "confidence",
            "a confidence in [0, 1]",
            |v: &f64| (0.0..=1.0).contains(v),
        )?;
        reach_x = reach_x.max(x.abs());
        reach_y = reach_y.max(y.abs());
        detections += 1;
        let (frame, _) = frames.entry((t.to_bits(), camera)).or_insert_with(|| {
            let number = frame_numbers.entry(camera).or_insert(0);
            *number += 1;
            (
                CameraFrame {
                    camera_id: camera,
                    frame_number: *number,
                    t_capture: t,
                    t_sent: t,
                    receive_ns: (t * 1e9) as i64,
                    robots: Vec::new(),
                    balls: Vec::new(),
                },
                line,
            )
        });
        if frame.robots.len() == MAX_DETECTIONS {
            return Err(ImportError::Crowded { line, camera, t });
        }
        frame.robots.push(RobotDetection {
            team,
            robot_id,
            confidence: confidence as f32,
            x: x as f32,
            y: y as f32,
            orientation: theta as f32,
        });
    }
    if detections == 0 {
        return Err(ImportError::Empty);
    }
    let cameras = frame_numbers.len();
    // Non-negative times order as their bits do.
    let t0 = frames.values().next().map_or(0.0, |(f, _)| f.t_capture);
    let mut stats = ConversionStats::default();
    let frames = frames
        .values()
        .enumerate()
        .map(|(seq, (cam, _))| to_vision_frame(cam, seq as u64, t0, &mut stats))
        .collect();
    Ok(Imported {
        frames,
        detections,
        cameras,
        field_mm: (
            2.0 * (reach_x + FIELD_MARGIN_MM),
            2.0 * (reach_y + FIELD_MARGIN_MM),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "t_capture_s,camera,team,robot_id,x_mm,y_mm,theta_rad,confidence\n";

    fn import(rows: &str) -> Result<Imported, ImportError> {
        read_csv(format!("{HEADER}{rows}").as_bytes())
    }

    #[test]
    fn rows_become_camera_frames_in_time_order() {
        let got = import(
            "0.02,0,blue,1,10,20,0.5,0.9\n\
             0.00,0,blue,1,0,0,,0.9\n\
             0.00,0,yellow,2,100,-50,1.0,0.8\n\
             0.01,1,0,1,5,5,0.4,1\n",
        )
        .unwrap();
        assert_eq!(got.detections, 4);
        assert_eq!(got.cameras, 2);
        let times: Vec<f64> = got.frames.iter().map(|f| f.t_frame).collect();
        assert_eq!(times, [0.0, 0.01, 0.02]);
        assert_eq!(got.frames[0].cameras()[0].robots().len(), 2);
        assert!(got.frames[0].cameras()[0].robots()[0].orientation.is_nan());
        assert_eq!(got.frames[1].header.seq, 1);
        assert_eq!(got.frames[1].header.t_capture_ns, 10_000_000);
        assert_eq!(got.field_mm, (1200.0, 1100.0));
    }

    /// What `write_csv` writes, `read_csv` reads back as the same frames: the real log's.
    #[test]
    fn written_detections_read_back_as_the_same_frames() {
        let frames = seeker_league::ssl_stream::read_path(std::path::Path::new(crate::REAL_LOG))
            .unwrap()
            .vision_frames()
            .0;
        let mut csv = Vec::new();
        let rows = write_csv(&mut csv, &frames).unwrap();
        assert_eq!(
            rows as usize,
            frames
                .iter()
                .map(VisionFrame::detection_count)
                .sum::<usize>()
        );
        let back = read_csv(&csv[..]).unwrap();
        assert_eq!(back.frames.len(), frames.len());
        for (a, b) in back.frames.iter().zip(&frames) {
            let (a, b) = (&a.cameras()[0], &b.cameras()[0]);
            assert_eq!((a.camera_id, a.t_capture), (b.camera_id, b.t_capture));
            // The detections, in the file's order (theta NaN compares by its bits).
            let bits = |c: &seeker_frames::CameraDetections| {
                c.robots()
                    .iter()
                    .map(|d| {
                        (
                            d.team,
                            d.robot_id,
                            d.x.to_bits(),
                            d.y.to_bits(),
                            d.orientation.to_bits(),
                            d.confidence.to_bits(),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(a), bits(b));
        }
    }

    /// One row per kind of bad value: the error names the line, the column and the value.
    #[test]
    fn a_bad_row_is_named_by_line_column_and_value() {
        let rows = [
            ("nan,0,blue,1,0,0,0,1", "t_capture_s", "nan"),
            ("-1,0,blue,1,0,0,0,1", "t_capture_s", "-1"),
            ("0,x,blue,1,0,0,0,1", "camera", "x"),
            ("0,0,red,1,0,0,0,1", "team", "red"),
            ("0,0,blue,300,0,0,0,1", "robot_id", "300"),
            ("0,0,blue,1,inf,0,0,1", "x_mm", "inf"),
            ("0,0,blue,1,0,,0,1", "y_mm", ""),
            ("0,0,blue,1,0,0,north,1", "theta_rad", "north"),
            ("0,0,blue,1,0,0,0,1.5", "confidence", "1.5"),
        ];
        for (row, column, value) in rows {
            let e = import(&format!("0,0,blue,1,0,0,0,1\n{row}\n")).unwrap_err();
            let text = e.to_string();
            assert!(
                text.starts_with(&format!("line 3, column {column}:"))
                    && text.contains(&format!("found {value:?}")),
                "{row}: {text}"
            );
        }
        assert!(matches!(
            import("0,0,blue,1,0,0\n"),
            Err(ImportError::Columns {
                line: 2,
                expected: 8,
                found: 6
            })
        ));
        assert!(matches!(
            read_csv("t,x,y\n".as_bytes()),
            Err(ImportError::Header { .. })
        ));
        assert!(matches!(import(""), Err(ImportError::Empty)));
    }
}
