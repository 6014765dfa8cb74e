//! The fault suite: the real binaries, killed, stalled and fed bad frames mid-run. In every
//! case the report is written, `frames_lost` is exactly the frames missing at the classifier
//! (checked against a recording of the labels the run published), the restart log accounts for
//! them, and no iceoryx2 file of the run remains. A fault is struck when the recording shows
//! the run has got that far, never after a fixed time, and what a fault may cost is bounded by
//! the outage the test itself measured: nothing here depends on the machine's speed.
//!
//! Every case runs under the default wake strategy (`auto`: predictive where SCHED_FIFO is
//! granted, block where not). The cases where the strategy changes what happens run under each
//! strategy instead — block, predictive (both with the default real-time scheduling, where
//! granted) and spin (under the normal scheduler: spinning under SCHED_FIFO is refused) — which
//! covers both of `auto`'s outcomes: a restarted source (every subscriber downstream learns its
//! new phase), a restarted stage in the middle (its waiter starts over, its neighbours
//! reconnect) and a stall (the burst of buffered frames after it). The tracker's and the
//! classifier's restarts take the same path as the feature server's, the recorder always
//! blocks, and the malformed frames, the replay's restart and the supervisor's files do not
//! depend on how a stage waits.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use seeker_bus::{REALTIME_BUFFER, RECORDER_BUFFER};
use seeker_frames::{LabelFrame, Stage, monotonic_ns};
use seeker_system::{
    Run, await_condition, await_labels, bin, count as u, ok, recorded_labels, run_files,
    vision_recording,
};

/// The live runs' frame period.
const PERIOD_NS: f64 = 1e9 / 60.0;
/// Labels between faults: 2.5 s of game.
const LABELS_BETWEEN_FAULTS: usize = 150;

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
    // Every stage waited as it was told (`auto` resolves to predictive or block).
    let asked = wake.get(1).copied().unwrap_or("auto");
    let stages = r["wake"].as_object().expect("the report's wake");
    for stage in ["ekf-tracker", "feature-server", "crf-classifier"] {
        if let Some(w) = stages.get(stage) {
            let strategy = w["strategy"].as_str().unwrap_or_default();
            let as_told = match asked {
                "auto" => ["predictive", "block"].contains(&strategy),
                _ => strategy == asked,
            };
            assert!(as_told, "{stage} waited by {strategy}, told {asked}: {r:#}");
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

/// One kill: when the test sent it, on the clock the frames are stamped with.
struct Kill {
    at_ns: u64,
}

/// Kills `service` with SIGKILL and waits for its restart.
fn kill(run: &Run, service: &str) -> Kill {
    let at_ns = monotonic_ns();
    run.kill_and_await_restart(service);
    Kill { at_ns }
}

/// Kills `service` once the recording at `rec` holds each of `labels` labels, in turn.
fn kills_at(
    run: &Run,
    rec: &std::path::Path,
    service: &str,
    labels: impl IntoIterator<Item = usize>,
) -> Vec<Kill> {
    labels
        .into_iter()
        .map(|n| {
            await_labels(rec, n);
            kill(run, service)
        })
        .collect()
}

/// The report restarted `service` once per kill, its restart log has an entry for each, and
/// they sum to the frames the run lost, which it returns.
fn check_restart_log(r: &serde_json::Value, service: &str, kills: usize) -> u64 {
    assert_eq!(r["restarts_by_service"][service], kills as u64, "{r:#}");
    let log = restarts_of(r, service);
    assert_eq!(log.len(), kills, "{r:#}");
    for entry in &log {
        assert_eq!(entry["cause"], "signal 9", "{r:#}");
    }
    let lost = u(r, "frames_lost");
    let logged: u64 = log.iter().map(|e| e["frames_lost"].as_u64().unwrap()).sum();
    assert_eq!(
        logged, lost,
        "the restart log accounts for every frame lost: {r:#}"
    );
    lost
}

/// Kills `service` with SIGKILL `times` times, each once another 150 labels are recorded, in a
/// 10 s live run recording its labels; returns the report, the labels recorded, the kills and
/// the run's pid.
fn kill_mid_run(
    service: &str,
    times: usize,
    wake: &[&str],
) -> (serde_json::Value, Vec<LabelFrame>, Vec<Kill>, u32) {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let run = Run::start_with(
        wake,
        &["--seconds", "10", "--record", &rec_arg],
        &["vision-sim", service],
    );
    let kills = kills_at(
        &run,
        &rec,
        service,
        (1..=times).map(|k| k * LABELS_BETWEEN_FAULTS),
    );
    let pid = run.pid;
    let (r, _) = run.finish();
    (r, recorded_labels(&rec), kills, pid)
}

/// What one outage cost at the classifier, read off the recorded labels by `stage`'s stamps:
/// the frames missing between the last label that stage published before the kill and the
/// first after, and the most the outage can explain — the frames due from the kill to that
/// first label, plus the `buffer` the killed process held, plus one at each end.
fn outage(labels: &[LabelFrame], stage: Stage, kill: &Kill) -> (u64, u64) {
    let at = |l: &LabelFrame| l.stamps.published_ns[stage as usize];
    let before = labels.iter().rev().find(|l| at(l) < kill.at_ns);
    let after = labels
        .iter()
        .find(|l| at(l) > kill.at_ns)
        .expect("a label after the restart");
    let next = before.map_or(0, |l| l.header.seq + 1);
    let missing = after.header.seq - next;
    let due = ((at(after) - kill.at_ns) as f64 / PERIOD_NS).ceil() as u64;
    (missing, due + 2)
}

/// Every outage lost only what it must: at most the frames due while the service was down and
/// what its buffer held.
fn check_outages(labels: &[LabelFrame], stage: Stage, buffer: usize, kills: &[Kill]) {
    for (k, kill) in kills.iter().enumerate() {
        let (missing, due) = outage(labels, stage, kill);
        assert!(
            missing <= due + buffer as u64,
            "kill {k}: {missing} frames missing, yet only {due} were due while it was down \
             and its buffer holds {buffer}"
        );
    }
}

/// The stage kills: each stage once, the source and the classifier twice. The frames the
/// recording misses are the frames the report counts lost, the restart log sums to them, and
/// each outage lost only what it explains.
fn check_stage_kill(service: &str, stage: Stage, times: usize, wake: &[&str]) {
    let (r, labels, kills, pid) = kill_mid_run(service, times, wake);
    let recorded: BTreeSet<u64> = labels.iter().map(|l| l.header.seq).collect();
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), 600, "{r:#}");
    let lost = check_restart_log(&r, service, times);
    for entry in restarts_of(&r, service) {
        assert!(
            entry["downtime_ms"].as_f64().is_some_and(|d| d > 0.0),
            "{r:#}"
        );
    }
    // A restart waits at least its backoff (20 ms), longer than a frame.
    assert!(lost > 0, "{r:#}");
    check_outages(&labels, stage, REALTIME_BUFFER, &kills);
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
    check_stage_kill("vision-sim", Stage::Source, 2, wake);
}

fn a_killed_tracker_loses_only_its_outage(wake: &[&str]) {
    check_stage_kill("ekf-tracker", Stage::Tracker, 1, wake);
}

fn a_killed_feature_server_loses_only_its_outage(wake: &[&str]) {
    check_stage_kill("feature-server", Stage::Features, 1, wake);
}

fn the_classifier_killed_twice_resumes_its_statistics(wake: &[&str]) {
    check_stage_kill("crf-classifier", Stage::Classifier, 2, wake);
}

fn a_killed_recorder_loses_only_its_outage_and_keeps_what_it_wrote(wake: &[&str]) {
    let (r, labels, kills, pid) = kill_mid_run("recorder", 1, wake);
    let recorded: BTreeSet<u64> = labels.iter().map(|l| l.header.seq).collect();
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
    assert!(missing > 0, "{r:#}");
    // The labels it missed are those the classifier published while it was down.
    check_outages(&labels, Stage::Classifier, RECORDER_BUFFER, &kills);
    // Before the crash and after the restart, everything is there: one gap, no truncation.
    let first_gap = (0..600).find(|s| !recorded.contains(s)).unwrap();
    assert!(
        first_gap as usize >= LABELS_BETWEEN_FAULTS,
        "what was recorded before the crash was kept: the first gap is at {first_gap}"
    );
    assert!((first_gap + missing..600).all(|s| recorded.contains(&s)));
}

fn a_killed_replay_resumes_on_its_clock(wake: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    vision_recording(d, "rec.mcap", 91, 10);
    let source = format!("replay:{}", d.join("rec.mcap").display());
    let rec = d.join("labels.mcap");
    let labels_arg = rec.display().to_string();
    let run = Run::start_with(
        wake,
        &["--source", &source, "--record", &labels_arg],
        &["replay"],
    );
    await_labels(&rec, LABELS_BETWEEN_FAULTS);
    let kills = [kill(&run, "replay")];
    let pid = run.pid;
    let (r, _) = run.finish();
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), 600, "{r:#}");
    let lost = u(&r, "frames_lost");
    assert!(lost > 0, "{r:#}");
    let log = restarts_of(&r, "replay");
    assert_eq!(log.len(), 1);
    assert_eq!(log[0]["frames_lost"].as_u64(), Some(lost));
    let labels = recorded_labels(&rec);
    check_outages(&labels, Stage::Source, REALTIME_BUFFER, &kills);
    table_row(wake, "kill -9 replay", 600 - labels.len() as u64, &r, pid);
    assert_eq!(600 - labels.len() as u64, lost);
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
    // Frames flow through the whole chain before the stall.
    await_labels(&rec, 60);
    let stopped = Instant::now();
    let pid = run.signal("feature-server", libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(2_000));
    // SAFETY: kill(2) of the process stopped above.
    unsafe { libc::kill(pid as i32, libc::SIGCONT) };
    let stall = stopped.elapsed();
    let run_pid = run.pid;
    let (r, _) = run.finish();
    check_accounting(&r, run_pid);
    assert_eq!(u(&r, "restarts"), 0, "a stall is not a crash: {r:#}");
    let lost = u(&r, "frames_lost");
    // The frames due during the stall: at least its 2 s, at most what the test measured around
    // the two signals. The feature server's buffer kept the newest 16 of them.
    let due = |t: Duration| (t.as_nanos() as f64 / PERIOD_NS) as u64;
    let (least, most) = (due(Duration::from_secs(2)), due(stall));
    let kept = REALTIME_BUFFER as u64;
    assert!(
        (least - kept - 4..=most + 2).contains(&lost),
        "a {stall:?} stall: {least}..{most} frames due, {kept} buffered, {lost} lost: {r:#}"
    );
    let recorded = recorded_labels(&rec).len() as u64;
    table_row(
        wake,
        "SIGSTOP feature-server 2 s",
        480 - recorded,
        &r,
        run_pid,
    );
    assert_eq!(480 - recorded, lost, "{r:#}");
    assert!(
        u(&r, "deadline_misses") > 0,
        "the buffered frames were late: {r:#}"
    );
}

fn malformed_frames_on_the_bus_are_dropped_and_counted(wake: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let run = Run::start_with(
        wake,
        &["--seconds", "6", "--record", &rec_arg],
        &["vision-sim", "feature-server"],
    );
    // The feature server takes frames: a misbehaving publisher reaches it.
    await_labels(&rec, 1);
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
    let alive = |p: &&u32| {
        std::fs::read_to_string(format!("/proc/{p}/stat"))
            .is_ok_and(|s| s.split_whitespace().nth(2).is_none_or(|st| st != "Z"))
    };
    await_condition("the dead supervisor's services to end", || {
        let living: Vec<_> = services.iter().filter(alive).collect();
        if living.is_empty() {
            Ok(())
        } else {
            Err(format!("still alive: {living:?}"))
        }
    });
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

/// The committed config with `key = value` in place of each key's line, written into `dir`.
fn config_with(dir: &std::path::Path, replaced: &[(&str, &str)]) -> std::path::PathBuf {
    let committed =
        std::fs::read_to_string(seeker_system::workspace().join("deploy/pipeline.toml"))
            .expect("the committed config");
    let mut text = String::new();
    let mut found = BTreeSet::new();
    for line in committed.lines() {
        let key = line.split('=').next().map(str::trim).unwrap_or_default();
        match replaced.iter().find(|(k, _)| *k == key) {
            Some((k, v)) => {
                found.insert(*k);
                text.push_str(&format!("{k} = {v}"));
            }
            None => text.push_str(line),
        }
        text.push('\n');
    }
    for (key, _) in replaced {
        assert!(
            found.contains(key),
            "the committed config has no {key:?} line to replace"
        );
    }
    let config = dir.join("pipeline.toml");
    std::fs::write(&config, text).unwrap();
    config
}

/// Restarts are a rate, not a count for the run: with at most 3 restarts in any 5 s, the
/// feature server killed every 2 s of game, 14 times, is restarted every time (a lifetime
/// limit of 3 would have failed the run at the fourth kill), and every frame is accounted for.
/// Its backoff starts over each time, since it has run more than `stable_after_s` = 1 s.
fn a_service_killed_every_two_seconds_is_restarted_within_its_window(wake: &[&str]) {
    const KILLS: usize = 14;
    const LABELS_APART: usize = 120;
    let dir = tempfile::tempdir().unwrap();
    let config = config_with(
        dir.path(),
        &[
            ("max_restarts", "3"),
            ("restart_window_s", "5"),
            ("stable_after_s", "1"),
        ],
    );
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let args: Vec<&str> = wake
        .iter()
        .copied()
        .chain(["--seconds", "40", "--record", &rec_arg])
        .collect();
    let service = "feature-server";
    let run = Run::start_config(&config, &args, &["vision-sim", service]);
    let kills = kills_at(&run, &rec, service, (1..=KILLS).map(|k| k * LABELS_APART));
    let pid = run.pid;
    let (r, _) = run.finish();
    let labels = recorded_labels(&rec);
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), 2400, "{r:#}");
    let lost = check_restart_log(&r, service, KILLS);
    let recorded: BTreeSet<u64> = labels.iter().map(|l| l.header.seq).collect();
    assert_eq!(2400 - recorded.len() as u64, lost, "{r:#}");
    check_outages(&labels, Stage::Features, REALTIME_BUFFER, &kills);
    table_row(
        wake,
        &format!("kill -9 {service} ×{KILLS}, 2 s apart"),
        lost,
        &r,
        pid,
    );
}

/// The ledger stays bounded and keeps its promise across kills. In segments of 30 labels (half
/// a second), the supervisor folds the closed ones into the run's account and deletes them as
/// the run goes, while the classifier is killed 8 times at random moments (60 to 180 labels
/// apart, its backoff at its first step since it has run 1 s; the seed is printed). The recording is checked against the report after every kill's
/// outage: the restart log sums to the frames lost, each outage lost only what it must, and
/// the recording misses exactly the frames the report counts lost, but for at most one label
/// per kill that the ledger took and the killed classifier never sent.
fn the_ledger_folded_as_the_run_goes_keeps_every_label_across_random_kills(wake: &[&str]) {
    const KILLS: usize = 8;
    const SEGMENT: u64 = 30;
    const FRAMES: u64 = 1_800;
    let seed = std::env::var("SEEKER_TEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| monotonic_ns() | 1);
    println!("fault | random kills of the classifier: SEEKER_TEST_SEED={seed}");
    let mut state: u64 = seed;
    let mut next = move |below: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % below
    };
    let dir = tempfile::tempdir().unwrap();
    let config = config_with(
        dir.path(),
        &[
            ("max_restarts", "10"),
            ("stable_after_s", "1"),
            ("ledger_segment_labels", &SEGMENT.to_string()),
        ],
    );
    let rec = dir.path().join("labels.mcap");
    let rec_arg = rec.display().to_string();
    let seconds = (FRAMES / 60).to_string();
    let args: Vec<&str> = wake
        .iter()
        .copied()
        .chain(["--seconds", &seconds, "--record", &rec_arg])
        .collect();
    let service = "crf-classifier";
    let run = Run::start_config(&config, &args, &["vision-sim", service]);
    let mut at = 0;
    let moments: Vec<usize> = (0..KILLS)
        .map(|_| {
            at += 60 + next(121) as usize;
            at
        })
        .collect();
    let kills = kills_at(&run, &rec, service, moments);
    let pid = run.pid;
    let (r, _) = run.finish();
    let labels = recorded_labels(&rec);
    check_accounting(&r, pid);
    assert_eq!(u(&r, "frames_published"), FRAMES, "{r:#}");
    let lost = check_restart_log(&r, service, KILLS);
    let classified = u(&r, "frames_classified");
    // Folded as the run went, not at its end: the last fold leaves a second's labels or so.
    assert!(
        u(&r, "ledger_segments_folded") >= classified / SEGMENT / 2,
        "{r:#}"
    );
    check_outages(&labels, Stage::Classifier, REALTIME_BUFFER, &kills);
    let recorded: BTreeSet<u64> = labels.iter().map(|l| l.header.seq).collect();
    let missing = FRAMES - recorded.len() as u64;
    assert!(
        (lost..=lost + KILLS as u64).contains(&missing),
        "missing {missing}, lost {lost}: {r:#}"
    );
    table_row(
        wake,
        &format!(
            "kill -9 {service} ×{KILLS} at random, {} ledger segments of {SEGMENT} folded",
            u(&r, "ledger_segments_folded")
        ),
        missing,
        &r,
        pid,
    );
}

/// The cases where the wake strategy changes what happens, once per strategy.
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
    a_killed_feature_server_loses_only_its_outage,
    a_stalled_stage_loses_what_its_buffer_cannot_hold_and_the_count_is_exact,
);

/// The rest, under the default wake strategy as a user runs it.
mod default_wake {
    macro_rules! default_wake {
        ($($case:ident),* $(,)?) => {
            $(#[test] fn $case() { super::$case(&[]) })*
        };
    }
    default_wake!(
        a_killed_tracker_loses_only_its_outage,
        the_classifier_killed_twice_resumes_its_statistics,
        a_killed_recorder_loses_only_its_outage_and_keeps_what_it_wrote,
        a_killed_replay_resumes_on_its_clock,
        malformed_frames_on_the_bus_are_dropped_and_counted,
        a_killed_supervisors_files_are_removed_by_the_next_run,
        a_service_killed_every_two_seconds_is_restarted_within_its_window,
        the_ledger_folded_as_the_run_goes_keeps_every_label_across_random_kills,
    );
}
