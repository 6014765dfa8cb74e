//! The pipeline split across two hosts: the tests make their own, two network namespaces
//! joined by a veth pair (iproute2's `ip netns`, `ip link … type veth`), and remove them after
//! themselves, after a failure too. Host A runs the source and the tracker and forwards the
//! tracks (`--forward track`); host B takes them from its bridge (`--source bridge:track`) and
//! runs the feature server and the classifier. Traffic goes only between the two namespaces.
//! The hosts meet over TLS with certificates made by `deploy/make-certs.sh`, as a user's do
//! (one test chooses plain TCP); a visitor (`seeker peek`) tries the doors from outside.

use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::Duration;

use seeker_system::netns::Hosts;
use seeker_system::{
    await_labels, bin, count as u, failed, ok, recorded_labels, run_files, workspace,
};

/// The zenoh endpoint host B listens on, over TLS or plain TCP.
fn zenoh_endpoint(hosts: &Hosts, doors: Doors) -> String {
    let scheme = match doors {
        Doors::Tls => "tls",
        Doors::Plain => "tcp",
    };
    format!("{scheme}/{}:7447", hosts.addr_b)
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Doors {
    /// The committed config's: TLS, a certificate per host from the run's own authority.
    Tls,
    /// Plain TCP, chosen in the config.
    Plain,
}

/// `deploy/make-certs.sh DIR HOSTS…`, as the README has a user do.
fn make_certs(dir: &Path, hosts: &[&str]) {
    let out = std::process::Command::new(workspace().join("deploy/make-certs.sh"))
        .arg(dir)
        .args(hosts)
        .output()
        .expect("deploy/make-certs.sh runs");
    ok(&out);
}

/// A supervisor's JSON report and stderr, asserting it exited 0.
fn finish(child: Child, host: &str) -> (serde_json::Value, String) {
    let pid = child.id();
    let out = child.wait_with_output().expect("supervisor ends");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = ok(&out);
    let report = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("host {host}: no JSON report ({e}):\n{stdout}\n{stderr}"));
    assert_eq!(
        run_files(pid),
        Vec::<PathBuf>::new(),
        "host {host} left files"
    );
    (report, stderr)
}

fn labelled_seqs(path: &Path) -> Vec<u64> {
    recorded_labels(path).iter().map(|l| l.header.seq).collect()
}

/// Every frame host A published is on host B or counted lost there, exactly, and the frames
/// flowed to the end: the last one arrived.
fn assert_counted_end_to_end(a: &serde_json::Value, b: &serde_json::Value, labelled: &[u64]) {
    assert_eq!(u(b, "frames_published"), u(a, "frames_published"), "{b:#}");
    assert_eq!(labelled.len() as u64, u(b, "frames_classified"), "{b:#}");
    assert_eq!(
        u(b, "frames_lost"),
        u(b, "frames_published") - labelled.len() as u64,
        "{b:#}"
    );
    assert_eq!(*labelled.last().unwrap(), u(a, "frames_published") - 1);
}

/// The committed config, its `[hosts]` placement (vision-pc: source and tracker; recognizer:
/// feature server and classifier) given this test's endpoint and run name; with TLS, its
/// certificates made in `DIR/certs` (host B's for the address it is reached at).
fn placed_config(dir: &Path, hosts: &Hosts, run: &str, doors: Doors) -> PathBuf {
    let committed = std::fs::read_to_string(workspace().join("deploy/pipeline.toml")).unwrap();
    let endpoint = "tls/192.168.10.2:7447";
    for moved in [endpoint, "deploy/certs/", "plain = false"] {
        assert!(
            committed.contains(moved),
            "the committed [net] or [hosts] moved: {moved}"
        );
    }
    let certs = dir.join("certs");
    let mut text = committed
        .replace(endpoint, &zenoh_endpoint(hosts, doors))
        .replace("run = \"seeker\"", &format!("run = {run:?}"))
        .replace("deploy/certs/", &format!("{}/", certs.display()));
    match doors {
        Doors::Tls => make_certs(
            &certs,
            &["vision-pc", &format!("recognizer@{}", hosts.addr_b)],
        ),
        Doors::Plain => text = text.replace("plain = false", "plain = true"),
    }
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Host B (the recognizer, recording its labels), then host A (the vision PC, sending
/// `seconds` of live game, or with `a_args` a replay), each started with `--host` and the
/// same config; `both` go to both.
struct Split {
    hosts: Hosts,
    a: Child,
    b: Child,
    labels: PathBuf,
    dir: tempfile::TempDir,
}

fn split(tag: u8, doors: Doors, a_args: &[&str], both: &[&str]) -> Split {
    let hosts = Hosts::new(tag);
    let dir = tempfile::tempdir().unwrap();
    let labels = dir.path().join("labels.mcap");
    let config = placed_config(dir.path(), &hosts, &format!("t{tag}"), doors);
    let mut b_args = vec!["--host", "recognizer", "--record", labels.to_str().unwrap()];
    b_args.extend(both);
    let b = hosts.supervisor(&hosts.b.clone(), &config, &b_args);
    let mut a_args = [&["--host", "vision-pc"], a_args].concat();
    a_args.extend(both);
    let a = hosts.supervisor(&hosts.a.clone(), &config, &a_args);
    Split {
        hosts,
        a,
        b,
        labels,
        dir,
    }
}

fn live_split(tag: u8, seconds: u32) -> Split {
    split(tag, Doors::Tls, &["--seconds", &seconds.to_string()], &[])
}

/// Over TLS, both hosts proving themselves with the certificates `deploy/make-certs.sh` made.
#[test]
fn the_split_pipeline_runs_ten_seconds_at_60_hz_with_no_frame_lost() {
    let s = live_split(1, 10);
    let (a, a_err) = finish(s.a, "A");
    let (b, b_err) = finish(s.b, "B");
    assert_eq!(a["status"], "ok", "{a:#}\n{a_err}");
    assert_eq!(b["status"], "ok", "{b:#}\n{b_err}");
    assert_eq!(u(&a, "frames_published"), 600, "{a:#}");
    assert_eq!(u(&a, "frames_forwarded"), 600, "{a:#}");
    assert_eq!(u(&a, "frames_lost"), 0, "{a:#}");
    assert_eq!(u(&b, "frames_published"), 600, "{b:#}");
    assert_eq!(u(&b, "frames_classified"), 600, "{b:#}");
    assert_eq!(u(&b, "frames_lost"), 0, "{b:#}");
    assert_eq!(labelled_seqs(&s.labels), (0..600).collect::<Vec<_>>());
    // The network hop is timed, and says how.
    let hop = &b["network_hop"];
    assert!(hop["network_us"]["p50"].as_f64().unwrap() > 0.0, "{b:#}");
    assert!(
        hop["network_method"].as_str().unwrap().contains("offset"),
        "{b:#}"
    );
    assert!(hop["round_trip_us"].as_f64().unwrap() > 0.0, "{b:#}");
    eprintln!("network hop over veth: {hop}");
    drop(s.hosts);
}

#[test]
fn a_cut_link_loses_frames_counted_exactly_and_frames_flow_again() {
    let s = live_split(2, 12);
    // Let the frames flow, then cut the link for a second.
    await_labels(&s.labels, 180);
    s.hosts.link("down");
    std::thread::sleep(Duration::from_secs(1));
    s.hosts.link("up");
    let (a, a_err) = finish(s.a, "A");
    let (b, b_err) = finish(s.b, "B");
    assert_eq!(a["status"], "ok", "{a:#}\n{a_err}");
    assert_eq!(b["status"], "ok", "{b:#}\n{b_err}");
    let labelled = labelled_seqs(&s.labels);
    assert_counted_end_to_end(&a, &b, &labelled);
    eprintln!(
        "link cut for 1 s: {} of {} frames lost; network hop {}",
        u(&b, "frames_lost"),
        u(&b, "frames_published"),
        b["network_hop"]["network_us"]
    );
    drop(s.hosts);
}

#[test]
fn a_killed_bridge_is_restarted_and_its_loss_counted() {
    let s = live_split(3, 12);
    await_labels(&s.labels, 180);
    // Host A's bridge: the supervisor is the child of `ip netns exec`'s exec, so its pid.
    let children = seeker_system::children(s.a.id());
    let (bridge, _) = children
        .iter()
        .find(|(_, name)| name == "bridge")
        .expect("host A runs its bridge");
    // SAFETY: kill(2) of a process this test's supervisor started.
    unsafe { libc::kill(*bridge as i32, libc::SIGKILL) };
    let (a, a_err) = finish(s.a, "A");
    let (b, b_err) = finish(s.b, "B");
    assert_eq!(a["status"], "ok", "{a:#}\n{a_err}");
    assert_eq!(b["status"], "ok", "{b:#}\n{b_err}");
    assert_eq!(a["restarts_by_service"]["bridge"], 1, "{a:#}");
    let labelled = labelled_seqs(&s.labels);
    assert_counted_end_to_end(&a, &b, &labelled);
    // Host A counts what its bridges handed to the network, the killed one's frames too, from
    // their ledger: at least every frame B took, and what the kill cost at most B's loss.
    let forwarded = u(&a, "frames_forwarded");
    assert!(forwarded >= labelled.len() as u64, "{a:#}");
    assert_eq!(
        u(&a, "frames_lost"),
        u(&a, "frames_published") - forwarded,
        "{a:#}"
    );
    assert!(u(&a, "frames_lost") <= u(&b, "frames_lost"), "{a:#}\n{b:#}");
    // Its restart log says what the kill cost there, and how long the bridge was down.
    let entry = &a["restart_log"][0];
    assert_eq!(entry["service"], "bridge", "{a:#}");
    assert_eq!(u(entry, "frames_lost"), u(&a, "frames_lost"), "{a:#}");
    assert!(entry["downtime_ms"].as_f64().unwrap() > 0.0, "{a:#}");
    eprintln!(
        "bridge killed: {} of {} frames lost; restart log {}",
        u(&b, "frames_lost"),
        u(&b, "frames_published"),
        a["restart_log"]
    );
    drop(s.hosts);
}

/// At `--rate max` both hosts deliver losslessly: the bridge holds host A back rather than drop,
/// and every frame of a replayed recording is labelled on host B, in order. Over plain TCP,
/// chosen in the config (`[net] plain = true`), and warned of.
#[test]
fn a_lossless_split_run_carries_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let recording = seeker_system::vision_recording(dir.path(), "game.mcap", 7, 30);
    let source = format!("replay:{}", recording.display());
    let s = split(4, Doors::Plain, &["--source", &source], &["--rate", "max"]);
    let (a, a_err) = finish(s.a, "A");
    let (b, b_err) = finish(s.b, "B");
    for err in [&a_err, &b_err] {
        assert!(
            err.contains("plain TCP") && err.contains("any host"),
            "{err}"
        );
    }
    assert_eq!(a["status"], "ok", "{a:#}\n{a_err}");
    assert_eq!(b["status"], "ok", "{b:#}\n{b_err}");
    assert_eq!(u(&a, "frames_published"), 1800, "{a:#}");
    assert_eq!(u(&a, "frames_forwarded"), 1800, "{a:#}");
    assert_eq!(u(&b, "frames_classified"), 1800, "{b:#}");
    assert_eq!(u(&b, "frames_lost"), 0, "{b:#}");
    assert_eq!(labelled_seqs(&s.labels), (0..1800).collect::<Vec<_>>());
    eprintln!(
        "lossless across hosts: {} frames/s on B",
        b["frames_per_second"]
    );
    drop(s.hosts);
}

/// Hosts started at different rates would drop frames in a run that promised none: host B's
/// bridge refuses the first frame, naming both deliveries, and host B's run fails with it (no
/// restart: a restart would only repeat it). Host A's run ends on its own.
#[test]
fn hosts_at_different_rates_fail_with_a_clear_error() {
    let hosts = Hosts::new(5);
    let dir = tempfile::tempdir().unwrap();
    let config = placed_config(dir.path(), &hosts, "t5", Doors::Tls);
    let b = hosts.supervisor(
        &hosts.b.clone(),
        &config,
        &["--host", "recognizer", "--rate", "max"],
    );
    let a = hosts.supervisor(
        &hosts.a.clone(),
        &config,
        &["--host", "vision-pc", "--seconds", "3"],
    );
    let b_pid = b.id();
    let b_out = b.wait_with_output().unwrap();
    let stderr = failed(&b_out);
    let report: serde_json::Value =
        serde_json::from_slice(&b_out.stdout).expect("host B still reports");
    // The report names the service; its own error, relayed on stderr, says why.
    assert!(
        report["error"]
            .as_str()
            .unwrap_or_default()
            .contains("bridge"),
        "{report:#}"
    );
    assert!(
        stderr.contains("sends live") && stderr.contains("lossless") && stderr.contains("--rate"),
        "{stderr}"
    );
    assert_eq!(report["restarts"], 0, "{report:#}");
    assert_eq!(run_files(b_pid), Vec::<PathBuf>::new(), "host B left files");
    let a_pid = a.id();
    let _ = a.wait_with_output().unwrap();
    assert_eq!(run_files(a_pid), Vec::<PathBuf>::new(), "host A left files");
    drop(hosts);
}

/// `seeker peek ARGS` from host A, against host B's listener: its JSON report, or its error.
fn peek(s: &Split, args: &[String]) -> std::process::Child {
    s.hosts
        .command(&s.hosts.a, &bin("seeker"))
        .arg("peek")
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("seeker peek runs")
}

/// A TLS run's doors, tried from outside while it runs: a certificate of another authority and
/// a plain TCP peer are refused (the run's own authority's certificate is let in: the control);
/// and a peer that is let in can use the run's key expressions only: its subscription to
/// everything gets nothing, and its puts onto keys that overlap the run's but are not the
/// run's never reach host B's bridge. The run's accounting stays exact throughout.
#[test]
fn the_doors_let_in_only_the_run_s_certificates_and_its_key_expressions() {
    let s = live_split(6, 20);
    await_labels(&s.labels, 60);
    let certs = s.dir.path().join("certs");
    let other = s.dir.path().join("other-authority");
    // A visitor with a certificate of the run's authority, and an intruder whose certificate
    // another authority signed. The intruder trusts the run's authority, so that only host B's
    // check of the intruder's certificate can keep it out.
    make_certs(&certs, &["visitor"]);
    make_certs(&other, &["intruder"]);
    let path = |p: PathBuf| p.display().to_string();
    let tls = zenoh_endpoint(&s.hosts, Doors::Tls);
    let with = |cert_dir: &Path, name: &str| -> Vec<String> {
        vec![
            "--net-connect".into(),
            tls.clone(),
            "--net-tls-ca".into(),
            path(certs.join("ca.pem")),
            "--net-tls-certificate".into(),
            path(cert_dir.join(format!("{name}.pem"))),
            "--net-tls-key".into(),
            path(cert_dir.join(format!("{name}.key"))),
            "--join-within-s".into(),
            "5".into(),
        ]
    };
    let intruder = peek(&s, &with(&other, "intruder"));
    let plain = peek(
        &s,
        &[
            "--net-plain".into(),
            "--net-connect".into(),
            zenoh_endpoint(&s.hosts, Doors::Plain),
            "--join-within-s".into(),
            "5".into(),
        ],
    );
    let run_track = "seeker/t6/track/*".to_string();
    let mut visitor_args = with(&certs, "visitor");
    visitor_args.extend(
        [
            "--subscribe",
            &run_track,
            "--subscribe",
            "**",
            // Overlaps the run's track key (host B's bridge subscribes to seeker/t6/track/*)
            // without being inside the run's seeker/t6/**.
            "--put",
            "seeker/*/track/seeker.TrackFrame.v9",
            "--until",
            "30",
            "--seconds",
            "60",
        ]
        .map(String::from),
    );
    let visitor = peek(&s, &visitor_args);

    for (who, child) in [("intruder", intruder), ("plain TCP peer", plain)] {
        let out = child.wait_with_output().unwrap();
        let stderr = failed(&out);
        assert!(stderr.contains("not let in"), "{who}: {stderr}");
    }
    let out = visitor.wait_with_output().unwrap();
    let seen: serde_json::Value = serde_json::from_str(&ok(&out)).unwrap();
    assert_eq!(seen["reached"], true, "{seen:#}");
    assert_eq!(seen["received"][0]["key"], run_track.as_str());
    assert!(u(&seen["received"][0], "samples") >= 30, "{seen:#}");
    assert_eq!(seen["received"][1]["key"], "**");
    assert_eq!(u(&seen["received"][1], "samples"), 0, "{seen:#}");
    assert_eq!(u(&seen, "put"), 20, "{seen:#}");

    let (a, a_err) = finish(s.a, "A");
    let (b, b_err) = finish(s.b, "B");
    assert_eq!(a["status"], "ok", "{a:#}\n{a_err}");
    assert_eq!(b["status"], "ok", "{b:#}\n{b_err}");
    // Nothing of the visitor's reached host B's bridge: it refused no frame.
    assert_eq!(b["malformed_frames"], serde_json::json!({}), "{b:#}");
    let labelled = labelled_seqs(&s.labels);
    assert_counted_end_to_end(&a, &b, &labelled);
    drop(s.hosts);
}
