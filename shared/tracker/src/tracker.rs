//! Tracking every robot the cameras report: one [`RobotFilter`] per (team, id), updated camera
//! by camera in capture-time order, with gating, a primary camera per robot and resets.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use seeker_frames::{
    Detection, TRACK_COASTING, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame, TrackedAgent,
    VisionFrame,
};

use crate::ekf::{Measurement, MeasurementNoise, RobotFilter, UpdateOutcome, X, Y, wrap_angle};
use crate::{BallStats, BallTracker, BallTrackerConfig, RobotKey, Slots};

/// The tracker's tuning. Defaults are matched to the camera model's defaults (themselves the
/// real log's figures) and to the robots' motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackerConfig {
    /// σ of the white acceleration, mm/s² (ER-Force's tracker uses 4 m/s²).
    pub accel_sigma_mm_s2: f64,
    /// σ of the white angular acceleration, rad/s²: 20 matches the simulated robots' turn
    /// limit; real SSL robots spin up much harder (see [`TrackerConfig::for_ssl_log`]).
    pub angular_accel_sigma_rad_s2: f64,
    /// Position noise of the primary camera: σ₀ + k·speed (mm, mm per m/s).
    pub meas_sigma_at_rest_mm: f64,
    pub meas_sigma_per_m_s_mm: f64,
    /// Orientation noise of the primary camera, rad.
    pub meas_sigma_rad: f64,
    /// Noise assumed for any other camera seeing the robot at the same time (ER-Force: 20 mm,
    /// 0.03 rad): cameras disagree by their calibration error, so a second view nudges the
    /// estimate instead of pulling it to and fro.
    pub secondary_sigma_mm: f64,
    pub secondary_sigma_rad: f64,
    /// When a robot's primary camera has not seen it for this long, the camera that does
    /// becomes primary, seconds.
    pub primary_timeout_s: f64,
    /// Position σ added at that hand-over to absorb the cameras' disagreement, mm.
    pub camera_switch_sigma_mm: f64,
    /// Gate on the normalized innovation squared (3 dof; 16.27 keeps 99.9 % of consistent
    /// measurements).
    pub gate_chi2: f64,
    /// A track with no accepted detection for this long is lost; the next detection restarts
    /// it, seconds.
    pub reset_after_s: f64,
    /// A gated detection is tried once more as a manoeuvre (a collision, a hard stop): with the
    /// position uncertainty grown by how far the track's own velocity carried it since its last
    /// accepted detection, and the velocity uncertainty by that velocity. An outlier hundreds of millimetres away still fails this second gate.
    pub manoeuvre_retry: bool,
    /// This many gated detections in a row restart the track at the last of them: the robot
    /// did something the motion model cannot follow (a collision stops it dead), and waiting
    /// out `reset_after_s` would coast it blind. Random outliers never come this many in a row.
    pub restart_after_gated: u32,
    /// Velocity uncertainty of a new track, mm/s and rad/s.
    pub initial_velocity_sigma_mm_s: f64,
    pub initial_omega_sigma_rad_s: f64,
    /// Detections outside the field by more than the margin are rejected before the gate, mm.
    pub field_length_mm: f64,
    pub field_width_mm: f64,
    pub field_margin_mm: f64,
    /// Detections below this confidence are rejected before the gate.
    pub min_confidence: f64,
    /// The ball's filter, where the cameras see one.
    #[serde(default)]
    pub ball: BallTrackerConfig,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            accel_sigma_mm_s2: 4000.0,
            angular_accel_sigma_rad_s2: 20.0,
            meas_sigma_at_rest_mm: 0.5,
            meas_sigma_per_m_s_mm: 0.65,
            meas_sigma_rad: 0.0025,
            secondary_sigma_mm: 20.0,
            secondary_sigma_rad: 0.03,
            primary_timeout_s: 0.05,
            camera_switch_sigma_mm: 10.0,
            gate_chi2: 16.27,
            reset_after_s: 0.5,
            restart_after_gated: 4,
            manoeuvre_retry: true,
            initial_velocity_sigma_mm_s: 1000.0,
            initial_omega_sigma_rad_s: 10.0,
            field_length_mm: 4000.0,
            field_width_mm: 3500.0,
            field_margin_mm: 400.0,
            min_confidence: 0.1,
            ball: BallTrackerConfig::default(),
        }
    }
}

impl TrackerConfig {
    /// Tuned for real SSL robots on a field of the given size (a real log's): they turn far
    /// harder than the simulated ones; at σ = 20 rad/s² the gate rejects 6 % of the real
    /// log's detections, at 100 it keeps 99.9 %.
    pub fn for_ssl_log(length_mm: f64, width_mm: f64) -> Self {
        Self {
            field_length_mm: length_mm,
            field_width_mm: width_mm,
            angular_accel_sigma_rad_s2: 100.0,
            ..Self::default()
        }
    }
}

/// A field size written `LENGTHxWIDTH` in mm (`12040x9020`): both finite and positive.
pub fn parse_field_mm(text: &str) -> Option<(f64, f64)> {
    let (l, w) = text.split_once('x')?;
    let (l, w): (f64, f64) = (l.trim().parse().ok()?, w.trim().parse().ok()?);
    (l.is_finite() && w.is_finite() && l > 0.0 && w > 0.0 && l <= 1e6 && w <= 1e6).then_some((l, w))
}

/// Counts over all detections (and per robot in [`Tracker::robot_stats`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TrackerStats {
    pub detections: u64,
    /// Rejected before the gate: not finite, off the field, or low confidence.
    pub invalid: u64,
    /// Started or restarted a track.
    pub initialized: u64,
    /// Of those, restarts of a lost track.
    pub resets: u64,
    /// Of those, restarts after `restart_after_gated` gated detections in a row.
    pub restarts_after_gating: u64,
    /// Accepted updates that passed only on the manoeuvre retry.
    pub manoeuvres: u64,
    pub accepted: u64,
    pub gated: u64,
    /// Sum and count of the NIS of accepted updates.
    pub nis_sum: f64,
    pub nis_count: u64,
}

impl TrackerStats {
    /// Mean normalized innovation squared of accepted updates (3 when consistent).
    pub fn mean_nis(&self) -> f64 {
        self.nis_sum / self.nis_count as f64
    }

    /// Share of the detections that reached the gate which it accepted.
    pub fn gate_accept_rate(&self) -> f64 {
        self.accepted as f64 / (self.accepted + self.gated) as f64
    }

    fn add(&mut self, outcome: Ingest) {
        self.detections += 1;
        match outcome {
            Ingest::Invalid => self.invalid += 1,
            Ingest::Initialized {
                reset,
                after_gating,
            } => {
                self.initialized += 1;
                self.resets += u64::from(reset);
                self.restarts_after_gating += u64::from(after_gating);
            }
            Ingest::Updated(UpdateOutcome::Accepted { nis }) | Ingest::Manoeuvre { nis } => {
                self.accepted += 1;
                self.nis_sum += nis;
                self.nis_count += 1;
                self.manoeuvres += u64::from(matches!(outcome, Ingest::Manoeuvre { .. }));
            }
            Ingest::Updated(UpdateOutcome::Gated { .. }) => self.gated += 1,
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Ingest {
    Invalid,
    Initialized { reset: bool, after_gating: bool },
    Updated(UpdateOutcome),
    Manoeuvre { nis: f64 },
}

#[derive(Debug, Clone)]
struct Track {
    filter: RobotFilter,
    primary_camera: u32,
    last_primary_t: f64,
    last_accepted_t: f64,
    gated_in_a_row: u32,
    updated_this_frame: bool,
    frames_unseen: u32,
    lost: bool,
}

/// The multi-robot tracker. Feed it [`VisionFrame`]s in order with [`Tracker::process`].
#[derive(Debug, Clone)]
pub struct Tracker {
    cfg: TrackerConfig,
    tracks: BTreeMap<RobotKey, Track>,
    stats: TrackerStats,
    robot_stats: BTreeMap<RobotKey, TrackerStats>,
    ball: BallTracker,
    /// Vision clock time of the last frame processed.
    frame_t: f64,
}

impl Tracker {
    pub fn new(cfg: TrackerConfig) -> Self {
        Self {
            cfg,
            tracks: BTreeMap::new(),
            stats: TrackerStats::default(),
            robot_stats: BTreeMap::new(),
            ball: BallTracker::new(cfg.ball),
            frame_t: f64::NEG_INFINITY,
        }
    }

    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    pub fn stats(&self) -> &TrackerStats {
        &self.stats
    }

    pub fn robot_stats(&self) -> &BTreeMap<RobotKey, TrackerStats> {
        &self.robot_stats
    }

    pub fn ball_stats(&self) -> &BallStats {
        self.ball.stats()
    }

    /// Robots that have ever been tracked.
    pub fn robots(&self) -> impl Iterator<Item = RobotKey> + '_ {
        self.tracks.keys().copied()
    }

    /// Takes in one frame's detections, camera by camera in capture order.
    pub fn process(&mut self, frame: &VisionFrame) {
        for track in self.tracks.values_mut() {
            track.updated_this_frame = false;
        }
        let mut cameras: Vec<_> = frame.cameras().iter().collect();
        cameras.sort_by(|a, b| a.t_capture.total_cmp(&b.t_capture));
        for cam in cameras {
            for det in cam.robots() {
                let key = RobotKey {
                    team: det.team,
                    id: det.robot_id,
                };
                let outcome = self.ingest(key, cam.camera_id, cam.t_capture, det);
                self.stats.add(outcome);
                self.robot_stats.entry(key).or_default().add(outcome);
            }
        }
        self.ball.process(frame);
        self.frame_t = frame.t_frame;
        for track in self.tracks.values_mut() {
            if track.updated_this_frame {
                track.frames_unseen = 0;
            } else {
                track.frames_unseen = track.frames_unseen.saturating_add(1);
            }
            if frame.t_frame - track.last_accepted_t > self.cfg.reset_after_s {
                track.lost = true;
            }
        }
    }

    fn ingest(&mut self, key: RobotKey, camera: u32, t: f64, det: &Detection) -> Ingest {
        let cfg = self.cfg;
        let valid = det.x.is_finite()
            && det.y.is_finite()
            && det.orientation.is_finite()
            && (det.x as f64).abs() <= cfg.field_length_mm / 2.0 + cfg.field_margin_mm
            && (det.y as f64).abs() <= cfg.field_width_mm / 2.0 + cfg.field_margin_mm
            && det.confidence as f64 >= cfg.min_confidence;
        if !valid {
            return Ingest::Invalid;
        }
        let z: Measurement = [det.x as f64, det.y as f64, det.orientation as f64];
        let start = |reset: bool, after_gating: bool| {
            let r = primary_noise(&cfg, 0.0);
            let filter = RobotFilter::new(
                &z,
                t,
                &r,
                [
                    cfg.initial_velocity_sigma_mm_s,
                    cfg.initial_omega_sigma_rad_s,
                ],
            );
            (
                Track {
                    filter,
                    primary_camera: camera,
                    last_primary_t: t,
                    last_accepted_t: t,
                    gated_in_a_row: 0,
                    updated_this_frame: true,
                    frames_unseen: 0,
                    lost: false,
                },
                Ingest::Initialized {
                    reset,
                    after_gating,
                },
            )
        };
        let Some(track) = self.tracks.get_mut(&key) else {
            let (track, outcome) = start(false, false);
            self.tracks.insert(key, track);
            return outcome;
        };
        let stale = track.lost || t - track.last_accepted_t > cfg.reset_after_s;
        if stale {
            let (fresh, outcome) = start(true, false);
            *track = fresh;
            return outcome;
        }
        track
            .filter
            .predict(t, cfg.accel_sigma_mm_s2, cfg.angular_accel_sigma_rad_s2);
        let primary = camera == track.primary_camera;
        let take_over = !primary && t - track.last_primary_t > cfg.primary_timeout_s;
        if take_over {
            let extra = cfg.camera_switch_sigma_mm.powi(2);
            track.filter.axes[X].var_pos += extra;
            track.filter.axes[Y].var_pos += extra;
        }
        let r = if primary || take_over {
            primary_noise(&cfg, track.filter.speed())
        } else {
            diag_noise(cfg.secondary_sigma_mm, cfg.secondary_sigma_rad)
        };
        let mut outcome = track.filter.update(&z, &r, cfg.gate_chi2);
        let mut manoeuvre = false;
        if matches!(outcome, UpdateOutcome::Gated { .. }) && cfg.manoeuvre_retry {
            let mut retry = track.filter.clone();
            let speed = retry.speed();
            let carried = speed * (t - track.last_accepted_t);
            for axis in &mut retry.axes[X..=Y] {
                axis.var_pos += carried * carried;
                axis.var_rate += speed * speed;
            }
            if let accepted @ UpdateOutcome::Accepted { .. } = retry.update(&z, &r, cfg.gate_chi2) {
                track.filter = retry;
                outcome = accepted;
                manoeuvre = true;
            }
        }
        if let UpdateOutcome::Gated { .. } = outcome {
            track.gated_in_a_row += 1;
            if track.gated_in_a_row >= cfg.restart_after_gated {
                let (fresh, outcome) = start(false, true);
                *track = fresh;
                return outcome;
            }
        }
        if let UpdateOutcome::Accepted { .. } = outcome {
            track.gated_in_a_row = 0;
            track.last_accepted_t = t;
            track.updated_this_frame = true;
            if primary || take_over {
                track.primary_camera = camera;
                track.last_primary_t = t;
            }
        }
        match outcome {
            UpdateOutcome::Accepted { nis } if manoeuvre => Ingest::Manoeuvre { nis },
            _ => Ingest::Updated(outcome),
        }
    }

    /// A robot's estimate at the last frame's time (predicted, if it was not seen then).
    pub fn estimate(&self, key: RobotKey) -> TrackedAgent {
        let mut out = TrackedAgent {
            robot_id: key.id,
            team: key.team,
            status: TRACK_UNTRACKED,
            ..TrackedAgent::default()
        };
        let Some(track) = self.tracks.get(&key) else {
            return out;
        };
        let [x, y, theta] = track.filter.predicted(
            self.frame_t,
            self.cfg.accel_sigma_mm_s2,
            self.cfg.angular_accel_sigma_rad_s2,
        );
        out.x = x.pos as f32;
        out.y = y.pos as f32;
        out.theta = wrap_angle(theta.pos) as f32;
        out.vx = x.rate as f32;
        out.vy = y.rate as f32;
        out.omega = theta.rate as f32;
        out.sigma_xy = (0.5 * (x.var_pos + y.var_pos)).sqrt() as f32;
        out.sigma_theta = theta.var_pos.sqrt() as f32;
        out.sigma_v = (0.5 * (x.var_rate + y.var_rate)).sqrt() as f32;
        out.frames_unseen = track.frames_unseen;
        out.status = if track.lost {
            TRACK_UNTRACKED
        } else if track.updated_this_frame {
            TRACK_UPDATED
        } else {
            TRACK_COASTING
        };
        out
    }

    /// Every slot's robot after `frame` (admitting robots first tracked in it, if the slots are
    /// open), with the frame's header, truth and stage stamps carried forward.
    pub fn track_frame(&self, frame: &VisionFrame, slots: &mut Slots) -> TrackFrame {
        slots.admit(self.tracks.keys().copied());
        let mut out: TrackFrame = bytemuck::Zeroable::zeroed();
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.num_agents = slots.len() as u32;
        for (slot, key) in out.agents.iter_mut().zip(slots.keys()) {
            *slot = self.estimate(*key);
        }
        out.ball = self.ball.estimate();
        out.truth = frame.truth;
        out.stamps = frame.stamps;
        out
    }
}

fn primary_noise(cfg: &TrackerConfig, speed_mm_s: f64) -> MeasurementNoise {
    diag_noise(
        cfg.meas_sigma_at_rest_mm + cfg.meas_sigma_per_m_s_mm * speed_mm_s / 1000.0,
        cfg.meas_sigma_rad,
    )
}

fn diag_noise(sigma_mm: f64, sigma_rad: f64) -> MeasurementNoise {
    [
        sigma_mm * sigma_mm,
        sigma_mm * sigma_mm,
        sigma_rad * sigma_rad,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;
    use seeker_frames::{CameraDetections, Header, TEAM_BLUE};

    fn frame(t: f64, dets: &[(u32, u8, f32, f32)]) -> VisionFrame {
        let mut f = VisionFrame::zeroed();
        f.header = Header::new(0, 0, 0);
        f.t_frame = t;
        let mut cams: BTreeMap<u32, CameraDetections> = BTreeMap::new();
        for &(cam, id, x, y) in dets {
            let block = cams.entry(cam).or_insert_with(|| {
                let mut c = CameraDetections::zeroed();
                c.camera_id = cam;
                c.t_capture = t;
                c
            });
            block.push(Detection {
                confidence: 0.95,
                x,
                y,
                orientation: 0.0,
                robot_id: id,
                team: TEAM_BLUE,
                _reserved: [0; 2],
            });
        }
        for (_, c) in cams {
            *f.push_camera().unwrap() = c;
        }
        f
    }

    const KEY: RobotKey = RobotKey {
        team: TEAM_BLUE,
        id: 0,
    };

    #[test]
    fn a_missed_detection_coasts_on_the_velocity_and_a_long_absence_resets() {
        let mut tr = Tracker::new(TrackerConfig::default());
        // 1 m/s along x for half a second.
        for k in 0..30 {
            let t = k as f64 / 60.0;
            tr.process(&frame(t, &[(0, 0, (1000.0 * t) as f32, 0.0)]));
        }
        let seen = tr.estimate(KEY);
        assert_eq!(seen.status, TRACK_UPDATED);
        assert!((seen.vx - 1000.0).abs() < 50.0, "vx {}", seen.vx);
        // Two frames without it: prediction only.
        for k in 30..32 {
            tr.process(&frame(k as f64 / 60.0, &[]));
        }
        let coasting = tr.estimate(KEY);
        assert_eq!(coasting.status, TRACK_COASTING);
        assert_eq!(coasting.frames_unseen, 2);
        assert!(
            (coasting.x as f64 - 1000.0 * 31.0 / 60.0).abs() < 5.0,
            "x {}",
            coasting.x
        );
        // Past 0.5 s unseen the track is lost; the next detection restarts it wherever it is.
        for k in 32..70 {
            tr.process(&frame(k as f64 / 60.0, &[]));
        }
        assert_eq!(tr.estimate(KEY).status, TRACK_UNTRACKED);
        tr.process(&frame(70.0 / 60.0, &[(0, 0, -500.0, 300.0)]));
        let restarted = tr.estimate(KEY);
        assert_eq!(restarted.status, TRACK_UPDATED);
        assert_eq!((restarted.x, restarted.y), (-500.0, 300.0));
        assert_eq!(tr.stats().resets, 1);
    }

    #[test]
    fn an_outlier_is_gated_and_nan_or_off_field_detections_are_invalid() {
        let mut tr = Tracker::new(TrackerConfig::default());
        for k in 0..20 {
            tr.process(&frame(k as f64 / 60.0, &[(0, 0, 100.0, 100.0)]));
        }
        tr.process(&frame(20.0 / 60.0, &[(0, 0, 400.0, 100.0)]));
        assert_eq!(tr.stats().gated, 1);
        assert!((tr.estimate(KEY).x - 100.0).abs() < 1.0);
        tr.process(&frame(
            21.0 / 60.0,
            &[
                (0, 0, f32::NAN, 100.0),
                (0, 0, 100.0, f32::INFINITY),
                (0, 0, 9000.0, 0.0),
            ],
        ));
        assert_eq!(tr.stats().invalid, 3);
        assert_eq!(tr.estimate(KEY).status, TRACK_COASTING);
    }

    #[test]
    fn a_second_camera_nudges_and_takes_over_when_the_first_loses_sight() {
        let mut tr = Tracker::new(TrackerConfig::default());
        // Camera 0 is primary; camera 1 sees the robot 10 mm off.
        for k in 0..60 {
            tr.process(&frame(
                k as f64 / 60.0,
                &[(0, 0, 0.0, 0.0), (1, 0, 10.0, 0.0)],
            ));
        }
        let both = tr.estimate(KEY);
        assert!(
            both.x > 0.0 && both.x < 1.0,
            "secondary pulled to {}",
            both.x
        );
        assert_eq!(tr.stats().gated, 0);
        // Camera 0 loses it: camera 1 takes over within a few frames, with nothing gated.
        for k in 60..120 {
            tr.process(&frame(k as f64 / 60.0, &[(1, 0, 10.0, 0.0)]));
        }
        assert!((tr.estimate(KEY).x - 10.0).abs() < 0.5);
        assert_eq!(tr.stats().gated, 0);
    }
}
