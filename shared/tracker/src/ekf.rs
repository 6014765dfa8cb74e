//! One robot's filter: state (x, y, θ, vx, vy, ω), constant-velocity motion with white
//! acceleration noise, pose measurements.
//!
//! With a world-frame constant-velocity model and a pose measurement, the EKF's Jacobians are
//! constant, so its predict and update are the linear Kalman filter's; the one nonlinearity is
//! the angle, handled by unwrapping the innovation (`anglemod(z − θ)`) and wrapping the output.

use nalgebra::{SMatrix, SVector};

pub type State = SVector<f64, 6>;
pub type Covariance = SMatrix<f64, 6, 6>;
pub type Measurement = SVector<f64, 3>;
pub type MeasurementCovariance = SMatrix<f64, 3, 3>;

/// Index of each state component.
pub const X: usize = 0;
pub const Y: usize = 1;
pub const THETA: usize = 2;
pub const VX: usize = 3;
pub const VY: usize = 4;
pub const OMEGA: usize = 5;

/// A constant-velocity filter for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFilter {
    pub x: State,
    pub p: Covariance,
    /// Vision clock time of `x`, seconds.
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
    /// Starts a filter at a measured pose with unknown velocity.
    pub fn new(
        z: &Measurement,
        t: f64,
        r: &MeasurementCovariance,
        velocity_sigma: [f64; 2],
    ) -> Self {
        let mut x = State::zeros();
        x[X] = z[0];
        x[Y] = z[1];
        x[THETA] = z[2];
        let mut p = Covariance::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
        p[(VX, VX)] = velocity_sigma[0].powi(2);
        p[(VY, VY)] = velocity_sigma[0].powi(2);
        p[(OMEGA, OMEGA)] = velocity_sigma[1].powi(2);
        Self { x, p, t }
    }

    /// The state transition over `dt` seconds.
    pub fn transition(dt: f64) -> Covariance {
        let mut f = Covariance::identity();
        f[(X, VX)] = dt;
        f[(Y, VY)] = dt;
        f[(THETA, OMEGA)] = dt;
        f
    }

    /// Discrete white-noise acceleration: the acceleration is constant over a step and
    /// independent between steps, σ = `accel_sigma` (mm/s²) for x and y, `angular_sigma`
    /// (rad/s²) for θ.
    pub fn process_noise(dt: f64, accel_sigma: f64, angular_sigma: f64) -> Covariance {
        let mut q = Covariance::zeros();
        for (pos, vel, sigma) in [
            (X, VX, accel_sigma),
            (Y, VY, accel_sigma),
            (THETA, OMEGA, angular_sigma),
        ] {
            let s2 = sigma * sigma;
            q[(pos, pos)] = s2 * dt.powi(4) / 4.0;
            q[(pos, vel)] = s2 * dt.powi(3) / 2.0;
            q[(vel, pos)] = s2 * dt.powi(3) / 2.0;
            q[(vel, vel)] = s2 * dt * dt;
        }
        q
    }

    /// State and covariance predicted to time `t`, without changing the filter. A `t` before
    /// the filter's time extrapolates the state back and leaves the covariance as it is.
    pub fn predicted(&self, t: f64, accel_sigma: f64, angular_sigma: f64) -> (State, Covariance) {
        let dt = t - self.t;
        let f = Self::transition(dt);
        let x = f * self.x;
        if dt <= 0.0 {
            return (x, self.p);
        }
        let p = f * self.p * f.transpose() + Self::process_noise(dt, accel_sigma, angular_sigma);
        (x, p)
    }

    /// Moves the filter forward to `t` (no-op for `t` at or before its time).
    pub fn predict(&mut self, t: f64, accel_sigma: f64, angular_sigma: f64) {
        if t <= self.t {
            return;
        }
        let (x, p) = self.predicted(t, accel_sigma, angular_sigma);
        self.x = x;
        self.p = p;
        self.t = t;
    }

    /// The innovation of a measurement, its angle unwrapped against the state.
    pub fn innovation(&self, z: &Measurement) -> Measurement {
        Measurement::new(
            z[0] - self.x[X],
            z[1] - self.x[Y],
            wrap_angle(z[2] - self.x[THETA]),
        )
    }

    /// Gated measurement update. `gate` bounds νᵀS⁻¹ν.
    pub fn update(
        &mut self,
        z: &Measurement,
        r: &MeasurementCovariance,
        gate: f64,
    ) -> UpdateOutcome {
        let nu = self.innovation(z);
        let p_hh = self.p.fixed_view::<3, 3>(0, 0).into_owned();
        let s = p_hh + r;
        let Some(s_inv) = s.try_inverse() else {
            return UpdateOutcome::Gated { nis: f64::INFINITY };
        };
        let nis = (nu.transpose() * s_inv * nu)[(0, 0)];
        // A NaN innovation (never from a validated detection) is gated too.
        if nis.is_nan() || nis > gate {
            return UpdateOutcome::Gated { nis };
        }
        // K = P Hᵀ S⁻¹ with H = [I₃ 0]: the first three columns of P.
        let p_h = self.p.fixed_view::<6, 3>(0, 0).into_owned();
        let k = p_h * s_inv;
        self.x += k * nu;
        // Joseph form: stays symmetric and positive definite under rounding.
        let mut i_kh = Covariance::identity();
        i_kh.fixed_view_mut::<6, 3>(0, 0).copy_from(&(-k));
        for d in 0..3 {
            i_kh[(d, d)] += 1.0;
        }
        self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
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

    fn r(sigma_mm: f64, sigma_rad: f64) -> MeasurementCovariance {
        MeasurementCovariance::from_diagonal(&Measurement::new(
            sigma_mm * sigma_mm,
            sigma_mm * sigma_mm,
            sigma_rad * sigma_rad,
        ))
    }

    /// The steady-state position σ of a matched constant-velocity filter at 60 Hz with
    /// σ_a = 4 m/s² is about 1.6 / 2.3 / 2.9 mm for 2 / 3 / 4 mm of measurement noise.
    #[test]
    fn steady_state_matches_the_textbook_figures() {
        for (noise, expected) in [(2.0, 1.6), (3.0, 2.3), (4.0, 2.9)] {
            let rm = r(noise, 0.01);
            let mut f = RobotFilter::new(&Measurement::zeros(), 0.0, &rm, [1000.0, 10.0]);
            for k in 1..2000 {
                f.predict(k as f64 / 60.0, 4000.0, 10.0);
                // A zero innovation keeps the state; the covariance recursion is what we test.
                let z = Measurement::new(f.x[X], f.x[Y], f.x[THETA]);
                assert!(matches!(
                    f.update(&z, &rm, 1e9),
                    UpdateOutcome::Accepted { .. }
                ));
            }
            let sigma = f.p[(X, X)].sqrt();
            assert!(
                (sigma - expected).abs() < 0.05,
                "{noise} mm noise: σ {sigma}"
            );
        }
    }

    #[test]
    fn the_innovation_takes_the_short_way_round() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&Measurement::new(0.0, 0.0, 3.1), 0.0, &rm, [100.0, 1.0]);
        let nu = f.innovation(&Measurement::new(0.0, 0.0, -3.1));
        assert!((nu[2] - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-12);
        // An update across ±π moves θ a little, not by 2π.
        f.update(&Measurement::new(0.0, 0.0, -3.1), &rm, 1e9);
        assert!(
            (wrap_angle(f.x[THETA]).abs() - std::f64::consts::PI).abs() < 0.05,
            "θ = {}",
            f.x[THETA]
        );
    }

    #[test]
    fn a_far_measurement_is_gated_and_leaves_the_filter_unchanged() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&Measurement::new(100.0, 100.0, 0.0), 0.0, &rm, [10.0, 1.0]);
        let before = f.clone();
        match f.update(&Measurement::new(400.0, 100.0, 0.0), &rm, 16.27) {
            UpdateOutcome::Gated { nis } => assert!(nis > 1000.0),
            other => panic!("expected a gated update, got {other:?}"),
        }
        assert_eq!(f, before);
    }

    #[test]
    fn prediction_moves_with_the_velocity_and_grows_the_covariance() {
        let rm = r(1.0, 0.01);
        let mut f = RobotFilter::new(&Measurement::zeros(), 0.0, &rm, [10.0, 1.0]);
        f.x[VX] = 600.0;
        f.x[OMEGA] = 1.0;
        let p0 = f.p[(X, X)];
        f.predict(0.5, 4000.0, 10.0);
        assert!((f.x[X] - 300.0).abs() < 1e-9 && (f.x[THETA] - 0.5).abs() < 1e-12);
        assert!(f.p[(X, X)] > p0);
        // Prediction to an earlier time changes nothing.
        let before = f.clone();
        f.predict(0.4, 4000.0, 10.0);
        assert_eq!(f, before);
    }
}
