//! `recorder`: subscribes to any of the four frame services and writes them to an MCAP
//! recording, one channel per frame type, until each stream ends (or SIGTERM). Frames go to
//! the file unchunked and reach the kernel as soon as no other frame is waiting, so a killed
//! recorder loses nothing it wrote; a restarted one (`--segment N`) continues in the next
//! segment file and never truncates the earlier ones.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Parser;
use crossbeam_channel::Sender;

use seeker_bus::{BusArgs, Flow, Patience, RunEnd};
use seeker_frames::{FeatureFrame, Frame, LabelFrame, RefereeFrame, TrackFrame, VisionFrame};
use seeker_protocol::settings::{RecorderSettings, Topic};
use seeker_protocol::{Ready, ServiceKind, Summary, say_ready, say_summary};
use seeker_record::{Metadata, RecordingWriter, segment_path};

const KIND: ServiceKind = ServiceKind::Recorder;

#[derive(Parser)]
#[command(name = "recorder", version, about = "Record frame services to MCAP")]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: RecorderSettings,
}

enum Item {
    Vision(Box<VisionFrame>),
    Track(Box<TrackFrame>),
    Features(Box<FeatureFrame>),
    Labels(Box<LabelFrame>),
    Referee(Box<RefereeFrame>),
    /// A topic's stream ended.
    Done,
}

fn main() -> ExitCode {
    seeker_service::main(KIND.binary(), || run(Args::parse()))
}

/// Follows one topic on its own node and thread.
fn follow<F: Frame + Send>(
    bus_args: BusArgs,
    wrap: fn(&F) -> Item,
    tx: Sender<(Item, u64)>,
    ready: Sender<Result<(), String>>,
    give_up: Duration,
) {
    let patience = Patience::giving_up_after(give_up);
    let name = format!("{}-{}", KIND.binary(), F::TOPIC);
    let ready = move |r| {
        let _ = ready.send(r);
    };
    let end = seeker_bus::follow::<F>(
        &bus_args,
        &name,
        true,
        patience,
        ready,
        |frame, arrived_ns| {
            // Stamped as it arrives: the recording's log time is where the label was received.
            if tx.send((wrap(frame), arrived_ns)).is_err() {
                return Flow::Stop;
            }
            if frame.header().end_of_stream() {
                Flow::Stop
            } else {
                Flow::Continue
            }
        },
    );
    if let Some(Ok(RunEnd::UpstreamSilent(d))) = end {
        tracing::warn!("{}: no frame for {d:?}", F::TOPIC);
    }
    let _ = tx.send((Item::Done, 0));
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    let metadata: Metadata = [
        ("kind", "recording".to_string()),
        ("topics", settings.topics.to_string()),
        ("segment", settings.segment.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let out = segment_path(&settings.out, settings.segment);
    if settings.segment > 0 && out.exists() {
        bail!(
            "segment {} exists already: {}",
            settings.segment,
            out.display()
        );
    }
    let mut writer = RecordingWriter::create_live(&out, &metadata)?;
    let (tx, rx) = crossbeam_channel::bounded::<(Item, u64)>(4096);
    let (ready_tx, ready_rx) = crossbeam_channel::unbounded();
    let give_up = settings.upstream.give_up_after();
    let mut threads = Vec::new();
    for topic in settings.topics.iter() {
        let (b, tx, r) = (args.bus.clone(), tx.clone(), ready_tx.clone());
        threads.push(match topic {
            Topic::Vision => std::thread::spawn(move || {
                follow::<VisionFrame>(b, |f| Item::Vision(Box::new(*f)), tx, r, give_up)
            }),
            Topic::Track => std::thread::spawn(move || {
                follow::<TrackFrame>(b, |f| Item::Track(Box::new(*f)), tx, r, give_up)
            }),
            Topic::Features => std::thread::spawn(move || {
                follow::<FeatureFrame>(b, |f| Item::Features(Box::new(*f)), tx, r, give_up)
            }),
            Topic::Labels => std::thread::spawn(move || {
                follow::<LabelFrame>(b, |f| Item::Labels(Box::new(*f)), tx, r, give_up)
            }),
            Topic::Referee => std::thread::spawn(move || {
                follow::<RefereeFrame>(b, |f| Item::Referee(Box::new(*f)), tx, r, give_up)
            }),
        });
    }
    drop(tx);
    for _ in settings.topics.iter() {
        if let Ok(Err(e)) = ready_rx.recv() {
            bail!("cannot subscribe: {e}");
        }
    }
    // It paces nothing: it blocks on each topic, at the normal priority.
    say_ready(&Ready {
        scheduling: None,
        clock: None,
    });
    let (mut done, mut written) = (0, 0u64);
    while done < settings.topics.len() {
        let Ok((item, arrived_ns)) = rx.recv() else {
            break;
        };
        match item {
            Item::Vision(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Track(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Features(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Labels(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Referee(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Done => {
                done += 1;
                continue;
            }
        }
        written += 1;
        // Batches only what is already waiting: at 60 Hz every frame is flushed as it comes.
        if rx.is_empty() {
            writer.flush()?;
        }
    }
    writer.finish()?;
    for t in threads {
        let _ = t.join();
    }
    say_summary(&Summary::new(written, 0, None));
    Ok(())
}
