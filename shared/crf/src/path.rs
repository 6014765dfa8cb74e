//! The ℓ1 regularization path (§III-D, §IV): λ₀ the smallest λ with the empty model optimal,
//! λₖ₊₁ = 0.9 λₖ, each fit warm-started from the last, a hold-out error at every step, and
//! λ* the step with the lowest. Along the way the sequential strong rule screens out features
//! that will almost surely stay at zero (|∂ℓ/∂wⱼ| < 2λₖ − λₖ₋₁ at the previous solution); the
//! optimality conditions are checked after each fit and any screened feature that violates
//! them is re-admitted and the fit repeated.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use seeker_features::FeatureSpace;

use crate::objective::Objective;
use crate::optim::{Groups, Termination};
use crate::train::{self, Fit, L1Optimizer, Loss, Regularizer};

mod group;
pub use group::{FunctionGroups, group_path};

mod loss;
pub use loss::{CostWeighted, PathLoss};

/// How to walk the path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathOptions {
    /// Upper bound on the number of λ values.
    pub max_steps: usize,
    /// λₖ₊₁ = ratio · λₖ (the paper: 0.9).
    pub ratio: f64,
    /// Stop once this share of the live features is active.
    pub target_active: f64,
    pub optimizer: L1Optimizer,
    pub strong_rule: bool,
    /// Stop once this many steps in a row have not improved on the best hold-out error
    /// (`None`: walk to the end). The hold-out error rises once λ is below λ*.
    pub patience: Option<usize>,
    pub termination: Termination,
    /// Also stop a step's fit once its optimality measure (the ℓ1 pseudo-gradient) is at most
    /// this share of the step's λ: every weight's optimality condition holds to that share of
    /// the penalty. A warm-started step starts near its optimum, and this ends it when it is
    /// there rather than after the decrease rule's window of iterations (`None`: the
    /// termination's rules alone, the paper model's).
    #[serde(default)]
    pub kkt_tolerance: Option<f64>,
    /// The quasi-Newton fits (OWL-QN, proximal quasi-Newton) keep their curvature pairs from
    /// one λ to the next.
    #[serde(default)]
    pub warm_curvature: bool,
    /// Refine each step's fit by Newton's method on its support (signs held, the Hessian by
    /// differences of the gradient): the weights to the last digits the objective's rounding
    /// allows, at k + 1 evaluations a Newton step for k nonzero weights. For small problems
    /// (and the tests that compare two paths' weights), not for a long path.
    #[serde(default)]
    pub polish: bool,
    /// Curvature pairs a warm-started quasi-Newton fit keeps (`warm_curvature`).
    #[serde(default = "default_memory")]
    pub memory: usize,
}

fn default_memory() -> usize {
    train::MEMORY
}

impl PathOptions {
    pub fn new(frames: usize) -> Self {
        Self {
            max_steps: 150,
            ratio: 0.9,
            target_active: 0.95,
            optimizer: L1Optimizer::Pcg,
            strong_rule: true,
            patience: None,
            termination: Termination::for_frames(frames),
            kkt_tolerance: None,
            warm_curvature: false,
            polish: false,
            memory: train::MEMORY,
        }
    }
}

impl PathOptions {
    /// The rules a fit at `lambda` stops by.
    pub fn step_termination(&self, lambda: f64) -> Termination {
        let mut t = self.termination;
        if let Some(share) = self.kkt_tolerance {
            t.gradient_tolerance = t.gradient_tolerance.max(share * lambda);
        }
        t
    }
}

/// One λ of the path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathStep {
    pub step: usize,
    pub lambda: f64,
    /// Non-zero weights.
    pub active: usize,
    pub l1_norm: f64,
    /// Penalized training objective: −log-likelihood + λ‖w‖₁.
    pub objective: f64,
    pub nll: f64,
    /// The hold-out error by the path's selection decoder (the paper: Viterbi).
    pub holdout_error: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub seconds: f64,
    /// Features the strong rule screened out of the fit.
    pub screened: usize,
    /// Screened features that violated the optimality conditions and were re-admitted.
    pub readmitted: usize,
    /// The non-zero weights: (feature id, weight).
    pub weights: Vec<(usize, f64)>,
}

impl PathStep {
    pub fn dense_weights(&self, features: usize) -> Vec<f64> {
        let mut w = vec![0.0; features];
        for &(i, v) in &self.weights {
            w[i] = v;
        }
        w
    }
}

/// A whole path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub lambda_max: f64,
    pub live_features: usize,
    pub steps: Vec<PathStep>,
    /// Index of λ*: the lowest hold-out error, ties to fewer features.
    pub best: usize,
    pub seconds: f64,
}

/// The index with the lowest error; ties go to fewer features, then to the larger λ.
pub fn select_best(errors: &[(f64, usize)]) -> usize {
    let mut best = 0;
    for (i, &(e, active)) in errors.iter().enumerate() {
        let (be, ba) = errors[best];
        if e < be || (e == be && active < ba) {
            best = i;
        }
    }
    best
}

/// Whether a path stops after its last step: enough features active, or (with patience) that
/// many steps past the best hold-out error. Patience counts from the first step that betters
/// the first model: a path whose first features do not help yet (a costly part's functions
/// come in late under cost weights) has not begun to overfit.
fn walked_far_enough(steps: &[PathStep], live: usize, opts: &PathOptions) -> bool {
    let active = steps.last().map_or(0, |s| s.active);
    if active as f64 >= opts.target_active * live as f64 {
        return true;
    }
    opts.patience.is_some_and(|patience| {
        let errors: Vec<(f64, usize)> = steps.iter().map(|s| (s.holdout_error, s.active)).collect();
        let best = select_best(&errors);
        best > 0 && steps.len() - 1 - best >= patience
    })
}

fn finish(lambda_max: f64, live: usize, steps: Vec<PathStep>, began: Instant) -> Path {
    let errors: Vec<(f64, usize)> = steps.iter().map(|s| (s.holdout_error, s.active)).collect();
    Path {
        lambda_max,
        live_features: live,
        best: select_best(&errors),
        steps,
        seconds: began.elapsed().as_secs_f64(),
    }
}

/// The non-zero weights as (feature id, weight).
fn nonzero(w: &[f64]) -> Vec<(usize, f64)> {
    w.iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i, *v))
        .collect()
}

/// Walks the ℓ1 path on `objective`. `holdout` gives the hold-out error of a weight vector;
/// `free` marks the live features (dead ones never move); `progress` sees every step.
pub fn l1_path(
    objective: &impl PathLoss,
    holdout: &dyn Fn(&[f64]) -> f64,
    free: &[bool],
    opts: &PathOptions,
    progress: &mut dyn FnMut(&PathStep),
) -> Path {
    let began = Instant::now();
    let n = objective.num_features();
    let live = free.iter().filter(|f| **f).count();
    let lambda_max = train::lambda_max(objective, free);
    let mut w = vec![0.0; n];
    let mut grad = vec![0.0; n];
    objective.value_and_gradient(&w, &mut grad);
    let mut steps: Vec<PathStep> = Vec::new();
    let mut previous_lambda = lambda_max;
    let mut curvature = match objective.curvature_scale() {
        Some(scale) => crate::optim::Curvature::with_scale(opts.memory, scale),
        None => crate::optim::Curvature::new(opts.memory),
    };
    for k in 0..opts.max_steps {
        let step_began = Instant::now();
        let lambda = lambda_max * opts.ratio.powi(k as i32);
        // Sequential strong rule: the features it expects to stay at zero sit this fit out.
        let threshold = 2.0 * lambda - previous_lambda;
        let mut screened: Vec<bool> = (0..n)
            .map(|j| {
                opts.strong_rule && k > 0 && free[j] && w[j] == 0.0 && grad[j].abs() < threshold
            })
            .collect();
        let (mut iterations, mut evaluations, mut readmitted) = (0, 0, 0);
        let fit = loop {
            let fit_free: Vec<bool> = (0..n).map(|j| free[j] && !screened[j]).collect();
            let view = objective.fit_view((0..n).map(|j| fit_free[j] || w[j] != 0.0).collect());
            let fit = if opts.warm_curvature {
                train::fit_l1_warm(
                    &*view,
                    lambda,
                    opts.optimizer,
                    &w,
                    &fit_free,
                    &opts.step_termination(lambda),
                    &mut curvature,
                )
            } else {
                train::fit(
                    &*view,
                    Regularizer::L1 { lambda },
                    opts.optimizer,
                    &w,
                    &fit_free,
                    &opts.step_termination(lambda),
                )
            };
            iterations += fit.iterations;
            evaluations += fit.evaluations + 1;
            w = fit.weights.clone();
            if opts.polish {
                evaluations += polish(objective, &mut w, lambda);
            }
            let value = objective.value_and_gradient(&w, &mut grad);
            // Optimality for a feature at zero: |∂ℓ/∂wⱼ| ≤ λ.
            let violators: Vec<usize> = (0..n)
                .filter(|&j| screened[j] && grad[j].abs() > lambda * (1.0 + 1e-9))
                .collect();
            if violators.is_empty() {
                break Fit {
                    nll: if opts.polish { value } else { fit.nll },
                    ..fit
                };
            }
            readmitted += violators.len();
            for j in violators {
                screened[j] = false;
            }
        };
        // Same predictions (and gradient), a penalty no larger, half the distance functions.
        objective.merge_negated_twins(&mut w);
        let objective_value = fit.nll + lambda * w.iter().map(|v| v.abs()).sum::<f64>();
        let active = w.iter().filter(|v| **v != 0.0).count();
        let step = PathStep {
            step: k,
            lambda,
            active,
            l1_norm: w.iter().map(|v| v.abs()).sum(),
            objective: objective_value,
            nll: fit.nll,
            holdout_error: holdout(&w),
            iterations,
            evaluations,
            seconds: step_began.elapsed().as_secs_f64(),
            screened: screened.iter().filter(|s| **s).count(),
            readmitted,
            weights: nonzero(&w),
        };
        progress(&step);
        steps.push(step);
        previous_lambda = lambda;
        if walked_far_enough(&steps, live, opts) {
            break;
        }
    }
    finish(lambda_max, live, steps, began)
}

/// Newton's method for ∇ℓ(w) + λ sign(w) = 0 on the support of `w`, the signs held: each step
/// solves H δ = −r with the support's Hessian by forward differences of the gradient, and is
/// kept while it lowers the residual and changes no sign. Returns the evaluations spent.
fn polish(objective: &dyn Loss, w: &mut [f64], lambda: f64) -> usize {
    let n = w.len();
    let support: Vec<usize> = (0..n).filter(|&j| w[j] != 0.0).collect();
    let k = support.len();
    if k == 0 || k > 200 {
        return 0;
    }
    let mut grad = vec![0.0; n];
    let mut evaluations = 0;
    let residual = |g: &[f64], w: &[f64]| -> Vec<f64> {
        support
            .iter()
            .map(|&j| g[j] + lambda * w[j].signum())
            .collect()
    };
    let norm = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    objective.value_and_gradient(w, &mut grad);
    evaluations += 1;
    let mut r = residual(&grad, w);
    for _ in 0..8 {
        let mut hessian = vec![0.0; k * k];
        let mut probe = w.to_vec();
        let mut g = vec![0.0; n];
        for (c, &j) in support.iter().enumerate() {
            let h = 1e-6 * w[j].abs().max(1.0);
            probe[j] = w[j] + h;
            objective.value_and_gradient(&probe, &mut g);
            evaluations += 1;
            probe[j] = w[j];
            for (row, &i) in support.iter().enumerate() {
                hessian[row * k + c] = (g[i] - grad[i]) / h;
            }
        }
        for a in 0..k {
            for b in a + 1..k {
                let m = 0.5 * (hessian[a * k + b] + hessian[b * k + a]);
                hessian[a * k + b] = m;
                hessian[b * k + a] = m;
            }
        }
        let Some(step) = solve(
            &mut hessian,
            &mut r.iter().map(|v| -v).collect::<Vec<_>>(),
            k,
        ) else {
            break;
        };
        let mut next = w.to_vec();
        for (c, &j) in support.iter().enumerate() {
            next[j] = w[j] + step[c];
        }
        if support.iter().any(|&j| next[j].signum() != w[j].signum()) {
            break;
        }
        let mut next_grad = vec![0.0; n];
        objective.value_and_gradient(&next, &mut next_grad);
        evaluations += 1;
        let next_r = residual(&next_grad, &next);
        // A residual no smaller (or NaN) ends the polish.
        if norm(&next_r).partial_cmp(&norm(&r)) != Some(std::cmp::Ordering::Less) {
            break;
        }
        w.copy_from_slice(&next);
        grad = next_grad;
        r = next_r;
    }
    evaluations
}

/// Solves A x = b (A k × k, row-major; both overwritten) by Gaussian elimination with partial
/// pivoting; `None` if A is singular to working precision.
fn solve(a: &mut [f64], b: &mut [f64], k: usize) -> Option<Vec<f64>> {
    for col in 0..k {
        let pivot =
            (col..k).max_by(|&x, &y| a[x * k + col].abs().total_cmp(&a[y * k + col].abs()))?;
        if a[pivot * k + col].abs() < 1e-300 {
            return None;
        }
        if pivot != col {
            for c in 0..k {
                a.swap(pivot * k + c, col * k + c);
            }
            b.swap(pivot, col);
        }
        for row in col + 1..k {
            let f = a[row * k + col] / a[col * k + col];
            for c in col..k {
                a[row * k + c] -= f * a[col * k + c];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; k];
    for row in (0..k).rev() {
        let mut s = b[row];
        for c in row + 1..k {
            s -= a[row * k + c] * x[c];
        }
        x[row] = s / a[row * k + row];
    }
    Some(x)
}

/// One ℓ2 fit of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct L2Step {
    pub lambda: f64,
    pub objective: f64,
    pub nll: f64,
    pub holdout_error: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub seconds: f64,
    pub active: usize,
}

/// ℓ2 fits over the same λ values, largest first, each warm-started from the last: the
/// paper's comparison. Returns the steps and the weights of the best.
pub fn l2_grid(
    objective: &dyn Loss,
    holdout: &dyn Fn(&[f64]) -> f64,
    free: &[bool],
    lambdas: &[f64],
    termination: &Termination,
    progress: &mut dyn FnMut(&L2Step),
) -> (Vec<L2Step>, usize, Vec<f64>) {
    let n = objective.num_features();
    let mut w = vec![0.0; n];
    let mut steps = Vec::new();
    let mut best: Option<(usize, f64, Vec<f64>)> = None;
    for &lambda in lambdas {
        let fit = train::fit(
            objective,
            Regularizer::L2 { lambda },
            L1Optimizer::Pcg,
            &w,
            free,
            termination,
        );
        w = fit.weights;
        let step = L2Step {
            lambda,
            objective: fit.objective,
            nll: fit.nll,
            holdout_error: holdout(&w),
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            seconds: fit.seconds,
            active: w.iter().filter(|v| **v != 0.0).count(),
        };
        progress(&step);
        // Ties go to the larger λ (the smoother model): strictly better only.
        if best.as_ref().is_none_or(|b| step.holdout_error < b.1) {
            best = Some((steps.len(), step.holdout_error, w.clone()));
        }
        steps.push(step);
    }
    let (index, _, weights) = best.unwrap_or((0, f64::NAN, w));
    (steps, index, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steps(errors: &[f64]) -> Vec<PathStep> {
        errors
            .iter()
            .enumerate()
            .map(|(k, &e)| PathStep {
                step: k,
                lambda: 1.0,
                active: k,
                l1_norm: 0.0,
                objective: 0.0,
                nll: 0.0,
                holdout_error: e,
                iterations: 0,
                evaluations: 0,
                seconds: 0.0,
                screened: 0,
                readmitted: 0,
                weights: Vec::new(),
            })
            .collect()
    }

    #[test]
    fn patience_counts_from_the_first_step_that_betters_the_first_model() {
        let mut opts = PathOptions::new(100);
        opts.patience = Some(2);
        // The first model stays best for four steps: not yet overfitting, walk on.
        assert!(!walked_far_enough(
            &steps(&[0.6, 0.6, 0.7, 0.6, 0.6]),
            100,
            &opts
        ));
        // Two steps past a best at step 2: stop.
        assert!(walked_far_enough(
            &steps(&[0.6, 0.5, 0.3, 0.4, 0.35]),
            100,
            &opts
        ));
        assert!(!walked_far_enough(
            &steps(&[0.6, 0.5, 0.3, 0.4]),
            100,
            &opts
        ));
        // Enough features active stops whatever the errors.
        opts.patience = None;
        assert!(walked_far_enough(&steps(&[0.6; 97]), 100, &opts));
    }
}
