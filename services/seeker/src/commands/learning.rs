//! `seeker learning-curve`: live and offline test error against minutes of training game, for
//! both likelihoods on both sources.

use std::path::PathBuf;

use anyhow::Result;

use seeker_experiments::learning::{CurveOptions, learning_curve, markdown, redraw};

use super::reproduce::Bars;

#[derive(clap::Args)]
pub struct Args {
    /// Directory for learning-curve.{json,md,png,svg} and the points' models.
    #[arg(long)]
    out: PathBuf,
    /// The smoke test: one-minute games at 1 and 2 minutes, short paths.
    #[arg(long)]
    quick: bool,
    /// Train nothing: draw the table and figure again from `<out>/learning-curve.json`.
    #[arg(long, conflicts_with_all = ["quick", "minutes"])]
    redraw: bool,
    /// Minutes of training game at each point, whole games of 10 minutes (1 with --quick),
    /// e.g. `--minutes 10,30` (default 10,30,60,180).
    #[arg(long, value_delimiter = ',')]
    minutes: Option<Vec<u64>>,
    /// The parametrizations to train: paper (a weight per robot per function), agent (weights
    /// tied across robots), or both (the default), e.g. `--models agent`.
    #[arg(long, value_delimiter = ',')]
    models: Option<Vec<seeker_experiments::learning::Model>>,
}

pub fn run(args: Args) -> Result<()> {
    if args.redraw {
        print!("{}", markdown(&redraw(&args.out)?));
        return Ok(());
    }
    let mut opts = if args.quick {
        CurveOptions::quick()
    } else {
        CurveOptions::full()
    };
    if let Some(m) = args.minutes {
        opts.minutes = m;
    }
    if let Some(m) = args.models {
        opts.models = m;
    }
    let mut bars = Bars::default();
    let curve = learning_curve(&opts, &args.out, &mut bars)?;
    bars.finish();
    print!("{}", markdown(&curve));
    Ok(())
}
