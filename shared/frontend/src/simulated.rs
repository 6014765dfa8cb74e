//! The source stage: the tag game seen by the cameras.

use serde::{Deserialize, Serialize};

use seeker_camera::{CameraModel, VisionConfig};
use seeker_frames::{FrameRate, VisionFrame};
use seeker_tagworld::{ConfigError, Snapshot, World, WorldConfig};
use seeker_tracker::TrackerConfig;

/// The two data sources, standing in for the paper's two.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// The paper's "Simulation": ideal kinematics, observations are the true positions.
    Sim,
    /// Standing in for the paper's "Real Robots": real dynamics, two calibrated cameras, EKF.
    Vision,
}

impl SourceKind {
    pub fn name(self) -> &'static str {
        match self {
            SourceKind::Sim => "sim",
            SourceKind::Vision => "vision",
        }
    }
}

impl std::str::FromStr for SourceKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "sim" => Ok(SourceKind::Sim),
            "vision" => Ok(SourceKind::Vision),
            other => Err(format!(
                "unknown source {other:?}: expected \"sim\" or \"vision\""
            )),
        }
    }
}

/// Everything that determines a source's frames, besides the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceConfig {
    pub kind: SourceKind,
    pub world: WorldConfig,
    pub vision: VisionConfig,
    pub tracker: TrackerConfig,
}

impl SourceConfig {
    /// The paper's source of `kind`, at the simulator's rate.
    pub fn new(kind: SourceKind) -> Self {
        Self::at(kind, FrameRate::SIMULATOR)
    }

    /// The source of `kind` whose world steps once a frame at `rate`.
    pub fn at(kind: SourceKind, rate: FrameRate) -> Self {
        let mut cfg = match kind {
            SourceKind::Sim => Self {
                kind,
                world: WorldConfig::ideal(),
                vision: VisionConfig::perfect(),
                tracker: TrackerConfig::default(),
            },
            SourceKind::Vision => Self {
                kind,
                world: WorldConfig::real(),
                vision: VisionConfig::default(),
                tracker: TrackerConfig::default(),
            },
        };
        cfg.world.rate_hz = rate.hz();
        cfg
    }

    /// The same source with `robots` robots: the world's field grows to keep the paper's area
    /// per robot ([`WorldConfig::with_robots`]), and the cameras and the tracker cover it.
    pub fn with_robots(mut self, robots: usize) -> Self {
        self.world = self.world.with_robots(robots);
        self.vision = self.vision.covering(self.world.field_length_mm);
        self.tracker.field_length_mm = self.world.field_length_mm;
        self.tracker.field_width_mm = self.world.field_width_mm;
        self
    }

    /// The frames `seconds` of this source hold: one per step of its world.
    pub fn frames_in(&self, seconds: f64) -> u64 {
        (seconds * self.world.rate_hz).round() as u64
    }
}

/// The tag world and its cameras: one [`VisionFrame`] per tick.
#[derive(Debug, Clone)]
pub struct VisionSource {
    world: World,
    camera: CameraModel,
    seq: u64,
}

impl VisionSource {
    pub fn new(cfg: &SourceConfig, seed: u64) -> Result<Self, ConfigError> {
        Ok(Self {
            world: World::new(cfg.world, seed)?,
            camera: CameraModel::new(cfg.vision.clone(), seed),
            seq: 0,
        })
    }

    /// Steps the world one tick and returns what the cameras saw, with the true state behind
    /// it. `t_capture_ns` is the header's capture stamp: the monotonic clock when live, `None`
    /// for simulated time.
    pub fn next_frame(&mut self, t_capture_ns: Option<u64>) -> (VisionFrame, &Snapshot) {
        let snapshot = self.world.step();
        let stamp = t_capture_ns.unwrap_or((snapshot.t * 1e9).round() as u64);
        let frame = self.camera.observe(snapshot, self.seq, stamp);
        self.seq += 1;
        (frame, snapshot)
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }
}
