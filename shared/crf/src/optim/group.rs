//! Group-ℓ1 (group lasso): f(x) + λ Σ_g w_g ‖x_g‖₂, solved by proximal gradient with
//! Barzilai–Borwein steps and a non-monotone line search (SpaRSA: Wright, Nowak & Figueiredo,
//! 2009). The proximal step of one group is its soft-thresholding in norm: a whole group goes
//! to zero at once, which is what lets a model drop an observation function and the work of
//! computing it.
//!
//! Proximal gradient finds which groups are active in a few steps and then crawls. So once the
//! active set has held for a few steps, L-BFGS minimizes over the active groups alone, where
//! the penalty is smooth (as OWL-QN does within an orthant); proximal steps then check the
//! groups at zero and change the set if they must.

use super::{Outcome, Smooth, StopReason, Termination, dot, lbfgs};

/// Disjoint groups of coordinates and their penalty weights. Coordinates in no group, and
/// groups of weight 0, are not penalized.
#[derive(Debug, Clone, PartialEq)]
pub struct Groups {
    pub members: Vec<Vec<usize>>,
    pub weights: Vec<f64>,
}

impl Groups {
    /// Σ_g w_g ‖x_g‖₂ (without λ).
    pub fn norm(&self, x: &[f64]) -> f64 {
        self.members
            .iter()
            .zip(&self.weights)
            .map(|(m, w)| w * group_norm(x, m))
            .sum()
    }

    /// Whether each group has a non-zero coordinate.
    pub fn active(&self, x: &[f64]) -> Vec<bool> {
        self.members
            .iter()
            .map(|m| m.iter().any(|&i| x[i] != 0.0))
            .collect()
    }
}

pub fn group_norm(x: &[f64], members: &[usize]) -> f64 {
    members.iter().map(|&i| x[i] * x[i]).sum::<f64>().sqrt()
}

/// The proximal step of τ‖·‖₂ on one group, in place: z ↦ max(0, 1 − τ/‖z‖) z.
pub fn shrink_group(z: &mut [f64], members: &[usize], tau: f64) {
    let norm = group_norm(z, members);
    let scale = if norm > tau { 1.0 - tau / norm } else { 0.0 };
    for &i in members {
        z[i] *= scale;
    }
}

/// How far `x` is from the optimality conditions of f + λ Σ w_g ‖x_g‖ (zero exactly at an
/// optimum), over the free coordinates, given ∇f(x):
/// - a group at zero: max(0, ‖∇_g f‖ − λ w_g) (its subdifferential is the ball of radius λ w_g);
/// - a group off zero: ‖∇_g f + λ w_g x_g / ‖x_g‖‖;
/// - a coordinate in no group: |∂f/∂xᵢ|.
///
/// The largest of them. Groups take only their free members (the others do not move).
pub fn group_optimality(
    x: &[f64],
    grad: &[f64],
    lambda: f64,
    groups: &Groups,
    free: &[bool],
) -> f64 {
    let mut grouped = vec![false; x.len()];
    let mut worst: f64 = 0.0;
    for (members, &w) in groups.members.iter().zip(&groups.weights) {
        let members: Vec<usize> = members.iter().copied().filter(|&i| free[i]).collect();
        for &i in &members {
            grouped[i] = true;
        }
        if members.is_empty() {
            continue;
        }
        let norm = group_norm(x, &members);
        let violation = if norm == 0.0 {
            (group_norm(grad, &members) - lambda * w).max(0.0)
        } else {
            members
                .iter()
                .map(|&i| (grad[i] + lambda * w * x[i] / norm).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        worst = worst.max(violation);
    }
    for i in 0..x.len() {
        if free[i] && !grouped[i] {
            worst = worst.max(grad[i].abs());
        }
    }
    worst
}

/// f + λ Σ w_g ‖x_g‖ where every group of the free coordinates is off zero: smooth there.
struct ActiveGroups<'a> {
    f: &'a mut dyn Smooth,
    lambda: f64,
    members: &'a [Vec<usize>],
    weights: &'a [f64],
    evaluations: usize,
}

impl Smooth for ActiveGroups<'_> {
    fn dim(&self) -> usize {
        self.f.dim()
    }
    fn eval(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.evaluations += 1;
        let mut v = self.f.eval(x, grad);
        for (m, &w) in self.members.iter().zip(self.weights) {
            let norm = group_norm(x, m);
            if w > 0.0 && norm > 0.0 {
                v += self.lambda * w * norm;
                for &i in m {
                    grad[i] += self.lambda * w * x[i] / norm;
                }
            }
        }
        v
    }
}

/// Proximal steps between L-BFGS phases. (Waiting for the active set to hold still does not
/// work: BB steps make a group on the edge flicker in and out.)
const PROXIMAL_STEPS: usize = 10;
/// Iterations of one L-BFGS phase at most (the proximal steps after it check the zeros).
const LBFGS_ITERATIONS: usize = 200;
const SIGMA: f64 = 1e-4;
/// The non-monotone line search compares with the worst of the last this many objectives.
const MEMORY: usize = 5;
const ALPHA_MIN: f64 = 1e-30;
const ALPHA_MAX: f64 = 1e30;
const MAX_BACKTRACKS: usize = 60;

/// Minimizes f(x) + λ Σ_g w_g ‖x_g‖₂ from `x0`, moving only the `free` coordinates.
pub fn group_lasso(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    groups: &Groups,
    free: &[bool],
    stop: &Termination,
) -> Outcome {
    let n = x0.len();
    let penalty = |x: &[f64]| lambda * groups.norm(x);
    // Only free coordinates of a group move; a fixed one keeps its start value.
    let free_members: Vec<Vec<usize>> = groups
        .members
        .iter()
        .map(|m| m.iter().copied().filter(|&i| free[i]).collect())
        .collect();
    let prox = |x: &[f64], g: &[f64], alpha: f64| -> Vec<f64> {
        let mut z: Vec<f64> = (0..n)
            .map(|i| if free[i] { x[i] - g[i] / alpha } else { x[i] })
            .collect();
        for (members, &w) in free_members.iter().zip(&groups.weights) {
            if w > 0.0 {
                shrink_group(&mut z, members, lambda * w / alpha);
            }
        }
        z
    };
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut total = f.eval(&x, &mut g) + penalty(&x);
    let mut evaluations = 1;
    let mut values = vec![total];
    let mut iterations = 0;
    // A first step of unit length along the gradient.
    let gnorm = dot(&g, &g).sqrt();
    let mut alpha = gnorm.clamp(ALPHA_MIN, ALPHA_MAX);
    let active_of = |x: &[f64]| -> Vec<bool> {
        free_members
            .iter()
            .map(|m| m.iter().any(|&i| x[i] != 0.0))
            .collect()
    };
    let mut active = active_of(&x);
    let mut since_phase = 0;
    loop {
        let optimality = group_optimality(&x, &g, lambda, groups, free);
        if let Some(reason) = stop.check(&values, optimality, iterations) {
            return Outcome {
                x,
                objective: total,
                iterations,
                evaluations,
                stop: reason,
                optimality,
            };
        }
        if since_phase >= PROXIMAL_STEPS && active.iter().any(|a| *a) {
            since_phase = 0;
            // The groups at zero stay there; the rest (and unpenalized coordinates) move.
            let mut moving = free.to_vec();
            for (m, &on) in free_members.iter().zip(&active) {
                if !on {
                    for &i in m {
                        moving[i] = false;
                    }
                }
            }
            let mut smooth = ActiveGroups {
                f: &mut *f,
                lambda,
                members: &free_members,
                weights: &groups.weights,
                evaluations: 0,
            };
            let phase = Termination {
                max_iterations: LBFGS_ITERATIONS,
                ..*stop
            };
            let out = lbfgs(&mut smooth, &x, &moving, 10, &phase);
            evaluations += smooth.evaluations;
            if out.objective < total && out.x.iter().all(|v| v.is_finite()) {
                x = out.x;
                total = f.eval(&x, &mut g) + penalty(&x);
                evaluations += 1;
                iterations += out.iterations;
                values.push(total);
                active = active_of(&x);
                continue;
            }
        }
        let reference = values[values.len().saturating_sub(MEMORY)..]
            .iter()
            .fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACKS {
            let xn = prox(&x, &g, alpha);
            let step2: f64 = xn.iter().zip(&x).map(|(a, b)| (a - b).powi(2)).sum();
            if step2 == 0.0 {
                break;
            }
            let mut gn = vec![0.0; n];
            let fxn = f.eval(&xn, &mut gn);
            evaluations += 1;
            let totaln = fxn + penalty(&xn);
            if totaln.is_finite() && totaln <= reference - 0.5 * SIGMA * alpha * step2 {
                accepted = Some((xn, gn, totaln));
                break;
            }
            alpha *= 2.0;
        }
        let Some((xn, gn, totaln)) = accepted else {
            return Outcome {
                x,
                objective: total,
                iterations,
                evaluations,
                stop: StopReason::LineSearch,
                optimality,
            };
        };
        // Barzilai–Borwein: the curvature along the step.
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let ss = dot(&s, &s);
        let sy = dot(&s, &y);
        alpha = if sy > 0.0 {
            (sy / ss).clamp(ALPHA_MIN, ALPHA_MAX)
        } else {
            (alpha * 0.5).max(ALPHA_MIN)
        };
        x = xn;
        g = gn;
        total = totaln;
        iterations += 1;
        values.push(total);
        active = active_of(&x);
        since_phase += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::test_problems::Quadratic;

    fn tight() -> Termination {
        Termination {
            gradient_tolerance: 1e-9,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        }
    }

    /// The proximal step against a brute-force minimization of ½‖x − z‖² + τ‖x‖ over a grid
    /// of scalings of z (the minimizer lies on the ray through z) and random other points.
    #[test]
    fn the_group_proximal_step_minimizes_its_problem() {
        let z = vec![0.3, -1.2, 2.0, 0.7];
        let members = vec![0, 1, 2];
        let objective = |x: &[f64], tau: f64| {
            let d: f64 = x.iter().zip(&z).map(|(a, b)| (a - b).powi(2)).sum();
            0.5 * d + tau * group_norm(x, &members)
        };
        for tau in [0.0, 0.5, 1.0, 2.3, 2.4, 5.0] {
            let mut x = z.clone();
            shrink_group(&mut x, &members, tau);
            assert_eq!(x[3], z[3], "a coordinate outside the group does not move");
            let best = objective(&x, tau);
            for k in 0..=2000 {
                let c = k as f64 / 1000.0 - 0.5;
                let mut y = z.clone();
                for &i in &members {
                    y[i] *= c;
                }
                assert!(best <= objective(&y, tau) + 1e-12, "τ {tau}, scale {c}");
            }
            let mut seed = 7u64;
            for _ in 0..500 {
                let mut y = x.clone();
                for &i in &members {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    y[i] += ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.1;
                }
                assert!(best <= objective(&y, tau) + 1e-12);
            }
        }
        // ‖z_g‖ = √5.53 ≈ 2.35: at τ above it the whole group is zero.
        let mut x = z.clone();
        shrink_group(&mut x, &members, 2.4);
        assert_eq!(&x[..3], &[0.0, 0.0, 0.0]);
    }

    fn problem(n: usize) -> Quadratic {
        Quadratic {
            c: (0..n).map(|i| 1.0 + (i % 5) as f64).collect(),
            a: (0..n).map(|i| ((i as f64) * 1.3).sin() * 2.0).collect(),
            evals: 0,
        }
    }

    #[test]
    fn the_solution_meets_the_group_optimality_conditions() {
        let n = 24;
        let groups = Groups {
            members: (0..8).map(|g| vec![3 * g, 3 * g + 1, 3 * g + 2]).collect(),
            weights: (0..8).map(|g| 0.5 + g as f64 * 0.3).collect(),
        };
        let free = vec![true; n];
        for lambda in [0.1, 1.0, 3.0] {
            let mut q = problem(n);
            let out = group_lasso(&mut q, &vec![0.0; n], lambda, &groups, &free, &tight());
            let mut g = vec![0.0; n];
            q.eval(&out.x, &mut g);
            let opt = group_optimality(&out.x, &g, lambda, &groups, &free);
            assert!(opt < 1e-8, "λ {lambda}: optimality {opt}");
            let zeros = groups.active(&out.x).iter().filter(|a| !**a).count();
            if lambda == 3.0 {
                assert!(zeros > 0, "a large λ zeroes whole groups");
            }
            // A zero group is all zero; a perturbation of the solution does no better.
            let base = q.eval(&out.x, &mut g) + lambda * groups.norm(&out.x);
            for k in 0..n {
                for d in [-1e-4, 1e-4] {
                    let mut y = out.x.clone();
                    y[k] += d;
                    let v = q.eval(&y, &mut g) + lambda * groups.norm(&y);
                    assert!(v >= base - 1e-12, "λ {lambda}, coordinate {k}");
                }
            }
        }
    }

    /// With every group a single coordinate of weight 1, group-ℓ1 is plain ℓ1: the same
    /// solution as OWL-QN's.
    #[test]
    fn singleton_groups_are_plain_l1() {
        let n = 30;
        let groups = Groups {
            members: (0..n).map(|i| vec![i]).collect(),
            weights: vec![1.0; n],
        };
        let free = vec![true; n];
        let lambda = 2.5;
        let mut q = problem(n);
        let group = group_lasso(&mut q, &vec![0.0; n], lambda, &groups, &free, &tight());
        let mut q = problem(n);
        let l1 = crate::optim::owlqn(&mut q, &vec![0.0; n], lambda, &free, 6, &tight());
        for i in 0..n {
            assert!(
                (group.x[i] - l1.x[i]).abs() < 1e-7,
                "x[{i}]: group {} ℓ1 {}",
                group.x[i],
                l1.x[i]
            );
            assert_eq!(group.x[i] == 0.0, l1.x[i] == 0.0, "the same zeros at {i}");
        }
    }

    #[test]
    fn fixed_coordinates_and_unpenalized_ones_behave() {
        let n = 9;
        let groups = Groups {
            members: vec![vec![0, 1, 2], vec![3, 4, 5]],
            weights: vec![0.0, 100.0],
        };
        let mut free = vec![true; n];
        free[8] = false;
        let mut x0 = vec![0.0; n];
        x0[8] = 7.0;
        let mut q = problem(n);
        let out = group_lasso(&mut q, &x0, 1.0, &groups, &free, &tight());
        assert_eq!(out.x[8], 7.0, "a fixed coordinate keeps its start");
        assert_eq!(&out.x[3..6], &[0.0; 3], "a heavily penalized group is zero");
        // Weight 0 and no group: the smooth minimum (a, up to the x₀–x₁ coupling).
        for i in [2, 6, 7] {
            assert!((out.x[i] - q.a[i]).abs() < 1e-7, "x[{i}]");
        }
    }
}
