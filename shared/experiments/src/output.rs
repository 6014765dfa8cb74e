//! What every study shares on its way out: its progress, its results as JSON and Markdown
//! beside its figure, and the figure's file names.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Told what the run is doing.
pub trait Progress {
    /// A new phase with `steps` steps.
    fn phase(&mut self, name: &str, steps: u64);
    /// One step done.
    fn step(&mut self, message: &str);
}

/// Where the figures go for a stem: `<stem>.png` and `<stem>.svg`.
/// Writes `<out>/<stem>.{json,md}` and, by `draw`, the figure `<out>/<stem>.{png,svg}`.
pub(crate) fn write_result<T: serde::Serialize>(
    out: &Path,
    stem: &str,
    value: &T,
    markdown: String,
    draw: impl FnOnce(&Path, &T) -> Result<()>,
) -> Result<()> {
    let stem: PathBuf = out.join(stem);
    std::fs::write(
        with_ext(&stem, "json"),
        serde_json::to_string_pretty(value)?,
    )?;
    std::fs::write(with_ext(&stem, "md"), markdown)?;
    draw(&stem, value)
}

/// Reads `<out>/<stem>.json`, written by this crate, as a `what`.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(
    out: &Path,
    stem: &str,
    what: &str,
) -> Result<T> {
    let json = with_ext(&out.join(stem), "json");
    let text = std::fs::read_to_string(&json)
        .with_context(|| format!("cannot read {}", json.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not {what}", json.display()))
}

pub(crate) fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut p = stem.as_os_str().to_owned();
    p.push(".");
    p.push(ext);
    PathBuf::from(p)
}
