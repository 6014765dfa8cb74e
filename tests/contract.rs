//! The contract between the supervisor and its services is written once, in `seeker-protocol`:
//! no service flag is spelled as a string in any other crate's code. (The supervisor's own
//! options are the user's: its error messages name them, and some share a service flag's name.)

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use seeker_system::{bin, workspace};

/// The `--flags` `supervisor --help` lists.
fn supervisor_options() -> BTreeSet<String> {
    let out = Command::new(bin("supervisor"))
        .arg("--help")
        .output()
        .expect("the supervisor runs");
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout)
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| w.starts_with("--") && w.len() > 2)
        .map(str::to_string)
        .collect()
}

/// The Rust files under `dir`, recursively.
fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_service_flag_is_spelled_outside_the_protocol_crate() {
    let flags = seeker_protocol::service_flags();
    for expected in [
        "--epoch-ns",
        "--from-seq",
        "--segment",
        "--give-up-s",
        "--frame-rate",
    ] {
        assert!(flags.contains(expected), "{expected} in {flags:?}");
    }
    let users = supervisor_options();
    assert!(
        users.contains("--rate") && users.contains("--model"),
        "{users:?}"
    );
    let mut files = Vec::new();
    for floor in ["services", "shared"] {
        for entry in std::fs::read_dir(workspace().join(floor)).unwrap() {
            let src = entry.unwrap().path().join("src");
            if src.is_dir() && !src.starts_with(workspace().join("shared/protocol")) {
                sources(&src, &mut files);
            }
        }
    }
    assert!(files.len() > 50, "found {} sources", files.len());
    let mut spelled = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        // A unit test may spell what it checks.
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (n, line) in code.lines().enumerate() {
            for flag in &flags {
                if line.contains(&format!("\"{flag}\"")) && !users.contains(flag) {
                    spelled.push(format!("{}:{}: {flag}", file.display(), n + 1));
                }
            }
        }
    }
    assert!(
        spelled.is_empty(),
        "service flags spelled outside seeker-protocol:\n{}",
        spelled.join("\n")
    );
}
