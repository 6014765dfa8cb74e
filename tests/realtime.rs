//! Real-time scheduling, asked for and refused. Where the system grants SCHED_FIFO, each service
//! runs at its planned priority (the source highest, each stage one below the stage it waits
//! for); where it refuses, the run goes on under the normal scheduler, says why, and loses
//! nothing for it.

use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};

use seeker_system::{Run, await_labels, bin, workspace};

const CAP_SYS_NICE: libc::c_ulong = 23;

/// A supervisor that can never get SCHED_FIFO: RLIMIT_RTPRIO 0, and CAP_SYS_NICE out of its
/// bounding set (so that not even root's exec regains it) — for it and all its children.
fn refused_supervisor(args: &[&str]) -> Command {
    let mut cmd = Command::new(bin("supervisor"));
    cmd.current_dir(workspace())
        .arg("--config")
        .arg(workspace().join("deploy/pipeline.toml"))
        .args(args)
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: only async-signal-safe calls (setrlimit, prctl) between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let zero = libc::rlimit {
                rlim_cur: 0,
                rlim_max: 0,
            };
            if libc::setrlimit(libc::RLIMIT_RTPRIO, &zero) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // Fails with EPERM without CAP_SETPCAP: then the capability was never ours anyway.
            libc::prctl(libc::PR_CAPBSET_DROP, CAP_SYS_NICE, 0, 0, 0);
            Ok(())
        });
    }
    cmd
}

fn run_refused(args: &[&str]) -> (serde_json::Value, String) {
    let out = refused_supervisor(args).output().expect("supervisor runs");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{stderr}");
    let report = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("no JSON report ({e}):\n{stderr}"));
    (report, stderr)
}

const CHAIN: [&str; 4] = [
    "vision-sim",
    "ekf-tracker",
    "feature-server",
    "crf-classifier",
];

fn assert_nothing_lost(r: &serde_json::Value) {
    assert_eq!(r["status"], "ok", "{r:#}");
    assert_eq!(r["frames_published"], 180, "{r:#}");
    assert_eq!(r["frames_classified"], 180, "{r:#}");
    assert_eq!(r["frames_lost"], 0, "{r:#}");
}

/// The default (`wake = "auto"`, `realtime = true`) where SCHED_FIFO is refused: every service
/// says so with the limit that refused it, blocks instead of predicting, and every frame is
/// labelled.
#[test]
fn refused_realtime_falls_back_to_blocking_and_loses_nothing() {
    let (r, stderr) = run_refused(&["--seconds", "3"]);
    assert_nothing_lost(&r);
    for service in CHAIN {
        let rt = r["realtime"][service].as_str().unwrap_or_default();
        assert!(
            rt.starts_with("refused SCHED_FIFO") && rt.contains("RLIMIT_RTPRIO 0"),
            "{service}: {rt:?}"
        );
        assert_eq!(r["wake"][service]["strategy"], "block", "{service}: {r:#}");
        assert_eq!(r["wake"][service]["spin_ns"], 0, "{service}");
    }
    assert!(
        stderr.contains("real-time scheduling refused"),
        "the warning: {stderr}"
    );
}

/// Predictive asked for explicitly, SCHED_FIFO refused: it predicts under the normal scheduler,
/// and still delivers every frame.
#[test]
fn refused_realtime_with_predictive_asked_for_still_delivers_every_frame() {
    let (r, _) = run_refused(&["--seconds", "3", "--wake", "predictive", "--realtime"]);
    assert_nothing_lost(&r);
    for service in &CHAIN[1..] {
        assert_eq!(r["wake"][service]["strategy"], "predictive", "{r:#}");
        let rt = r["realtime"][service].as_str().unwrap_or_default();
        assert!(rt.starts_with("refused"), "{service}: {rt:?}");
    }
    let tracker = &r["wake"]["ekf-tracker"];
    assert!(tracker["windows"].as_u64().unwrap() > 0, "{r:#}");
}

fn scheduling_of(pid: u32) -> (i32, i32) {
    // SAFETY: plain queries of another process's scheduling; `param` is writable.
    unsafe {
        let policy = libc::sched_getscheduler(pid as i32);
        let mut param = libc::sched_param { sched_priority: 0 };
        libc::sched_getparam(pid as i32, &mut param);
        (policy, param.sched_priority)
    }
}

/// The default where nothing is taken away: each running service's actual scheduling is what
/// its report line says — SCHED_FIFO along the chain (53, 52, 51, 50) where granted, the normal
/// scheduler with the reason where not.
#[test]
fn each_service_runs_at_its_planned_priority_or_says_why_not() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let run = Run::start(
        &["--seconds", "4", "--record", rec.to_str().unwrap()],
        &CHAIN,
    );
    // A label came out: every service of the chain has set its scheduling and taken a frame.
    await_labels(&rec, 1);
    let seen: Vec<(i32, i32)> = CHAIN
        .iter()
        .map(|s| scheduling_of(run.pid_of(s).expect("running")))
        .collect();
    let (supervisor_policy, _) = scheduling_of(run.pid);
    let (r, _) = run.finish();
    assert_eq!(r["status"], "ok", "{r:#}");
    assert_eq!(
        supervisor_policy,
        libc::SCHED_OTHER,
        "the supervisor stays normal"
    );
    for (service, (policy, priority)) in CHAIN.iter().zip(&seen) {
        let said = r["realtime"][service].as_str().unwrap_or_default();
        if said.starts_with("SCHED_FIFO") {
            assert_eq!(*policy, libc::SCHED_FIFO, "{service}");
            assert!(
                said.starts_with(&format!("SCHED_FIFO {priority},")),
                "{said}"
            );
            assert_eq!(r["wake"][service]["strategy"], "predictive", "{service}");
        } else {
            assert!(said.starts_with("refused"), "{service}: {said:?}");
            assert_eq!(*policy, libc::SCHED_OTHER, "{service}");
            assert_eq!(r["wake"][service]["strategy"], "block", "{service}");
        }
    }
    if seen.iter().all(|(p, _)| *p == libc::SCHED_FIFO) {
        let priorities: Vec<i32> = seen.iter().map(|(_, p)| *p).collect();
        assert_eq!(priorities, [53, 52, 51, 50], "upstream above downstream");
    }
}

/// Spinning under SCHED_FIFO would starve the supervisor: refused before anything starts.
#[test]
fn spin_under_realtime_is_refused_by_name() {
    let out = Command::new(bin("supervisor"))
        .current_dir(workspace())
        .args(["--config", "deploy/pipeline.toml", "--wake", "spin"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--no-realtime"), "{stderr}");
}
