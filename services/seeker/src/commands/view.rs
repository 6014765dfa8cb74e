//! `seeker view FILE.mcap`: plays a recording in the live view's page (and to Foxglove over
//! its WebSocket), with play, pause and seek; its labels are the recording's own, or made with
//! `--model` where it has none.

use seeker_features::agent_catalog::AgentCatalog;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{Result, bail};
use serde_json::json;

use seeker_frames::{LabelFrame, TrackFrame};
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
    /// Labels a recording without LabelFrames (the causal filter, as the live classifier).
    #[arg(long, default_value = "models/default.model")]
    model: PathBuf,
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

pub fn run(args: Args) -> Result<()> {
    let recording = Recording::open(&args.file)?;
    let (labels, made_by, task) = labels_of(&recording, &args.file, &args.model)?;
    let tracks = if recording.has::<TrackFrame>() {
        recording.frames::<TrackFrame>()?
    } else {
        Vec::new()
    };
    let tape = Tape::new(labels, tracks)?.for_task(task);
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
    })?;
    eprintln!(
        "view: {} ({} frames, {:.1} s, labels {made_by}) · page http://{}/ · Foxglove ws://{} · Ctrl-C ends",
        args.file.display(),
        tape.len(),
        tape.duration_s(),
        server.http_addr.unwrap_or(args.http),
        server.ws_addr,
    );
    let recorded_field = recording
        .metadata
        .get("field_mm")
        .and_then(|f| seeker_tracker::parse_field_mm(f))
        .map(|(length_mm, width_mm)| Field {
            length_mm,
            width_mm,
        });
    let field = args
        .field_mm
        .or(recorded_field)
        .unwrap_or_else(seeker_view::default_field);
    // The control sender lives in the page server, which lives as long as the process.
    play(&tape, field, &server.hub, &control_rx, &state);
    Ok(())
}
