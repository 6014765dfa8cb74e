//! Measures a real log's vision noise and timing, for the camera model's defaults.
//!
//! - Stationary noise: windows of 60 consecutive detections of one robot by one camera whose
//!   start and end (means of 20 detections each) differ by less than [`STATIONARY_DRIFT_MM`].
//!   Within such a window the spread about the mean is sensor noise.
//! - Noise against speed: a quadratic fitted to 15 consecutive detections (a quarter second,
//!   over which a robot's path is smooth) leaves residuals that are sensor noise; binned by the
//!   fitted speed, and a line σ = σ₀ + k·speed fitted through the bins.
//! - Dropouts: frames missing from a robot's run of detections by one camera, in gaps of at
//!   most [`MAX_DROPOUT_GAP`] frames (longer gaps are the robot leaving the camera's view).
//! - Camera offset: a robot seen by two cameras, one camera's detection against the other's
//!   interpolated to the same capture time.

use std::collections::BTreeMap;

use serde::Serialize;

use seeker_league::ssl_stream::SslLog;

/// Detections per noise window (the notes' 60-frame windows).
pub const WINDOW: usize = 60;
/// A window whose first and last 20 detections' means differ by less than this is stationary.
pub const STATIONARY_DRIFT_MM: f64 = 3.0;
/// ... and whose orientation drifts less than this, rad.
pub const STATIONARY_DRIFT_RAD: f64 = 0.03;

/// Detections per local quadratic fit for the noise-against-speed measurement.
pub const FIT_WINDOW: usize = 15;
/// Speed bins of the noise-against-speed measurement, mm/s.
pub const SPEED_BIN_MM_S: f64 = 250.0;
/// Longer runs of missing frames are a robot out of view, not a dropout.
pub const MAX_DROPOUT_GAP: u32 = 3;

/// Median, smallest and largest of a measured quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub samples: usize,
}

impl Spread {
    fn of(mut values: Vec<f64>) -> Option<Spread> {
        values.retain(|v| v.is_finite());
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some(Spread {
            median: median_sorted(&values),
            min: values[0],
            max: values[values.len() - 1],
            samples: values.len(),
        })
    }
}

/// One speed bin of the noise-against-speed measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedBin {
    /// Lower edge, mm/s.
    pub speed_mm_s: f64,
    pub sigma_mm: f64,
    pub samples: usize,
}

/// What the real log says about its cameras.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Stationary windows found.
    pub stationary_windows: usize,
    /// Per-window σ of x and of y, mm (both axes pooled).
    pub position_sigma_mm: Option<Spread>,
    /// Per-window σ of orientation, rad.
    pub orientation_sigma_rad: Option<Spread>,
    /// Median residual σ per speed bin (see the module doc).
    pub noise_by_speed: Vec<SpeedBin>,
    /// σ₀ and k of σ = σ₀ + k·speed (mm, and mm per m/s) fitted through `noise_by_speed`,
    /// weighted by samples, over bins up to 1.5 m/s (the tag robots' range).
    pub noise_at_rest_mm: f64,
    pub noise_per_m_s_mm: f64,
    /// Fraction of a robot's frames missing in short gaps.
    pub dropout_rate: f64,
    /// Constant offset (camera a − camera b) for robots seen by both, mm; the clock offset
    /// fitted with it, seconds; and the detection pairs behind both.
    pub camera_offset_mm: Option<[f64; 2]>,
    pub camera_time_offset_s: f64,
    pub camera_offset_pairs: usize,
    /// Robot detections in the log.
    pub detections: usize,
    pub confidence_mean: f64,
    pub confidence_sigma: f64,
    /// t_sent − t_capture, seconds.
    pub latency_mean_s: f64,
    pub latency_sigma_s: f64,
    /// Median spacing of t_capture between consecutive frames of one camera, seconds.
    pub frame_period_s: f64,
    /// Robust σ (1.4826 · MAD) of that spacing, seconds.
    pub frame_period_sigma_s: f64,
    /// The capture-time jitter that would explain that spacing σ if each capture time were
    /// perturbed independently: σ_spacing / √2.
    pub capture_jitter_s: f64,
}

/// Measures `log`. Returns `None` when it holds no detections at all.
pub fn calibrate(log: &SslLog) -> Option<Calibration> {
    let mut series: Series = BTreeMap::new();
    let mut confidences = Vec::new();
    let mut latencies = Vec::new();
    let mut captures: BTreeMap<u32, Vec<(u32, f64)>> = BTreeMap::new();
    for f in &log.frames {
        latencies.push(f.t_sent - f.t_capture);
        captures
            .entry(f.camera_id)
            .or_default()
            .push((f.frame_number, f.t_capture));
        for r in &f.robots {
            confidences.push(r.confidence as f64);
            series
                .entry((f.camera_id, r.team, r.robot_id))
                .or_default()
                .push(Sample {
                    frame: f.frame_number,
                    t: f.t_capture,
                    x: r.x as f64,
                    y: r.y as f64,
                    theta: r.orientation as f64,
                });
        }
    }
    if confidences.is_empty() {
        return None;
    }

    let (mut pos_sigmas, mut rot_sigmas) = (Vec::new(), Vec::new());
    let mut windows = 0;
    for samples in series.values_mut() {
        samples.sort_by_key(|s| s.frame);
    }
    for samples in series.values() {
        for w in samples.chunks_exact(WINDOW) {
            // Consecutive frames only: a gap means the robot left the camera's view.
            if w[WINDOW - 1].frame - w[0].frame > (WINDOW as u32) * 3 / 2 {
                continue;
            }
            if !is_stationary(w) {
                continue;
            }
            windows += 1;
            let xs: Vec<f64> = w.iter().map(|s| s.x).collect();
            let ys: Vec<f64> = w.iter().map(|s| s.y).collect();
            pos_sigmas.push(std_dev(&xs));
            pos_sigmas.push(std_dev(&ys));
            let thetas: Vec<f64> = w.iter().map(|s| s.theta).collect();
            rot_sigmas.push(angular_std_dev(&thetas));
        }
    }

    let mut spacings = Vec::new();
    for frames in captures.values_mut() {
        frames.sort_by_key(|f| f.0);
        for pair in frames.windows(2) {
            if pair[1].0 == pair[0].0 + 1 {
                spacings.push(pair[1].1 - pair[0].1);
            }
        }
    }
    spacings.sort_by(f64::total_cmp);
    let period = if spacings.is_empty() {
        f64::NAN
    } else {
        median_sorted(&spacings)
    };
    let period_sigma = robust_sigma(&spacings, period);

    let noise_by_speed = noise_by_speed(&series);
    let (noise_at_rest_mm, noise_per_m_s_mm) = fit_noise_line(&noise_by_speed);
    let (camera_offset_mm, camera_time_offset_s, camera_offset_pairs) = camera_offset(&series);
    let detections = confidences.len();

    Some(Calibration {
        stationary_windows: windows,
        position_sigma_mm: Spread::of(pos_sigmas),
        orientation_sigma_rad: Spread::of(rot_sigmas),
        noise_by_speed,
        noise_at_rest_mm,
        noise_per_m_s_mm,
        dropout_rate: dropout_rate(&series),
        camera_offset_mm,
        camera_time_offset_s,
        camera_offset_pairs,
        detections,
        confidence_mean: mean(&confidences),
        confidence_sigma: std_dev(&confidences),
        latency_mean_s: mean(&latencies),
        latency_sigma_s: std_dev(&latencies),
        frame_period_s: period,
        frame_period_sigma_s: period_sigma,
        capture_jitter_s: period_sigma / std::f64::consts::SQRT_2,
    })
}

/// One detection of one robot by one camera.
#[derive(Debug, Clone, Copy)]
struct Sample {
    frame: u32,
    t: f64,
    x: f64,
    y: f64,
    theta: f64,
}

/// Each (camera, team, robot id)'s detections, in frame order.
type Series = BTreeMap<(u32, u8, u8), Vec<Sample>>;

fn noise_by_speed(series: &Series) -> Vec<SpeedBin> {
    let mut bins: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for samples in series.values() {
        for w in samples.windows(FIT_WINDOW).step_by(FIT_WINDOW / 3) {
            if w[FIT_WINDOW - 1].frame - w[0].frame != FIT_WINDOW as u32 - 1 {
                continue;
            }
            let t0 = w[FIT_WINDOW / 2].t;
            let ts: Vec<f64> = w.iter().map(|s| s.t - t0).collect();
            let xs: Vec<f64> = w.iter().map(|s| s.x).collect();
            let ys: Vec<f64> = w.iter().map(|s| s.y).collect();
            let (Some((sx, vx)), Some((sy, vy))) =
                (quadratic_fit(&ts, &xs), quadratic_fit(&ts, &ys))
            else {
                continue;
            };
            let bin = ((vx.hypot(vy)) / SPEED_BIN_MM_S) as usize;
            bins.entry(bin).or_default().extend([sx, sy]);
        }
    }
    bins.into_iter()
        .map(|(bin, mut v)| {
            v.sort_by(f64::total_cmp);
            SpeedBin {
                speed_mm_s: bin as f64 * SPEED_BIN_MM_S,
                sigma_mm: median_sorted(&v),
                samples: v.len(),
            }
        })
        .collect()
}

/// Least-squares z ≈ a + b·t + c·t²; returns (residual σ corrected for 3 fitted parameters, b).
fn quadratic_fit(t: &[f64], z: &[f64]) -> Option<(f64, f64)> {
    let mut a = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for (&ti, &zi) in t.iter().zip(z) {
        accumulate_normal_equations(&mut a, &mut rhs, [1.0, ti, ti * ti], zi);
    }
    let rhs = solve3(a, rhs)?;
    let ss: f64 = t
        .iter()
        .zip(z)
        .map(|(&ti, &zi)| (zi - (rhs[0] + rhs[1] * ti + rhs[2] * ti * ti)).powi(2))
        .sum();
    Some(((ss / (t.len() as f64 - 3.0)).sqrt(), rhs[1]))
}

/// Adds one least-squares row `row · x ≈ z` to the normal equations `a·x = b`.
fn accumulate_normal_equations(a: &mut [[f64; 3]; 3], b: &mut [f64; 3], row: [f64; 3], z: f64) {
    for (i, ai) in a.iter_mut().enumerate() {
        b[i] += row[i] * z;
        for (j, aij) in ai.iter_mut().enumerate() {
            *aij += row[i] * row[j];
        }
    }
}

/// Solves the 3×3 system `a·x = b`; `None` if singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let x = m.lu().solve(&nalgebra::Vector3::from(b))?;
    Some([x[0], x[1], x[2]])
}

/// Weighted least-squares line through the bins up to 1.5 m/s: (σ₀ mm, k mm per m/s).
fn fit_noise_line(bins: &[SpeedBin]) -> (f64, f64) {
    let used: Vec<&SpeedBin> = bins.iter().filter(|b| b.speed_mm_s < 1500.0).collect();
    let w: f64 = used.iter().map(|b| b.samples as f64).sum();
    if used.len() < 2 || w == 0.0 {
        return (used.first().map_or(f64::NAN, |b| b.sigma_mm), 0.0);
    }
    // Bin centres in m/s.
    let x = |b: &SpeedBin| (b.speed_mm_s + SPEED_BIN_MM_S / 2.0) / 1000.0;
    let mx = used.iter().map(|b| b.samples as f64 * x(b)).sum::<f64>() / w;
    let my = used
        .iter()
        .map(|b| b.samples as f64 * b.sigma_mm)
        .sum::<f64>()
        / w;
    let sxy: f64 = used
        .iter()
        .map(|b| b.samples as f64 * (x(b) - mx) * (b.sigma_mm - my))
        .sum();
    let sxx: f64 = used
        .iter()
        .map(|b| b.samples as f64 * (x(b) - mx).powi(2))
        .sum();
    let k = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - k * mx, k)
}

fn dropout_rate(series: &Series) -> f64 {
    let (mut seen, mut missing) = (0u64, 0u64);
    for samples in series.values() {
        seen += samples.len() as u64;
        for pair in samples.windows(2) {
            let gap = pair[1].frame - pair[0].frame - 1;
            if gap > 0 && gap <= MAX_DROPOUT_GAP {
                missing += u64::from(gap);
            }
        }
    }
    if seen == 0 {
        return f64::NAN;
    }
    missing as f64 / (seen + missing) as f64
}

/// Pairs each detection of a robot by a lower-numbered camera with the other camera's track of
/// it, interpolated linearly to the same capture time (bracketing detections ≤ 40 ms apart), and
/// fits difference = offset + velocity · τ: a constant spatial offset between the cameras and a
/// time offset τ between their clocks. Returns (offset, τ, pairs).
fn camera_offset(series: &Series) -> (Option<[f64; 2]>, f64, usize) {
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    let mut n = 0usize;
    for (&(cam_a, team, id), a) in series {
        for (&(_, team_b, id_b), b) in series.range((cam_a + 1, team, id)..) {
            if team_b != team || id_b != id {
                continue;
            }
            for s in a {
                let after = b.partition_point(|o| o.t < s.t);
                if after == 0 || after >= b.len() {
                    continue;
                }
                let (p, q) = (&b[after - 1], &b[after]);
                let span = q.t - p.t;
                if span > 0.040 || span <= 0.0 {
                    continue;
                }
                let f = (s.t - p.t) / span;
                let (vx, vy) = ((q.x - p.x) / span, (q.y - p.y) / span);
                let dx = s.x - (p.x + f * (q.x - p.x));
                let dy = s.y - (p.y + f * (q.y - p.y));
                accumulate_normal_equations(&mut ata, &mut atb, [1.0, 0.0, vx], dx);
                accumulate_normal_equations(&mut ata, &mut atb, [0.0, 1.0, vy], dy);
                n += 1;
            }
        }
    }
    match solve3(ata, atb) {
        Some(x) if n >= 10 => (Some([x[0], x[1]]), x[2], n),
        _ => (None, f64::NAN, n),
    }
}

fn is_stationary(w: &[Sample]) -> bool {
    let part = 20;
    let (head, tail) = (&w[..part], &w[w.len() - part..]);
    let mean_of =
        |s: &[Sample], f: fn(&Sample) -> f64| s.iter().map(f).sum::<f64>() / s.len() as f64;
    let drift_x = (mean_of(head, |v| v.x) - mean_of(tail, |v| v.x)).abs();
    let drift_y = (mean_of(head, |v| v.y) - mean_of(tail, |v| v.y)).abs();
    let heads: Vec<f64> = head.iter().map(|v| v.theta).collect();
    let tails: Vec<f64> = tail.iter().map(|v| v.theta).collect();
    let drift_theta = wrap(circular_mean(&heads) - circular_mean(&tails)).abs();
    drift_x < STATIONARY_DRIFT_MM
        && drift_y < STATIONARY_DRIFT_MM
        && drift_theta < STATIONARY_DRIFT_RAD
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn circular_mean(v: &[f64]) -> f64 {
    let (s, c) = v
        .iter()
        .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    s.atan2(c)
}

fn angular_std_dev(v: &[f64]) -> f64 {
    let m = circular_mean(v);
    let d: Vec<f64> = v.iter().map(|a| wrap(a - m)).collect();
    std_dev(&d)
}

fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a + PI).rem_euclid(TAU) - PI
}

fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn robust_sigma(sorted: &[f64], median: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let mut dev: Vec<f64> = sorted.iter().map(|x| (x - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    1.4826 * median_sorted(&dev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use seeker_league::messages::{CameraFrame, RobotDetection};

    #[test]
    fn recovers_the_noise_of_a_synthetic_stationary_robot() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let pos = Normal::new(0.0, 0.7).unwrap();
        let rot = Normal::new(0.0, 0.01).unwrap();
        let mut log = SslLog::default();
        for k in 0..600u32 {
            let t = k as f64 / 70.0;
            log.frames.push(CameraFrame {
                camera_id: 0,
                frame_number: k,
                t_capture: t,
                t_sent: t + 0.01,
                receive_ns: 0,
                balls: Vec::new(),
                robots: vec![RobotDetection {
                    team: 0,
                    robot_id: 3,
                    confidence: 0.9,
                    x: (100.0 + pos.sample(&mut rng)) as f32,
                    y: (-50.0 + pos.sample(&mut rng)) as f32,
                    orientation: (3.1 + rot.sample(&mut rng)) as f32,
                }],
            });
        }
        let c = calibrate(&log).unwrap();
        assert_eq!(c.stationary_windows, 10);
        let p = c.position_sigma_mm.unwrap();
        assert!((p.median - 0.7).abs() < 0.1, "{p:?}");
        // Orientation near ±π must not look like huge noise.
        let r = c.orientation_sigma_rad.unwrap();
        assert!((r.median - 0.01).abs() < 0.003, "{r:?}");
        assert!((c.latency_mean_s - 0.01).abs() < 1e-9);
        assert!((c.frame_period_s - 1.0 / 70.0).abs() < 1e-9);
    }

    #[test]
    fn a_moving_robot_gives_no_stationary_window() {
        let mut log = SslLog::default();
        for k in 0..120u32 {
            log.frames.push(CameraFrame {
                camera_id: 0,
                frame_number: k,
                t_capture: k as f64 / 60.0,
                t_sent: k as f64 / 60.0,
                receive_ns: 0,
                balls: Vec::new(),
                robots: vec![RobotDetection {
                    team: 0,
                    robot_id: 1,
                    confidence: 0.9,
                    x: k as f32 * 10.0,
                    y: 0.0,
                    orientation: 0.0,
                }],
            });
        }
        let c = calibrate(&log).unwrap();
        assert_eq!(c.stationary_windows, 0);
        assert!(c.position_sigma_mm.is_none());
    }
}
