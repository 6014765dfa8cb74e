//! The live view, as a user meets it: the real pipeline with `--view`, Debian's Chromium
//! driving the page (through playwright-core), the Foxglove WebSocket protocol's own client,
//! `seeker view` playing a recording, and `seeker export --format foxglove` validated against
//! the Foxglove SDK's JSON schemas. The browser side lives in `tests/browser/` (`npm ci` there
//! installs it; `.ci/run` does, and installs Chromium). A missing browser or package fails the
//! test, naming what to install.

use std::collections::BTreeMap;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use seeker_frames::{LabelFrame, TrackFrame};
use seeker_record::Recording;
use seeker_system::{
    Run, await_condition, await_labels, bin, count as u, dataset, labelled_so_far, ok,
    recorded_labels, run_files, seeker, workspace,
};

const CHROMIUM: &str = "/usr/bin/chromium";

/// A port nothing listens on now.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

fn browser_dir() -> PathBuf {
    workspace().join("tests/browser")
}

/// Runs one of `tests/browser/`'s scripts and parses the JSON it prints.
fn node(script: &str, args: &[&str]) -> serde_json::Value {
    assert!(
        browser_dir().join("node_modules/playwright-core").is_dir(),
        "tests/browser's packages are not installed: run `npm ci --prefix tests/browser`"
    );
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} is missing: install Debian's chromium (apt-get install chromium)"
    );
    let out = Command::new("node")
        .current_dir(browser_dir())
        .arg(script)
        .args(args)
        .output()
        .expect("node runs (install Node.js)");
    let stdout = ok(&out);
    serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "{script} printed no JSON ({e}):\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// Where the tests leave their screenshots: `target/view/<test>/`.
fn shots(test: &str) -> PathBuf {
    let dir = workspace().join("target/view").join(test);
    std::fs::create_dir_all(&dir).expect("screenshot directory");
    dir
}

/// Waits until something answers HTTP on `port` (the page is served).
fn await_listening(port: u16, what: &str) {
    await_condition(&format!("{what} to listen on {port}"), || {
        TcpStream::connect(("127.0.0.1", port))
            .map(drop)
            .map_err(|e| e.to_string())
    });
}

/// A plain HTTP GET of `path`: the whole response, headers and body.
fn http_get(port: u16, path: &str) -> String {
    use std::io::{Read, Write};
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    write!(stream, "GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n").unwrap();
    let mut response = String::new();
    stream.read_to_string(&mut response).unwrap();
    response
}

fn labels_by_seq(path: &Path) -> BTreeMap<u64, LabelFrame> {
    recorded_labels(path)
        .into_iter()
        .map(|l| (l.header.seq, l))
        .collect()
}

/// A live run with the viewer on its own ports, recording the labels (and tracks) it published.
struct Viewed {
    run: Run,
    http: u16,
    ws: u16,
    record: PathBuf,
    _dir: tempfile::TempDir,
}

fn viewed(seconds: u32, source: Option<&str>) -> Viewed {
    viewed_with(seconds, source, &[])
}

/// [`viewed`] with more of the supervisor's arguments.
fn viewed_with(seconds: u32, source: Option<&str>, extra: &[&str]) -> Viewed {
    viewed_recording(seconds, source, "track,labels", extra)
}

/// [`viewed_with`], recording `topics`.
fn viewed_recording(seconds: u32, source: Option<&str>, topics: &str, extra: &[&str]) -> Viewed {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("run.mcap");
    let (http, ws) = (free_port(), free_port());
    let (http_addr, ws_addr) = (format!("127.0.0.1:{http}"), format!("127.0.0.1:{ws}"));
    let seconds = seconds.to_string();
    let mut args = vec![
        "--seconds",
        &seconds,
        "--view",
        "--view-http",
        &http_addr,
        "--view-ws",
        &ws_addr,
        "--record",
        record.to_str().unwrap(),
        "--record-topics",
        topics,
    ];
    if let Some(s) = source {
        args.extend(["--source", s]);
    }
    args.extend(extra);
    let run = Run::start(&args, &["viewer", "crf-classifier"]);
    await_listening(http, "the page");
    await_listening(ws, "the Foxglove WebSocket");
    Viewed {
        run,
        http,
        ws,
        record,
        _dir: dir,
    }
}

/// What a browser script saw, asserting it got what it waited for (it says if it ran out of
/// patience).
fn saw_all(seen: &serde_json::Value) {
    assert_eq!(seen["errors"], serde_json::json!([]), "{seen:#}");
    assert!(
        seen["timedOut"].is_null(),
        "waited in vain for {}: {seen:#}",
        seen["timedOut"]
    );
}

#[test]
fn the_page_shows_the_robots_moving_and_the_seeker_of_that_moment() {
    // Until Ctrl-C: the page is watched for as long as it takes. Six robots, the agent model
    // (the default) weighing each: the page draws them all and a bar for each.
    let v = viewed_with(0, None, &["--robots", "6"]);
    let out = shots("live");
    let url = format!("http://127.0.0.1:{}/", v.http);
    let page = node(
        "page.mjs",
        &["live", &url, out.to_str().unwrap(), "20", "10"],
    );
    let (report, stderr) = v.run.interrupt();
    saw_all(&page);
    for shot in ["view-1.png", "view-2.png"] {
        let bytes = std::fs::read(out.join(shot)).expect("screenshot saved");
        assert!(bytes.starts_with(b"\x89PNG"), "{shot} is not a PNG");
    }
    // The robots moved between the two screenshots.
    let (first, second) = (&page["first"], &page["second"]);
    let seq = |v: &serde_json::Value| v["seq"].as_str().unwrap().parse::<u64>().unwrap();
    assert!(seq(second) > seq(first), "{page:#}");
    assert_ne!(first["robots"], second["robots"], "{page:#}");
    let robots: Vec<serde_json::Value> =
        serde_json::from_str(second["robots"].as_str().unwrap()).unwrap();
    assert_eq!(robots.len(), 6, "every robot drawn: {page:#}");
    assert_eq!(second["bars"], "6", "a bar per robot: {page:#}");
    // What the page showed is what the classifier published for that frame.
    let labels = labels_by_seq(&v.record);
    let samples = page["samples"].as_array().unwrap();
    assert!(samples.len() >= 20, "{page:#}");
    let mut distinct = std::collections::BTreeSet::new();
    for s in samples {
        let seq = s["seq"].as_u64().unwrap();
        let label = labels
            .get(&seq)
            .unwrap_or_else(|| panic!("the page showed frame {seq}, which was never labelled"));
        assert_eq!(
            s["predicted"].as_u64().unwrap(),
            u64::from(label.label),
            "frame {seq}"
        );
        distinct.insert(seq);
    }
    assert!(distinct.len() >= 10, "the page kept up: {distinct:?}");
    // It redraws and counts its redraws (how fast is benches/viewer.sh's figure).
    let fps: f64 = second["fps"].as_str().unwrap().parse().unwrap();
    assert!(fps > 0.0, "{fps} fps");
    // Watching cost the pipeline nothing.
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    assert_eq!(u(&report, "frames_lost"), 0, "{report:#}");
    assert_eq!(
        u(&report, "frames_classified"),
        labels.len() as u64,
        "{report:#}"
    );
}

#[test]
fn the_page_states_the_deadline_of_the_runs_rate() {
    // At --rate 30 the deadline is one period, 33.3 ms: the page says so, not 60 Hz's 16.7.
    let v = viewed_with(0, None, &["--rate", "30"]);
    let out = shots("counters");
    let url = format!("http://127.0.0.1:{}/", v.http);
    let page = node("page.mjs", &["counters", &url, out.to_str().unwrap()]);
    let (report, stderr) = v.run.interrupt();
    saw_all(&page);
    let rows = page["counters"].as_array().expect("the counters' rows");
    let names: Vec<&str> = rows.iter().filter_map(|r| r[0].as_str()).collect();
    assert!(
        names.contains(&"deadline misses (> 33.3 ms)"),
        "{names:?}\n{page:#}"
    );
    assert!(!names.iter().any(|n| n.contains("16.7")), "{names:?}");
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
}

#[test]
fn a_foxglove_client_sees_the_channels_and_every_message_fits_its_schema() {
    // A replay: --view works with --source replay:FILE too.
    let dir = tempfile::tempdir().unwrap();
    // Longer than the client needs on any machine: it is stopped once the client has seen
    // enough.
    let recording = seeker_system::vision_recording(dir.path(), "replayed.mcap", 5, 60);
    let source = format!("replay:{}", recording.display());
    let v = viewed(0, Some(&source));
    let url = format!("ws://127.0.0.1:{}", v.ws);
    let seen = node("protocol.mjs", &[&url, "scenes", "60"]);
    let (report, stderr) = v.run.interrupt();
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    saw_all(&seen);
    assert_eq!(seen["serverInfo"]["name"], "seeker viewer", "{seen:#}");
    let channels = seen["channels"].as_array().unwrap();
    let topics: Vec<&str> = channels
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    assert_eq!(
        topics,
        [
            "/field",
            "/scene",
            "/marginals",
            "/labels",
            "/latency",
            "/stats"
        ]
    );
    for c in channels {
        assert_eq!(c["encoding"], "json", "{c:#}");
        assert_eq!(c["schemaEncoding"], "jsonschema", "{c:#}");
        assert!(u(c, "received") >= 1, "nothing on {c:#}");
        assert_eq!(u(c, "invalid"), 0, "{c:#}");
        assert_eq!(u(c, "invalidSdk"), 0, "{c:#}");
    }
    let scene = &channels[1];
    assert_eq!(scene["schemaName"], "foxglove.SceneUpdate");
    assert_eq!(scene["checkedAgainstSdk"], true);
    assert!(u(scene, "received") >= 60, "{scene:#}");
    assert_eq!(
        scene["sample"]["entities"].as_array().unwrap().len(),
        3,
        "three robots: {scene:#}"
    );
}

#[test]
fn killing_the_viewer_loses_no_pipeline_frame_and_it_comes_back() {
    let v = viewed(10, None);
    await_labels(&v.record, 60);
    v.run.kill_and_await_restart("viewer");
    // The restarted viewer serves again on the same ports.
    await_listening(v.http, "the restarted viewer's page");
    let info = http_get(v.http, "/info");
    assert!(info.contains("\"mode\":\"live\""), "{info}");
    let pid = v.run.pid;
    let (report, stderr) = v.run.finish();
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    assert_eq!(u(&report, "frames_lost"), 0, "{report:#}");
    assert_eq!(
        u(&report, "frames_classified"),
        u(&report, "frames_published"),
        "{report:#}"
    );
    assert_eq!(report["restarts_by_service"]["viewer"], 1, "{report:#}");
    let log = report["restart_log"].as_array().unwrap();
    let viewer: Vec<_> = log.iter().filter(|e| e["service"] == "viewer").collect();
    assert_eq!(viewer.len(), 1, "{report:#}");
    assert_eq!(viewer[0]["frames_lost"], 0, "{report:#}");
    // Every frame the pipeline published was labelled and recorded, in order.
    let labels = labels_by_seq(&v.record);
    let published = u(&report, "frames_published");
    assert_eq!(labels.len() as u64, published, "{report:#}");
    assert_eq!(
        labels.keys().copied().collect::<Vec<_>>(),
        (0..published).collect::<Vec<_>>()
    );
    assert_eq!(run_files(pid), Vec::<PathBuf>::new());
}

#[test]
fn a_stalled_viewer_drops_frames_for_itself_and_counts_each_one() {
    let v = viewed(0, None);
    await_labels(&v.record, 60);
    // Stopped for 3 s of game (180 frames): many more than its buffer holds.
    const STALLED_FRAMES: usize = 180;
    let before = labelled_so_far(&v.record);
    v.run.signal("viewer", libc::SIGSTOP);
    await_labels(&v.record, before + STALLED_FRAMES);
    v.run.signal("viewer", libc::SIGCONT);
    let (report, stderr) = v.run.interrupt();
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    // The pipeline did not wait for it.
    assert_eq!(u(&report, "frames_lost"), 0, "{report:#}");
    assert_eq!(
        labels_by_seq(&v.record).len() as u64,
        u(&report, "frames_published")
    );
    // The viewer started before the source: every frame was shown or counted missed.
    let view = &report["view"];
    assert_eq!(
        u(view, "frames_shown") + u(view, "frames_missed"),
        u(&report, "frames_published"),
        "{report:#}"
    );
    // Of the frames published while it was stopped, its buffer held 16. The recording may
    // have been behind the classifier by up to the recorder's buffer when the viewer stopped.
    let least = STALLED_FRAMES - seeker_bus::RECORDER_BUFFER - seeker_bus::REALTIME_BUFFER;
    assert!(u(view, "frames_missed") >= least as u64, "{report:#}");
}

/// `seeker view FILE` on its own ports, killed when dropped.
struct Player(Child);

impl Drop for Player {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `seeker view DATA` on ports of its own, with `extra` arguments.
fn play(data: &Path, http: u16, ws: u16, extra: &[&str]) -> Player {
    Player(
        Command::new(bin("seeker"))
            .current_dir(workspace())
            .args(["view", data.to_str().unwrap()])
            .args(["--http", &format!("127.0.0.1:{http}")])
            .args(["--ws", &format!("127.0.0.1:{ws}")])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("seeker view starts"),
    )
}

#[test]
fn seeker_view_plays_pauses_and_seeks_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    // A dataset has tracks only: the view labels them with the default model.
    let data = dataset(dir.path(), "vision", 4, 30, "game.mcap");
    let (http, ws) = (free_port(), free_port());
    let _player = play(&data, http, ws, &[]);
    await_listening(http, "seeker view's page");
    let out = shots("playback");
    let url = format!("http://127.0.0.1:{http}/");
    let page = node("page.mjs", &["playback", &url, out.to_str().unwrap()]);
    saw_all(&page);
    let seq = |v: &serde_json::Value| v["seq"].as_str().unwrap().parse::<u64>().unwrap();
    let paused = page["paused"].as_array().unwrap();
    assert_eq!(paused[0]["playing"], "false", "{page:#}");
    assert!(
        paused.iter().all(|p| seq(p) == seq(&paused[0])),
        "paused, yet it moved: {page:#}"
    );
    // The dataset starts at frame 0, 60 frames a second.
    let target = page["seek_to_s"].as_f64().unwrap() * 60.0;
    let sought = seq(&page["sought"]) as f64;
    assert!(
        (sought - target).abs() <= 2.0,
        "sought {sought}, wanted {target}: {page:#}"
    );
    assert_eq!(
        page["sought"]["playing"], "false",
        "a seek keeps the pause: {page:#}"
    );
    assert!(seq(&page["playing"]) > seq(&page["sought"]), "{page:#}");
    assert_eq!(page["playing"]["playing"], "true", "{page:#}");
    // What the page shows is the model's label of that frame, as the live classifier gives it.
    let tracks = Recording::open(&data)
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap();
    let model = seeker_crf::file::load(&workspace().join("models/default.model")).unwrap();
    let labels = seeker_stages::label_tracks(&model, 0, &tracks).unwrap();
    let at = seq(&page["sought"]) as usize;
    assert_eq!(
        page["sought"]["predictedSeeker"].as_str().unwrap(),
        labels[at].label.to_string()
    );
}

/// The status line of a WebSocket handshake (or a POST of `body` to `path`) sent to `port`
/// with `origin` in its `Origin` header (none: no header), and the response's body.
fn request_with_origin(
    port: u16,
    request: &str,
    origin: Option<&str>,
    body: &str,
) -> (String, String) {
    use std::io::{Read, Write};
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    let origin = origin.map_or(String::new(), |o| format!("Origin: {o}\r\n"));
    let headers = match request {
        "handshake" => {
            "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n"
                .to_string()
        }
        path => format!(
            "POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\
             Content-Type: application/json\r\nContent-Length: {}\r\n",
            body.len()
        ),
    };
    write!(stream, "{headers}{origin}\r\n{body}").unwrap();
    stream
        .set_read_timeout(Some(std::time::Duration::from_secs(30)))
        .unwrap();
    let mut response = Vec::new();
    let mut buf = [0u8; 4096];
    // Up to the end of the headers and what body came with them (a 101 leaves the socket open).
    while let Ok(n) = stream.read(&mut buf) {
        if n == 0 {
            break;
        }
        response.extend_from_slice(&buf[..n]);
        let text = String::from_utf8_lossy(&response);
        if let Some(end) = text.find("\r\n\r\n") {
            let length = text[..end]
                .lines()
                .find_map(|l| {
                    l.to_ascii_lowercase()
                        .strip_prefix("content-length:")
                        .map(|v| v.trim().to_string())
                })
                .and_then(|v| v.parse::<usize>().ok());
            if text.starts_with("HTTP/1.1 101") || length.is_some_and(|n| text.len() >= end + 4 + n)
            {
                break;
            }
        }
    }
    let text = String::from_utf8_lossy(&response).into_owned();
    let status = text.lines().next().unwrap_or_default().to_string();
    let body = text
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_string();
    (status, body)
}

/// Closed doors: a page from another origin can neither read the stream nor drive the player
/// (403, saying what is let in); the view's own page, a configured origin and a client that is
/// no browser (no Origin) can.
#[test]
fn a_page_from_a_foreign_origin_is_refused_and_the_configured_ones_are_let_in() {
    let dir = tempfile::tempdir().unwrap();
    let data = dataset(dir.path(), "vision", 4, 10, "game.mcap");
    let (http, ws) = (free_port(), free_port());
    let _player = play(
        &data,
        http,
        ws,
        &["--allow-origin", "https://app.foxglove.dev"],
    );
    await_listening(http, "seeker view's page");
    await_listening(ws, "seeker view's WebSocket");
    let own = format!("http://127.0.0.1:{http}");
    let own_by_name = format!("http://localhost:{http}");
    for (origin, let_in) in [
        (Some("http://evil.example"), false),
        (Some("http://127.0.0.1:1"), false),
        (Some("null"), false),
        (Some(own.as_str()), true),
        (Some(own_by_name.as_str()), true),
        (Some("https://app.foxglove.dev"), true),
        (None, true),
    ] {
        let (status, body) = request_with_origin(ws, "handshake", origin, "");
        if let_in {
            assert!(
                status.starts_with("HTTP/1.1 101"),
                "{origin:?}: {status} {body}"
            );
        } else {
            assert!(
                status.starts_with("HTTP/1.1 403"),
                "{origin:?}: {status} {body}"
            );
            assert!(
                body.contains(origin.unwrap())
                    && body.contains(&own)
                    && body.contains("--allow-origin"),
                "{origin:?}: {body}"
            );
        }
        let (status, body) = request_with_origin(http, "/control", origin, r#"{"action":"pause"}"#);
        let expected = if let_in {
            "HTTP/1.1 200"
        } else {
            "HTTP/1.1 403"
        };
        assert!(
            status.starts_with(expected),
            "POST from {origin:?}: {status} {body}"
        );
    }
    // Reading the page needs no Origin check: a GET changes nothing.
    assert!(http_get(http, "/info").contains("playback"));
}

#[test]
fn a_bad_recording_or_address_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an mcap").unwrap();
    let out = seeker(dir.path(), &["view", junk.to_str().unwrap()]);
    let e = seeker_system::failed(&out);
    assert!(e.contains("junk.mcap"), "{e}");
    let out = seeker(
        dir.path(),
        &["view", junk.to_str().unwrap(), "--field-mm", "4000"],
    );
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("LENGTHxWIDTH"),
        "{out:?}"
    );
}

/// Reads an MCAP's JSON channels: topic → (schema name, schema encoding, message encoding,
/// schema text, messages).
type JsonChannels = BTreeMap<String, (String, String, String, String, Vec<serde_json::Value>)>;

fn json_channels(path: &Path) -> JsonChannels {
    let bytes = std::fs::read(path).unwrap();
    let mut out = JsonChannels::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        let Some(schema) = &m.channel.schema else {
            continue;
        };
        if m.channel.message_encoding != "json" {
            continue;
        }
        let entry = out.entry(m.channel.topic.clone()).or_insert_with(|| {
            (
                schema.name.clone(),
                schema.encoding.clone(),
                m.channel.message_encoding.clone(),
                String::from_utf8(schema.data.to_vec()).unwrap(),
                Vec::new(),
            )
        });
        entry.4.push(serde_json::from_slice(&m.data).unwrap());
    }
    out
}

#[test]
fn the_foxglove_export_reads_back_with_foxglove_schemas_and_valid_messages() {
    // The committed schemas are the SDK's.
    let out = Command::new("node")
        .current_dir(browser_dir())
        .args(["schemas.mjs", "check"])
        .output()
        .expect("node runs");
    ok(&out);

    let dir = tempfile::tempdir().unwrap();
    let data = dataset(dir.path(), "vision", 6, 20, "game.mcap");
    let exported = dir.path().join("game.foxglove.mcap");
    ok(&seeker(
        dir.path(),
        &[
            "export",
            "--format",
            "foxglove",
            "--data",
            data.to_str().unwrap(),
            "--out",
            exported.to_str().unwrap(),
            "--model",
            workspace().join("models/default.model").to_str().unwrap(),
        ],
    ));
    // The raw frames are there, as they were, and it still reads as a recording.
    let original = Recording::open(&data)
        .unwrap()
        .frames::<TrackFrame>()
        .unwrap();
    let back = Recording::open(&exported).unwrap();
    assert_eq!(back.frames::<TrackFrame>().unwrap(), original);
    assert_eq!(back.frames::<LabelFrame>().unwrap().len(), original.len());

    let channels = json_channels(&exported);
    let names: BTreeMap<&str, &str> = channels
        .iter()
        .map(|(t, c)| (t.as_str(), c.0.as_str()))
        .collect();
    assert_eq!(
        names,
        BTreeMap::from([
            ("/field", "foxglove.SceneUpdate"),
            ("/scene", "foxglove.SceneUpdate"),
            ("/marginals", "seeker.view.Marginals"),
            ("/labels", "seeker.view.Labels"),
            ("/latency", "seeker.view.Latency"),
            ("/stats", "seeker.view.Stats"),
        ])
    );
    for (topic, (_, schema_encoding, message_encoding, _, messages)) in &channels {
        assert_eq!(schema_encoding, "jsonschema", "{topic}");
        assert_eq!(message_encoding, "json", "{topic}");
        assert!(!messages.is_empty(), "{topic}");
    }
    assert_eq!(channels["/scene"].4.len(), original.len());
    assert_eq!(channels["/marginals"].4.len(), original.len());

    // Every message against its schema, and the scene's against the SDK's own; one broken
    // scene shows that the check can fail.
    let mut input: Vec<serde_json::Value> = channels
        .iter()
        .map(|(topic, (name, _, _, schema, messages))| {
            serde_json::json!({ "topic": topic, "schemaName": name, "schema": schema, "messages": messages })
        })
        .collect();
    let mut broken = channels["/scene"].4[0].clone();
    broken["entities"][0]["cylinders"][0]["color"]["r"] = serde_json::json!("red");
    input.push(serde_json::json!({
        "topic": "broken", "schemaName": "foxglove.SceneUpdate",
        "schema": channels["/scene"].3, "messages": [broken],
    }));
    let file = dir.path().join("messages.json");
    std::fs::write(&file, serde_json::to_vec(&input).unwrap()).unwrap();
    let checked = node("validate.mjs", &[file.to_str().unwrap()]);
    for c in checked.as_array().unwrap() {
        if c["topic"] == "broken" {
            assert_eq!(c["invalid"], 1, "{c:#}");
            assert_eq!(c["invalidSdk"], 1, "{c:#}");
            continue;
        }
        assert_eq!(c["invalid"], 0, "{c:#}");
        assert_eq!(c["invalidSdk"], 0, "{c:#}");
        assert!(u(c, "checked") >= 1, "{c:#}");
        if c["schemaName"] == "foxglove.SceneUpdate" {
            assert_eq!(c["checkedAgainstSdk"], true, "{c:#}");
        }
    }
}

/// `seconds` of the soccer world's division B game from `seed`, with its truth, in `dir`.
fn soccer_dataset(dir: &Path, seconds: u32, seed: u64) -> PathBuf {
    let data = dir.join("soccer.mcap");
    let (seconds, seed) = (seconds.to_string(), seed.to_string());
    ok(&seeker(
        &workspace(),
        &[
            "dataset",
            "--world",
            "soccer",
            "--source",
            "sim",
            "--seconds",
            &seconds,
            "--seed",
            &seed,
            "--out",
            data.to_str().unwrap(),
        ],
    ));
    data
}

#[test]
fn a_soccer_dataset_exports_every_robots_activity_for_foxglove() {
    let dir = tempfile::tempdir().unwrap();
    let data = soccer_dataset(dir.path(), 10, 4);
    let exported = dir.path().join("soccer.foxglove.mcap");
    // The recording of activities is answered by the soccer model, as `seeker view` does.
    ok(&seeker(
        &workspace(),
        &[
            "export",
            "--format",
            "foxglove",
            "--data",
            data.to_str().unwrap(),
            "--out",
            exported.to_str().unwrap(),
        ],
    ));
    let original = Recording::open(&data).unwrap();
    let tracks = original.frames::<TrackFrame>().unwrap();
    let back = Recording::open(&exported).unwrap();
    assert_eq!(back.frames::<TrackFrame>().unwrap(), tracks);
    assert_eq!(
        back.frames::<seeker_frames::ActivityFrame>().unwrap(),
        original.frames::<seeker_frames::ActivityFrame>().unwrap()
    );
    let (_, model) =
        seeker_crf::file::load_activity(&workspace().join("models/soccer.activity.json")).unwrap();
    let b = seeker_soccerworld::SoccerConfig::division_b().field;
    let field = seeker_stages::Field::new(b.length_mm, b.width_mm).unwrap();
    let answers = seeker_stages::label_activities(&model, field, &tracks).unwrap();
    assert_eq!(
        back.frames::<seeker_frames::ActivityLabelFrame>().unwrap(),
        answers,
        "the answers written are the model's, on the dataset's own field"
    );
    assert!(!back.has::<LabelFrame>(), "no one role is labelled");

    let channels = json_channels(&exported);
    let topics: Vec<&str> = channels.keys().map(String::as_str).collect();
    assert_eq!(
        topics,
        ["/activities", "/field", "/latency", "/scene", "/stats"]
    );
    assert_eq!(channels["/activities"].4.len(), tracks.len());
    // The field is the dataset's (division B), not the tag game's.
    let size = channels["/field"].4[0]["entities"][0]["metadata"][0]["value"].clone();
    assert_eq!(size, "9000x6000", "{size}");
    let input: Vec<serde_json::Value> = channels
        .iter()
        .map(|(topic, (name, _, _, schema, messages))| {
            serde_json::json!({ "topic": topic, "schemaName": name, "schema": schema, "messages": messages })
        })
        .collect();
    let file = dir.path().join("messages.json");
    std::fs::write(&file, serde_json::to_vec(&input).unwrap()).unwrap();
    for c in node("validate.mjs", &[file.to_str().unwrap()])
        .as_array()
        .unwrap()
    {
        assert_eq!((u(c, "invalid"), u(c, "invalidSdk")), (0, 0), "{c:#}");
        assert!(u(c, "checked") >= 1, "{c:#}");
    }
}

/// What the page showed of one frame of an activity model's run, against what the model
/// answered for that frame: every robot's class and target, each relation named by team and
/// id, and how many robots the model had right against the truth.
fn assert_page_shows_the_answers(
    frame: &serde_json::Value,
    tracks: &[TrackFrame],
    answers: &[seeker_frames::ActivityLabelFrame],
    truth: &[seeker_frames::ActivityFrame],
    classes: &[String],
    robots: usize,
) -> u64 {
    let seq: u64 = frame["seq"].as_str().unwrap().parse().unwrap();
    let find = |seq: u64| {
        answers
            .iter()
            .find(|a| a.header.seq == seq)
            .unwrap_or_else(|| panic!("the page showed frame {seq}, which was never answered"))
    };
    let answer = find(seq);
    let track = tracks
        .iter()
        .find(|t| t.header.seq == seq)
        .expect("the frame's track");
    let name = |slot: usize| {
        let a = track.agents()[slot];
        let team = if a.team == seeker_frames::TEAM_BLUE {
            "blue"
        } else {
            "yellow"
        };
        format!("{team} {}", a.robot_id)
    };
    let shown: Vec<(usize, Option<String>, Option<usize>)> =
        serde_json::from_str(frame["activities"].as_str().unwrap()).unwrap();
    let want: Vec<(usize, Option<String>, Option<usize>)> = (0..robots)
        .map(|i| {
            (
                i,
                answer.activity_of(i).map(|c| classes[c].clone()),
                answer.target_of(i),
            )
        })
        .collect();
    assert_eq!(shown, want, "frame {seq}");
    let relations: Vec<String> =
        serde_json::from_str(frame["relations"].as_str().unwrap()).unwrap();
    let named: Vec<String> = (0..robots)
        .filter_map(|i| {
            let to = answer.target_of(i)?;
            Some(format!(
                "{} {} {}",
                name(i),
                classes[answer.activity_of(i)?],
                name(to)
            ))
        })
        .collect();
    assert_eq!(relations, named, "frame {seq}");
    assert!(relations.iter().any(|r| r.contains(" marking ")));
    // The side panel lists the same relations, in place of one role's bars.
    let panel = frame["panel"].as_array().unwrap();
    assert_eq!(panel.len(), relations.len(), "{frame:#}");
    for (row, relation) in panel.iter().zip(&relations) {
        let row = row.as_str().unwrap().replace('\t', " ");
        assert!(
            row.starts_with(relation.as_str()),
            "{row:?} for {relation:?}"
        );
    }
    assert_eq!(frame["rolesHidden"], true, "{frame:#}");
    let t = truth.iter().find(|t| t.header.seq == seq).unwrap();
    let right = (0..robots)
        .filter(|&i| {
            t.activity_of(i) == answer.activity_of(i) && t.target_of(i) == answer.target_of(i)
        })
        .count();
    assert_eq!(
        frame["correct"],
        format!("{right}/{robots}").as_str(),
        "frame {seq}"
    );
    seq
}

#[test]
fn seeker_view_shows_every_robots_activity_and_whom_it_marks() {
    let dir = tempfile::tempdir().unwrap();
    let data = soccer_dataset(dir.path(), 30, 3);
    let (http, ws) = (free_port(), free_port());
    // A soccer dataset holds tracks and the truth: the view answers with the soccer model.
    let _player = play(&data, http, ws, &[]);
    await_listening(http, "seeker view's page");
    let out = shots("activities-playback");
    let url = format!("http://127.0.0.1:{http}/");
    let page = node(
        "page.mjs",
        &["activities", &url, out.to_str().unwrap(), "12"],
    );
    saw_all(&page);
    let recording = Recording::open(&data).unwrap();
    let tracks = recording.frames::<TrackFrame>().unwrap();
    let truth = recording.frames::<seeker_frames::ActivityFrame>().unwrap();
    let (file, model) =
        seeker_crf::file::load_activity(&workspace().join("models/soccer.activity.json")).unwrap();
    let b = seeker_soccerworld::SoccerConfig::division_b().field;
    let field = seeker_stages::Field::new(b.length_mm, b.width_mm).unwrap();
    let answers = seeker_stages::label_activities(&model, field, &tracks).unwrap();
    assert_page_shows_the_answers(&page["frame"], &tracks, &answers, &truth, &file.classes, 12);
    let shot = std::fs::read(out.join("activities.png")).expect("screenshot saved");
    assert!(shot.starts_with(b"\x89PNG"));
    // A model of one role cannot answer a recording of activities: refused, by name.
    let out = seeker(
        &workspace(),
        &[
            "view",
            data.to_str().unwrap(),
            "--model",
            "models/default.model",
        ],
    );
    let e = seeker_system::failed(&out);
    assert!(
        e.contains("soccer.mcap") && e.contains("activity model"),
        "{e}"
    );
}

#[test]
fn the_live_page_names_whom_each_defender_marks_as_the_classifier_says() {
    let v = viewed_recording(
        0,
        None,
        "track,activities",
        &["--world", "soccer", "--seed", "5"],
    );
    let (http, ws_addr, record, run) = (v.http, format!("127.0.0.1:{}", v.ws), v.record, v.run);
    let out = shots("activities-live");
    let url = format!("http://127.0.0.1:{http}/");
    let page = node(
        "page.mjs",
        &["activities", &url, out.to_str().unwrap(), "12"],
    );
    // A Foxglove client is offered the channels an activity model's run sends, and every
    // message fits its schema.
    let seen = node(
        "protocol.mjs",
        &[&format!("ws://{ws_addr}"), "scenes", "30"],
    );
    let (report, stderr) = run.interrupt();
    saw_all(&page);
    saw_all(&seen);
    let channels = seen["channels"].as_array().unwrap();
    let topics: Vec<&str> = channels
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    assert_eq!(
        topics,
        ["/field", "/scene", "/latency", "/stats", "/activities"]
    );
    for c in channels {
        assert!(u(c, "received") >= 1, "nothing on {c:#}");
        assert_eq!(u(c, "invalid"), 0, "{c:#}");
        assert_eq!(u(c, "invalidSdk"), 0, "{c:#}");
    }
    assert_eq!(report["status"], "ok", "{report:#}\n{stderr}");
    assert_eq!(u(&report, "frames_lost"), 0, "{report:#}");
    let recording = Recording::open(&record).unwrap();
    let tracks = recording.frames::<TrackFrame>().unwrap();
    let answers = recording
        .frames::<seeker_frames::ActivityLabelFrame>()
        .unwrap();
    let (file, _) =
        seeker_crf::file::load_activity(&workspace().join("models/soccer.activity.json")).unwrap();
    // The source publishes the truth beside the tracks: the soccer world's, seed for seed.
    let mut world =
        seeker_frontend::SoccerSource::new(seeker_soccerworld::SoccerConfig::division_b(), 5)
            .unwrap();
    let last = answers.iter().map(|a| a.header.seq).max().unwrap();
    let truth: Vec<_> = (0..=last).map(|_| world.next_frame(None).1).collect();
    assert_page_shows_the_answers(&page["frame"], &tracks, &answers, &truth, &file.classes, 12);
}
