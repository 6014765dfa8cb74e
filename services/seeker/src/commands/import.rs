//! `seeker import`: another tracking system's detections (CSV) as a VisionFrame recording,
//! which `replay`, the EKF and `seeker info` take like a real log.

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::PathBuf;

use anyhow::{Context, Result};

use seeker_record::write_frames;
use seeker_vision::import::read_csv;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// One detection per row: t_capture_s, camera, team, robot_id, x_mm, y_mm, theta_rad,
    /// confidence (with that header line).
    Csv,
}

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, value_enum)]
    format: Format,
    /// The MCAP recording to write.
    #[arg(long)]
    out: PathBuf,
    /// The detections.
    input: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let Format::Csv = args.format;
    let file = std::fs::File::open(&args.input)
        .with_context(|| format!("cannot open {}", args.input.display()))?;
    let imported =
        read_csv(BufReader::new(file)).with_context(|| format!("{}", args.input.display()))?;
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
    // Written beside the target and renamed: a failed import leaves no half file.
    let partial = args.out.with_extension("mcap.partial");
    write_frames(&partial, &metadata, &imported.frames)?;
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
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
