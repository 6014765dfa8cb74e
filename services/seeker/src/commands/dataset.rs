//! `seeker dataset`: the tag world through the cameras and tracker, or the robot-soccer world
//! with every robot's activity, into a recording.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use seeker_frontend::dataset::{self, GenerateError};
use seeker_frontend::{SourceConfig, SourceKind};
use seeker_record::RecordingWriter;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Source {
    /// The paper's "Simulation": ideal kinematics, observations are the true positions.
    Sim,
    /// Standing in for "Real Robots": real dynamics, two calibrated cameras, the EKF.
    Vision,
}

impl From<Source> for SourceKind {
    fn from(s: Source) -> Self {
        match s {
            Source::Sim => SourceKind::Sim,
            Source::Vision => SourceKind::Vision,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WorldName {
    /// The paper's tag game.
    Tag,
    /// Robot soccer at SSL scale, every robot's activity and target labelled.
    Soccer,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum DivisionName {
    /// 6 against 6 on 9 × 6 m.
    B,
    /// 11 against 11 on 12 × 9 m.
    A,
}

#[derive(clap::Args)]
pub struct Args {
    /// The game.
    #[arg(long, value_enum, default_value = "tag")]
    world: WorldName,
    /// The soccer world's division (soccer only).
    #[arg(long, value_enum)]
    division: Option<DivisionName>,
    /// Where the observations come from.
    #[arg(long, value_enum)]
    source: Source,
    /// Seed of the game and of the cameras: the same seed gives a bit-identical recording.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Robots in the tag game, 2 to 32 (the paper's 3); the field grows to keep the paper's
    /// area per robot. A soccer game's division sets its robots.
    #[arg(long, value_parser = seeker_protocol::settings::robots)]
    robots: Option<usize>,
    /// Length in seconds at 60 Hz (600 s = the paper's 36,000 steps).
    #[arg(long, default_value_t = 600.0)]
    seconds: f64,
    /// The MCAP file to write.
    #[arg(long)]
    out: PathBuf,
    /// Also record the cameras' VisionFrames (for replay into the tracker).
    #[arg(long)]
    with_vision: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 86_400.0) {
        bail!(
            "--seconds must be a number of seconds in (0, 86400], found {}",
            args.seconds
        );
    }
    if args.world == WorldName::Soccer {
        return soccer(args);
    }
    if args.division.is_some() {
        bail!("--division is the soccer world's: add --world soccer, or leave --division out");
    }
    let robots = args
        .robots
        .unwrap_or(seeker_protocol::settings::PAPER_ROBOTS);
    let cfg = SourceConfig::new(args.source.into()).with_robots(robots);
    let frames = cfg.frames_in(args.seconds);
    let metadata = dataset::metadata(&cfg, args.seed, frames);
    let mut file = DatasetFile::create(&args.out, &metadata, frames, "generating")?;
    let summary = dataset::generate_into(&cfg, args.seed, frames, |vision, track| {
        if args.with_vision {
            file.writer.write(vision)?;
        }
        file.writer.write(track)?;
        file.frame_written();
        Ok::<(), seeker_record::RecordError>(())
    });
    let summary = file.close(&args.out, summary, "invalid source configuration")?;

    if args.json {
        return super::print_json(&summary);
    }
    println!(
        "wrote {} ({} frames, {:.0} s, source {}, seed {})",
        args.out.display(),
        summary.frames,
        summary.seconds,
        summary.source,
        summary.seed
    );
    println!(
        "tags: {} ({:.2} per minute); frames as seeker: {:?}",
        summary.tags, summary.tags_per_minute, summary.label_counts
    );
    if let Some(t) = summary.tracking {
        println!(
            "EKF: position RMSE {:.3} mm against raw detections {:.3} mm (ratio {:.3}); velocity RMSE {:.1} mm/s; mean NIS {:.2}; gate accepted {:.2} % of {} detections",
            t.position_rmse_mm,
            t.raw_rmse_mm,
            t.rmse_ratio,
            t.velocity_rmse_mm_s,
            t.mean_nis,
            100.0 * t.gate_accept_rate,
            t.detections
        );
    }
    Ok(())
}

/// `--world soccer`: the game's frame pairs, every robot's activity on its own channel.
fn soccer(args: Args) -> Result<()> {
    use seeker_frontend::dataset::soccer;
    use seeker_soccerworld::SoccerConfig;
    if let Some(robots) = args.robots {
        bail!(
            "--robots is the tag game's, found --robots {robots}: a soccer game's division sets its robots (--division b: 12, a: 22)"
        );
    }
    let kind = SourceKind::from(args.source);
    if args.with_vision && kind == SourceKind::Sim {
        bail!(
            "--with-vision: the soccer world's sim source makes no VisionFrames (--source vision does)"
        );
    }
    let cfg = match args.division.unwrap_or(DivisionName::B) {
        DivisionName::B => SoccerConfig::division_b(),
        DivisionName::A => SoccerConfig::division_a(),
    };
    let frames = (args.seconds * cfg.rate_hz).round() as u64;
    let metadata = soccer::metadata(&cfg, kind, args.seed, frames);
    let mut file = DatasetFile::create(&args.out, &metadata, frames, "playing")?;
    let summary =
        soccer::generate_into(&cfg, kind, args.seed, frames, |vision, track, activity| {
            if let Some(vision) = vision.filter(|_| args.with_vision) {
                file.writer.write(vision)?;
            }
            file.writer.write(track)?;
            file.writer.write(activity)?;
            file.frame_written();
            Ok::<(), seeker_record::RecordError>(())
        });
    let summary = file.close(&args.out, summary, "invalid soccer configuration")?;
    if args.json {
        return super::print_json(&summary);
    }
    println!(
        "wrote {} ({} frames, {:.0} s, soccer division {}, {} source, {} robots, seed {})",
        args.out.display(),
        summary.frames,
        summary.seconds,
        summary.division,
        summary.source.name(),
        summary.robots,
        summary.seed
    );
    println!(
        "score {}:{} (blue:yellow); {} passes, {} shots, {} restarts",
        summary.score[0], summary.score[1], summary.passes, summary.shots, summary.restarts
    );
    let classes: Vec<String> = summary
        .activity_frames
        .iter()
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
    println!("robot-frames by activity: {}", classes.join(", "));
    Ok(())
}

/// A dataset's recording, written beside its target and renamed at the end, with a progress
/// bar: a failed run leaves no half file behind.
struct DatasetFile {
    partial: PathBuf,
    writer: RecordingWriter,
    bar: indicatif::ProgressBar,
    done: u64,
}

impl DatasetFile {
    fn create(
        out: &std::path::Path,
        metadata: &seeker_record::Metadata,
        frames: u64,
        what: &str,
    ) -> Result<Self> {
        let partial = out.with_extension("mcap.partial");
        let writer = RecordingWriter::create(&partial, metadata)?;
        Ok(Self {
            partial,
            writer,
            bar: crate::progress::bar(frames, what),
            done: 0,
        })
    }

    fn frame_written(&mut self) {
        self.done += 1;
        if self.done.is_multiple_of(600) {
            self.bar.set_position(self.done);
        }
    }

    /// Moves the recording to `out` after a run that ended well; removes it after one that
    /// did not, and says why (`invalid` heads a configuration's error).
    fn close<S, C>(
        self,
        out: &std::path::Path,
        run: Result<S, GenerateError<seeker_record::RecordError, C>>,
        invalid: &'static str,
    ) -> Result<S>
    where
        C: std::error::Error + Send + Sync + 'static,
    {
        self.bar.finish_and_clear();
        let summary = match run {
            Ok(summary) => summary,
            Err(e) => {
                let _ = std::fs::remove_file(&self.partial);
                return Err(match e {
                    GenerateError::Config(c) => anyhow::Error::new(c).context(invalid),
                    GenerateError::Sink(w) => anyhow::Error::new(w),
                });
            }
        };
        self.writer.finish()?;
        std::fs::rename(&self.partial, out)
            .with_context(|| format!("cannot move the recording to {}", out.display()))?;
        Ok(summary)
    }
}
