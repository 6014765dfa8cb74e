//! `seeker benchmark`: Seeker against the methods a user would otherwise pick, on the same
//! frames.

use std::path::PathBuf;

use anyhow::Result;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Real labelled football (tests/data/real): the ball holder and the team in possession,
    /// trained on one half and tested on the other; writes <out>/real-data.{json,md,png,svg}.
    Real(RealArgs),
}

#[derive(clap::Args)]
pub struct RealArgs {
    /// The converted data (tests/data/real/README.md).
    #[arg(long, default_value = "tests/data/real")]
    data: PathBuf,
    /// Directory for real-data.{json,md,png,svg}.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// The smoke test: the first 1,800 frames of each stream.
    #[arg(long)]
    quick: bool,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Real(args) => {
            let report = seeker_experiments::real::benchmark(&args.data, args.quick)?;
            report.write(&args.out)?;
            if args.json {
                return super::print_json(&report);
            }
            print!("{}", report.markdown());
            Ok(())
        }
    }
}
