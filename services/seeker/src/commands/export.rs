//! `seeker export`: a recording's observations in formats other tools read.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};

use seeker_features::{
    AllObservations, FeatureSpace, Layout, ObsKind, ObservationTable, Standardization,
};
use seeker_frames::{LABEL_NONE, LABEL_UNKNOWN, TrackFrame};
use seeker_record::Recording;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// t, label, x0, y0, x1, y1, … for every slot of the recording (seconds, slot, none or empty,
    /// millimetres; an absent agent's cells empty); with --features, one column per
    /// observation function instead of the positions.
    Csv,
    /// CRFsuite's attribute format: `label TAB attr:value …` per frame, a blank line between
    /// sequences; every observation function standardized, as Seeker trains on them.
    Crfsuite,
    /// MCAP for Foxglove or Lichtblick (deploy/foxglove-layout.json): the recording's frames,
    /// and beside them the live view's channels (foxglove.SceneUpdate, marginals, labels,
    /// latency, counters) as JSON with JSON schemas.
    Foxglove,
    /// The camera detections of a recording's VisionFrames, in the format `seeker import
    /// --format detections` reads (t_capture_s, camera, team, robot_id, x_mm, y_mm,
    /// theta_rad, confidence): one row per detection, every number as it was.
    Detections,
    /// The recording's tracks in the format `seeker import --format tracks --units mm` reads
    /// (t_s, team, agent_id, x, y, vx, vy): one row per agent and per ball, every number as
    /// it was.
    Tracks,
    /// A recording's per-agent activities in the format `seeker import --activities` reads
    /// (t_s, agent, activity, target; agents as team:agent_id).
    Activities,
}

#[derive(clap::Args)]
pub struct Args {
    /// A recording with TrackFrames (from `seeker dataset`); for foxglove, any recording with
    /// tracks or labels.
    #[arg(long)]
    data: PathBuf,
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// The file to write.
    #[arg(long)]
    out: PathBuf,
    /// CSV: one column per observation function (raw values) after t and label.
    #[arg(long)]
    features: bool,
    /// CRFsuite: standardize with this recording's mean and σ (the training data; default:
    /// the exported data itself). Export train and test with the same one.
    #[arg(long)]
    standardize_with: Option<PathBuf>,
    /// CRFsuite: frames per sequence (a blank line between sequences), as `seeker train`
    /// cuts its chains.
    #[arg(long, default_value_t = 1000, value_parser = seeker_process::bounds::count)]
    sequence_length: usize,
    /// Foxglove: labels a recording without LabelFrames (the causal filter), or one of
    /// activities without answers (default: models/default.model, or
    /// models/soccer.activity.json for a recording of activities), as `seeker view`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Foxglove: the field's size, LENGTHxWIDTH in millimetres (default: the recording's own,
    /// as `seeker view` finds it, else the live world's).
    #[arg(long, value_parser = seeker_view::Field::parse)]
    field_mm: Option<seeker_view::Field>,
}

pub fn run(args: Args) -> Result<()> {
    match args.format {
        Format::Foxglove => export_foxglove(&args),
        Format::Csv | Format::Crfsuite => export_rows(&args),
        Format::Detections => export_detections(&args),
        Format::Tracks | Format::Activities => export_agents(&args),
    }
}

/// CSV or CRFsuite: one row per frame of the recording's tracks.
fn export_rows(args: &Args) -> Result<()> {
    let frames = Recording::open(&args.data)?.frames::<TrackFrame>()?;
    let partial = args.out.with_extension("partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let mut out = std::io::BufWriter::new(file);
    if let Format::Crfsuite = args.format {
        let reference = match &args.standardize_with {
            Some(p) => Recording::open(p)?.frames::<TrackFrame>()?,
            None => frames.clone(),
        };
        write_crfsuite(&mut out, &frames, &reference, args.sequence_length.max(1))?;
    } else if args.features {
        write_feature_csv(&mut out, &frames)?;
    } else {
        write_csv(&mut out, &frames)?;
    }
    out.flush()?;
    drop(out);
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!("wrote {} rows to {}", frames.len(), args.out.display());
    Ok(())
}

/// Tracks or activities, agents named by the recording's teams.
fn export_agents(args: &Args) -> Result<()> {
    let recording = Recording::open(&args.data)?;
    let tracks = recording.frames::<TrackFrame>()?;
    let teams: Vec<&str> = recording
        .metadata
        .get("teams")
        .map(|t| t.split(',').collect())
        .unwrap_or_default();
    let partial = args.out.with_extension("partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let mut out = std::io::BufWriter::new(file);
    match args.format {
        Format::Activities => {
            if !recording.has::<seeker_frames::ActivityFrame>() {
                anyhow::bail!(
                    "{}: no activity channel: expected a recording with per-agent activities (`seeker dataset --world soccer`, or an import with --activities)",
                    args.data.display()
                );
            }
            let activities = recording.frames::<seeker_frames::ActivityFrame>()?;
            if activities.len() != tracks.len() {
                anyhow::bail!(
                    "{}: {} activity frames for {} track frames: expected one each",
                    args.data.display(),
                    activities.len(),
                    tracks.len()
                );
            }
            let classes: Vec<&str> = recording
                .metadata
                .get("activity_classes")
                .map(|c| c.split(',').collect())
                .unwrap_or_default();
            seeker_imports::tracks::write_activities(
                &mut out,
                &tracks,
                &activities,
                &teams,
                &classes,
            )?;
        }
        _ => {
            seeker_imports::tracks::write_tracks(&mut out, &tracks, &teams)?;
        }
    }
    out.flush()?;
    drop(out);
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!("wrote {} frames to {}", tracks.len(), args.out.display());
    Ok(())
}

fn export_detections(args: &Args) -> Result<()> {
    let frames = Recording::open(&args.data)?.frames::<seeker_frames::VisionFrame>()?;
    let partial = args.out.with_extension("partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let mut out = std::io::BufWriter::new(file);
    let rows = seeker_imports::detections::write_csv(&mut out, &frames)?;
    out.flush()?;
    drop(out);
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!(
        "wrote {rows} detections of {} frames to {}",
        frames.len(),
        args.out.display()
    );
    Ok(())
}

fn export_foxglove(args: &Args) -> Result<()> {
    let recording = Recording::open(&args.data)?;
    let found = super::view::tape_of(&recording, &args.data, args.model.as_deref())?;
    let mut metadata = recording.metadata.clone();
    metadata.insert("foxglove_export_labels".into(), found.made_by);
    let field = args
        .field_mm
        .or(found.field)
        .unwrap_or_else(seeker_view::default_field);
    let partial = args.out.with_extension("partial");
    let exported =
        seeker_view::export::foxglove(&recording, &found.tape, field, &partial, &metadata)?;
    std::fs::rename(&partial, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!(
        "wrote {} frames and {} view messages to {}",
        exported.raw_frames,
        exported.view_messages,
        args.out.display()
    );
    Ok(())
}

/// Observation functions of the state-only layout, the constants left out.
fn exported_observations(space: &FeatureSpace) -> Vec<usize> {
    (0..space.observations().len())
        .filter(|&o| space.observations()[o].kind != ObsKind::Constant)
        .collect()
}

fn write_feature_csv(out: &mut impl Write, frames: &[TrackFrame]) -> Result<()> {
    let mut all = AllObservations::new(Layout::Full)?;
    write!(out, "t,label")?;
    for name in all.names() {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    for f in frames {
        write!(out, "{:.6},{}", f.t_frame, label_text(f))?;
        for v in all.values(f) {
            write!(out, ",{v}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// CRFsuite has no observation features on a label pair: the distance thresholds go out as
/// ordinary attributes of the current label (the state-only layout), the intercept as a
/// constant `bias` attribute; CRFsuite adds the transitions itself.
fn write_crfsuite(
    out: &mut impl Write,
    frames: &[TrackFrame],
    reference: &[TrackFrame],
    sequence_length: usize,
) -> Result<()> {
    let space = FeatureSpace::new(Layout::StateOnly);
    let reference_table = ObservationTable::new(&space, reference)?;
    let std = Standardization::from_table(&space, &reference_table);
    let table = ObservationTable::new(&space, frames)?;
    let obs: Vec<usize> = exported_observations(&space)
        .into_iter()
        .filter(|&o| !std.is_dead(o))
        .collect();
    let names: Vec<String> = obs
        .iter()
        .map(|&o| {
            let ob = &space.observations()[o];
            seeker_features::catalog::crfsuite_attribute(&ob.kind.name(ob.conditioning))
        })
        .collect();
    for t in 0..table.frames {
        if t > 0 && t % sequence_length == 0 {
            writeln!(out)?;
        }
        write!(out, "{}\tbias:1", table.labels[t])?;
        for (name, &o) in names.iter().zip(&obs) {
            let v = std.apply(o, table.value(&space, o, t));
            if v != 0.0 {
                write!(out, "\t{name}:{v}")?;
            }
        }
        writeln!(out)?;
    }
    writeln!(out)?;
    Ok(())
}

fn label_text(f: &TrackFrame) -> String {
    match f.header.truth_label {
        LABEL_UNKNOWN => String::new(),
        LABEL_NONE => "none".to_string(),
        l => l.to_string(),
    }
}

fn write_csv(out: &mut impl Write, frames: &[TrackFrame]) -> Result<()> {
    let slots = frames.iter().map(|f| f.agents().len()).max().unwrap_or(0);
    write!(out, "t,label")?;
    for i in 0..slots {
        write!(out, ",x{i},y{i}")?;
    }
    writeln!(out)?;
    for f in frames {
        write!(out, "{:.6},{}", f.t_frame, label_text(f))?;
        for i in 0..slots {
            match f.agents().get(i).filter(|a| a.present()) {
                Some(a) => write!(out, ",{},{}", a.x, a.y)?,
                None => write!(out, ",,")?,
            }
        }
        writeln!(out)?;
    }
    Ok(())
}
