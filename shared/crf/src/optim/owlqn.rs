//! OWL-QN (Andrew & Gao, 2007): L-BFGS on the orthant the iterate is in, for f + λ‖x‖₁. The
//! ℓ1 method of CRFsuite and Wapiti.

use super::{History, Outcome, Smooth, StopReason, Termination, dot, inf_norm, pseudo_gradient};

const C1: f64 = 1e-4;
const MAX_BACKTRACKS: usize = 40;

/// Minimizes f(x) + λ‖x‖₁ from `x0`, moving only the `free` coordinates.
pub fn owlqn(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    free: &[bool],
    memory: usize,
    stop: &Termination,
) -> Outcome {
    owlqn_warm(f, x0, lambda, free, &mut Curvature::new(memory), stop)
}

/// The curvature pairs an OWL-QN fit learnt: a path's next fit, at a λ a little smaller,
/// starts from them rather than from the steepest descent.
#[derive(Debug)]
pub struct Curvature(pub(super) History);

impl Curvature {
    pub fn new(memory: usize) -> Self {
        Self(History::new(memory))
    }

    /// The initial inverse Hessian shaped as `scale`, a diagonal: the loss's curvature along
    /// each coordinate is about proportional to 1 / scale (a feature that fires on few frames
    /// bends the loss little, and wants a long step).
    pub fn with_scale(memory: usize, scale: Vec<f64>) -> Self {
        Self(History::new(memory).with_scale(scale))
    }
}

/// [`owlqn`] starting from (and leaving in) `curvature`.
pub fn owlqn_warm(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    free: &[bool],
    curvature: &mut Curvature,
    stop: &Termination,
) -> Outcome {
    let history = &mut curvature.0;
    let n = x0.len();
    let l1 = |x: &[f64]| lambda * x.iter().map(|v| v.abs()).sum::<f64>();
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut fx = f.eval(&x, &mut g) + l1(&x);
    let mut evaluations = 1;
    let mut pg = vec![0.0; n];
    pseudo_gradient(&x, &g, lambda, free, &mut pg);
    let mut values = vec![fx];
    let mut iterations = 0;
    loop {
        let optimality = inf_norm(&pg);
        if let Some(reason) = stop.check(&values, optimality, iterations) {
            return Outcome {
                x,
                objective: fx,
                iterations,
                evaluations,
                stop: reason,
                optimality,
            };
        }
        let mut d = history.direction(&pg);
        // Keep only the components that agree with steepest descent on the pseudo-gradient.
        for i in 0..n {
            if !free[i] || d[i] * pg[i] >= 0.0 {
                d[i] = 0.0;
            }
        }
        if dot(&d, &pg) >= 0.0 || d.iter().all(|v| *v == 0.0) {
            history.clear();
            d = history.direction(&pg);
            for i in 0..n {
                if !free[i] || d[i] * pg[i] >= 0.0 {
                    d[i] = 0.0;
                }
            }
            if dot(&d, &pg) >= 0.0 {
                d = pg.iter().map(|v| -v).collect();
            }
        }
        // The orthant to stay in: the current signs, or for zeros the sign of the descent.
        let orthant: Vec<f64> = (0..n)
            .map(|i| {
                if x[i] != 0.0 {
                    x[i].signum()
                } else {
                    -pg[i].signum()
                }
            })
            .collect();
        let mut alpha = if history.is_empty() {
            1.0 / inf_norm(&d).max(1e-300)
        } else {
            1.0
        };
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACKS {
            let xn: Vec<f64> = (0..n)
                .map(|i| {
                    let v = x[i] + alpha * d[i];
                    // Project: a coordinate that would cross zero stops at zero.
                    if v * orthant[i] > 0.0 { v } else { 0.0 }
                })
                .collect();
            let mut gn = vec![0.0; n];
            let fn_ = f.eval(&xn, &mut gn) + l1(&xn);
            evaluations += 1;
            let moved: f64 = (0..n).map(|i| pg[i] * (xn[i] - x[i])).sum();
            if fn_.is_finite() && fn_ <= fx + C1 * moved {
                accepted = Some((xn, gn, fn_));
                break;
            }
            // The predicted decrease is below what f's rounding can show: optimal to working
            // precision.
            if moved.abs() <= f64::EPSILON * fx.abs() {
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, gn, fn_)) = accepted else {
            return Outcome {
                x,
                objective: fx,
                iterations,
                evaluations,
                stop: StopReason::LineSearch,
                optimality,
            };
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        history.push(s, y);
        x = xn;
        g = gn;
        fx = fn_;
        pseudo_gradient(&x, &g, lambda, free, &mut pg);
        iterations += 1;
        values.push(fx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::test_problems::check_soft_thresholding;

    /// ½ Σ cᵢ(xᵢ − aᵢ)² + λ|x|₁ without coupling has the closed form: soft thresholding.
    #[test]
    fn recovers_soft_thresholding() {
        let stop = Termination {
            gradient_tolerance: 1e-9,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        };
        let (out, _) = check_soft_thresholding(
            |q, x0, lambda| owlqn(q, x0, lambda, &vec![true; x0.len()], 6, &stop),
            1e-7,
        );
        assert!(
            out.x.iter().filter(|v| **v == 0.0).count() > 2,
            "some exact zeros"
        );
    }
}
