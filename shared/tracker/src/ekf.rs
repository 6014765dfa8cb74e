//! One robot's filter: state (x, y, θ, vx, vy, ω), constant-velocity motion with white
//! acceleration noise, pose measurements.
//!
//! With a world-frame constant-velocity model and a pose measurement, the EKF's Jacobians are
//! constant, so its predict and update are the linear Kalman filter's; the one nonlinearity is
//! the angle, handled by unwrapping the innovation (`anglemod(z − θ)`) and wrapping the output.
//! The filter is three independent [`Axis`] filters, (x, vx), (y, vy) and (θ, ω): see
//! [`crate::axis`] for why that is exact.

use crate::axis::{self, Axis};

/// A pose measurement (x mm, y mm, θ rad).
pub type Measurement = [f64; 3];
/// The variances of a pose measurement's x, y and θ, independent (a diagonal R).
pub type MeasurementNoise = [f64; 3];

/// Index of each axis: its position is (x, y, θ)\[i\], its rate (vx, vy, ω)\[i\].
pub const X: usize = 0;
pub const Y: usize = 1;
pub const THETA: usize = 2;

/// A constant-velocity filter for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFilter {
    /// x, y and θ, each with its rate.
    pub axes: [Axis; 3],
    /// Vision clock time of `axes`, seconds.
    pub t: f64,
}

/// What became of one measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Applied; the normalized innovation squared νᵀS⁻¹ν.
    Accepted { nis: f64 },
    /// Outside the gate; the filter is unchanged.
    Gated { nis: f64 },
}

impl RobotFilter {
    /// Starts a filter at a measured pose with unknown velocity (σ mm/s for vx and vy, rad/s
    /// for ω).
    pub fn new(z: &Measurement, t: f64, r: &MeasurementNoise, velocity_sigma: [f64; 2]) -> Self {
        let [v, omega] = velocity_sigma.map(|s| s * s);
        Self {
            axes: [
                Axis::at_rest(z[X], r[X], v),
                Axis::at_rest(z[Y], r[Y], v),
                Axis::at_rest(z[THETA], r[THETA], omega),
            ],
            t,
        }
    }

    /// The axes predicted to time `t`, without changing the filter: white acceleration of σ
    /// `accel_sigma` (mm/s²) on x and y and `angular_sigma` (rad/s²) on θ. A `t` before the
    /// filter's time extrapolates the state back and leaves the covariance as it is.
    pub fn predicted(&self, t: f64, accel_sigma: f64, angular_sigma: f64) -> [Axis; 3] {
        let dt = t - self.t;
        let accel_var = [accel_sigma, accel_sigma, angular_sigma].map(|s| s * s);
        let mut axes = self.axes;
        for (axis, q) in axes.iter_mut().zip(accel_var) {
            *axis = axis.moved(dt);
            if dt > 0.0 {
                *axis = axis.grown(dt, q);
            }
        }
        axes
    }

    /// Moves the filter forward to `t` (no-op for `t` at or before its time).
    pub fn predict(&mut self, t: f64, accel_sigma: f64, angular_sigma: f64) {
        if t <= self.t {
            return;
        }
        self.axes = self.predicted(t, accel_sigma, angular_sigma);
        self.t = t;
    }

    /// The innovation of a measurement, its angle unwrapped against the state.
    pub fn innovation(&self, z: &Measurement) -> Measurement {
        [
            z[X] - self.axes[X].pos,
            z[Y] - self.axes[Y].pos,
            wrap_angle(z[THETA] - self.axes[THETA].pos),
        ]
    }

    /// The speed over the ground, mm/s.
    pub fn speed(&self) -> f64 {
        self.axes[X].rate.hypot(self.axes[Y].rate)
    }

    /// Gated measurement update. `gate` bounds νᵀS⁻¹ν.
    pub fn update(&mut self, z: &Measurement, r: &MeasurementNoise, gate: f64) -> UpdateOutcome {
        let nu = self.innovation(z);
        let nis = axis::nis(&self.axes, &nu, r);
        // A NaN innovation (never from a validated detection) is gated too.
        if nis.is_nan() || nis > gate {
            return UpdateOutcome::Gated { nis };
        }
        for ((axis, nu), r) in self.axes.iter_mut().zip(nu).zip(r) {
            axis.update(nu, *r);
        }
        UpdateOutcome::Accepted { nis }
    }
}

/// Angle in (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(sigma_mm: f64, sigma_rad: f64) -> MeasurementNoise {
        [
            sigma_mm * sigma_mm,
            sigma_mm * sigma_mm,
            sigma_rad * sigma_rad,
        ]
    }

    /// The steady-state position σ of a matched constant-velocity filter at 60 Hz with
    /// σ_a = 4 m/s² is about 1.6 / 2.3 / 2.9 mm for 2 / 3 / 4 mm of measurement noise.
    #[test]
    fn steady_state_matches_the_textbook_figures() {
        for (noise, expected) in [(2.0, 1.6), (3.0, 2.3), (4.0, 2.9)] {
            let rm = r(noise, 0.01);
            let mut f = RobotFilter::new(&[0.0; 3], 0.0, &rm, [1000.0, 10.0]);
            for k in 1..2000 {
                f.predict(k as f64 / 60.0, 4000.0, 10.0);
                // A zero innovation keeps the state; the covariance recursion is what we test.
                let z = f.axes.map(|a| a.pos);
                assert!(matches!(
                    f.update(&z, &rm, 1e9),
                    UpdateOutcome::Accepted { .. }
                ));
            }
            let sigma = f.axes[X].var_pos.sqrt();
            assert!(
                (sigma - expected).abs() < 0.05,
                "{noise} mm noise: σ {sigma}"
            );
        }
    }

    #[test]
    fn the_innovation_takes_the_short_way_round() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&[0.0, 0.0, 3.1], 0.0, &rm, [100.0, 1.0]);
        let nu = f.innovation(&[0.0, 0.0, -3.1]);
        assert!((nu[2] - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-12);
        // An update across ±π moves θ a little, not by 2π.
        f.update(&[0.0, 0.0, -3.1], &rm, 1e9);
        assert!(
            (wrap_angle(f.axes[THETA].pos).abs() - std::f64::consts::PI).abs() < 0.05,
            "θ = {}",
            f.axes[THETA].pos
        );
    }

    #[test]
    fn a_far_measurement_is_gated_and_leaves_the_filter_unchanged() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&[100.0, 100.0, 0.0], 0.0, &rm, [10.0, 1.0]);
        let before = f.clone();
        match f.update(&[400.0, 100.0, 0.0], &rm, 16.27) {
            UpdateOutcome::Gated { nis } => assert!(nis > 1000.0),
            other => panic!("expected a gated update, got {other:?}"),
        }
        assert_eq!(f, before);
    }

    #[test]
    fn prediction_moves_with_the_velocity_and_grows_the_covariance() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&[0.0; 3], 0.0, &rm, [10.0, 1.0]);
        f.axes[X].rate = 600.0;
        f.axes[THETA].rate = 1.0;
        let p0 = f.axes[X].var_pos;
        f.predict(0.5, 4000.0, 10.0);
        assert!((f.axes[X].pos - 300.0).abs() < 1e-9 && (f.axes[THETA].pos - 0.5).abs() < 1e-12);
        assert!(f.axes[X].var_pos > p0);
        // Prediction to an earlier time changes nothing.
        let before = f.clone();
        f.predict(0.4, 4000.0, 10.0);
        assert_eq!(f, before);
    }
}
