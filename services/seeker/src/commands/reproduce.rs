//! `seeker reproduce`: the paper's experiments end to end.

use std::path::PathBuf;

use anyhow::Result;
use indicatif::ProgressBar;

use seeker_experiments::{Options, Progress, reproduce};

use super::training::Optimizer;

#[derive(clap::Args)]
pub struct Args {
    /// Directory for tables.md, tables.json, the figures, the models and the datasets.
    #[arg(long)]
    out: PathBuf,
    /// The smoke test: two-minute datasets, 30 λ values.
    #[arg(long)]
    quick: bool,
    /// The ℓ1 optimizer of the paths.
    #[arg(long, value_enum, default_value = "pcg")]
    optimizer: Optimizer,
}

/// One progress bar per phase.
#[derive(Default)]
pub struct Bars {
    bar: Option<ProgressBar>,
}

impl Bars {
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

impl Progress for Bars {
    fn phase(&mut self, name: &str, steps: u64) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        eprintln!("{name}");
        self.bar = Some(crate::progress::bar(steps, name));
    }

    fn step(&mut self, message: &str) {
        if let Some(b) = &self.bar {
            b.inc(1);
            b.set_message(message.to_string());
        }
    }
}

pub fn run(args: Args) -> Result<()> {
    let mut opts = if args.quick {
        Options::quick(args.out.clone())
    } else {
        Options::full(args.out.clone())
    };
    opts.optimizer = args.optimizer.into();
    let mut bars = Bars::default();
    let results = reproduce(&opts, &mut bars)?;
    bars.finish();
    print!("{}", std::fs::read_to_string(args.out.join("tables.md"))?);
    eprintln!(
        "reproduce: done in {:.0} s; wrote {}",
        results.seconds,
        args.out.display()
    );
    Ok(())
}
