//! `seeker view FILE.mcap`: plays a recording in the live view's page (and to Foxglove over
//! its WebSocket), with play, pause and seek; its labels are the recording's own, or made with
//! `--model` where it has none. A recording of activities (a soccer dataset's truth, or a live
//! run's answers) shows every agent's activity and target, the truth beside them where known.

use seeker_features::agent_catalog::AgentCatalog;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use serde_json::json;

use seeker_frames::{ActivityFrame, ActivityLabelFrame, LabelFrame, TrackFrame};
use seeker_record::Recording;
use seeker_view::playback::{PlayState, Tape, play};
use seeker_view::{Field, ServerConfig};

use super::training::load_model;

#[derive(clap::Args)]
pub struct Args {
    /// A recording with TrackFrames and LabelFrames (deploy/pipeline.sh --record FILE
    /// --record-topics track,labels), or TrackFrames only (`seeker dataset`: labelled here
    /// with --model).
    file: PathBuf,
    /// Labels a recording without LabelFrames (the causal filter, as the live classifier), or
    /// one of activities without answers; names the classes of recorded answers (default:
    /// models/default.model, or models/soccer.activity.json for a recording of activities).
    #[arg(long)]
    model: Option<PathBuf>,
    /// The page: http://ADDR/.
    #[arg(long, default_value = "127.0.0.1:8080")]
    http: SocketAddr,
    /// The Foxglove WebSocket.
    #[arg(long, default_value = "127.0.0.1:8765")]
    ws: SocketAddr,
    /// A web origin whose pages may connect and use the controls besides the view's own page,
    /// e.g. https://app.foxglove.dev (repeatable); any other browser page is refused with 403.
    #[arg(long)]
    allow_origin: Vec<seeker_protocol::settings::WebOrigin>,
    /// The field's size, LENGTHxWIDTH in millimetres (default: the recording's own, as an
    /// import or a dataset states it, else the live world's).
    #[arg(long, value_parser = Field::parse)]
    field_mm: Option<Field>,
}

/// A recording's labels: its own, or the live classifier's on its tracks (and who made them).
pub fn labels_of(
    recording: &Recording,
    file: &Path,
    model: &Path,
) -> Result<(Vec<LabelFrame>, String, AgentCatalog)> {
    if recording.has::<LabelFrame>() {
        // Recorded labels say no task: a recording of a run on a ball game's model is
        // viewed with --task.
        return Ok((
            recording.frames::<LabelFrame>()?,
            "recorded".to_string(),
            AgentCatalog::Tag,
        ));
    }
    if !recording.has::<TrackFrame>() {
        bail!(
            "{}: expected a labels or a track channel, found neither (record with \
             --record-topics track,labels)",
            file.display()
        );
    }
    let tracks = recording.frames::<TrackFrame>()?;
    let model_file = load_model(model)?;
    let labels = seeker_stages::label_tracks(&model_file, 0, &tracks)?;
    let task = match &model_file {
        seeker_crf::Recognizer::Agent(m) => m.catalog(),
        seeker_crf::Recognizer::Paper(_) => AgentCatalog::Tag,
    };
    Ok((
        labels,
        format!("labelled with {} (filter)", model.display()),
        task,
    ))
}

/// A recording of activities as a tape: its recorded answers, or the activity model's on its
/// tracks, with its truth where it has one; `None` for a recording of neither.
fn activity_tape(
    recording: &Recording,
    file: &Path,
    model: &Path,
    tracks: &[TrackFrame],
) -> Result<Option<(Tape, String, Option<Field>)>> {
    let (recorded, truth) = (
        recording.has::<ActivityLabelFrame>(),
        recording.has::<ActivityFrame>(),
    );
    if !recorded && !truth {
        return Ok(None);
    }
    let what = file.display().to_string();
    let (model_file, compiled) = seeker_crf::file::load_activity(model)
        .with_context(|| format!("{what} holds activities: --model must be an activity model"))?;
    let truth = if truth {
        recording.frames::<ActivityFrame>()?
    } else {
        Vec::new()
    };
    // A dataset states its field; a live recording's is its division's, by its robots.
    let stated =
        seeker_experiments::agent_path::sizes_of(&recording.metadata, tracks, &what).map(|s| {
            Field {
                length_mm: s.field_length_mm,
                width_mm: s.field_width_mm,
            }
        });
    let (answers, made_by) = if recorded {
        (
            recording.frames::<ActivityLabelFrame>()?,
            "recorded".to_string(),
        )
    } else {
        let field = stated.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let field = seeker_stages::Field::new(field.length_mm, field.width_mm)
            .map_err(anyhow::Error::msg)?;
        (
            seeker_stages::label_activities(&compiled, field, tracks)?,
            format!("labelled with {} (filter)", model.display()),
        )
    };
    if let Some(a) = answers.first()
        && a.num_classes as usize != model_file.classes.len()
    {
        bail!(
            "{what}: its answers have {} classes, {} names {}: pass the model that made them (--model)",
            a.num_classes,
            model.display(),
            model_file.classes.len()
        );
    }
    let field = stated.ok().or_else(|| {
        let robots = answers.first()?.num_agents as usize;
        let cfg = seeker_soccerworld::SoccerConfig::for_robots(robots)?;
        Some(Field {
            length_mm: cfg.field.length_mm,
            width_mm: cfg.field.width_mm,
        })
    });
    let tape = Tape::of_activities(answers, truth, model_file.classes, tracks.to_vec())?;
    Ok(Some((tape, made_by, field)))
}

/// A recording ready to play or export: its tape, who made its answers, and its field where
/// the recording says it (or, for a live recording of activities, its robots' division).
pub struct TapeOf {
    pub tape: Tape,
    pub made_by: String,
    pub field: Option<Field>,
}

/// The tape of `recording`: its activities (recorded answers, or the activity model's on its
/// tracks, beside its truth), else its labels (recorded, or `model`'s on its tracks). `model`
/// defaults by the recording: models/soccer.activity.json for activities, else
/// models/default.model.
pub fn tape_of(recording: &Recording, file: &Path, model: Option<&Path>) -> Result<TapeOf> {
    let tracks = if recording.has::<TrackFrame>() {
        recording.frames::<TrackFrame>()?
    } else {
        Vec::new()
    };
    let activities = recording.has::<ActivityLabelFrame>() || recording.has::<ActivityFrame>();
    let model = model.map_or_else(
        || {
            PathBuf::from(if activities {
                "models/soccer.activity.json"
            } else {
                "models/default.model"
            })
        },
        Path::to_path_buf,
    );
    let recorded_field = recording
        .metadata
        .get("field_mm")
        .and_then(|f| seeker_tracker::parse_field_mm(f))
        .map(|(length_mm, width_mm)| Field {
            length_mm,
            width_mm,
        });
    if let Some((tape, made_by, field)) = activity_tape(recording, file, &model, &tracks)? {
        return Ok(TapeOf {
            tape,
            made_by,
            field: recorded_field.or(field),
        });
    }
    let (labels, made_by, task) = labels_of(recording, file, &model)?;
    Ok(TapeOf {
        tape: Tape::new(labels, tracks)?.for_task(task),
        made_by,
        field: recorded_field,
    })
}

pub fn run(args: Args) -> Result<()> {
    let recording = Recording::open(&args.file)?;
    let TapeOf {
        tape,
        made_by,
        field: recorded_field,
    } = tape_of(&recording, &args.file, args.model.as_deref())?;
    let state = Arc::new(Mutex::new(PlayState::default()));
    let (control_tx, control_rx) = crossbeam_channel::unbounded();
    let name = args
        .file
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let info = {
        let (state, name) = (state.clone(), name.clone());
        Arc::new(move || {
            let s = state.lock().unwrap_or_else(|p| p.into_inner()).clone();
            let mut v = serde_json::to_value(s).unwrap_or_default();
            v["mode"] = json!("playback");
            v["file"] = json!(name);
            v
        })
    };
    let server = seeker_view::server::start(ServerConfig {
        ws: args.ws,
        http: Some(args.http),
        name: format!("seeker view {name}"),
        info,
        control: Some(control_tx),
        allowed_origins: args.allow_origin.iter().map(ToString::to_string).collect(),
        channels: tape.channels(),
    })?;
    eprintln!(
        "view: {} ({} frames, {:.1} s, labels {made_by}) · page http://{}/ · Foxglove ws://{} · Ctrl-C ends",
        args.file.display(),
        tape.len(),
        tape.duration_s(),
        server.http_addr.unwrap_or(args.http),
        server.ws_addr,
    );
    let field = args
        .field_mm
        .or(recorded_field)
        .unwrap_or_else(seeker_view::default_field);
    // The control sender lives in the page server, which lives as long as the process.
    play(&tape, field, &server.hub, &control_rx, &state);
    Ok(())
}
