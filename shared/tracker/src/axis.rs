//! One axis of a constant-velocity Kalman filter: a position, its rate, and their 2 × 2
//! covariance. The robot's filter is three such axes (x, y, θ), the ball's two (x, y).
//!
//! Why per axis: the motion model moves each position by its own rate, the process noise is
//! drawn per axis, and a camera measures each position with its own noise (a diagonal R). So a
//! covariance that starts block-diagonal stays block-diagonal, and the dense 6 × 6 filter is
//! exactly three 2 × 2 ones: every other entry of its products is a sum of zeros. Written per
//! axis, a robot's predict and update take about a hundred multiplications where the dense
//! products (F P Fᵀ, and the Joseph form's (I − KH) P (I − KH)ᵀ) took over a thousand.
//! `tests::the_axes_are_the_dense_filter_up_to_rounding` holds the two forms together.

/// A position, its rate, and their covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    pub pos: f64,
    pub rate: f64,
    /// Var(pos).
    pub var_pos: f64,
    /// Cov(pos, rate).
    pub cov: f64,
    /// Var(rate).
    pub var_rate: f64,
}

impl Axis {
    /// At `pos` with rate 0, the two uncertain by these variances and uncorrelated.
    pub fn at_rest(pos: f64, var_pos: f64, var_rate: f64) -> Self {
        Self {
            pos,
            rate: 0.0,
            var_pos,
            cov: 0.0,
            var_rate,
        }
    }

    /// The state carried `dt` seconds along its rate (back, for a negative `dt`); the
    /// covariance is the caller's to grow ([`Axis::grown`]).
    pub fn moved(&self, dt: f64) -> Self {
        Self {
            pos: self.pos + dt * self.rate,
            ..*self
        }
    }

    /// The covariance after `dt > 0` seconds of white acceleration of variance `accel_var`
    /// (constant over the step, independent between steps): F P Fᵀ + Q with F = [1 dt; 0 1] and
    /// Q = accel_var · [dt⁴/4 dt³/2; dt³/2 dt²].
    pub fn grown(&self, dt: f64, accel_var: f64) -> Self {
        // F P first, then (F P) Fᵀ: the order the dense product sums in.
        let fp_pos = self.var_pos + dt * self.cov;
        let fp_cov = self.cov + dt * self.var_rate;
        Self {
            var_pos: fp_pos + fp_cov * dt + accel_var * dt.powi(4) / 4.0,
            cov: fp_cov + accel_var * dt.powi(3) / 2.0,
            var_rate: self.var_rate + accel_var * dt * dt,
            ..*self
        }
    }

    /// The variance of the innovation of a position measured with variance `r`.
    pub fn innovation_variance(&self, r: f64) -> f64 {
        self.var_pos + r
    }

    /// Whether a measurement of variance `r` can update the axis: its innovation variance is
    /// positive (not zero, not a NaN).
    pub fn can_update(&self, r: f64) -> bool {
        self.innovation_variance(r) > 0.0
    }

    /// The update by a position innovation `nu` measured with variance `r`, in the Joseph
    /// form, which keeps the covariance positive semi-definite under rounding (the variances
    /// are sums of squares times positive terms).
    pub fn update(&mut self, nu: f64, r: f64) {
        let s = self.innovation_variance(r);
        // K = P Hᵀ / s with H = [1 0].
        let k_pos = self.var_pos / s;
        let k_rate = self.cov / s;
        // I − K H = [a 0; b 1].
        let a = 1.0 - k_pos;
        let b = -k_rate;
        // The second row of (I − K H) P.
        let lower_pos = b * self.var_pos + self.cov;
        let lower_rate = b * self.cov + self.var_rate;
        let var_pos = a * self.var_pos * a + k_pos * r * k_pos;
        let cov = a * lower_pos + k_pos * r * k_rate;
        let var_rate = lower_pos * b + lower_rate + k_rate * r * k_rate;
        self.pos += k_pos * nu;
        self.rate += k_rate * nu;
        self.var_pos = var_pos;
        self.cov = cov;
        self.var_rate = var_rate;
    }
}

/// The normalized innovation squared νᵀS⁻¹ν of one measurement across `axes`, S diagonal
/// (`innovations[i]` with variance `r[i]`). Infinite where S is singular or not a number, so
/// such a measurement is gated.
pub fn nis<const N: usize>(axes: &[Axis; N], innovations: &[f64; N], r: &[f64; N]) -> f64 {
    let mut nis = 0.0;
    for ((axis, nu), r) in axes.iter().zip(innovations).zip(r) {
        if !axis.can_update(*r) {
            return f64::INFINITY;
        }
        nis += nu * nu / axis.innovation_variance(*r);
    }
    nis
}

#[cfg(test)]
pub(crate) mod dense {
    //! The textbook filter over the whole state with dense matrices: the reference the axes
    //! are checked against. State order: every axis's position, then every axis's rate.
    use nalgebra::{SMatrix, SVector};

    use super::Axis;

    pub struct Dense<const S: usize, const M: usize> {
        pub x: SVector<f64, S>,
        pub p: SMatrix<f64, S, S>,
    }

    impl<const S: usize, const M: usize> Dense<S, M> {
        pub fn of(axes: &[Axis; M]) -> Self {
            let mut x = SVector::<f64, S>::zeros();
            let mut p = SMatrix::<f64, S, S>::zeros();
            for (i, a) in axes.iter().enumerate() {
                x[i] = a.pos;
                x[M + i] = a.rate;
                p[(i, i)] = a.var_pos;
                p[(i, M + i)] = a.cov;
                p[(M + i, i)] = a.cov;
                p[(M + i, M + i)] = a.var_rate;
            }
            Self { x, p }
        }

        pub fn predict(&mut self, dt: f64, accel_var: &[f64; M]) {
            let mut f = SMatrix::<f64, S, S>::identity();
            let mut q = SMatrix::<f64, S, S>::zeros();
            for i in 0..M {
                f[(i, M + i)] = dt;
                q[(i, i)] = accel_var[i] * dt.powi(4) / 4.0;
                q[(i, M + i)] = accel_var[i] * dt.powi(3) / 2.0;
                q[(M + i, i)] = q[(i, M + i)];
                q[(M + i, M + i)] = accel_var[i] * dt * dt;
            }
            self.x = f * self.x;
            self.p = f * self.p * f.transpose() + q;
        }

        /// Updates by innovations `nu` of variances `r`; the NIS, or None if S is singular.
        pub fn update(&mut self, nu: &[f64; M], r: &[f64; M]) -> Option<f64> {
            let mut h = SMatrix::<f64, M, S>::zeros();
            for i in 0..M {
                h[(i, i)] = 1.0;
            }
            let r = SMatrix::<f64, M, M>::from_diagonal(&SVector::from(*r));
            let nu = SVector::<f64, M>::from(*nu);
            let s = h * self.p * h.transpose() + r;
            let s_inv = s.try_inverse()?;
            let nis = (nu.transpose() * s_inv * nu)[(0, 0)];
            let k = self.p * h.transpose() * s_inv;
            self.x += k * nu;
            let i_kh = SMatrix::<f64, S, S>::identity() - k * h;
            self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
            Some(nis)
        }

        /// The largest difference from `axes`, relative to each entry's scale, and the largest
        /// entry off the axes' blocks.
        pub fn distance(&self, axes: &[Axis; M]) -> (f64, f64) {
            let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(1e-300);
            let mut worst: f64 = 0.0;
            for (i, a) in axes.iter().enumerate() {
                worst = worst
                    .max(rel(self.x[i], a.pos))
                    .max(rel(self.x[M + i], a.rate))
                    .max(rel(self.p[(i, i)], a.var_pos))
                    .max(rel(self.p[(i, M + i)], a.cov))
                    .max(rel(self.p[(M + i, i)], a.cov))
                    .max(rel(self.p[(M + i, M + i)], a.var_rate));
            }
            let mut off: f64 = 0.0;
            for r in 0..S {
                for c in 0..S {
                    if r % M != c % M {
                        off = off.max(self.p[(r, c)].abs());
                    }
                }
            }
            (worst, off)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::dense::Dense;
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Random filters taken through random steps (dt from 1 ms to 0.3 s, measurement noise
    /// from 0.01 to 100 mm, the variance bumps the trackers add at a camera switch or a
    /// retry): the axes and the dense filter agree to rounding, and the dense filter's
    /// cross-axis entries stay exactly zero, which is why the axes are the whole filter.
    #[test]
    fn the_axes_are_the_dense_filter_up_to_rounding() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let mut axes = [0; 3].map(|_| {
                Axis::at_rest(
                    rng.random_range(-4000.0..4000.0),
                    rng.random_range(0.1..100.0),
                    rng.random_range(1.0..1e6),
                )
            });
            let mut dense = Dense::<6, 3>::of(&axes);
            let accel = [4000.0f64.powi(2), 4000.0f64.powi(2), 20.0f64.powi(2)];
            for _ in 0..100 {
                let dt = rng.random_range(0.001..0.3);
                for (a, q) in axes.iter_mut().zip(accel) {
                    *a = a.moved(dt).grown(dt, q);
                }
                dense.predict(dt, &accel);
                if rng.random_bool(0.1) {
                    let bump = rng.random_range(0.0..400.0);
                    axes[0].var_pos += bump;
                    dense.p[(0, 0)] += bump;
                }
                let r = [0; 3].map(|_| rng.random_range(0.01f64..100.0).powi(2));
                let nu = [0; 3].map(|_| rng.random_range(-50.0..50.0));
                let expected = dense.update(&nu, &r).expect("S is positive definite");
                let got = nis(&axes, &nu, &r);
                assert!(
                    (got - expected).abs() <= 1e-9 * expected.max(1.0),
                    "NIS {got} against {expected}"
                );
                for ((a, nu), r) in axes.iter_mut().zip(nu).zip(r) {
                    a.update(nu, r);
                }
                let (rel, off) = dense.distance(&axes);
                assert_eq!(off, 0.0, "the dense filter's axes coupled");
                worst = worst.max(rel);
            }
        }
        assert!(
            worst < 1e-9,
            "the axes drifted from the dense filter: {worst:e}"
        );
    }

    /// A measurement far more precise than the state, again and again, between predictions
    /// long and short: the Joseph form keeps the covariance positive semi-definite.
    #[test]
    fn the_joseph_form_keeps_the_covariance_positive() {
        let mut axis = Axis::at_rest(0.0, 1e8, 1e10);
        for k in 0..10_000 {
            let dt = if k % 7 == 0 { 0.5 } else { 1.0 / 60.0 };
            axis = axis.moved(dt).grown(dt, 1e6);
            axis.update(1e-3, 1e-12);
            let det = axis.var_pos * axis.var_rate - axis.cov * axis.cov;
            assert!(
                axis.var_pos >= 0.0 && axis.var_rate >= 0.0,
                "step {k}: {axis:?}"
            );
            assert!(
                det >= -1e-9 * axis.var_pos * axis.var_rate,
                "step {k}: not positive semi-definite, det {det:e}: {axis:?}"
            );
        }
    }

    #[test]
    fn a_singular_or_nan_innovation_variance_gates_the_measurement() {
        let axes = [Axis::at_rest(0.0, 0.0, 1.0), Axis::at_rest(0.0, 1.0, 1.0)];
        assert_eq!(nis(&axes, &[1.0, 1.0], &[0.0, 1.0]), f64::INFINITY);
        assert_eq!(nis(&axes, &[1.0, 1.0], &[f64::NAN, 1.0]), f64::INFINITY);
        assert!((nis(&axes, &[1.0, 2.0], &[1.0, 1.0]) - (1.0 + 2.0)).abs() < 1e-12);
    }
}
