pub mod activities;
pub mod benchmark;
pub mod calibrate;
pub mod dataset;
pub mod eval;
pub mod export;
pub mod features;
pub mod frontier;
pub mod import;
pub mod info;
pub mod latency;
pub mod learning;
pub mod model;
pub mod path;
pub mod peek;
pub mod play;
pub mod reproduce;
pub mod run;
pub mod teams;
pub mod train;
pub mod training;
pub mod view;

use std::path::Path;

use anyhow::{Context, Result};

/// What kind of file a path holds, by its first bytes.
pub enum FileKind {
    Mcap,
    SslLog,
}

pub fn sniff(path: &Path) -> Result<FileKind> {
    use std::io::Read;
    let mut head = [0u8; 12];
    let mut file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let n = file
        .read(&mut head)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let head = &head[..n];
    if head.starts_with(&seeker_record::MCAP_MAGIC[..n.min(8)]) && n >= 8 {
        Ok(FileKind::Mcap)
    } else if seeker_league::ssl_log::is_ssl_log(path)
        .with_context(|| format!("cannot read {}", path.display()))?
    {
        Ok(FileKind::SslLog)
    } else {
        anyhow::bail!(
            "{}: expected an MCAP recording (starts with \\x89MCAP0) or an SSL_LOG_FILE (plain or gzipped), found {:?}",
            path.display(),
            head.escape_ascii().to_string()
        )
    }
}

/// Prints `value` as one JSON object on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}
