//! `ssl-receive`: a league feed off the network, published in place of the processes it stands
//! for. `--feed vision` joins ssl-vision's group and publishes each camera frame as a
//! VisionFrame (the EKF tracks it); `--feed tracker` follows one league tracker and publishes
//! its frames as TrackFrames (in place of the EKF). The feed's work is
//! `seeker_frontend::live_feed`; each frame goes out the moment its datagram arrives, stamped with
//! that arrival, so the run's latency starts at the network.

use std::cell::RefCell;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Parser;

use seeker_bus::sending::{Arrived, publish_live};
use seeker_bus::{Bus, BusArgs};
use seeker_feed::{Endpoint, Receiver};
use seeker_frames::RefereeFrame;
use seeker_frontend::live_feed::{
    Arrivals, LeagueFeed, POLL, RefereeStream, TrackerLeague, VisionLeague,
};
use seeker_protocol::settings::{FeedKind, SslReceiveSettings};
use seeker_protocol::{ServiceKind, Summary};
use seeker_report::FeedReport;

const KIND: ServiceKind = ServiceKind::SslReceive;

#[derive(Parser)]
#[command(
    name = "ssl-receive",
    version,
    about = "Publish a live league feed (ssl-vision or a tracker) into the pipeline"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    settings: SslReceiveSettings,
}

fn main() -> ExitCode {
    seeker_process::main(KIND.binary(), || run(Args::parse()))
}

fn serve<F: LeagueFeed>(
    bus: &Bus,
    receiver: Receiver,
    referee: Option<Receiver>,
    feed: F,
    settings: &SslReceiveSettings,
) -> Result<()> {
    let out = bus.publisher::<F::Out>()?;
    // The referee's topic is opened only where the run has a game controller.
    let referee_out = match referee {
        Some(_) => Some(bus.publisher::<RefereeFrame>()?),
        None => None,
    };
    let referee = referee.map(|receiver| {
        RefCell::new(RefereeStream::new(receiver, |frame: &RefereeFrame| {
            if let Some(Err(e)) = referee_out.as_ref().map(|out| out.send(frame)) {
                tracing::warn!("cannot publish a referee frame: {e}");
            }
        }))
    });
    let (receiver, feed) = (RefCell::new(receiver), RefCell::new(feed));
    let ended = || bus.terminated();
    let frames =
        Arrivals::new(&receiver, &feed, referee.as_ref(), settings.seconds, &ended).map(|a| {
            a.map(|a| Arrived {
                frame: a.frame,
                arrived_ns: a.arrived_ns,
                last: a.last,
            })
        });
    let account = |summary: Summary| {
        let (receiver, feed) = (receiver.borrow(), feed.borrow());
        Summary {
            feed: Some(Box::new(FeedReport {
                feed: settings.feed.name().to_string(),
                group: settings.group.to_string(),
                interface: settings.interface.clone(),
                followed: feed.followed(),
                socket_drops: u64::from(receiver.dropped()),
                kernel_stamps: receiver.kernel_stamps(),
                counts: feed.counts().clone(),
                referee: referee.as_ref().map(|r| r.borrow().feed.counts.clone()),
            })),
            ..summary
        }
    };
    publish_live(
        bus,
        &out,
        settings.wait_subscribers,
        settings.from_seq,
        frames,
        account,
    )?;
    Ok(())
}

fn run(args: Args) -> Result<()> {
    let settings = args.settings;
    if !(settings.seconds >= 0.0 && settings.seconds.is_finite()) {
        bail!("--seconds must be 0 or more, found {}", settings.seconds);
    }
    // The game controller's group is joined first: once the feed's group is joined, no
    // message of either is missed.
    let referee = settings
        .referee
        .map(|group| Receiver::join(&Endpoint::new(group, settings.interface.clone()), POLL))
        .transpose()?;
    let endpoint = Endpoint::new(settings.group, settings.interface.clone());
    let receiver = Receiver::join(&endpoint, POLL)?;
    let bus = Bus::open(&args.bus, KIND.binary())?;
    match settings.feed {
        FeedKind::Vision => serve(
            &bus,
            receiver,
            referee,
            VisionLeague::new(settings.reorder),
            &settings,
        ),
        FeedKind::Tracker => serve(
            &bus,
            receiver,
            referee,
            TrackerLeague::new(settings.tracker_source.clone(), settings.robots),
            &settings,
        ),
    }
}
