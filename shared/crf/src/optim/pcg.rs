//! The paper's ℓ1 trainer (§III-E): write w = w⁺ − w⁻ with w⁺, w⁻ ≥ 0, so that
//! f(w) + λ‖w‖₁ becomes the smooth f(w⁺ − w⁻) + λ Σ(w⁺ + w⁻) over the non-negative orthant,
//! and minimize it by projected conjugate gradient: every candidate point of the line search is
//! projected by max(0, ·) before it is evaluated (Bertsekas 1982).

use super::{Outcome, Smooth, StopReason, Termination, dot, inf_norm, pseudo_gradient};

const C1: f64 = 1e-4;
const MAX_BACKTRACKS: usize = 40;
/// Extrapolations of a first trial that succeeded (each up to 10× further).
const MAX_EXPANSIONS: usize = 12;
/// Restart the conjugate directions this often (iterations).
const RESTART_EVERY: usize = 50;

/// The split problem F(z) = f(w⁺ − w⁻) + λ Σ z over z = [w⁺; w⁻] ≥ 0.
struct Split<'a> {
    f: &'a mut dyn Smooth,
    lambda: f64,
    n: usize,
    evaluations: usize,
}

/// A point of the split problem with what was computed there.
#[derive(Clone)]
struct Point {
    z: Vec<f64>,
    w: Vec<f64>,
    /// F(z).
    value: f64,
    /// ∇f(w) (the smooth part, in w).
    grad_w: Vec<f64>,
}

impl Split<'_> {
    fn eval(&mut self, z: Vec<f64>) -> Point {
        let n = self.n;
        let w: Vec<f64> = (0..n).map(|i| z[i] - z[n + i]).collect();
        let mut grad_w = vec![0.0; n];
        let value = self.f.eval(&w, &mut grad_w) + self.lambda * z.iter().sum::<f64>();
        self.evaluations += 1;
        Point {
            z,
            w,
            value,
            grad_w,
        }
    }

    /// ∇F(z) = [∇f + λ; −∇f + λ].
    fn gradient(&self, p: &Point) -> Vec<f64> {
        let g = &p.grad_w;
        g.iter()
            .map(|gi| gi + self.lambda)
            .chain(g.iter().map(|gi| -gi + self.lambda))
            .collect()
    }

    /// The projected gradient: zero where a coordinate sits on its bound and the gradient
    /// pushes it outward, and on fixed features.
    fn projected(&self, p: &Point, grad_z: &[f64], free: &[bool]) -> Vec<f64> {
        (0..2 * self.n)
            .map(|k| {
                if !free[k % self.n] {
                    0.0
                } else if p.z[k] > 0.0 {
                    grad_z[k]
                } else {
                    grad_z[k].min(0.0)
                }
            })
            .collect()
    }
}

/// Minimizes f(x) + λ‖x‖₁ from `x0`, moving only the `free` coordinates.
pub fn projected_cg(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    free: &[bool],
    stop: &Termination,
) -> Outcome {
    let n = x0.len();
    let mut problem = Split {
        f,
        lambda,
        n,
        evaluations: 0,
    };
    let start: Vec<f64> = x0
        .iter()
        .map(|v| v.max(0.0))
        .chain(x0.iter().map(|v| (-v).max(0.0)))
        .collect();
    let mut point = problem.eval(start);
    let mut grad_z = problem.gradient(&point);
    let mut proj = problem.projected(&point, &grad_z, free);
    let mut d: Vec<f64> = proj.iter().map(|v| -v).collect();
    // The previous step's length and slope, for the next step's first guess.
    let mut previous: Option<(f64, f64)> = None;
    let mut values = vec![point.value];
    let mut pg_w = vec![0.0; n];
    let mut iterations = 0;
    loop {
        pseudo_gradient(&point.w, &point.grad_w, lambda, free, &mut pg_w);
        let optimality = inf_norm(&pg_w);
        let done = |stop: StopReason, point: Point, evaluations| Outcome {
            x: point.w,
            objective: point.value,
            iterations,
            evaluations,
            stop,
            optimality,
        };
        if let Some(reason) = stop.check(&values, optimality, iterations) {
            return done(reason, point, problem.evaluations);
        }
        // The active set, a coordinate on its bound that the gradient holds there or the
        // direction would push out of the orthant, stays put; elsewhere the projected and the
        // true gradient agree, so d·proj is the true slope.
        for k in 0..2 * n {
            if point.z[k] <= 0.0 && (d[k] < 0.0 || grad_z[k] >= 0.0) {
                d[k] = 0.0;
            }
        }
        let mut slope = dot(&d, &proj);
        if slope >= 0.0 {
            d = proj.iter().map(|v| -v).collect();
            slope = dot(&d, &proj);
        }
        let alpha0 = match previous {
            Some((alpha, prev_slope)) if prev_slope < 0.0 => alpha * prev_slope / slope,
            _ => 1.0 / inf_norm(&d).max(1e-300),
        };
        let Some((alpha, mut next)) =
            projected_search(&mut problem, &point, &grad_z, &d, slope, alpha0)
        else {
            return done(StopReason::LineSearch, point, problem.evaluations);
        };
        // w⁺ and w⁻ both positive is never optimal: moving both down by the smaller keeps w
        // (so f and its gradient) and lowers the penalty.
        for i in 0..n {
            let both = next.z[i].min(next.z[n + i]);
            if both > 0.0 {
                next.z[i] -= both;
                next.z[n + i] -= both;
                next.value -= 2.0 * lambda * both;
            }
        }
        tracing::trace!(
            iterations,
            value = next.value,
            alpha,
            slope,
            optimality,
            "pcg step"
        );
        point = next;
        grad_z = problem.gradient(&point);
        let old_proj = std::mem::replace(&mut proj, problem.projected(&point, &grad_z, free));
        iterations += 1;
        // Polak–Ribière+, restarted periodically.
        let denom = dot(&old_proj, &old_proj);
        let beta = if iterations % RESTART_EVERY == 0 || denom == 0.0 {
            0.0
        } else {
            (dot(&proj, &proj) - dot(&proj, &old_proj)) / denom
        }
        .max(0.0);
        previous = Some((alpha, slope));
        for k in 0..2 * n {
            d[k] = -proj[k] + beta * d[k];
        }
        values.push(point.value);
    }
}

/// Search along the projected path max(0, z + α·d) with an Armijo condition on the projected
/// step. Each trial fits a parabola to F(0), the slope and F(α): a failed trial backtracks to
/// its minimizer (within [0.1α, 0.5α]); a first trial that succeeds while the parabola says the
/// minimum lies well beyond moves on towards it, for as long as the value keeps falling.
fn projected_search(
    problem: &mut Split,
    from: &Point,
    grad_z: &[f64],
    d: &[f64],
    slope: f64,
    alpha0: f64,
) -> Option<(f64, Point)> {
    let at = |alpha: f64| -> Vec<f64> {
        from.z
            .iter()
            .zip(d)
            .map(|(zi, di)| (zi + alpha * di).max(0.0))
            .collect()
    };
    // ∇F·(z(α) − z): the first-order change along the projected step.
    let moved = |p: &Point| -> f64 {
        p.z.iter()
            .zip(&from.z)
            .zip(grad_z)
            .map(|((a, b), gk)| gk * (a - b))
            .sum()
    };
    let f0 = from.value;
    let armijo = |p: &Point| {
        let m = moved(p);
        p.value.is_finite() && m < 0.0 && p.value <= f0 + C1 * m
    };
    let parabola = |alpha: f64, fa: f64| {
        let curvature = fa - f0 - slope * alpha;
        (curvature > 0.0).then(|| -slope * alpha * alpha / (2.0 * curvature))
    };
    let mut alpha = alpha0;
    for k in 0..MAX_BACKTRACKS {
        let trial = problem.eval(at(alpha));
        if armijo(&trial) {
            let mut best = (alpha, trial);
            // The first guess comes from the previous step, and one nearly orthogonal step
            // makes it tiny; a search that could only grow it a little per iteration then
            // crawls until the decrease rule ends the fit far from the optimum. So extrapolate
            // while the value keeps falling.
            if k == 0 {
                for _ in 0..MAX_EXPANSIONS {
                    let (a, fa) = (best.0, best.1.value);
                    let further = match parabola(a, fa) {
                        Some(aq) if aq > 1.5 * a => aq.min(10.0 * a),
                        Some(_) => break,
                        // Still going down as steeply as it started.
                        None => 4.0 * a,
                    };
                    let trial = problem.eval(at(further));
                    if trial.value < fa && armijo(&trial) {
                        best = (further, trial);
                    } else {
                        break;
                    }
                }
            }
            return Some(best);
        }
        if moved(&trial).abs() <= f64::EPSILON * f0.abs() {
            // The predicted decrease is below F's rounding: optimal to working precision.
            return None;
        }
        alpha = match parabola(alpha, trial.value) {
            Some(aq) if aq.is_finite() => aq.clamp(0.1 * alpha, 0.5 * alpha),
            _ => 0.5 * alpha,
        };
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::test_problems::check_soft_thresholding;

    #[test]
    fn recovers_soft_thresholding() {
        let stop = Termination {
            gradient_tolerance: 1e-8,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        };
        let (out, _) = check_soft_thresholding(
            |q, x0, lambda| projected_cg(q, x0, lambda, &vec![true; x0.len()], &stop),
            1e-7,
        );
        // Either the gradient test, or no decrease left to find at working precision.
        assert!(out.optimality < 1e-6, "{out:?}");
    }
}
