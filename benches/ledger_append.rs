//! What the ledger costs a label's path: one append to the classifier's ledger (a store into a
//! shared file mapping, then its count) against the `write(2)` per label it replaced, each
//! append timed alone. Twice: back to back, and paced as the live pipeline paces them (a label
//! every 16.7 ms, the caches cold from sleeping), since a store that misses a page costs a page
//! fault where a write costs a system call.
//!
//!     cargo run --release --example ledger_append [-- --labels 100000 --paced 3000 --dir DIR]
//!
//! Prints one JSON line per case: p50, p99 and max in ns. DIR is the system's temporary
//! directory by default, where the supervisor keeps a run's ledger.

use std::io::Write;
use std::time::Duration;

use seeker_frames::{Frame, Header, LabelFrame, monotonic_ns};
use seeker_report::ledger::{LedgerWriter, SEGMENT_RECORDS};

fn quantiles(mut ns: Vec<u64>) -> (u64, u64, u64) {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q) as usize];
    (at(0.5), at(0.99), *ns.last().unwrap_or(&0))
}

fn label(seq: u64) -> LabelFrame {
    let mut l: LabelFrame = bytemuck::Zeroable::zeroed();
    l.header = Header::new(seq, 1, 0);
    l.num_labels = 3;
    l
}

fn time_appends(n: usize, pace: Option<Duration>, mut append: impl FnMut(&LabelFrame)) -> Vec<u64> {
    (0..n as u64)
        .map(|seq| {
            if let Some(pace) = pace {
                std::thread::sleep(pace);
            }
            let l = label(seq);
            let t = monotonic_ns();
            append(&l);
            monotonic_ns() - t
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut labels, mut paced, mut dir) = (100_000usize, 3_000usize, std::env::temp_dir());
    while let Some(flag) = args.next() {
        let value = args
            .next()
            .ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))?;
        match flag.as_str() {
            "--labels" => labels = value.parse()?,
            "--paced" => paced = value.parse()?,
            "--dir" => dir = value.into(),
            other => anyhow::bail!("expected --labels, --paced or --dir, found {other}"),
        }
    }
    let scratch = tempfile::tempdir_in(&dir)?;
    let period = Duration::from_nanos(16_666_667);
    for (case, n, pace) in [
        ("back to back", labels, None),
        ("paced 60 Hz", paced, Some(period)),
    ] {
        let ledger = scratch.path().join(format!("ledger-{n}"));
        let (mut writer, _) = LedgerWriter::resume(&ledger, SEGMENT_RECORDS, |_| {})?;
        let mapped = quantiles(time_appends(n, pace, |l| {
            writer.append(l).expect("append");
        }));
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(scratch.path().join(format!("write-{n}")))?;
        let written = quantiles(time_appends(n, pace, |l| {
            file.write_all(l.as_bytes()).expect("write");
        }));
        for (how, (p50, p99, max)) in [("mapped store", mapped), ("write(2)", written)] {
            println!(
                "{{\"case\": \"{case}\", \"labels\": {n}, \"append\": \"{how}\", \"p50_ns\": {p50}, \"p99_ns\": {p99}, \"max_ns\": {max}}}"
            );
        }
    }
    Ok(())
}
