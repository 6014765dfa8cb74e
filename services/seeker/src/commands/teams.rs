//! `seeker teams`: the agent model across team sizes.

use std::path::PathBuf;

use anyhow::Result;

use seeker_experiments::teams::{TeamsOptions, markdown, teams};

use super::reproduce::Bars;

#[derive(clap::Args)]
pub struct Args {
    /// Directory for teams.{json,md}.
    #[arg(long)]
    out: PathBuf,
    /// The smoke test: one-minute games, 3 and 6 robots, two minutes of training.
    #[arg(long)]
    quick: bool,
}

pub fn run(args: Args) -> Result<()> {
    let opts = if args.quick {
        TeamsOptions::quick()
    } else {
        TeamsOptions::full()
    };
    let mut bars = Bars::default();
    let table = teams(&opts, &args.out, &mut bars)?;
    bars.finish();
    print!("{}", markdown(&table));
    Ok(())
}
