//! A synthetic ssl-vision for the live feed's benches (`benches/ssl_feed.sh`): CAMERAS cameras
//! at HZ each, ROBOTS robots split over the cameras (each camera sees its share), for SECONDS,
//! sent to ssl-vision's group out of INTERFACE — and, with `--log FILE`, the same packets as an
//! SSL_LOG_FILE at their send times, for the same frames through the file path.
//!
//!   ssl_load CAMERAS HZ ROBOTS SECONDS INTERFACE [--log FILE]
//!
//! `ssl_load hop RECORDING` prints, as JSON, the live source's own time per frame: from the
//! datagram's arrival (the frame's capture stamp) to its publication, p50 / p99 / max µs, from
//! a recording of the run's vision frames.

use std::io::Write;
use std::time::{Duration, Instant};

use prost::Message;
use seeker_league::messages::proto;

fn packet(camera: u32, cameras: u32, number: u32, t: f64, robots: u32) -> Vec<u8> {
    let seen = (0..robots).filter(|r| r % cameras == camera);
    let robot = |r: u32| proto::SslDetectionRobot {
        confidence: 0.95,
        robot_id: Some(r % 16),
        x: -5000.0 + 400.0 * r as f32 + (t.sin() * 300.0) as f32,
        y: -3000.0 + 250.0 * (r % 11) as f32 + (t.cos() * 200.0) as f32,
        orientation: Some((t * 0.5) as f32),
        pixel_x: 0.0,
        pixel_y: 0.0,
        height: None,
    };
    let (blue, yellow): (Vec<u32>, Vec<u32>) = seen.partition(|r| *r < 16);
    proto::SslWrapperPacket {
        detection: Some(proto::SslDetectionFrame {
            frame_number: number,
            t_capture: t,
            t_sent: t + 0.001,
            camera_id: camera,
            robots_blue: blue.into_iter().map(robot).collect(),
            robots_yellow: yellow.into_iter().map(robot).collect(),
            ..Default::default()
        }),
        ..Default::default()
    }
    .encode_to_vec()
}

/// The source's hop of every frame of a recording: arrival to publication.
fn source_hop(recording: &str) {
    use seeker_frames::{Stage, VisionFrame};
    let rec = seeker_record::Recording::open(std::path::Path::new(recording)).expect("a recording");
    let mut us: Vec<f64> = rec
        .frames::<VisionFrame>()
        .expect("vision frames")
        .iter()
        .filter(|f| !f.header.end_of_stream())
        .map(|f| {
            let published = f.stamps.published_ns[Stage::Source as usize];
            published.saturating_sub(f.header.t_capture_ns) as f64 / 1e3
        })
        .collect();
    us.sort_by(f64::total_cmp);
    let q = |p: f64| us[((us.len() - 1) as f64 * p).round() as usize];
    println!(
        "{{\"frames\":{},\"p50\":{:.2},\"p99\":{:.2},\"max\":{:.2}}}",
        us.len(),
        q(0.5),
        q(0.99),
        q(1.0)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("hop") {
        source_hop(args.get(2).expect("ssl_load hop RECORDING"));
        return;
    }
    let usage = "usage: ssl_load CAMERAS HZ ROBOTS SECONDS INTERFACE [--log FILE]";
    let num = |i: usize| -> f64 { args.get(i).and_then(|a| a.parse().ok()).expect(usage) };
    let (cameras, hz, robots, seconds) = (num(1) as u32, num(2), num(3) as u32, num(4));
    let interface = args.get(5).expect(usage);
    let log = args
        .iter()
        .position(|a| a == "--log")
        .map(|i| args.get(i + 1).expect(usage).clone());
    let sender = seeker_feed::Sender::new(Some(interface)).expect("a sender on the interface");
    let mut file = log.map(|path| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("the log"));
        f.write_all(b"SSL_LOG_FILE").unwrap();
        f.write_all(&1i32.to_be_bytes()).unwrap();
        f
    });
    let period = Duration::from_secs_f64(1.0 / hz);
    let start = Instant::now();
    let t0 = 1_700_000_000.0;
    let frames = (seconds * hz) as u32;
    let mut sent = 0u64;
    for n in 0..frames {
        // The cameras run unsynchronised: camera c a fraction of a period after camera 0.
        for camera in 0..cameras {
            let offset = period.mul_f64(f64::from(camera) / f64::from(cameras));
            let due = start + period * n + offset;
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            let t = t0 + (period * n + offset).as_secs_f64();
            let bytes = packet(camera, cameras, n + 1, t, robots);
            sender.send(seeker_feed::VISION, &bytes).expect("send");
            sent += 1;
            if let Some(f) = file.as_mut() {
                let ns = (due - start).as_nanos() as i64;
                f.write_all(&ns.to_be_bytes()).unwrap();
                f.write_all(&seeker_league::ssl_log::TYPE_VISION_2014.to_be_bytes())
                    .unwrap();
                f.write_all(&(bytes.len() as i32).to_be_bytes()).unwrap();
                f.write_all(&bytes).unwrap();
            }
        }
    }
    if let Some(mut f) = file {
        f.flush().unwrap();
    }
    println!(
        "{{\"sent\":{sent},\"seconds\":{:.3}}}",
        start.elapsed().as_secs_f64()
    );
}
