//! `seeker export`: a recording's observations in formats other tools read.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};

use seeker_frames::{LABEL_UNKNOWN, TrackFrame};
use seeker_record::Recording;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// t, label, x0, y0, x1, y1, x2, y2 (seconds, robot index or empty, millimetres).
    Csv,
}

#[derive(clap::Args)]
pub struct Args {
    /// A recording with TrackFrames (from `seeker dataset`).
    #[arg(long)]
    data: PathBuf,
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// The file to write.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    let frames = Recording::open(&args.data)?.frames::<TrackFrame>()?;
    let partial = args.out.with_extension("partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let mut out = std::io::BufWriter::new(file);
    match args.format {
        Format::Csv => write_csv(&mut out, &frames)?,
    }
    out.flush()?;
    drop(out);
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!("wrote {} rows to {}", frames.len(), args.out.display());
    Ok(())
}

fn write_csv(out: &mut impl Write, frames: &[TrackFrame]) -> Result<()> {
    writeln!(out, "t,label,x0,y0,x1,y1,x2,y2")?;
    for f in frames {
        let label = match f.header.truth_seeker {
            LABEL_UNKNOWN => String::new(),
            l => l.to_string(),
        };
        let p = f.positions();
        writeln!(
            out,
            "{:.6},{label},{},{},{},{},{},{}",
            f.t_frame, p[0], p[1], p[2], p[3], p[4], p[5]
        )?;
    }
    Ok(())
}
