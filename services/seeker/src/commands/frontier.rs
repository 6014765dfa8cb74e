//! `seeker frontier`: the cost–error front of ℓ1, group-ℓ1 and cost-weighted group-ℓ1 paths
//! over both catalogs, both likelihoods and both sources.

use std::path::PathBuf;

use anyhow::Result;

use seeker_experiments::frontier::{FrontOptions, frontier, markdown, redraw};

use super::reproduce::Bars;

#[derive(clap::Args)]
pub struct Args {
    /// Directory for front.{json,md,png,svg} and every path's λ* model (front-models/).
    #[arg(long)]
    out: PathBuf,
    /// The smoke test: one-minute games, one source, short paths.
    #[arg(long)]
    quick: bool,
    /// Train nothing: draw the table and figure again from `<out>/front.json`.
    #[arg(long, conflicts_with_all = ["quick", "games"])]
    redraw: bool,
    /// Training games of 10 minutes each (1 minute with --quick); default 3.
    #[arg(long, value_parser = seeker_process::bounds::count)]
    games: Option<usize>,
    /// Run only these penalties again and replace their runs in `<out>/front.json`, e.g.
    /// `--replace cost-group-l1`.
    #[arg(long, value_enum, value_delimiter = ',', conflicts_with = "redraw")]
    replace: Option<Vec<super::training::PenaltyArg>>,
}

pub fn run(args: Args) -> Result<()> {
    if args.redraw {
        print!("{}", markdown(&redraw(&args.out)?));
        return Ok(());
    }
    let mut opts = if args.quick {
        FrontOptions::quick()
    } else {
        FrontOptions::full()
    };
    if let Some(g) = args.games {
        opts.train_games = g;
    }
    let replace = args.replace.is_some();
    if let Some(penalties) = args.replace {
        use super::training::PenaltyArg;
        for p in &penalties {
            let other = match p {
                PenaltyArg::L2 => "l2",
                PenaltyArg::CostL1 => "cost-l1",
                _ => continue,
            };
            anyhow::bail!(
                "--replace takes the front's penalties (l1, group-l1, cost-group-l1), found {other}"
            );
        }
        opts.penalties = penalties.into_iter().map(Into::into).collect();
    }
    let mut bars = Bars::default();
    let front = frontier(&opts, &args.out, replace, &mut bars)?;
    bars.finish();
    print!("{}", markdown(&front));
    Ok(())
}
