//! python-crfsuite as a peer: `benches/crfsuite_real.py` (carried in the binary) run on files in
//! CRFsuite's data format, fitting CRFsuite's defaults and ℓ1 with c1 on a hold-out, and
//! tagging what it is given. `real` (the real match) and `soccer` (every robot's chain) write
//! the files and score the labels it returns.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail, ensure};
use serde::Deserialize;

/// Where to run the peer.
#[derive(Debug, Clone)]
pub struct Peer {
    /// A Python with `pycrfsuite` (`pip install -r tools/real-data/requirements.txt`).
    pub python: std::path::PathBuf,
    /// Scratch directory for the scripts and the CRFsuite files.
    pub work: std::path::PathBuf,
}

/// The scripts, carried in the binary so that the benchmark runs from anywhere.
const SCRIPTS: [(&str, &str); 2] = [
    (
        "crfsuite_real.py",
        include_str!("../../../benches/crfsuite_real.py"),
    ),
    (
        "crfsuite_compare.py",
        include_str!("../../../benches/crfsuite_compare.py"),
    ),
];

impl Peer {
    /// Fails, before an hour's benchmark, if `pycrfsuite` is missing; writes the scripts.
    pub fn check(&self) -> Result<()> {
        for (name, text) in SCRIPTS {
            let path = self.work.join(name);
            std::fs::write(&path, text)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let output = Command::new(&self.python)
            .args(["-c", "import pycrfsuite"])
            .output()
            .with_context(|| format!("cannot run {}", self.python.display()))?;
        ensure!(
            output.status.success(),
            "{} cannot import pycrfsuite (pip install -r tools/real-data/requirements.txt): {}",
            self.python.display(),
            String::from_utf8_lossy(&output.stderr).trim()
        );
        Ok(())
    }
}

/// What the script says of one fit.
#[derive(Debug, Deserialize)]
pub(crate) struct Fitted {
    pub method: String,
    pub fit_s: f64,
    pub fitted: String,
    /// Per predicted file (by name), one CRFsuite label per item.
    pub predictions: std::collections::BTreeMap<String, Vec<String>>,
}

/// Runs `benches/crfsuite_real.py` (written by [`Peer::check`]): its two fits on `fit`, c1
/// chosen on `holdout`, each tagging every `(name, file)` of `tags`.
pub(crate) fn run_peer(
    peer: &Peer,
    fit: &Path,
    holdout: &Path,
    tags: &[(String, std::path::PathBuf)],
    quick: bool,
) -> Result<Vec<Fitted>> {
    let script = peer.work.join(SCRIPTS[0].0);
    let mut command = Command::new(&peer.python);
    command
        .arg(&script)
        .arg("--fit")
        .arg(fit)
        .arg("--holdout")
        .arg(holdout);
    if quick {
        command.args(["--c1", QUICK_C1]);
    }
    for (name, path) in tags {
        command
            .arg("--tag")
            .arg(format!("{name}={}", path.display()));
    }
    let output = command
        .output()
        .with_context(|| format!("cannot run {} {}", peer.python.display(), script.display()))?;
    if !output.status.success() {
        bail!(
            "{} failed ({}): {}",
            SCRIPTS[0].0,
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    let out: Output = serde_json::from_slice(&output.stdout)
        .with_context(|| format!("{} printed no report", SCRIPTS[0].0))?;
    Ok(out.fits)
}

#[derive(Debug, Deserialize)]
struct Output {
    fits: Vec<Fitted>,
}

/// The c1 a quick run's tuned fit tries (the script's grid has six).
const QUICK_C1: &str = "1,10";
