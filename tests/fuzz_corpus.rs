//! Replays every fuzz corpus and regression input (`fuzz/corpus/<target>/`,
//! `fuzz/regressions/<target>/`) through its target's body on stable Rust: what the fuzzer
//! once found, or started from, must still be handled without a panic. No fuzzing here:
//! `fuzz/run.sh` fuzzes.

use seeker_system::fuzz::TARGETS;
use seeker_system::workspace;

#[test]
fn every_corpus_and_regression_input_is_handled() {
    for (name, body) in TARGETS {
        let mut inputs = Vec::new();
        for dir in ["fuzz/corpus", "fuzz/regressions"] {
            let dir = workspace().join(dir).join(name);
            for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                inputs.push(entry.path());
            }
        }
        inputs.sort();
        assert!(
            !inputs.is_empty(),
            "target {name} has no corpus in fuzz/corpus/{name}: the seeds are part of the repository"
        );
        for path in &inputs {
            let data = std::fs::read(path).unwrap();
            let outcome = std::panic::catch_unwind(|| body(&data));
            assert!(outcome.is_ok(), "{name}: {} panicked", path.display());
        }
        println!("{name}: {} inputs", inputs.len());
    }
}
