//! L-BFGS (Liu & Nocedal) with a strong-Wolfe line search (Nocedal & Wright, alg. 3.5–3.6).

use super::{History, Outcome, Smooth, StopReason, Termination, dot, inf_norm};

const C1: f64 = 1e-4;
const C2: f64 = 0.9;
const MAX_LINE_EVALS: usize = 25;

/// Minimizes `f` from `x0`, moving only the coordinates marked `free`.
pub fn lbfgs(
    f: &mut dyn Smooth,
    x0: &[f64],
    free: &[bool],
    memory: usize,
    stop: &Termination,
) -> Outcome {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut fx = f.eval(&x, &mut g);
    mask(&mut g, free);
    let mut evaluations = 1;
    let mut history = History::new(memory);
    let mut values = vec![fx];
    let mut iterations = 0;
    loop {
        let optimality = inf_norm(&g);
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
        let mut d = history.direction(&g);
        mask(&mut d, free);
        let mut slope = dot(&g, &d);
        if slope >= 0.0 {
            // Lost descent (rounding in the history): start over from steepest descent.
            history.clear();
            d = g.iter().map(|v| -v).collect();
            slope = dot(&g, &d);
        }
        // A unit step is the quasi-Newton guess; before any curvature is known, take one of
        // unit length.
        let alpha0 = if history.is_empty() {
            1.0 / inf_norm(&d).max(1e-300)
        } else {
            1.0
        };
        match wolfe(f, &x, fx, slope, &d, alpha0, free) {
            Some(step) => {
                evaluations += step.evaluations;
                let s: Vec<f64> = step.x.iter().zip(&x).map(|(a, b)| a - b).collect();
                let y: Vec<f64> = step.g.iter().zip(&g).map(|(a, b)| a - b).collect();
                history.push(s, y);
                x = step.x;
                g = step.g;
                fx = step.f;
            }
            None => {
                return Outcome {
                    x,
                    objective: fx,
                    iterations,
                    evaluations: evaluations + MAX_LINE_EVALS,
                    stop: StopReason::LineSearch,
                    optimality,
                };
            }
        }
        iterations += 1;
        values.push(fx);
    }
}

fn mask(v: &mut [f64], free: &[bool]) {
    for (vi, &fr) in v.iter_mut().zip(free) {
        if !fr {
            *vi = 0.0;
        }
    }
}

struct Step {
    x: Vec<f64>,
    g: Vec<f64>,
    f: f64,
    evaluations: usize,
}

/// Finds a step satisfying the strong Wolfe conditions along `d`; falls back to the best
/// decrease seen, and returns `None` only when nothing decreased.
fn wolfe(
    f: &mut dyn Smooth,
    x: &[f64],
    f0: f64,
    slope0: f64,
    d: &[f64],
    alpha0: f64,
    free: &[bool],
) -> Option<Step> {
    let mut evals = 0;
    let mut probe = |alpha: f64, evals: &mut usize| {
        let xa: Vec<f64> = x.iter().zip(d).map(|(xi, di)| xi + alpha * di).collect();
        let mut ga = vec![0.0; x.len()];
        let fa = f.eval(&xa, &mut ga);
        mask(&mut ga, free);
        *evals += 1;
        let slope = dot(&ga, d);
        (xa, ga, fa, slope)
    };
    let mut best: Option<Step> = None;
    let keep = |best: &mut Option<Step>, xa: &Vec<f64>, ga: &Vec<f64>, fa: f64, evals: usize| {
        if fa < f0 && best.as_ref().is_none_or(|b| fa < b.f) {
            *best = Some(Step {
                x: xa.clone(),
                g: ga.clone(),
                f: fa,
                evaluations: evals,
            });
        }
    };
    let (mut lo, mut f_lo, mut slope_lo) = (0.0, f0, slope0);
    let mut hi: Option<(f64, f64, f64)> = None;
    let mut alpha = alpha0;
    while evals < MAX_LINE_EVALS {
        let (xa, ga, fa, slope) = probe(alpha, &mut evals);
        if !fa.is_finite() {
            // Overshot into overflow: come back.
            hi = Some((alpha, f64::INFINITY, 0.0));
        } else if fa > f0 + C1 * alpha * slope0 || fa >= f_lo {
            keep(&mut best, &xa, &ga, fa, evals);
            hi = Some((alpha, fa, slope));
        } else {
            keep(&mut best, &xa, &ga, fa, evals);
            if slope.abs() <= -C2 * slope0 {
                return Some(Step {
                    x: xa,
                    g: ga,
                    f: fa,
                    evaluations: evals,
                });
            }
            // The minimum lies between this point and the far end of the bracket (or, before
            // there is one, the point behind us) only if the slope points there.
            let turn = match hi {
                Some((a_hi, _, _)) => slope * (a_hi - alpha) >= 0.0,
                None => slope >= 0.0,
            };
            if turn {
                hi = Some((lo, f_lo, slope_lo));
            }
            lo = alpha;
            f_lo = fa;
            slope_lo = slope;
        }
        alpha = match hi {
            // Bracketed: interpolate inside [lo, hi].
            Some((a_hi, f_hi, s_hi)) => {
                let a = interpolate(lo, f_lo, slope_lo, a_hi, f_hi, s_hi);
                if (a_hi - lo).abs() < 1e-16 * lo.abs().max(1e-300) {
                    break;
                }
                a
            }
            // Not yet: extrapolate.
            None => alpha * 2.5,
        };
    }
    best.map(|mut b| {
        b.evaluations = evals;
        b
    })
}

/// A trial step between `a` and `b`: the minimizer of the cubic through both ends' values and
/// slopes, kept away from the ends; bisection where the cubic is not to be trusted.
fn interpolate(a: f64, fa: f64, da: f64, b: f64, fb: f64, db: f64) -> f64 {
    let (lo, hi) = (a.min(b), a.max(b));
    let bisect = 0.5 * (a + b);
    if !fb.is_finite() {
        return a + 0.1 * (b - a);
    }
    let d1 = da + db - 3.0 * (fa - fb) / (a - b);
    let disc = d1 * d1 - da * db;
    if disc < 0.0 {
        return bisect;
    }
    let d2 = disc.sqrt() * (b - a).signum();
    let t = b - (b - a) * (db + d2 - d1) / (db - da + 2.0 * d2);
    let margin = 0.1 * (hi - lo);
    if t.is_finite() && t > lo + margin && t < hi - margin {
        t
    } else {
        bisect
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::test_problems::{Quadratic, Rosenbrock};

    #[test]
    fn finds_the_minimum_of_an_ill_conditioned_quadratic() {
        let n = 50;
        let mut q = Quadratic {
            c: (0..n).map(|i| 10f64.powf(i as f64 / 16.0)).collect(),
            a: (0..n).map(|i| (i as f64).sin()).collect(),
            evals: 0,
        };
        let stop = Termination {
            gradient_tolerance: 1e-9,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        };
        let out = lbfgs(&mut q, &vec![0.0; n], &vec![true; n], 8, &stop);
        // At 1e-7 the remaining decrease is below f64's resolution of f: the line search may
        // be the one to stop.
        assert!(out.optimality < 1e-7, "{out:?}");
        assert!(out.iterations < 400, "{} iterations", out.iterations);
        // The coupling moves x₀, x₁ a little off aᵢ; the others sit on it.
        for i in 2..n {
            assert!((out.x[i] - q.a[i]).abs() < 1e-8);
        }
    }

    #[test]
    fn solves_rosenbrock() {
        let stop = Termination {
            gradient_tolerance: 1e-8,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        };
        let out = lbfgs(
            &mut Rosenbrock,
            &[-1.2, 1.0, -1.2, 1.0],
            &[true; 4],
            6,
            &stop,
        );
        for xi in &out.x {
            assert!((xi - 1.0).abs() < 1e-6, "{out:?}");
        }
    }

    #[test]
    fn fixed_coordinates_do_not_move() {
        let mut q = Quadratic {
            c: vec![1.0; 4],
            a: vec![1.0, 2.0, 3.0, 4.0],
            evals: 0,
        };
        let free = [true, true, false, true];
        let out = lbfgs(&mut q, &[0.0; 4], &free, 5, &Termination::for_frames(1));
        assert_eq!(out.x[2], 0.0);
        assert!((out.x[3] - 4.0).abs() < 1e-5);
    }
}
