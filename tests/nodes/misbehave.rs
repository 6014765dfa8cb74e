//! `seeker-misbehave`: a deliberately misbehaving node for the fault tests, in the spirit of
//! dora's test nodes. It joins a running pipeline's bus (the run's prefix and root, as every
//! service takes them) and publishes what no Seeker stage would:
//!
//! - `nan-track`: TrackFrames whose robot positions are NaN — the feature server must drop
//!   and count them, and go on;
//! - `old-layout`: TrackFrames of another layout version (type name `seeker.TrackFrame.v1`) —
//!   iceoryx2 must refuse the publisher, so not one byte of it reaches a stage.
//!
//! It prints `sent N` or `refused: REASON` and exits 0.

use std::time::Duration;

use anyhow::Result;
use bytemuck::{Pod, Zeroable};
use clap::Parser;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use seeker_bus::{Bus, BusArgs};
use seeker_frames::{Frame, FrameError, Header, Stage, StageStamps, TrackFrame};

#[derive(Parser)]
#[command(
    name = "seeker-misbehave",
    about = "Publish malformed frames into a running pipeline"
)]
struct Args {
    #[command(flatten)]
    bus: BusArgs,
    /// nan-track or old-layout.
    #[arg(long, value_parser = ["nan-track", "old-layout"])]
    kind: String,
    /// Frames to send.
    #[arg(long, default_value_t = 5)]
    count: u64,
}

/// A TrackFrame as an older layout would name it: same size, another type name.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, ZeroCopySend)]
#[type_name("seeker.TrackFrame.v1")]
struct OldTrackFrame {
    header: Header,
    bytes: [u8; 1848],
    stamps: StageStamps,
}

const _: () = assert!(std::mem::size_of::<OldTrackFrame>() == std::mem::size_of::<TrackFrame>());

impl Frame for OldTrackFrame {
    const TYPE_NAME: &'static str = "seeker.TrackFrame.v1";
    const LAYOUT_VERSION: u32 = 1;
    const TOPIC: &'static str = "track";
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn stamps(&self) -> &StageStamps {
        &self.stamps
    }
    fn stamps_mut(&mut self) -> &mut StageStamps {
        &mut self.stamps
    }
    fn validate(&self) -> Result<(), FrameError> {
        Ok(())
    }
}

fn main() -> Result<()> {
    let args = Args::parse();
    let bus = Bus::open(&args.bus, "misbehave")?;
    match args.kind.as_str() {
        "nan-track" => {
            let out = bus.publisher::<TrackFrame>()?;
            for k in 0..args.count {
                let mut f = TrackFrame::zeroed();
                // A sequence number far from the run's: were it taken, the counts would show it.
                f.header = Header::new(1 << 40 | k, seeker_frames::monotonic_ns(), 0);
                f.num_agents = 3;
                f.agents[0].x = f32::NAN;
                f.stamps.mark_published(Stage::Tracker);
                out.send(&f)?;
                std::thread::sleep(Duration::from_millis(20));
            }
            println!("sent {}", args.count);
        }
        _ => match bus.publisher::<OldTrackFrame>() {
            Ok(_) => println!("sent 0: the publisher was accepted"),
            Err(e) => println!("refused: {e}"),
        },
    }
    Ok(())
}
