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
use seeker_frames::{
    ActivityFrame, ActivityLabelFrame, FeatureFrame, Frame, LabelFrame, RefereeFrame, TrackFrame,
    VisionFrame,
};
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
    Activities(Box<ActivityLabelFrame>),
    Activity(Box<ActivityFrame>),
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

/// Follows one topic on its own node and thread, each frame to `tx` with its arrival stamp
/// (the recording's log time is where it was received); the thread's `tx` goes with it.
fn follow<F: Frame + Send>(
    bus_args: &BusArgs,
    wrap: fn(&F) -> Item,
    tx: Sender<(Item, u64)>,
    give_up: Duration,
) -> Result<Follower> {
    let name = format!("{}-{}", KIND.binary(), F::TOPIC);
    let thread = seeker_bus::follow_on_thread::<F>(
        bus_args,
        name,
        true,
        Patience::giving_up_after(give_up),
        move |frame, arrived_ns| {
            if tx.send((wrap(frame), arrived_ns)).is_err() {
                return Flow::Stop;
            }
            Flow::until_the_end(frame.header())
        },
    )
    .map_err(|e| anyhow::anyhow!("cannot subscribe: {e}"))?;
    Ok((F::TOPIC, thread))
}

/// A topic's thread, which ends with its stream.
type Follower = (
    &'static str,
    std::thread::JoinHandle<Option<Result<RunEnd, seeker_bus::BusError>>>,
);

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
    let give_up = settings.upstream.give_up_after();
    let mut threads = Vec::new();
    for topic in settings.topics.iter() {
        let (b, tx) = (&args.bus, tx.clone());
        threads.push(match topic {
            Topic::Vision => follow::<VisionFrame>(b, |f| Item::Vision(Box::new(*f)), tx, give_up),
            Topic::Track => follow::<TrackFrame>(b, |f| Item::Track(Box::new(*f)), tx, give_up),
            Topic::Features => {
                follow::<FeatureFrame>(b, |f| Item::Features(Box::new(*f)), tx, give_up)
            }
            Topic::Labels => follow::<LabelFrame>(b, |f| Item::Labels(Box::new(*f)), tx, give_up),
            Topic::Referee => {
                follow::<RefereeFrame>(b, |f| Item::Referee(Box::new(*f)), tx, give_up)
            }
            Topic::Activities => {
                follow::<ActivityLabelFrame>(b, |f| Item::Activities(Box::new(*f)), tx, give_up)
            }
            Topic::Activity => {
                follow::<ActivityFrame>(b, |f| Item::Activity(Box::new(*f)), tx, give_up)
            }
        }?);
    }
    // Every topic's thread holds a sender: the channel closes when the last stream ends.
    drop(tx);
    // It paces nothing: it blocks on each topic, at the normal priority.
    say_ready(&Ready {
        scheduling: None,
        clock: None,
    });
    let mut written = 0u64;
    while let Ok((item, arrived_ns)) = rx.recv() {
        match item {
            Item::Vision(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Track(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Features(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Labels(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Referee(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Activities(f) => writer.write_logged(&*f, arrived_ns)?,
            Item::Activity(f) => writer.write_logged(&*f, arrived_ns)?,
        }
        written += 1;
        // Batches only what is already waiting: at 60 Hz every frame is flushed as it comes.
        if rx.is_empty() {
            writer.flush()?;
        }
    }
    writer.finish()?;
    for (topic, thread) in threads {
        if let Ok(Some(Ok(RunEnd::UpstreamSilent(d)))) = thread.join() {
            tracing::warn!("{topic}: no frame for {d:?}");
        }
    }
    say_summary(&Summary::new(written, 0, None));
    Ok(())
}
