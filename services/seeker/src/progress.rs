//! Progress bars on stderr; hidden when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressStyle};

pub fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// One step of an activity model's path: on the bar, and in the log (`RUST_LOG=info`) where
/// no terminal shows the bar.
pub fn activity_step(bar: &ProgressBar, what: &str, step: &seeker_crf::path::PathStep) {
    bar.inc(1);
    bar.set_message(format!(
        "{what}: λ {:.3e}, {} active, hold-out error {:.3}",
        step.lambda, step.active, step.holdout_error
    ));
    tracing::info!(
        what,
        step = step.step,
        lambda = step.lambda,
        active = step.active,
        holdout_error = step.holdout_error,
        iterations = step.iterations,
        evaluations = step.evaluations,
        seconds = step.seconds,
        "activity path step"
    );
}
