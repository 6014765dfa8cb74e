//! `seeker import`: another system's data as a recording. Detections (`--format csv`) become
//! VisionFrames, which `replay`, the EKF and `seeker info` take like a real log; tracks with
//! labels (`--format tracks`) become labelled TrackFrames, which `eval`, `path`, `train` and
//! `replay` take like a dataset. Input files may be gzipped.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use seeker_imports::detections::read_csv;
use seeker_imports::tracks::{Units, read_tracks};
use seeker_record::write_frames;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// One detection per row: t_capture_s, camera, team, robot_id, x_mm, y_mm, theta_rad,
    /// confidence (with that header line).
    Csv,
    /// One tracked agent (or the ball, team `ball`) per row: t_s, team, agent_id, x, y
    /// [, vx, vy], in --units; labels from --labels.
    Tracks,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum UnitsArg {
    /// Metres (and metres per second).
    M,
    /// Millimetres.
    Mm,
}

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, value_enum)]
    format: Format,
    /// The MCAP recording to write.
    #[arg(long)]
    out: PathBuf,
    /// The detections or tracks (CSV, or CSV gzipped).
    input: PathBuf,
    /// The unit of the tracks' positions (tracks only; required there).
    #[arg(long, value_enum)]
    units: Option<UnitsArg>,
    /// Per frame, who or what holds the role: t_s, label (team:agent_id, a class, none, or
    /// empty for unknown). Tracks only.
    #[arg(long)]
    labels: Option<PathBuf>,
    /// The class names in the order of their label values (default: sorted), so files of one
    /// task number their classes alike.
    #[arg(long, value_delimiter = ',')]
    classes: Option<Vec<String>>,
    /// Per agent and frame, its activity and the agent it concerns: t_s, agent, activity
    /// [, target] (agents as team:agent_id; an empty activity is unknown). Tracks only.
    #[arg(long)]
    activities: Option<PathBuf>,
    /// The activity classes in the order of their values (default: sorted).
    #[arg(long, value_delimiter = ',')]
    activity_classes: Option<Vec<String>>,
    /// An agent's radius, in --units (tracks only): the smallest distance the agent model's
    /// generated candidates threshold (its grids run from it to the field's length). Without
    /// it they take a 250th of the field's length.
    #[arg(long, value_parser = seeker_process::bounds::length)]
    agent_radius: Option<f64>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// A file as lines, gunzipped where it starts with gzip's magic bytes.
fn open_text(path: &Path) -> Result<Box<dyn BufRead>> {
    let stream = seeker_league::ssl_log::open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    Ok(Box::new(BufReader::new(stream)))
}

/// Writes beside the target and renames: a failed import leaves no half file.
fn write_recording<F: seeker_frames::Frame>(
    out: &Path,
    metadata: &seeker_record::Metadata,
    frames: &[F],
) -> Result<()> {
    let partial = out.with_extension("mcap.partial");
    write_frames(&partial, metadata, frames)?;
    std::fs::rename(&partial, out).with_context(|| format!("cannot write {}", out.display()))
}

pub fn run(args: Args) -> Result<()> {
    match args.format {
        Format::Csv => {
            if args.units.is_some()
                || args.labels.is_some()
                || args.classes.is_some()
                || args.agent_radius.is_some()
                || args.activities.is_some()
                || args.activity_classes.is_some()
            {
                bail!(
                    "--units, --labels, --classes, --activities, --activity-classes and --agent-radius are for --format tracks; detections are in mm and unlabelled"
                );
            }
            detections(&args)
        }
        Format::Tracks => tracks(&args),
    }
}

fn detections(args: &Args) -> Result<()> {
    let imported =
        read_csv(open_text(&args.input)?).with_context(|| format!("{}", args.input.display()))?;
    let (length, width) = imported.field_mm;
    let metadata = BTreeMap::from([
        ("kind".to_string(), "import".to_string()),
        (
            "source".to_string(),
            format!("csv:{}", args.input.display()),
        ),
        ("frames".to_string(), imported.frames.len().to_string()),
        ("field_mm".to_string(), format!("{length}x{width}")),
        (
            "seeker_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ]);
    write_recording(&args.out, &metadata, &imported.frames)?;
    let summary = serde_json::json!({
        "out": args.out.display().to_string(),
        "detections": imported.detections,
        "cameras": imported.cameras,
        "frames": imported.frames.len(),
        "field_mm": [length, width],
    });
    if args.json {
        return super::print_json(&summary);
    }
    println!(
        "{}: {} detections from {} cameras in {} frames; field {length:.0} × {width:.0} mm",
        args.out.display(),
        imported.detections,
        imported.cameras,
        imported.frames.len()
    );
    Ok(())
}

fn tracks(args: &Args) -> Result<()> {
    let units = match args.units {
        Some(UnitsArg::M) => Units::Metres,
        Some(UnitsArg::Mm) => Units::Millimetres,
        None => bail!("--format tracks needs --units m or --units mm: the file does not say"),
    };
    let mut imported = read_tracks(open_text(&args.input)?, units)
        .with_context(|| format!("{}", args.input.display()))?;
    let labels = match &args.labels {
        Some(path) => Some(
            imported
                .apply_labels(open_text(path)?, args.classes.as_deref())
                .with_context(|| format!("{}", path.display()))?,
        ),
        None if args.classes.is_some() => bail!("--classes names the classes of --labels"),
        None => None,
    };
    let (length, width) = imported.field_mm;
    let rate_hz = imported.rate.map(|r| r.hz());
    let mut metadata =
        imported.metadata(&format!("tracks:{}", args.input.display()), labels.as_ref());
    if let Some(r) = args.agent_radius {
        let mm = match units {
            Units::Metres => r * 1000.0,
            Units::Millimetres => r,
        };
        if mm * 2.0 >= width {
            bail!(
                "--agent-radius {r} is half the field's width ({width} mm) or more: a radius, in --units"
            );
        }
        metadata.insert("agent_radius_mm".to_string(), mm.to_string());
    }
    let activities = match &args.activities {
        Some(path) => Some(
            imported
                .read_activities(open_text(path)?, args.activity_classes.as_deref())
                .with_context(|| format!("{}", path.display()))?,
        ),
        None if args.activity_classes.is_some() => {
            bail!("--activity-classes names the classes of --activities")
        }
        None => None,
    };
    match &activities {
        Some((frames, summary)) => {
            metadata.insert("activity_classes".to_string(), summary.classes.join(","));
            let partial = args.out.with_extension("mcap.partial");
            let mut writer = seeker_record::RecordingWriter::create(&partial, &metadata)?;
            for (track, activity) in imported.frames.iter().zip(frames) {
                writer.write(track)?;
                writer.write(activity)?;
            }
            writer.finish()?;
            std::fs::rename(&partial, &args.out)
                .with_context(|| format!("cannot write {}", args.out.display()))?;
        }
        None => write_recording(&args.out, &metadata, &imported.frames)?,
    }
    let activity_summary = activities.as_ref().map(|(_, s)| s);
    let summary = serde_json::json!({
        "out": args.out.display().to_string(),
        "activities": activity_summary,
        "frames": imported.frames.len(),
        "rows": imported.rows,
        "agents": imported.agents,
        "teams": imported.teams,
        "ball_frames": imported.ball_frames,
        "rate_hz": rate_hz,
        "field_mm": [length, width],
        "labels": labels,
    });
    if args.json {
        return super::print_json(&summary);
    }
    println!(
        "{}: {} frames at {} of {} agents in {} teams, the ball in {}; field {length:.0} × {width:.0} mm",
        args.out.display(),
        imported.frames.len(),
        rate_hz.map_or("no rate (one frame)".to_string(), |hz| format!(
            "{hz:.2} Hz"
        )),
        imported.agents,
        imported.teams.len(),
        imported.ball_frames,
    );
    if let Some(l) = labels {
        println!(
            "labels ({}): {} labelled, {} none, {} unknown{}",
            l.kind,
            l.labelled,
            l.none,
            l.unknown,
            if l.classes.is_empty() {
                String::new()
            } else {
                format!("; classes {}", l.classes.join(", "))
            }
        );
    }
    if let Some(a) = activity_summary {
        println!(
            "activities: {} agent-frames labelled ({} with a target), {} unknown; classes {}",
            a.labelled,
            a.with_target,
            a.unknown,
            a.classes.join(", ")
        );
    }
    Ok(())
}
