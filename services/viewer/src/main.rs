//! `viewer`: watches a run. It subscribes to the TrackFrames and LabelFrames (an activity
//! model's run: ActivityLabelFrames) on the bus with
//! buffers of its own, turns each labelled frame into the view's messages (`seeker_view`),
//! and serves them over the Foxglove WebSocket and on its page. It never holds up the
//! pipeline: the bus drops the oldest frames of a viewer that falls behind (counted as gaps
//! in what it saw), and a browser that falls behind loses messages in its own queue (counted
//! too). A dead viewer costs the pipeline nothing; the supervisor restarts it.

use std::process::ExitCode;
use std::sync::{Arc, Mutex};

use anyhow::{Result, bail};
use clap::Parser;
use serde_json::json;

use seeker_bus::{Bus, BusArgs, Delivery, Patience, RunEnd, keep_following, watch_to_the_end};
use seeker_frames::{ActivityFrame, ActivityLabelFrame, LabelFrame, RefereeFrame, TrackFrame};
use seeker_protocol::settings::ViewerSettings;
use seeker_protocol::{ServiceKind, Summary, say_summary};
use seeker_view::live::{LiveView, TRACK_WAIT};
use seeker_view::recent_tracks::RecentFrames;
use seeker_view::recent_tracks::RecentTracks;
use seeker_view::{Field, ServerConfig, View};

const KIND: ServiceKind = ServiceKind::Viewer;

#[derive(Parser)]
#[command(
    name = "viewer",
    version,
    about = "Watch the live pipeline: Foxglove WebSocket and a page"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: ViewerSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    if args.bus.delivery == Delivery::Lossless {
        bail!(
            "the viewer watches runs in real time: at --rate max every subscriber holds up \
             the publishers, and a viewer must not"
        );
    }
    let settings = args.settings;
    let patience = Patience::giving_up_after(settings.upstream.give_up_after());
    // The newest tracks by sequence number, what the game controller said last, and the truth
    // of an activity model's frames where the source publishes it (the live soccer world):
    // each kept by the thread that owns its subscriber. The truth's thread is not joined, as
    // that stream marks no end of its own.
    let bus_args = &args.bus;
    let tracks = Arc::new(RecentTracks::default());
    let track_thread = {
        let tracks = tracks.clone();
        let keep = move |f: &TrackFrame| tracks.put(f);
        keep_following(bus_args, KIND.binary(), patience, true, keep).map_err(anyhow::Error::msg)?
    };
    let referee = Arc::new(Mutex::new(None));
    let referee_thread = match settings.referee {
        true => {
            let latest = referee.clone();
            let keep = move |f: &RefereeFrame| {
                *latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(*f)
            };
            let thread = keep_following(bus_args, KIND.binary(), patience, true, keep);
            Some(thread.map_err(anyhow::Error::msg)?)
        }
        false => None,
    };
    let truth = Arc::new(RecentFrames::<ActivityFrame>::default());
    if settings.activity_truth {
        let truth = truth.clone();
        let keep = move |f: &ActivityFrame| truth.put(f);
        keep_following(bus_args, KIND.binary(), patience, false, keep)
            .map_err(anyhow::Error::msg)?;
    }
    let bus = Bus::open(&args.bus, KIND.binary())?;
    let field = settings
        .field_mm
        .map_or_else(seeker_view::default_field, |f| Field {
            length_mm: f.length_mm,
            width_mm: f.width_mm,
        });
    let view = View::new(field, settings.frame_rate)
        .for_task(settings.task)
        .for_activities(settings.activity_class.clone());
    let server = seeker_view::server::start(ServerConfig {
        ws: settings.ws,
        http: Some(settings.http),
        name: "seeker viewer".into(),
        info: Arc::new(|| json!({ "mode": "live" })),
        control: None,
        allowed_origins: settings
            .allow_origin
            .iter()
            .map(ToString::to_string)
            .collect(),
        channels: view.channels(),
    })?;
    let mut watch = LiveView::new(view, &tracks, &referee, &server);
    let say_ready = || {
        bus.ready(None);
        eprintln!(
            "viewer: Foxglove WebSocket ws://{}, page http://{}/",
            server.ws_addr,
            server.http_addr.unwrap_or(settings.http)
        );
    };
    // An activity model's classifier publishes every agent's answers; any other, one label.
    let watched = if settings.activity_class.is_empty() {
        watch_to_the_end(&bus, patience, say_ready, |label: &LabelFrame| {
            watch.show(label.header.seq, |view, track| view.frame(track, label))
        })?
    } else {
        watch_to_the_end(&bus, patience, say_ready, |answer: &ActivityLabelFrame| {
            let seq = answer.header.seq;
            let truth = settings
                .activity_truth
                .then(|| truth.take(seq, TRACK_WAIT))
                .flatten();
            watch.show(seq, |view, track| {
                view.activity_frame(track, answer, truth.as_ref())
            })
        })?
    };
    if let RunEnd::UpstreamSilent(d) = watched.end {
        tracing::warn!("no answer for {d:?}");
    }
    let _ = track_thread.join();
    if let Some(t) = referee_thread {
        let _ = t.join();
    }
    say_summary(&Summary {
        view: Some(watch.summary()),
        ..Summary::new(watch.shown, watched.malformed, Some(watched.wake))
    });
    Ok(())
}
