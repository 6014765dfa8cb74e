//! The league's live feeds end to end, on the project's own network: two hosts (network
//! namespaces joined by a veth pair, `seeker_system::netns`). Host A plays the real RoboCup log
//! onto multicast (`seeker play`, or a sender of faults made here); host B's pipeline takes it
//! off the network (`--source ssl-vision@LINK` or `ssl-tracker#TIGERs@LINK`), tracks (or takes
//! the tracker's tracks), featurizes, classifies and records. What arrives is compared with what
//! the file path reads from the same log, frame for frame, and every datagram is accounted for.

use std::net::Ipv4Addr;
use std::process::Child;

use seeker_frames::{TrackFrame, VisionFrame};
use seeker_league::ssl_log::{self, Records, TYPE_TRACKER_2020, TYPE_VISION_2014};
use seeker_league::ssl_stream;
use seeker_system::netns::Hosts;
use seeker_system::{await_condition, bin, count as u, ok, real_log, workspace};

fn config() -> std::path::PathBuf {
    workspace().join("deploy/pipeline.toml")
}

/// Host B's pipeline on `spec`, recording `topics`, once its live source has joined `group`
/// (it joins the game controller's group before the feed's, so that one is joined too).
fn receive(hosts: &Hosts, spec: &str, args: &[&str], group: Ipv4Addr) -> Child {
    let source = format!("{spec}@{}", hosts.link_b);
    let mut all = vec!["--source", &source];
    all.extend_from_slice(args);
    let child = hosts.supervisor(&hosts.b, &config(), &all);
    let pid = child.id();
    await_condition("host B's live source to join the group", || {
        let running = seeker_system::children(pid)
            .iter()
            .any(|(_, name)| name == "ssl-receive");
        // The plan's short listen has left the group by the time the services start: a
        // membership while ssl-receive runs is ssl-receive's.
        if running && hosts.joined(&hosts.b, group) {
            Ok(())
        } else {
            Err(format!("ssl-receive running: {running}"))
        }
    });
    child
}

/// Plays the real log from host A (`seeker play … ARGS`) to its end.
fn play(hosts: &Hosts, args: &[&str]) -> String {
    let out = hosts
        .command(&hosts.a, &bin("seeker"))
        .arg("play")
        .arg(real_log())
        .args(["--interface", &hosts.link_a])
        .args(args)
        .output()
        .expect("seeker play runs");
    ok(&out)
}

fn finish(child: Child) -> (serde_json::Value, String) {
    let out = child.wait_with_output().expect("supervisor ends");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = ok(&out);
    let report = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("no JSON report ({e}):\n{stdout}\n{stderr}"));
    (report, stderr)
}

fn records(kind: i32) -> Vec<ssl_log::Record> {
    Records::new(ssl_log::open(&real_log()).unwrap())
        .unwrap()
        .map(Result::unwrap)
        .filter(|r| r.message_type == kind)
        .collect()
}

/// Every frame published is classified or counted lost, and the feed's datagrams each became
/// one thing.
fn assert_accounted(report: &serde_json::Value) -> &serde_json::Value {
    assert_eq!(report["status"], "ok", "{report:#}");
    assert_eq!(
        u(report, "frames_classified") + u(report, "frames_lost"),
        u(report, "frames_published"),
        "{report:#}"
    );
    let c = &report["live_feed"]["counts"];
    let refused: u64 = [
        "oversized",
        "malformed",
        "foreign",
        "implausible",
        "other_sender",
        "duplicates",
    ]
    .iter()
    .map(|k| u(c, k))
    .sum();
    // Geometry-only packets make no frame and are no fault.
    let geometry_only = u(c, "datagrams") - refused - u(c, "frames");
    assert!(geometry_only <= u(c, "geometry"), "{c:#}");
    c
}

#[test]
fn the_real_log_played_onto_the_network_is_received_frame_for_frame() {
    let hosts = Hosts::new(21);
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("live.mcap");
    let rec_s = rec.display().to_string();
    // The log's 5 s, its cameras' 145.7 frames a second; the feed ends 7 s after its first frame.
    let run = receive(
        &hosts,
        "ssl-vision",
        &[
            "--rate",
            "145.7",
            "--seconds",
            "7",
            "--record",
            &rec_s,
            "--record-topics",
            "vision,track,labels,referee",
        ],
        *seeker_feed::VISION.ip(),
    );
    // Every feed of the log: vision to its group, the tracker's and the game controller's to
    // theirs (the vision source takes the referee's beside, and no tracker packet).
    let played = play(&hosts, &[]);
    let (report, stderr) = finish(run);
    let c = assert_accounted(&report);

    // What the file path reads from the same log.
    let file = ssl_stream::read_path(&real_log())
        .unwrap()
        .vision_frames()
        .0;
    let recording = seeker_record::Recording::open(&rec).unwrap();
    let live: Vec<VisionFrame> = recording.frames().unwrap();
    assert_eq!(live.len(), file.len() + 1, "{played}\n{stderr}");
    let mut live_sorted: Vec<&VisionFrame> = live[..file.len()].iter().collect();
    // Each frame goes on as its datagram arrives (no frame is held back): the order is the
    // network's, which is the log's record order; the file path orders by capture.
    live_sorted.sort_by(|a, b| {
        let (a, b) = (&a.cameras()[0], &b.cameras()[0]);
        a.t_capture
            .total_cmp(&b.t_capture)
            .then(a.camera_id.cmp(&b.camera_id))
    });
    for (k, (got, want)) in live_sorted.iter().zip(&file).enumerate() {
        assert_eq!(got.cameras(), want.cameras(), "frame {k}");
        assert_eq!(got.t_frame, want.t_frame, "frame {k}");
    }
    // The feed's end: an empty frame at the last frame's time carries the end of stream.
    let end = live.last().unwrap();
    assert!(end.header.end_of_stream() && end.cameras().is_empty());
    let in_record_order: Vec<f64> = records(TYPE_VISION_2014)
        .iter()
        .filter_map(|r| seeker_league::ssl_log::decode_packet(&r.body).unwrap())
        .map(|f| f.t_capture)
        .collect();
    let mut latest = f64::NEG_INFINITY;
    let late = in_record_order
        .iter()
        .filter(|&&t| {
            let behind = t < latest;
            latest = latest.max(t);
            behind
        })
        .count() as u64;

    assert_eq!(
        u(c, "datagrams"),
        records(TYPE_VISION_2014).len() as u64,
        "{c:#}"
    );
    assert_eq!(u(c, "frames"), file.len() as u64);
    assert_eq!(u(c, "late"), late, "{c:#}");
    assert_eq!(u(c, "geometry"), 2);
    for refused in [
        "oversized",
        "malformed",
        "foreign",
        "implausible",
        "other_sender",
        "duplicates",
    ] {
        assert_eq!(u(c, refused), 0, "{refused}: {c:#}");
    }
    assert_eq!(u(&report["live_feed"], "socket_drops"), 0);
    assert_eq!(u(&report, "frames_published"), file.len() as u64 + 1);
    // All 16 robots tracked, and every frame labelled.
    let tracks: Vec<TrackFrame> = recording.frames().unwrap();
    assert_eq!(tracks.iter().map(|t| t.num_agents).max(), Some(16));
    let labels: Vec<seeker_frames::LabelFrame> = recording.frames().unwrap();
    assert_eq!(labels.len() as u64, u(&report, "frames_classified"));

    // The game controller's messages, beside: each newer one once, as the feed reads the log.
    let mut referee = seeker_league::live::RefereeFeed::default();
    let expected: Vec<seeker_frames::RefereeFrame> = records(ssl_log::TYPE_REFEREE_2013)
        .iter()
        .filter_map(|r| referee.take(&r.body, false))
        .collect();
    let got: Vec<seeker_frames::RefereeFrame> = recording.frames().unwrap();
    assert_eq!(
        got.len(),
        expected.len() + 1,
        "the last again ends the stream"
    );
    let same = |a: &seeker_frames::RefereeFrame, b: &seeker_frames::RefereeFrame| {
        (
            a.packet_timestamp_us,
            a.command_counter,
            a.stage,
            a.command,
            a.team,
        ) == (
            b.packet_timestamp_us,
            b.command_counter,
            b.stage,
            b.command,
            b.team,
        )
    };
    assert!(got.iter().zip(&expected).all(|(a, b)| same(a, b)));
    assert!(got.last().unwrap().header.end_of_stream());
    let r = &report["live_feed"]["referee"];
    assert_eq!(
        u(r, "datagrams"),
        records(ssl_log::TYPE_REFEREE_2013).len() as u64
    );
    assert_eq!(u(r, "frames"), expected.len() as u64, "{r:#}");
}

#[test]
fn a_trackers_feed_runs_the_pipeline_in_place_of_the_ekf() {
    let hosts = Hosts::new(22);
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("tracked.mcap");
    let rec_s = rec.display().to_string();
    let run = receive(
        &hosts,
        "ssl-tracker#TIGERs",
        &[
            "--rate",
            "80",
            "--seconds",
            "7",
            "--record",
            &rec_s,
            "--record-topics",
            "track,labels",
        ],
        *seeker_feed::TRACKER.ip(),
    );
    play(&hosts, &["--only", "tracker"]);
    let (report, stderr) = finish(run);
    let c = assert_accounted(&report);
    assert!(
        report["cpu_seconds"].get("ekf-tracker").is_none(),
        "no EKF: {report:#}"
    );

    // The file path: the log's tracker packets through the same stage, in the EKF's slots.
    let mut stage = seeker_frontend::TrackedFeedStage::new(seeker_tracker::Slots::team(
        seeker_frames::TEAM_BLUE,
        3,
    ));
    let mut feed = seeker_league::live::TrackerFeed::new(Some("TIGERs".into()));
    let expected: Vec<TrackFrame> = records(TYPE_TRACKER_2020)
        .iter()
        .filter_map(|r| feed.take(&r.body, false, 0))
        .map(|p| stage.process(&p, 0))
        .collect();
    let live: Vec<TrackFrame> = seeker_record::Recording::open(&rec)
        .unwrap()
        .frames()
        .unwrap();
    assert_eq!(live.len(), expected.len() + 1, "{stderr}");
    for (k, (got, want)) in live.iter().zip(&expected).enumerate() {
        assert_eq!(got.agents(), want.agents(), "frame {k}");
        assert_eq!(
            (got.t_frame, got.ball),
            (want.t_frame, want.ball),
            "frame {k}"
        );
    }
    assert_eq!(
        live.last().unwrap().agents(),
        expected.last().unwrap().agents()
    );
    assert_eq!(u(c, "frames"), expected.len() as u64);
    assert_eq!(u(c, "datagrams"), records(TYPE_TRACKER_2020).len() as u64);
    let uuid = seeker_league::messages::decode_tracker(&records(TYPE_TRACKER_2020)[0].body)
        .unwrap()
        .uuid;
    assert_eq!(report["live_feed"]["followed"], uuid.as_str());
    assert_eq!(expected.iter().map(|t| t.num_agents).max(), Some(16));
}

/// One camera frame of the fault test's game: robot blue 1 moving along x.
fn camera_packet(camera: u32, number: u32, t_capture: f64) -> Vec<u8> {
    use prost::Message;
    use seeker_league::messages::proto;
    proto::SslWrapperPacket {
        detection: Some(proto::SslDetectionFrame {
            frame_number: number,
            t_capture,
            t_sent: t_capture + 0.01,
            camera_id: camera,
            robots_blue: vec![proto::SslDetectionRobot {
                confidence: 0.95,
                robot_id: Some(1),
                x: -2000.0 + 10.0 * number as f32,
                y: 500.0,
                orientation: Some(0.3),
                ..Default::default()
            }],
            ..Default::default()
        }),
        ..Default::default()
    }
    .encode_to_vec()
}

/// What the fault test's sender did, to check the report against.
#[derive(Debug, Default)]
struct Sent {
    datagrams: u64,
    frames: u64,
    duplicates: u64,
    bad_protobuf: u64,
    oversized: u64,
    implausible: u64,
    other_sender: u64,
    reordered: u64,
    missing: u64,
}

/// Camera 0 at 60 Hz for 5 s (its last frame arrives) with every fault of a real network, camera 1 for the first
/// second only, and a second ssl-vision on the same group; host A's link goes down and comes
/// back in the middle.
fn send_faults(hosts: &Hosts, second_sender: Ipv4Addr) -> Sent {
    use prost::Message;
    use seeker_league::messages::proto;
    hosts.enter(&hosts.a);
    let group = seeker_feed::VISION;
    let vision = seeker_feed::Sender::new(Some(&hosts.link_a)).unwrap();
    let other = std::net::UdpSocket::bind((second_sender, 0)).unwrap();
    other.set_multicast_ttl_v4(1).unwrap();
    let mut sent = Sent::default();
    let send = |bytes: &[u8], sent: &mut Sent| {
        vision.send(group, bytes).unwrap();
        sent.datagrams += 1;
    };
    let t0 = 1_700_000_000.0;
    let period = std::time::Duration::from_secs_f64(1.0 / 60.0);
    let start = std::time::Instant::now();
    // The field's geometry first, as ssl-vision sends it.
    let geometry = proto::SslWrapperPacket {
        geometry: Some(proto::SslGeometryData {
            field: proto::SslGeometryFieldSize {
                field_length: 12_040,
                field_width: 9_020,
                ..Default::default()
            },
            ..Default::default()
        }),
        ..Default::default()
    }
    .encode_to_vec();
    send(&geometry, &mut sent);
    let mut held_back: Option<Vec<u8>> = None;
    let down = 150..=185;
    for n in 1..=301u32 {
        let due = start + period * n;
        if let Some(wait) = due.checked_duration_since(std::time::Instant::now()) {
            std::thread::sleep(wait);
        }
        let t = t0 + f64::from(n) / 60.0;
        if n == *down.start() {
            hosts.link("down");
        }
        if down.contains(&n) {
            // Sent into a link that is down: lost.
            sent.missing += 1;
            if n == *down.end() {
                hosts.link("up");
            }
            continue;
        }
        let frame = camera_packet(0, n, t);
        if n % 20 == 0 {
            // 5 % lost on the way.
            sent.missing += 1;
        } else if n % 30 == 5 {
            // This one overtakes by the next.
            held_back = Some(frame);
            sent.reordered += 1;
            sent.frames += 1;
        } else {
            send(&frame, &mut sent);
            sent.frames += 1;
            if let Some(late) = held_back.take() {
                send(&late, &mut sent);
            }
            if n % 25 == 2 {
                send(&frame, &mut sent);
                sent.duplicates += 1;
            }
        }
        if n <= 60 {
            // Camera 1 runs for the first second, then stops.
            send(&camera_packet(1, n, t + 0.004), &mut sent);
            sent.frames += 1;
        }
        match n {
            // Garbage, and packets cut short.
            10 | 70 | 130 | 190 | 250 => {
                send(&[0xff, 0x01, 0x42, 0x00, 0x17, 0x9a, 0xff, 0xff], &mut sent);
                sent.bad_protobuf += 1;
            }
            20 | 80 | 140 => {
                let good = camera_packet(0, 10_000 + n, t);
                send(&good[..good.len() / 2], &mut sent);
                sent.bad_protobuf += 1;
            }
            // Longer than any league message.
            30 | 90 => {
                let mut big = camera_packet(0, 20_000 + n, t);
                big.resize(40_000, 0);
                send(&big, &mut sent);
                sent.oversized += 1;
            }
            // A tracker's and a referee's packets on the vision port.
            40 | 100 => {
                let tracker = proto::TrackerWrapperPacket {
                    uuid: "a-tracker".into(),
                    source_name: Some("TIGERs".into()),
                    tracked_frame: None,
                }
                .encode_to_vec();
                let referee = proto::Referee {
                    packet_timestamp: 1,
                    command_counter: 7,
                    ..Default::default()
                }
                .encode_to_vec();
                send(&tracker, &mut sent);
                send(&referee, &mut sent);
                sent.bad_protobuf += 2;
            }
            // Times no ssl-vision sends.
            50 | 110 => {
                send(&camera_packet(0, 30_000 + n, f64::NAN), &mut sent);
                sent.implausible += 1;
            }
            // Another ssl-vision on the same group.
            60 | 120 | 180 | 240 => {
                other.send_to(&camera_packet(0, n + 1, t), group).unwrap();
                sent.datagrams += 1;
                sent.other_sender += 1;
            }
            _ => {}
        }
    }
    sent
}

#[test]
fn network_faults_are_counted_exactly_and_none_is_a_crash() {
    let hosts = Hosts::new(23);
    let second = Ipv4Addr::new(10, 77, 23, 3);
    seeker_system::netns::ip(&[
        "-n",
        &hosts.a,
        "addr",
        "add",
        &format!("{second}/24"),
        "dev",
        &hosts.link_a,
    ]);
    let run = receive(
        &hosts,
        "ssl-vision",
        &["--rate", "120", "--seconds", "8"],
        *seeker_feed::VISION.ip(),
    );
    let sent = std::thread::scope(|s| s.spawn(|| send_faults(&hosts, second)).join().unwrap());
    let (report, stderr) = finish(run);
    let c = assert_accounted(&report);
    assert_eq!(
        u(c, "datagrams"),
        sent.datagrams,
        "{sent:?}\n{c:#}\n{stderr}"
    );
    assert_eq!(u(c, "frames"), sent.frames, "{sent:?}\n{c:#}");
    assert_eq!(u(c, "duplicates"), sent.duplicates, "{c:#}");
    assert_eq!(
        u(c, "malformed") + u(c, "foreign"),
        sent.bad_protobuf,
        "{c:#}"
    );
    assert_eq!(u(c, "oversized"), sent.oversized, "{c:#}");
    assert_eq!(u(c, "implausible"), sent.implausible, "{c:#}");
    assert_eq!(u(c, "other_sender"), sent.other_sender, "{c:#}");
    assert_eq!(u(c, "geometry"), 1);
    assert_eq!(u(c, "late"), sent.reordered, "{c:#}");
    let cam0 = &c["cameras"]["0"];
    assert_eq!(u(cam0, "reordered"), sent.reordered, "{c:#}");
    assert_eq!(u(cam0, "missing"), sent.missing, "{c:#}");
    assert_eq!(u(cam0, "pauses"), 1, "the link's outage: {c:#}");
    assert_eq!(cam0["stopped"], true, "silent at the end of the run");
    let cam1 = &c["cameras"]["1"];
    assert_eq!((u(cam1, "frames"), u(cam1, "missing")), (60, 0));
    assert_eq!(
        cam1["stopped"], true,
        "camera 1 stopped after a second: {c:#}"
    );
    assert_eq!(report["restarts"], 0, "nothing crashed: {report:#}");
    assert_eq!(u(&report, "frames_published"), sent.frames + 1);
}

#[test]
fn a_killed_live_source_is_restarted_and_every_frame_is_accounted_for() {
    let hosts = Hosts::new(24);
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("labels.mcap");
    let rec_s = rec.display().to_string();
    let run = receive(
        &hosts,
        "ssl-vision",
        &[
            "--rate",
            "145.7",
            "--seconds",
            "4",
            "--record",
            &rec_s,
            "--record-topics",
            "labels",
        ],
        *seeker_feed::VISION.ip(),
    );
    let pid = run.id();
    let mut player = hosts
        .command(&hosts.a, &bin("seeker"))
        .arg("play")
        .arg(real_log())
        .args(["--interface", &hosts.link_a, "--only", "vision", "--loop"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("seeker play runs");
    seeker_system::await_labels(&rec, 100);
    let source = |pid: u32| {
        seeker_system::children(pid)
            .into_iter()
            .find(|(_, n)| n == "ssl-receive")
            .map(|(p, _)| p)
    };
    let first = source(pid).expect("ssl-receive runs");
    // SAFETY: kill(2) of a process this test's supervisor started.
    unsafe { libc::kill(first as i32, libc::SIGKILL) };
    await_condition("ssl-receive's restart", || match source(pid) {
        Some(p) if p != first => Ok(()),
        seen => Err(format!("ssl-receive {seen:?}, killed {first}")),
    });
    let (report, stderr) = finish(run);
    let _ = player.kill();
    let _ = player.wait();
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    assert_eq!(u(&report, "restarts"), 1, "{report:#}");
    assert_eq!(
        u(&report, "frames_classified") + u(&report, "frames_lost"),
        u(&report, "frames_published"),
        "{report:#}"
    );
    let labels = seeker_system::recorded_labels(&rec);
    assert_eq!(labels.len() as u64, u(&report, "frames_classified"));
    assert!(
        labels.windows(2).all(|w| w[0].header.seq < w[1].header.seq),
        "each frame labelled once, in order"
    );
    // The restarted incarnation's datagrams are in the account (a killed one cannot say its
    // own): it published frames.
    let c = &report["live_feed"]["counts"];
    assert!(u(c, "frames") > 0, "{c:#}");
}
