//! The camera model: two overhead cameras seeing the tag game as ssl-vision would.
//!
//! Each 60 Hz tick both cameras capture (the paper's setup); every robot inside a camera's
//! coverage is detected with ssl-vision's fields. What is drawn, per detection unless stated:
//! position noise growing with speed (σ = σ₀ + k·speed), orientation noise, confidence, a
//! per-camera calibration offset (constant), dropouts, rare outliers; per camera frame:
//! capture-time jitter, processing latency (`t_sent − t_capture`) and whole-frame drops. The
//! defaults are the figures measured on a real RoboCup 2022 log by
//! [`calibrate`](crate::calibrate::calibrate) (`seeker calibrate-vision LOG` prints both).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use seeker_frames::{
    Detection, GroundTruth, Header, MAX_AGENTS, RobotPose, StageStamps, TEAM_BLUE, VisionFrame,
};
use seeker_tagworld::Snapshot;

/// Mixed into the seed so the cameras draw from a stream of their own: the same seed gives the
/// same game whether or not it is watched.
const CAMERA_STREAM: u64 = 0x5eed_ca4e_7a60_0001;

/// One camera: the slice of the field it covers along x and its calibration error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraLayout {
    pub camera_id: u32,
    /// Robot centres with x in [x_min_mm, x_max_mm] are in view.
    pub x_min_mm: f64,
    pub x_max_mm: f64,
    /// Constant error this camera adds to every position, mm. The default pair differs by 2 mm
    /// in the direction of the real log's inter-camera offset (−16, −27 mm, measured on a
    /// 12 m competition field with cameras 6 m up): small, as on the paper's 4 m lab field.
    pub offset_mm: [f64; 2],
}

/// The camera model's parameters. [`VisionConfig::default`] is calibrated on the real log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VisionConfig {
    pub cameras: Vec<CameraLayout>,
    /// Position noise σ of a robot at rest, mm per axis (real log: 0.50 from the fit against
    /// speed, 0.55 from stationary windows).
    pub noise_at_rest_mm: f64,
    /// Growth of the position noise σ with speed, mm per m/s (real log: 0.66).
    pub noise_per_m_s_mm: f64,
    /// Orientation noise σ, rad (real log, stationary robots: 0.0025).
    pub orientation_sigma_rad: f64,
    /// Detection confidence (real log: 0.952, nearly constant).
    pub confidence_mean: f64,
    pub confidence_sigma: f64,
    /// `t_sent − t_capture`, seconds (real log: 10.9 ms, σ 2.1 ms).
    pub latency_mean_s: f64,
    pub latency_sigma_s: f64,
    /// σ of the capture time about the nominal tick, seconds (real log: 0.4 ms).
    pub capture_jitter_s: f64,
    /// Probability that a robot in view goes undetected in one frame. The real log has none in
    /// about 7,000 detections; the default is that count's 95 % upper bound (3 / n).
    pub dropout_rate: f64,
    /// Probability that a camera frame is lost entirely.
    pub frame_drop_rate: f64,
    /// Probability that a detection is an outlier, displaced 100–500 mm in a random direction
    /// (a misread marker); the tracker's gate should reject these.
    pub outlier_rate: f64,
    /// Team colour of the tag robots; their ids are 0, 1, …
    pub team: u8,
}

impl Default for VisionConfig {
    fn default() -> Self {
        // Two cameras each covering half of the 4 m field with 500 mm of overlap.
        Self {
            cameras: vec![
                CameraLayout {
                    camera_id: 0,
                    x_min_mm: -2100.0,
                    x_max_mm: 250.0,
                    offset_mm: [-0.5, -0.85],
                },
                CameraLayout {
                    camera_id: 1,
                    x_min_mm: -250.0,
                    x_max_mm: 2100.0,
                    offset_mm: [0.5, 0.85],
                },
            ],
            noise_at_rest_mm: 0.5,
            noise_per_m_s_mm: 0.65,
            orientation_sigma_rad: 0.0025,
            confidence_mean: 0.952,
            confidence_sigma: 0.0002,
            latency_mean_s: 0.0109,
            latency_sigma_s: 0.0021,
            capture_jitter_s: 0.0004,
            dropout_rate: 0.0004,
            frame_drop_rate: 0.001,
            outlier_rate: 0.001,
            team: TEAM_BLUE,
        }
    }
}

impl VisionConfig {
    /// A camera that sees the truth: no noise, no drops, no offsets, no jitter.
    pub fn perfect() -> Self {
        let mut cfg = Self::default();
        for c in &mut cfg.cameras {
            c.offset_mm = [0.0, 0.0];
        }
        Self {
            noise_at_rest_mm: 0.0,
            noise_per_m_s_mm: 0.0,
            orientation_sigma_rad: 0.0,
            confidence_sigma: 0.0,
            latency_sigma_s: 0.0,
            capture_jitter_s: 0.0,
            dropout_rate: 0.0,
            frame_drop_rate: 0.0,
            outlier_rate: 0.0,
            ..cfg
        }
    }

    /// The same cameras, split over a field `length_mm` long: each covers its half and the
    /// robots' radius beyond the line, with the default's 500 mm of overlap in the middle. The
    /// default field (4 m) keeps the default bounds exactly.
    pub fn covering(mut self, length_mm: f64) -> Self {
        // An outer bound lies beyond the overlap; it moves with the field's end line.
        let outer = |x: f64| {
            if x.abs() > 250.0 {
                x.signum() * (length_mm / 2.0 + 100.0)
            } else {
                x
            }
        };
        for c in &mut self.cameras {
            c.x_min_mm = outer(c.x_min_mm);
            c.x_max_mm = outer(c.x_max_mm);
        }
        self
    }

    /// Position noise σ (mm) at a speed (mm/s).
    pub fn position_sigma_mm(&self, speed_mm_s: f64) -> f64 {
        self.noise_at_rest_mm + self.noise_per_m_s_mm * speed_mm_s / 1000.0
    }
}

/// What the model drew besides the detections, for checking the tracker against.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ObservationStats {
    pub detections: u64,
    pub outliers: u64,
    pub dropouts: u64,
    pub frames_dropped: u64,
}

/// The two cameras, seeded.
#[derive(Debug, Clone)]
pub struct CameraModel {
    cfg: VisionConfig,
    rng: ChaCha8Rng,
    frame_numbers: Vec<u32>,
    stats: ObservationStats,
}

impl CameraModel {
    pub fn new(cfg: VisionConfig, seed: u64) -> Self {
        let frame_numbers = vec![0; cfg.cameras.len()];
        Self {
            cfg,
            rng: ChaCha8Rng::seed_from_u64(seed ^ CAMERA_STREAM),
            frame_numbers,
            stats: ObservationStats::default(),
        }
    }

    pub fn config(&self) -> &VisionConfig {
        &self.cfg
    }

    pub fn stats(&self) -> ObservationStats {
        self.stats
    }

    /// The cameras' view of `snapshot`, as frame `seq`. The vision clock is the game's time.
    pub fn observe(&mut self, snapshot: &Snapshot, seq: u64, t_capture_ns: u64) -> VisionFrame {
        let mut frame: VisionFrame = bytemuck::Zeroable::zeroed();
        frame.header = Header::new(seq, t_capture_ns, snapshot.seeker as u8);
        frame.t_frame = snapshot.t;
        frame.stamps = StageStamps::default();
        frame.truth = GroundTruth::known(&[]);
        for (pose, r) in frame.truth.poses.iter_mut().zip(&snapshot.robots) {
            *pose = RobotPose {
                x: r.pos.x as f32,
                y: r.pos.y as f32,
                theta: r.theta as f32,
            };
        }
        frame.truth.count = snapshot.robots.len().min(MAX_AGENTS) as u32;

        let cfg = &self.cfg;
        let normal = |sigma: f64| Normal::new(0.0, sigma.max(0.0)).expect("σ ≥ 0 is valid");
        let jitter = normal(cfg.capture_jitter_s);
        let latency = normal(cfg.latency_sigma_s);
        let confidence = normal(cfg.confidence_sigma);
        let orientation = normal(cfg.orientation_sigma_rad);
        let unit = normal(1.0);

        for (c, layout) in cfg.cameras.iter().enumerate() {
            let frame_number = self.frame_numbers[c];
            self.frame_numbers[c] += 1;
            if self.rng.random::<f64>() < cfg.frame_drop_rate {
                self.stats.frames_dropped += 1;
                continue;
            }
            let dt_capture = (jitter.sample(&mut self.rng))
                .clamp(-3.0 * cfg.capture_jitter_s, 3.0 * cfg.capture_jitter_s);
            let t_capture = snapshot.t + dt_capture;
            let t_sent = t_capture + (cfg.latency_mean_s + latency.sample(&mut self.rng)).max(0.0);
            let Some(block) = frame.push_camera() else {
                break;
            };
            block.camera_id = layout.camera_id;
            block.frame_number = frame_number;
            block.t_capture = t_capture;
            block.t_sent = t_sent;
            for (i, robot) in snapshot.robots.iter().enumerate().take(MAX_AGENTS) {
                if robot.pos.x < layout.x_min_mm || robot.pos.x > layout.x_max_mm {
                    continue;
                }
                if self.rng.random::<f64>() < cfg.dropout_rate {
                    self.stats.dropouts += 1;
                    continue;
                }
                // Where the robot is at this camera's capture instant.
                let pos = robot.pos + robot.vel * dt_capture;
                let sigma = cfg.position_sigma_mm(robot.vel.length());
                let mut x = pos.x + layout.offset_mm[0] + sigma * unit.sample(&mut self.rng);
                let mut y = pos.y + layout.offset_mm[1] + sigma * unit.sample(&mut self.rng);
                if self.rng.random::<f64>() < cfg.outlier_rate {
                    let angle = self.rng.random_range(0.0..std::f64::consts::TAU);
                    let distance = self.rng.random_range(100.0..500.0);
                    x += distance * angle.cos();
                    y += distance * angle.sin();
                    self.stats.outliers += 1;
                }
                let theta =
                    robot.theta + robot.omega * dt_capture + orientation.sample(&mut self.rng);
                let conf =
                    (cfg.confidence_mean + confidence.sample(&mut self.rng)).clamp(0.01, 1.0);
                self.stats.detections += 1;
                block.push(Detection {
                    confidence: conf as f32,
                    x: x as f32,
                    y: y as f32,
                    orientation: wrap(theta) as f32,
                    robot_id: i as u8,
                    team: cfg.team,
                    _reserved: [0; 2],
                });
            }
        }
        frame
    }
}

fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_tagworld::{World, WorldConfig};

    #[test]
    fn a_perfect_camera_reports_the_truth_from_both_cameras_in_the_overlap() {
        let mut world = World::new(WorldConfig::ideal(), 4).unwrap();
        let mut model = CameraModel::new(VisionConfig::perfect(), 4);
        let mut in_overlap = 0;
        for seq in 0..2000 {
            let snap = world.step().clone();
            let frame = model.observe(&snap, seq, 0);
            assert_eq!(frame.num_cameras, 2);
            for (i, r) in snap.robots.iter().enumerate() {
                let seen: Vec<&Detection> = frame
                    .cameras()
                    .iter()
                    .flat_map(|c| c.robots())
                    .filter(|d| d.robot_id as usize == i)
                    .collect();
                let expected = if r.pos.x.abs() <= 250.0 { 2 } else { 1 };
                in_overlap += usize::from(expected == 2);
                assert_eq!(seen.len(), expected, "robot {i} at x = {}", r.pos.x);
                for d in seen {
                    assert!(
                        (d.x as f64 - r.pos.x).abs() < 1e-3 && (d.y as f64 - r.pos.y).abs() < 1e-3
                    );
                }
            }
            assert_eq!(frame.header.truth_label as usize, snap.seeker);
        }
        assert!(in_overlap > 100);
    }

    #[test]
    fn noise_matches_its_sigma_and_frame_numbers_count_up() {
        let mut world = World::new(WorldConfig::ideal(), 6).unwrap();
        let cfg = VisionConfig {
            outlier_rate: 0.0,
            capture_jitter_s: 0.0,
            ..VisionConfig::default()
        };
        let mut model = CameraModel::new(cfg.clone(), 6);
        let mut z2 = Vec::new();
        let mut last_numbers = [u32::MAX; 2];
        for seq in 0..6000 {
            let snap = world.step().clone();
            let frame = model.observe(&snap, seq, 0);
            for cam in frame.cameras() {
                let layout = &cfg.cameras[cam.camera_id as usize];
                let prev = last_numbers[cam.camera_id as usize];
                assert!(prev == u32::MAX || cam.frame_number > prev);
                last_numbers[cam.camera_id as usize] = cam.frame_number;
                let latency = cam.t_sent - cam.t_capture;
                assert!((0.0..0.03).contains(&latency));
                for d in cam.robots() {
                    let r = &snap.robots[d.robot_id as usize];
                    let sigma = cfg.position_sigma_mm(r.vel.length());
                    z2.push(((d.x as f64 - layout.offset_mm[0] - r.pos.x) / sigma).powi(2));
                }
            }
        }
        let mean_z2 = z2.iter().sum::<f64>() / z2.len() as f64;
        assert!(
            (mean_z2 - 1.0).abs() < 0.05,
            "normalised squared error {mean_z2}"
        );
        let stats = model.stats();
        let rate = stats.dropouts as f64 / (stats.detections + stats.dropouts) as f64;
        assert!(
            (rate - cfg.dropout_rate).abs() < 0.003,
            "dropout rate {rate}"
        );
    }

    #[test]
    fn the_same_seed_sees_the_same_thing() {
        let run = |seed| {
            let mut world = World::new(WorldConfig::real(), seed).unwrap();
            let mut model = CameraModel::new(VisionConfig::default(), seed);
            (0..500u64)
                .map(|seq| {
                    let snap = world.step().clone();
                    bytemuck::bytes_of(&model.observe(&snap, seq, 0)).to_vec()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
