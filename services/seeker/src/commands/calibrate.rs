//! `seeker calibrate-vision`: the real log's figures beside the camera model's defaults.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use seeker_camera::{Calibration, VisionConfig, calibrate};
use seeker_frames::FrameRate;
use seeker_league::ssl_stream::CameraFrames;
use seeker_league::{SslLog, ssl_log};

#[derive(clap::Args)]
pub struct Args {
    /// An SSL_LOG_FILE (a real match's ssl-vision output).
    log: PathBuf,
    /// Calibrate on the first this many seconds of capture time (a whole match is more than
    /// the figures need, and would sit in memory): 0 reads the whole log.
    #[arg(long, default_value_t = 120.0, value_parser = calibration_seconds)]
    seconds: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

fn calibration_seconds(text: &str) -> Result<f64, String> {
    seeker_process::bounds::Range::non_negative(seeker_process::bounds::YEAR_S, "s").parse(text)
}

#[derive(Serialize)]
struct Report {
    measured: Calibration,
    model: VisionConfig,
}

pub fn run(args: Args) -> Result<()> {
    let context = || format!("{}", args.log.display());
    let stream = ssl_log::open(&args.log).with_context(|| format!("cannot read {}", context()))?;
    let mut frames = CameraFrames::new(stream).with_context(context)?;
    let mut log = SslLog::default();
    let mut t0 = None;
    for frame in frames.by_ref() {
        let frame = frame.with_context(context)?;
        let start = *t0.get_or_insert(frame.t_capture);
        if args.seconds > 0.0 && frame.t_capture - start > args.seconds {
            break;
        }
        log.frames.push(frame);
    }
    log.duplicates = frames.counts.duplicates;
    let Some(measured) = calibrate(&log) else {
        bail!(
            "{}: the log holds no robot detections to calibrate on",
            args.log.display()
        );
    };
    let model = VisionConfig::default();
    if args.json {
        return super::print_json(&Report { measured, model });
    }
    let m = &measured;
    let spread = |s: &Option<seeker_camera::calibrate::Spread>, scale: f64| match s {
        Some(s) => format!(
            "{:.2} (range {:.2}–{:.2}, {} windows)",
            s.median * scale,
            s.min * scale,
            s.max * scale,
            s.samples
        ),
        None => "no stationary window".to_string(),
    };
    let offset = |o: Option<[f64; 2]>| {
        o.map_or("not seen".to_string(), |o| {
            format!("({:.1}, {:.1})", o[0], o[1])
        })
    };
    let model_offset =
        [0, 1].map(|a| model.cameras[0].offset_mm[a] - model.cameras[1].offset_mm[a]);
    println!(
        "{}: {} detections in {} camera frames, {} stationary windows",
        args.log.display(),
        m.detections,
        log.frames.len(),
        m.stationary_windows
    );
    println!("{:<44} {:<40} model default", "quantity", "real log");
    let rows = [
        (
            "position σ at rest, mm (fit against speed)".to_string(),
            format!("{:.2}", m.noise_at_rest_mm),
            format!("{:.2}", model.noise_at_rest_mm),
        ),
        (
            "position σ growth, mm per m/s".to_string(),
            format!("{:.2}", m.noise_per_m_s_mm),
            format!("{:.2}", model.noise_per_m_s_mm),
        ),
        (
            "position σ, stationary windows, mm".to_string(),
            spread(&m.position_sigma_mm, 1.0),
            format!("{:.2}", model.noise_at_rest_mm),
        ),
        (
            "orientation σ, stationary windows, mrad".to_string(),
            spread(&m.orientation_sigma_rad, 1e3),
            format!("{:.2}", 1e3 * model.orientation_sigma_rad),
        ),
        (
            "confidence mean (σ)".to_string(),
            format!("{:.4} ({:.4})", m.confidence_mean, m.confidence_sigma),
            format!(
                "{:.4} ({:.4})",
                model.confidence_mean, model.confidence_sigma
            ),
        ),
        (
            "t_sent − t_capture, ms (σ)".to_string(),
            format!(
                "{:.2} ({:.2})",
                1e3 * m.latency_mean_s,
                1e3 * m.latency_sigma_s
            ),
            format!(
                "{:.2} ({:.2})",
                1e3 * model.latency_mean_s,
                1e3 * model.latency_sigma_s
            ),
        ),
        (
            "capture-time jitter σ, ms".to_string(),
            format!("{:.2}", 1e3 * m.capture_jitter_s),
            format!("{:.2}", 1e3 * model.capture_jitter_s),
        ),
        (
            "frame period, ms (robust σ)".to_string(),
            format!(
                "{:.2} ({:.2}) = {:.1} Hz",
                1e3 * m.frame_period_s,
                1e3 * m.frame_period_sigma_s,
                1.0 / m.frame_period_s
            ),
            format!(
                "{:.2} ({} Hz, the paper's rate)",
                1e3 * FrameRate::SIMULATOR.period_s(),
                FrameRate::SIMULATOR
            ),
        ),
        (
            "dropout rate".to_string(),
            format!(
                "{:.5} (0 of {} is < {:.5})",
                m.dropout_rate,
                m.detections,
                3.0 / m.detections as f64
            ),
            format!("{:.5}", model.dropout_rate),
        ),
        (
            "camera offset (cam a − cam b), mm".to_string(),
            format!(
                "{} over {} pairs; clock {:.2} ms",
                offset(m.camera_offset_mm),
                m.camera_offset_pairs,
                1e3 * m.camera_time_offset_s
            ),
            format!("{} (small, on a 4 m field)", offset(Some(model_offset))),
        ),
    ];
    for (q, real, ours) in rows {
        println!("{q:<44} {real:<40} {ours}");
    }
    println!("noise against speed (median per bin):");
    for b in &m.noise_by_speed {
        println!(
            "  {:>5.0}–{:<5.0} mm/s: σ {:.2} mm ({} samples); model {:.2}",
            b.speed_mm_s,
            b.speed_mm_s + seeker_camera::calibrate::SPEED_BIN_MM_S,
            b.sigma_mm,
            b.samples,
            model.position_sigma_mm(b.speed_mm_s + 125.0)
        );
    }
    Ok(())
}
