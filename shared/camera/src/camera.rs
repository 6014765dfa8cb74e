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

use glam::DVec2;
use seeker_frames::{
    BallDetection, Detection, GroundTruth, Header, MAX_AGENTS, RobotPose, StageStamps, TEAM_BLUE,
    VisionFrame,
};
use seeker_tagworld::{RobotState, Snapshot};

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
    /// How the cameras see a ball, where the world has one.
    #[serde(default)]
    pub ball: BallVision,
}

/// The cameras' view of the ball. ssl-vision finds the ball as an orange blob: its position is
/// noisier than a robot's pattern and it is lost more often, above all when a robot's body
/// hides it (a ball held at the dribbler sits half under the robot's hood).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallVision {
    /// Position noise σ of a ball at rest, mm per axis.
    pub noise_at_rest_mm: f64,
    /// Growth of σ with the ball's speed, mm per m/s (motion blur over the exposure).
    pub noise_per_m_s_mm: f64,
    /// Probability that a ball in view goes undetected in one frame.
    pub dropout_rate: f64,
    /// Probability that a ball held at a robot's dribbler is hidden in one frame.
    pub hidden_when_held: f64,
    pub confidence: f64,
}

impl Default for BallVision {
    fn default() -> Self {
        Self {
            noise_at_rest_mm: 1.5,
            noise_per_m_s_mm: 2.0,
            dropout_rate: 0.01,
            hidden_when_held: 0.3,
            confidence: 0.9,
        }
    }
}

impl BallVision {
    /// A ball seen exactly, every frame.
    pub fn perfect() -> Self {
        Self {
            noise_at_rest_mm: 0.0,
            noise_per_m_s_mm: 0.0,
            dropout_rate: 0.0,
            hidden_when_held: 0.0,
            ..Self::default()
        }
    }
}

/// A robot in front of the cameras: its state and the pattern they read (team, id).
#[derive(Debug, Clone, Copy)]
pub struct SeenRobot<'a> {
    pub state: &'a RobotState,
    pub team: u8,
    pub robot_id: u8,
}

/// The ball in front of the cameras.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenBall {
    /// mm and mm/s.
    pub pos: DVec2,
    pub vel: DVec2,
    /// At a robot's dribbler, where the robot may hide it.
    pub held: bool,
}

/// One instant of a world, as the cameras look at it.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The world's clock, s (the vision clock).
    pub t: f64,
    /// The header's truth label.
    pub truth_label: u8,
    pub robots: &'a [SeenRobot<'a>],
    pub ball: Option<SeenBall>,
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
            ball: BallVision::default(),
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
            ball: BallVision::perfect(),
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
    pub ball_detections: u64,
    /// Balls in view not reported: dropped, or hidden by the robot holding them.
    pub balls_missed: u64,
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

    /// The cameras' view of the tag game's `snapshot`, as frame `seq`: its robots are
    /// [`VisionConfig::team`]'s, ids 0, 1, …; the truth label is the seeker.
    pub fn observe(&mut self, snapshot: &Snapshot, seq: u64, t_capture_ns: u64) -> VisionFrame {
        let robots: Vec<SeenRobot> = snapshot
            .robots
            .iter()
            .enumerate()
            .map(|(i, state)| SeenRobot {
                state,
                team: self.cfg.team,
                robot_id: i as u8,
            })
            .collect();
        let scene = Scene {
            t: snapshot.t,
            truth_label: snapshot.seeker as u8,
            robots: &robots,
            ball: None,
        };
        self.observe_scene(&scene, seq, t_capture_ns)
    }

    /// The cameras' view of `scene`, as frame `seq`. The vision clock is the world's time.
    pub fn observe_scene(&mut self, scene: &Scene, seq: u64, t_capture_ns: u64) -> VisionFrame {
        let mut frame: VisionFrame = bytemuck::Zeroable::zeroed();
        frame.header = Header::new(seq, t_capture_ns, scene.truth_label);
        frame.t_frame = scene.t;
        frame.stamps = StageStamps::default();
        frame.truth = GroundTruth::known(&[]);
        for (pose, r) in frame.truth.poses.iter_mut().zip(scene.robots) {
            *pose = RobotPose {
                x: r.state.pos.x as f32,
                y: r.state.pos.y as f32,
                theta: r.state.theta as f32,
            };
        }
        frame.truth.count = scene.robots.len().min(MAX_AGENTS) as u32;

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
            let t_capture = scene.t + dt_capture;
            let t_sent = t_capture + (cfg.latency_mean_s + latency.sample(&mut self.rng)).max(0.0);
            let Some(block) = frame.push_camera() else {
                break;
            };
            block.camera_id = layout.camera_id;
            block.frame_number = frame_number;
            block.t_capture = t_capture;
            block.t_sent = t_sent;
            for seen in scene.robots.iter().take(MAX_AGENTS) {
                let robot = seen.state;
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
                    robot_id: seen.robot_id,
                    team: seen.team,
                    _reserved: [0; 2],
                });
            }
            // The ball's draws come after the robots', so a world without a ball (the tag game)
            // draws exactly what it drew before balls were seen.
            let Some(ball) = scene.ball else {
                continue;
            };
            if ball.pos.x < layout.x_min_mm || ball.pos.x > layout.x_max_mm {
                continue;
            }
            let seen = &cfg.ball;
            let hidden = ball.held && self.rng.random::<f64>() < seen.hidden_when_held;
            if hidden || self.rng.random::<f64>() < seen.dropout_rate {
                self.stats.balls_missed += 1;
                continue;
            }
            let pos = ball.pos + ball.vel * dt_capture;
            let sigma = seen.noise_at_rest_mm + seen.noise_per_m_s_mm * ball.vel.length() / 1000.0;
            let x = pos.x + layout.offset_mm[0] + sigma * unit.sample(&mut self.rng);
            let y = pos.y + layout.offset_mm[1] + sigma * unit.sample(&mut self.rng);
            self.stats.ball_detections += 1;
            block.push_ball(BallDetection {
                confidence: seen.confidence as f32,
                x: x as f32,
                y: y as f32,
                z: 0.0,
            });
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
