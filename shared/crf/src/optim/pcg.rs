//! The paper's ℓ1 trainer (§III-E): write w = w⁺ − w⁻ with w⁺, w⁻ ≥ 0, so that
//! f(w) + λ‖w‖₁ becomes the smooth f(w⁺ − w⁻) + λ Σ(w⁺ + w⁻) over the non-negative orthant,
//! and minimize it by projected conjugate gradient: every candidate point of the line search is
//! projected by max(0, ·) before it is evaluated (Bertsekas 1982).

use super::{Outcome, Smooth, StopReason, Termination, dot, inf_norm, pseudo_gradient};

const C1: f64 = 1e-4;
const MAX_BACKTRACKS: usize = 40;
/// Restart the conjugate directions this often (iterations).
const RESTART_EVERY: usize = 50;

/// Minimizes f(x) + λ‖x‖₁ from `x0`, moving only the `free` coordinates.
pub fn projected_cg(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    free: &[bool],
    stop: &Termination,
) -> Outcome {
    let n = x0.len();
    // z = [w⁺; w⁻].
    let mut z: Vec<f64> = x0
        .iter()
        .map(|v| v.max(0.0))
        .chain(x0.iter().map(|v| (-v).max(0.0)))
        .collect();
    let mut w = vec![0.0; n];
    let mut g = vec![0.0; n];
    let mut evaluations = 0;
    let mut eval = |z: &[f64], w: &mut Vec<f64>, g: &mut Vec<f64>, evaluations: &mut usize| {
        for i in 0..n {
            w[i] = z[i] - z[n + i];
        }
        *evaluations += 1;
        f.eval(w, g) + lambda * z.iter().sum::<f64>()
    };
    let mut fz = eval(&z, &mut w, &mut g, &mut evaluations);
    let mut grad_z = vec![0.0; 2 * n];
    let mut proj = vec![0.0; 2 * n];
    let mut pg_w = vec![0.0; n];
    let fill = |g: &[f64], z: &[f64], grad_z: &mut [f64], proj: &mut [f64]| {
        for i in 0..n {
            grad_z[i] = g[i] + lambda;
            grad_z[n + i] = -g[i] + lambda;
        }
        for k in 0..2 * n {
            let free_k = free[k % n];
            proj[k] = if !free_k {
                0.0
            } else if z[k] > 0.0 {
                grad_z[k]
            } else {
                grad_z[k].min(0.0)
            };
        }
    };
    fill(&g, &z, &mut grad_z, &mut proj);
    let mut d: Vec<f64> = proj.iter().map(|v| -v).collect();
    let mut previous: Option<(Vec<f64>, f64, f64)> = None; // (proj, α, proj·d)
    let mut values = vec![fz];
    let mut iterations = 0;
    loop {
        pseudo_gradient(&w, &g, lambda, free, &mut pg_w);
        let optimality = inf_norm(&pg_w);
        if let Some(reason) = stop.check(&values, optimality, iterations) {
            return Outcome {
                x: w,
                objective: fz,
                iterations,
                evaluations,
                stop: reason,
                optimality,
            };
        }
        // The active set, a coordinate on its bound that the gradient holds there or the
        // direction would push out of the orthant, stays put; elsewhere the projected and the
        // true gradient agree, so d·proj is the true slope.
        for k in 0..2 * n {
            if z[k] <= 0.0 && (d[k] < 0.0 || grad_z[k] >= 0.0) {
                d[k] = 0.0;
            }
        }
        let mut slope = dot(&d, &proj);
        if slope >= 0.0 {
            d = proj.iter().map(|v| -v).collect();
            slope = dot(&d, &proj);
        }
        let alpha0 = match &previous {
            Some((_, alpha, prev_slope)) if *prev_slope < 0.0 => alpha * prev_slope / slope,
            _ => 1.0 / inf_norm(&d).max(1e-300),
        };
        let Some((alpha, zn, fzn, gn)) = projected_search(
            &mut eval,
            &z,
            fz,
            &grad_z,
            &d,
            slope,
            alpha0,
            &mut w,
            &mut g,
            &mut evaluations,
        ) else {
            return Outcome {
                x: w,
                objective: fz,
                iterations,
                evaluations,
                stop: StopReason::LineSearch,
                optimality,
            };
        };
        z = zn;
        g = gn;
        fz = fzn;
        // w⁺ and w⁻ both positive is never optimal: moving both down by the smaller keeps w
        // (so f and its gradient) and lowers the penalty.
        for i in 0..n {
            let both = z[i].min(z[n + i]);
            if both > 0.0 {
                z[i] -= both;
                z[n + i] -= both;
                fz -= 2.0 * lambda * both;
            }
            w[i] = z[i] - z[n + i];
        }
        let old_proj = proj.clone();
        fill(&g, &z, &mut grad_z, &mut proj);
        iterations += 1;
        // Polak–Ribière+, restarted periodically.
        let denom = dot(&old_proj, &old_proj);
        let beta = if iterations % RESTART_EVERY == 0 || denom == 0.0 {
            0.0
        } else {
            (dot(&proj, &proj) - dot(&proj, &old_proj)) / denom
        }
        .max(0.0);
        previous = Some((old_proj, alpha, slope));
        for k in 0..2 * n {
            d[k] = -proj[k] + beta * d[k];
        }
        values.push(fz);
    }
}

/// Search along the projected path max(0, z + α·d) with an Armijo condition on the projected
/// step. Each trial fits a parabola to f(0), the slope and f(α): a failed trial backtracks to
/// its minimizer (within [0.1α, 0.5α]); a first trial that succeeds while the parabola says the
/// minimum lies well beyond tries that point once.
#[allow(clippy::too_many_arguments)]
fn projected_search(
    eval: &mut dyn FnMut(&[f64], &mut Vec<f64>, &mut Vec<f64>, &mut usize) -> f64,
    z: &[f64],
    fz: f64,
    grad_z: &[f64],
    d: &[f64],
    slope: f64,
    alpha0: f64,
    w: &mut Vec<f64>,
    g: &mut Vec<f64>,
    evaluations: &mut usize,
) -> Option<(f64, Vec<f64>, f64, Vec<f64>)> {
    let at = |alpha: f64| -> Vec<f64> {
        z.iter()
            .zip(d)
            .map(|(zi, di)| (zi + alpha * di).max(0.0))
            .collect()
    };
    let moved = |zn: &[f64]| -> f64 {
        zn.iter()
            .zip(z)
            .zip(grad_z)
            .map(|((a, b), gk)| gk * (a - b))
            .sum()
    };
    let armijo = |m: f64, fzn: f64| fzn.is_finite() && m < 0.0 && fzn <= fz + C1 * m;
    // The parabola's minimizer given f(α).
    let parabola = |alpha: f64, fa: f64| {
        let curvature = fa - fz - slope * alpha;
        (curvature > 0.0).then(|| -slope * alpha * alpha / (2.0 * curvature))
    };
    let mut alpha = alpha0;
    for k in 0..MAX_BACKTRACKS {
        let zn = at(alpha);
        let fzn = eval(&zn, w, g, evaluations);
        let m = moved(&zn);
        if armijo(m, fzn) {
            let mut best = (alpha, zn, fzn, g.clone());
            if k == 0 {
                let further = match parabola(alpha, fzn) {
                    Some(aq) if aq > 1.5 * alpha => Some(aq.min(4.0 * alpha)),
                    Some(_) => None,
                    // Still going down as steeply as it started: double.
                    None => Some(2.0 * alpha),
                };
                if let Some(a) = further {
                    let zn = at(a);
                    let fzn = eval(&zn, w, g, evaluations);
                    if fzn < best.2 && armijo(moved(&zn), fzn) {
                        best = (a, zn, fzn, g.clone());
                    }
                }
            }
            return Some(best);
        }
        if m.abs() <= f64::EPSILON * fz.abs() {
            // The predicted decrease is below f's rounding: optimal to working precision.
            return None;
        }
        alpha = match parabola(alpha, fzn) {
            Some(aq) if aq.is_finite() => aq.clamp(0.1 * alpha, 0.5 * alpha),
            _ => 0.5 * alpha,
        };
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::test_problems::Quadratic;

    #[test]
    fn recovers_soft_thresholding() {
        let n = 30;
        let c: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let a: Vec<f64> = (0..n).map(|i| ((i as f64) * 1.7).sin() * 3.0).collect();
        let lambda = 4.0;
        let mut q = Quadratic {
            c: c.clone(),
            a: a.clone(),
            evals: 0,
        };
        let stop = Termination {
            gradient_tolerance: 1e-8,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        };
        let out = projected_cg(&mut q, &vec![0.0; n], lambda, &vec![true; n], &stop);
        // Either the gradient test, or no decrease left to find at working precision.
        assert!(out.optimality < 1e-6, "{out:?}");
        for i in 2..n {
            let want = (a[i].abs() - lambda / c[i]).max(0.0) * a[i].signum();
            assert!(
                (out.x[i] - want).abs() < 1e-7,
                "x[{i}] = {} want {want}",
                out.x[i]
            );
        }
    }
}
