//! The fault suite: the real binaries, killed, stalled and fed bad frames mid-run. In every
//! case the report is written, `frames_lost` is exactly the frames missing at the classifier
//! (checked against a recording of the labels the run published), the restart log accounts for
//! them, and no iceoryx2 file of the run remains. Every case runs under each wake strategy:
//! block, predictive (both with the default real-time scheduling, where granted), and spin
//! (under the normal scheduler: spinning under SCHED_FIFO is refused).

use std::collections::BTreeSet;
use std::path::Path;
use std::time::{Duration, Instant};

use seeker_system::{Run, bin, count as u, ok, recorded_labels, run_files, vision_recording};

/// The sequence numbers a recording of labels holds (a cut-short one read as far as it goes).
fn recorded_seqs(path: &Path) -> BTreeSet<u64> {
    recorded_labels(path).iter().map(|l| l.header.seq).collect()
}

/// What every faulty run must show: a report with status ok, every published frame classified
/// or counted lost, and nothing left behind.
fn check_accounting(r: &serde_json::Value, run_pid: u32) {
    assert_eq!(r["status"], "ok", "{r:#}");
    assert!(r["error"].is_null(), "{r:#}");
    assert_eq!(
        u(r, "frames_classified") + u(r, "frames_lost"),
        u(r, "frames_published"),
        "{r:#}"
    );
    assert_eq!(run_files(run_pid), Vec::<std::path::PathBuf>::new());
}

/// One line of the fault table (`cargo test --test faults -- --nocapture` prints them all).
fn table_row(wake: &[&str], case: &str, expected_lost: u64, r: &serde_json::Value, run_pid: u32) {
    // Every stage waited as it was told.
    let asked = wake[1];
    let stages = r["wake"].as_object().expect("the report's wake");
    for stage in ["ekf-tracker", "feature-server", "crf-classifier"] {
        if let Some(w) = stages.get(stage) {
            assert_eq!(w["strategy"], asked, "{stage}: {r:#}");
        }
    }
    let downtimes: Vec<String> = r["restart_log"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|e| {
            e["downtime_ms"]
                .as_f64()
                .map_or("-".to_string(), |d| format!("{d:.0}"))
        })
        .collect();
    println!(
        "fault | {case} | wake {asked} | expected lost {expected_lost} | reported lost {} | downtime ms [{}] | files left {}",
        u(r, "frames_lost"),
        downtimes.join(", "),
        run_files(run_pid).len()
    );
}

fn restarts_of<'a>(r: &'a serde_json::Value, service: &str) -> Vec<&'a serde_json::Value> {
    r["restart_log"]
        .as_array()
        .expect("restart_log")
        .iter()
        .filter(|e| e["service"] == service)
        .collect()
}

/// Kills `service` with SIGKILL `times` times, `gap` apart, in a 10 s live run recording its
/// labels; returns the report, the labels recorded and the run's pid.
fn kill_mid_run(
    service: &str,
    times: usize,
    wake: &[&str],
) -> (serde_json::Value, BTreeSet<u64>, u32) {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let run = Run::start_with(
        wake,
        &["--seconds", "10", "--record", &rec_arg],
        &["vision-sim", service],
    );
    for _ in 0..times {
        std::thread::sleep(Duration::from_millis(2_500));
        run.kill_and_await_restart(service);
    }
    let pid = run.pid;
    let (r, _) = run.finish();
    let seqs = recorded_seqs(&rec);
    (r, seqs, pid)
}

/// The stage kills: each stage once, the source and the classifier twice. The frames the
/// recording misses are the frames the report counts lost, and the restart log sums to them.
fn check_stage_kill(service: &str, times: usize, wake: &[&str]) {
    let (r, recorded, pid) = kill_mid_run(service, times, wake);
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), 600, "{r:#}");
    assert_eq!(r["restarts_by_service"][service], times as u64, "{r:#}");
    let log = restarts_of(&r, service);
    assert_eq!(log.len(), times, "{r:#}");
    for entry in &log {
        assert_eq!(entry["cause"], "signal 9");
        assert!(
            entry["downtime_ms"].as_f64().is_some_and(|d| d > 0.0),
            "{r:#}"
        );
    }
    let lost = u(&r, "frames_lost");
    let logged: u64 = log.iter().map(|e| e["frames_lost"].as_u64().unwrap()).sum();
    assert_eq!(
        logged, lost,
        "the restart log accounts for every frame lost: {r:#}"
    );
    assert!(lost > 0 && lost < 60 * times as u64, "{r:#}");
    let missing = 600 - recorded.len() as u64;
    table_row(
        wake,
        &format!("kill -9 {service} ×{times}"),
        missing,
        &r,
        pid,
    );
    if service == "crf-classifier" {
        // A label still waiting in the recorder's buffer vanishes with the killed classifier
        // that published it, and a kill between the ledger's append and the send leaves a
        // label counted and never sent: the recording may miss one label per kill that was
        // classified, never hold one the report counts lost.
        assert!(
            (lost..=lost + times as u64).contains(&missing),
            "missing {missing}, lost {lost}: {r:#}"
        );
    } else {
        assert_eq!(missing, lost, "{r:#}");
    }
}

fn the_source_killed_twice_resumes_on_its_clock(wake: &[&str]) {
    check_stage_kill("vision-sim", 2, wake);
}

fn a_killed_tracker_loses_only_its_outage(wake: &[&str]) {
    check_stage_kill("ekf-tracker", 1, wake);
}

fn a_killed_feature_server_loses_only_its_outage(wake: &[&str]) {
    check_stage_kill("feature-server", 1, wake);
}

fn the_classifier_killed_twice_resumes_its_statistics(wake: &[&str]) {
    check_stage_kill("crf-classifier", 2, wake);
}

fn a_killed_recorder_loses_only_its_outage_and_keeps_what_it_wrote(wake: &[&str]) {
    let (r, recorded, pid) = kill_mid_run("recorder", 1, wake);
    check_accounting(&r, pid);
    assert_eq!(
        u(&r, "frames_lost"),
        0,
        "the pipeline itself lost nothing: {r:#}"
    );
    let log = restarts_of(&r, "recorder");
    assert_eq!(log.len(), 1, "{r:#}");
    let missing = 600 - recorded.len() as u64;
    table_row(
        wake,
        "kill -9 recorder (lost from the recording)",
        missing,
        &r,
        pid,
    );
    println!(
        "fault | recorder restart_log frames_lost {}",
        log[0]["frames_lost"]
    );
    assert_eq!(log[0]["frames_lost"].as_u64(), Some(missing), "{r:#}");
    assert!(missing > 0 && missing < 60, "{r:#}");
    // Before the crash and after the restart, everything is there: one gap, no truncation.
    let first_gap = (0..600).find(|s| !recorded.contains(s)).unwrap();
    assert!(
        first_gap > 100,
        "what was recorded before the crash was kept"
    );
    assert!((first_gap + missing..600).all(|s| recorded.contains(&s)));
}

fn a_killed_replay_resumes_on_its_clock(wake: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    vision_recording(d, "rec.mcap", 91, 10);
    let source = format!("replay:{}", d.join("rec.mcap").display());
    let labels = d.join("labels.mcap").display().to_string();
    let run = Run::start_with(
        wake,
        &["--source", &source, "--record", &labels],
        &["replay"],
    );
    std::thread::sleep(Duration::from_millis(3_000));
    run.kill_and_await_restart("replay");
    let pid = run.pid;
    let (r, _) = run.finish();
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), 600, "{r:#}");
    let lost = u(&r, "frames_lost");
    assert!(lost > 0 && lost < 60, "{r:#}");
    let log = restarts_of(&r, "replay");
    assert_eq!(log.len(), 1);
    assert_eq!(log[0]["frames_lost"].as_u64(), Some(lost));
    let recorded = recorded_seqs(&d.join("labels.mcap"));
    table_row(wake, "kill -9 replay", 600 - recorded.len() as u64, &r, pid);
    assert_eq!(600 - recorded.len() as u64, lost);
}

fn a_stalled_stage_loses_what_its_buffer_cannot_hold_and_the_count_is_exact(wake: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let run = Run::start_with(
        wake,
        &["--seconds", "8", "--record", &rec_arg],
        &["vision-sim", "feature-server"],
    );
    std::thread::sleep(Duration::from_millis(2_000));
    let pid = run.signal("feature-server", libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(2_000));
    // SAFETY: kill(2) of the process stopped above.
    unsafe { libc::kill(pid as i32, libc::SIGCONT) };
    let run_pid = run.pid;
    let (r, _) = run.finish();
    check_accounting(&r, run_pid);
    assert_eq!(u(&r, "restarts"), 0, "a stall is not a crash: {r:#}");
    let lost = u(&r, "frames_lost");
    // 120 frames came during the stall; the feature server's buffer kept the newest 16.
    assert!((80..=120).contains(&lost), "{r:#}");
    let recorded = recorded_seqs(&rec);
    table_row(
        wake,
        "SIGSTOP feature-server 2 s",
        480 - recorded.len() as u64,
        &r,
        run_pid,
    );
    assert_eq!(480 - recorded.len() as u64, lost, "{r:#}");
    assert!(
        u(&r, "deadline_misses") > 0,
        "the buffered frames were late: {r:#}"
    );
}

fn malformed_frames_on_the_bus_are_dropped_and_counted(wake: &[&str]) {
    let run = Run::start_with(wake, &["--seconds", "6"], &["vision-sim", "feature-server"]);
    std::thread::sleep(Duration::from_millis(1_500));
    let (prefix, root) = run.bus();
    let misbehave = |kind: &str| {
        let out = std::process::Command::new(bin("seeker-misbehave"))
            .args(["--kind", kind, "--count", "5"])
            .env("SEEKER_BUS_PREFIX", &prefix)
            .env("SEEKER_BUS_ROOT", &root)
            .output()
            .expect("the misbehaving node runs");
        ok(&out)
    };
    assert_eq!(misbehave("nan-track").trim(), "sent 5");
    // Another layout version is refused by iceoryx2 when the publisher opens the service.
    let old = misbehave("old-layout");
    assert!(old.starts_with("refused:"), "{old}");
    let pid = run.pid;
    let (r, _) = run.finish();
    check_accounting(&r, pid);
    table_row(
        wake,
        "5 NaN track frames + an old-layout publisher",
        0,
        &r,
        pid,
    );
    assert_eq!(r["malformed_frames"]["feature-server"], 5, "{r:#}");
    assert_eq!(u(&r, "frames_published"), 360);
    assert_eq!(u(&r, "frames_lost"), 0, "{r:#}");
}

fn a_killed_supervisors_files_are_removed_by_the_next_run(wake: &[&str]) {
    let run = Run::start_with(wake, &["--seconds", "0"], &["vision-sim", "crf-classifier"]);
    std::thread::sleep(Duration::from_millis(1_000));
    let services: Vec<u32> = seeker_system::children(run.pid)
        .into_iter()
        .map(|(p, _)| p)
        .collect();
    let dead = run.kill_supervisor();
    // Its services end with it (they are told by SIGTERM when their parent dies).
    let until = Instant::now() + Duration::from_secs(20);
    let alive = |p: &u32| {
        std::fs::read_to_string(format!("/proc/{p}/stat"))
            .is_ok_and(|s| s.split_whitespace().nth(2).is_none_or(|st| st != "Z"))
    };
    while services.iter().any(alive) {
        assert!(
            Instant::now() < until,
            "the dead supervisor's services lived on"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        !run_files(dead).is_empty(),
        "a killed supervisor cleans nothing"
    );
    let next = Run::start_with(wake, &["--seconds", "1"], &[]);
    let next_pid = next.pid;
    let (r, stderr) = next.finish();
    assert_eq!(r["status"], "ok");
    let said = format!("of a dead run (supervisor pid {dead})");
    let line = stderr
        .lines()
        .find(|l| l.contains(&said))
        .unwrap_or_else(|| panic!("the next run said nothing of the dead one:\n{stderr}"));
    let removed: u64 = line
        .split_whitespace()
        .nth(2)
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(removed > 0, "{line}");
    println!("fault | kill -9 supervisor | next run: {line}");
    assert_eq!(run_files(dead), Vec::<std::path::PathBuf>::new());
    assert_eq!(run_files(next_pid), Vec::<std::path::PathBuf>::new());
}

/// Every case, once per wake strategy.
macro_rules! under_each_wake {
    ($($case:ident),* $(,)?) => {
        mod block {
            $(#[test] fn $case() { super::$case(&["--wake", "block"]) })*
        }
        mod predictive {
            $(#[test] fn $case() { super::$case(&["--wake", "predictive"]) })*
        }
        mod spin {
            $(#[test] fn $case() { super::$case(&["--wake", "spin", "--no-realtime"]) })*
        }
    };
}

under_each_wake!(
    the_source_killed_twice_resumes_on_its_clock,
    a_killed_tracker_loses_only_its_outage,
    a_killed_feature_server_loses_only_its_outage,
    the_classifier_killed_twice_resumes_its_statistics,
    a_killed_recorder_loses_only_its_outage_and_keeps_what_it_wrote,
    a_killed_replay_resumes_on_its_clock,
    a_stalled_stage_loses_what_its_buffer_cannot_hold_and_the_count_is_exact,
    malformed_frames_on_the_bus_are_dropped_and_counted,
    a_killed_supervisors_files_are_removed_by_the_next_run,
);
