//! Tracking the ball: one constant-velocity Kalman filter over (x, y, vx, vy), fed the ball
//! detection of each camera that fits it best.
//!
//! A ball moves as nothing else on the field does: it rolls smoothly for seconds, then a kick
//! takes it from rest to 6.5 m/s in one frame, and a robot's body hides it while it is held.
//! So the filter is gated like a robot's, and a detection outside the gate is tried once more
//! as a kick: a velocity jump of up to a kick's speed at the last accepted detection, which
//! moves the position by the jump times the time since (the two uncertainties correlated, so
//! the first detection after a kick gives its velocity too), before it counts as gated.

use serde::{Deserialize, Serialize};

use seeker_frames::{
    BallDetection, TRACK_COASTING, TRACK_UNTRACKED, TRACK_UPDATED, TrackedBall, VisionFrame,
};

use crate::axis::{self, Axis};

/// A detected position (x, y), mm.
type Position = [f64; 2];

const X: usize = 0;
const Y: usize = 1;

/// The ball tracker's tuning, matched to the camera model's ball ([`seeker_camera`]'s
/// `BallVision`) and to the league's ball: kicked at up to 6.5 m/s, slowing by rolling friction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallTrackerConfig {
    /// σ of the white acceleration, mm/s²: a dribbled ball follows its robot (about 3 m/s²).
    pub accel_sigma_mm_s2: f64,
    /// Detection noise: σ₀ + k·speed (mm, mm per m/s).
    pub meas_sigma_at_rest_mm: f64,
    pub meas_sigma_per_m_s_mm: f64,
    /// Gate on the normalized innovation squared (2 dof; 13.82 keeps 99.9 %).
    pub gate_chi2: f64,
    /// The fastest kick the retry allows for, mm/s.
    pub kick_speed_mm_s: f64,
    /// With no accepted detection for this long the ball is lost, seconds.
    pub reset_after_s: f64,
    /// This many gated detections in a row restart the track at the last of them.
    pub restart_after_gated: u32,
    /// Detections below this confidence are ignored.
    pub min_confidence: f64,
}

impl BallTrackerConfig {
    /// The detection variance per axis at a speed, mm².
    fn variance(&self, speed_mm_s: f64) -> f64 {
        (self.meas_sigma_at_rest_mm + self.meas_sigma_per_m_s_mm * speed_mm_s / 1000.0).powi(2)
    }
}

impl Default for BallTrackerConfig {
    fn default() -> Self {
        Self {
            accel_sigma_mm_s2: 3000.0,
            meas_sigma_at_rest_mm: 1.5,
            meas_sigma_per_m_s_mm: 2.0,
            gate_chi2: 13.82,
            kick_speed_mm_s: 8000.0,
            reset_after_s: 0.5,
            restart_after_gated: 3,
            min_confidence: 0.1,
        }
    }
}

/// What the ball tracker did with its detections.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct BallStats {
    /// Ball detections offered (every camera's, every candidate).
    pub detections: u64,
    /// Camera frames whose best detection updated the filter.
    pub accepted: u64,
    /// Of those, accepted only as a kick.
    pub kicks: u64,
    /// Camera frames whose best detection fell outside both gates.
    pub gated: u64,
    /// Tracks started (the first, and after a loss or a run of gated detections).
    pub started: u64,
}

/// The ball's (x, vx) and (y, vy), each an [`Axis`]: independent, as the robots' are.
#[derive(Debug, Clone, PartialEq)]
struct BallFilter {
    axes: [Axis; 2],
    /// Vision clock time of `axes`, seconds.
    t: f64,
}

impl BallFilter {
    fn start(z: &Position, t: f64, sigma_mm: f64, speed_sigma: f64) -> Self {
        let axis = |pos| Axis::at_rest(pos, sigma_mm * sigma_mm, speed_sigma * speed_sigma);
        Self {
            axes: [axis(z[X]), axis(z[Y])],
            t,
        }
    }

    /// The axes carried to `t` (never backwards).
    fn predicted(&self, t: f64, accel_sigma: f64) -> [Axis; 2] {
        let dt = (t - self.t).max(0.0);
        if dt == 0.0 {
            return self.axes;
        }
        self.axes
            .map(|a| a.moved(dt).grown(dt, accel_sigma * accel_sigma))
    }

    fn predict(&mut self, t: f64, accel_sigma: f64) {
        self.axes = self.predicted(t, accel_sigma);
        self.t = self.t.max(t);
    }

    fn speed(&self) -> f64 {
        self.axes[X].rate.hypot(self.axes[Y].rate)
    }

    fn innovation(&self, z: &Position) -> Position {
        [z[X] - self.axes[X].pos, z[Y] - self.axes[Y].pos]
    }

    /// The normalized innovation squared of `z` against the current state.
    fn nis(&self, z: &Position, r: f64) -> f64 {
        axis::nis(&self.axes, &self.innovation(z), &[r, r])
    }

    /// The update by a position `z` of variance `r` per axis, in the Joseph form.
    fn update(&mut self, z: &Position, r: f64) {
        let nu = self.innovation(z);
        if !self.axes.iter().all(|a| a.can_update(r)) {
            return;
        }
        for (axis, nu) in self.axes.iter_mut().zip(nu) {
            axis.update(nu, r);
        }
    }
}

/// The ball's track across frames. Feed it frames in order with [`BallTracker::process`].
#[derive(Debug, Clone, PartialEq)]
pub struct BallTracker {
    cfg: BallTrackerConfig,
    filter: Option<BallFilter>,
    last_accepted_t: f64,
    gated_in_a_row: u32,
    updated_this_frame: bool,
    frame_t: f64,
    stats: BallStats,
}

impl BallTracker {
    pub fn new(cfg: BallTrackerConfig) -> Self {
        Self {
            cfg,
            filter: None,
            last_accepted_t: f64::NEG_INFINITY,
            gated_in_a_row: 0,
            updated_this_frame: false,
            frame_t: f64::NEG_INFINITY,
            stats: BallStats::default(),
        }
    }

    pub fn stats(&self) -> &BallStats {
        &self.stats
    }

    /// Takes in one frame's ball detections, camera by camera in capture order.
    pub fn process(&mut self, frame: &VisionFrame) {
        self.updated_this_frame = false;
        let mut cameras: Vec<_> = frame.cameras().iter().collect();
        cameras.sort_by(|a, b| a.t_capture.total_cmp(&b.t_capture));
        for cam in cameras {
            self.ingest(cam.t_capture, cam.balls());
        }
        self.frame_t = frame.t_frame;
        if frame.t_frame - self.last_accepted_t > self.cfg.reset_after_s {
            self.filter = None;
        }
    }

    fn ingest(&mut self, t: f64, balls: &[BallDetection]) {
        let cfg = self.cfg;
        self.stats.detections += balls.len() as u64;
        let candidates: Vec<&BallDetection> = balls
            .iter()
            .filter(|b| {
                b.x.is_finite() && b.y.is_finite() && b.confidence as f64 >= cfg.min_confidence
            })
            .collect();
        let position = |b: &BallDetection| -> Position { [b.x as f64, b.y as f64] };
        let stale = t - self.last_accepted_t > cfg.reset_after_s;
        let filter = match &mut self.filter {
            _ if candidates.is_empty() => return,
            Some(filter) if !stale => filter,
            _ => {
                // No ball to follow: the most confident detection starts one.
                let best = candidates
                    .iter()
                    .max_by(|a, b| a.confidence.total_cmp(&b.confidence))
                    .expect("candidates is not empty");
                self.start(&position(best), t);
                return;
            }
        };
        filter.predict(t, cfg.accel_sigma_mm_s2);
        let r = cfg.variance(filter.speed());
        let (nis, z) = candidates
            .iter()
            .map(|b| (filter.nis(&position(b), r), position(b)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("candidates is not empty");
        if nis <= cfg.gate_chi2 {
            filter.update(&z, r);
            self.accepted(t, false);
            return;
        }
        // A kick: a velocity jump Δv (σ a kick's speed) at the last accepted detection, τ ago,
        // has moved the ball by Δv·τ since: per axis it adds σ²·[τ² τ; τ 1] to the covariance
        // of (position, velocity).
        let mut kicked = filter.clone();
        let tau = t - self.last_accepted_t;
        let s2 = cfg.kick_speed_mm_s * cfg.kick_speed_mm_s;
        for axis in &mut kicked.axes {
            axis.var_pos += s2 * tau * tau;
            axis.cov += s2 * tau;
            axis.var_rate += s2;
        }
        if kicked.nis(&z, r) <= cfg.gate_chi2 {
            kicked.update(&z, r);
            *filter = kicked;
            self.accepted(t, true);
            return;
        }
        self.stats.gated += 1;
        self.gated_in_a_row += 1;
        if self.gated_in_a_row >= cfg.restart_after_gated {
            self.start(&z, t);
        }
    }

    fn start(&mut self, z: &Position, t: f64) {
        let sigma = self.cfg.variance(0.0).sqrt();
        self.filter = Some(BallFilter::start(z, t, sigma, self.cfg.kick_speed_mm_s));
        self.stats.started += 1;
        self.last_accepted_t = t;
        self.gated_in_a_row = 0;
        self.updated_this_frame = true;
    }

    fn accepted(&mut self, t: f64, kick: bool) {
        self.stats.accepted += 1;
        self.stats.kicks += u64::from(kick);
        self.last_accepted_t = t;
        self.gated_in_a_row = 0;
        self.updated_this_frame = true;
    }

    /// The ball at the last frame's time (predicted, if no camera saw it then).
    pub fn estimate(&self) -> TrackedBall {
        let Some(filter) = &self.filter else {
            return TrackedBall::default();
        };
        let [x, y] = filter.predicted(self.frame_t, self.cfg.accel_sigma_mm_s2);
        TrackedBall {
            x: x.pos as f32,
            y: y.pos as f32,
            z: 0.0,
            vx: x.rate as f32,
            vy: y.rate as f32,
            sigma_xy: (0.5 * (x.var_pos + y.var_pos)).sqrt() as f32,
            status: if self.updated_this_frame {
                TRACK_UPDATED
            } else {
                TRACK_COASTING
            },
            _reserved: [0; 7],
        }
    }
}

impl Default for BallTracker {
    fn default() -> Self {
        Self::new(BallTrackerConfig::default())
    }
}

/// Whether a [`TrackedBall`] holds a ball this frame.
pub fn ball_present(ball: &TrackedBall) -> bool {
    ball.status != TRACK_UNTRACKED
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;

    /// One camera seeing balls at `(x, y)` (confidence 0.9) at time `t`.
    fn frame(t: f64, at: &[(f64, f64)]) -> VisionFrame {
        let mut frame = VisionFrame::zeroed();
        frame.t_frame = t;
        let camera = frame.push_camera().expect("room for a camera");
        camera.t_capture = t;
        for &(x, y) in at {
            camera.push_ball(BallDetection {
                confidence: 0.9,
                x: x as f32,
                y: y as f32,
                z: 0.0,
            });
        }
        frame
    }

    #[test]
    fn a_rolling_ball_is_followed_and_its_velocity_found() {
        let mut tracker = BallTracker::default();
        let dt = 1.0 / 60.0;
        for k in 0..120 {
            let t = k as f64 * dt;
            tracker.process(&frame(t, &[(2000.0 * t, -500.0 + 1000.0 * t)]));
        }
        let ball = tracker.estimate();
        assert_eq!(ball.status, TRACK_UPDATED);
        assert!(
            (ball.vx - 2000.0).abs() < 20.0 && (ball.vy - 1000.0).abs() < 20.0,
            "{ball:?}"
        );
        assert_eq!(tracker.stats().started, 1);
        assert_eq!(tracker.stats().gated, 0);
    }

    #[test]
    fn a_kick_from_rest_is_taken_as_a_kick_not_a_restart() {
        let mut tracker = BallTracker::default();
        let dt = 1.0 / 60.0;
        for k in 0..60 {
            tracker.process(&frame(k as f64 * dt, &[(0.0, 0.0)]));
        }
        for k in 1..=30 {
            let t = (59 + k) as f64 * dt;
            tracker.process(&frame(t, &[(6500.0 * k as f64 * dt, 0.0)]));
            // The first detection after the kick gives its velocity.
            let vx = tracker.estimate().vx;
            assert!(
                (vx - 6500.0).abs() < 100.0,
                "{k} frames after the kick: {vx} mm/s"
            );
        }
        let stats = *tracker.stats();
        assert_eq!((stats.started, stats.gated), (1, 0), "{stats:?}");
        assert!(stats.kicks >= 1, "{stats:?}");
        let ball = tracker.estimate();
        assert!((ball.vx - 6500.0).abs() < 100.0, "{ball:?}");
    }

    #[test]
    fn a_false_blob_beside_the_ball_is_not_taken_and_a_hidden_ball_coasts_then_is_lost() {
        let mut tracker = BallTracker::default();
        let dt = 1.0 / 60.0;
        for k in 0..60 {
            let t = k as f64 * dt;
            // The ball rolls at 1 m/s along x; an orange shirt stands 2 m away, seen first
            // from the second frame on.
            let seen = if k == 0 {
                vec![(0.0, 0.0)]
            } else {
                vec![(3000.0, 2000.0), (1000.0 * t, 0.0)]
            };
            tracker.process(&frame(t, &seen));
        }
        let ball = tracker.estimate();
        assert!(
            (ball.x - 1000.0 * 59.0 * dt as f32).abs() < 10.0,
            "{ball:?}"
        );
        // Hidden for 0.2 s: coasting where it would have rolled.
        for k in 60..72 {
            tracker.process(&frame(k as f64 * dt, &[]));
        }
        let ball = tracker.estimate();
        assert_eq!(ball.status, TRACK_COASTING);
        assert!(
            (ball.x - 1000.0 * 71.0 * dt as f32).abs() < 20.0,
            "{ball:?}"
        );
        // Hidden past the reset: no ball.
        for k in 72..120 {
            tracker.process(&frame(k as f64 * dt, &[]));
        }
        assert!(!ball_present(&tracker.estimate()));
    }
}
