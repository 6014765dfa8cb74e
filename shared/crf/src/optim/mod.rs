//! The trainers' optimizers, written for this problem: L-BFGS (no regularization and ℓ2),
//! the paper's projected conjugate gradient on the split w = w⁺ − w⁻ (ℓ1), OWL-QN (ℓ1,
//! the method of CRFsuite and Wapiti), proximal quasi-Newton (ℓ1: the L-BFGS model and the
//! penalty minimized together), and proximal gradient for group-ℓ1. All stop by the same
//! [`Termination`] rules.

mod group;
mod lbfgs;
mod owlqn;
mod pcg;
mod proxqn;

use serde::{Deserialize, Serialize};

pub use group::{Groups, group_lasso, group_norm, group_optimality, shrink_group};
pub use lbfgs::lbfgs;
pub use owlqn::{Curvature, owlqn, owlqn_warm};
pub use pcg::projected_cg;
pub use proxqn::proximal_qn;

/// A smooth function and its gradient.
pub trait Smooth {
    fn dim(&self) -> usize;
    /// f(x), with ∇f(x) written to `grad`.
    fn eval(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
}

/// When an optimizer stops. Shared by all of them so their fits are comparable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Termination {
    pub max_iterations: usize,
    /// Stop when the optimality measure's largest entry is at most this: the gradient (smooth
    /// problems) or the minimum-norm subgradient of the ℓ1 objective.
    pub gradient_tolerance: f64,
    /// ... or when the objective fell by less than this fraction over `window` iterations.
    pub relative_decrease: f64,
    pub window: usize,
}

impl Termination {
    /// Defaults for an objective summed over `frames` frames: the gradient tolerance scales
    /// with the data (1e-6 per frame); the relative decrease is CRFsuite's, 1e-5 over 10
    /// iterations. Near-separable data (small λ, no regularization) has its optimum at
    /// infinity, and only the second rule ends those fits.
    pub fn for_frames(frames: usize) -> Self {
        Self {
            max_iterations: 5000,
            gradient_tolerance: 1e-6 * frames.max(1) as f64,
            relative_decrease: 1e-5,
            window: 10,
        }
    }

    /// Tight rules, for comparing optimizers at one λ.
    pub fn tight(frames: usize) -> Self {
        Self {
            max_iterations: 20_000,
            gradient_tolerance: 1e-8 * frames.max(1) as f64,
            relative_decrease: 1e-13,
            window: 10,
        }
    }

    fn check(&self, history: &[f64], optimality: f64, iterations: usize) -> Option<StopReason> {
        if optimality <= self.gradient_tolerance {
            return Some(StopReason::Gradient);
        }
        if history.len() > self.window {
            let now = history[history.len() - 1];
            let then = history[history.len() - 1 - self.window];
            if then - now <= self.relative_decrease * now.abs().max(1.0) {
                return Some(StopReason::Decrease);
            }
        }
        if iterations >= self.max_iterations {
            return Some(StopReason::MaxIterations);
        }
        None
    }
}

/// Why an optimizer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    Gradient,
    Decrease,
    MaxIterations,
    /// The line search found no decrease: the iterate is optimal to working precision.
    LineSearch,
}

/// What an optimizer returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub x: Vec<f64>,
    /// The full objective at `x` (smooth part plus any ℓ1 term).
    pub objective: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub stop: StopReason,
    /// The optimality measure at `x`.
    pub optimality: f64,
}

/// The minimum-norm subgradient of f + λ‖x‖₁ (zero exactly at an optimum), restricted to the
/// free coordinates.
pub fn pseudo_gradient(x: &[f64], grad: &[f64], lambda: f64, free: &[bool], out: &mut [f64]) {
    for i in 0..x.len() {
        out[i] = if !free[i] {
            0.0
        } else if x[i] > 0.0 {
            grad[i] + lambda
        } else if x[i] < 0.0 {
            grad[i] - lambda
        } else if grad[i] + lambda < 0.0 {
            grad[i] + lambda
        } else if grad[i] - lambda > 0.0 {
            grad[i] - lambda
        } else {
            0.0
        };
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The limited-memory BFGS history and its two-loop recursion.
#[derive(Debug, Clone)]
pub(crate) struct History {
    memory: usize,
    s: std::collections::VecDeque<Vec<f64>>,
    y: std::collections::VecDeque<Vec<f64>>,
    rho: std::collections::VecDeque<f64>,
    /// The initial inverse Hessian's shape, a diagonal (`None`: the identity), scaled by the
    /// newest pair as the identity is.
    scale: Option<Vec<f64>>,
}

impl History {
    pub(crate) fn new(memory: usize) -> Self {
        Self {
            memory,
            s: Default::default(),
            y: Default::default(),
            rho: Default::default(),
            scale: None,
        }
    }

    /// The initial inverse Hessian shaped as `scale` (one positive entry a coordinate).
    pub(crate) fn with_scale(mut self, scale: Vec<f64>) -> Self {
        self.scale = Some(scale);
        self
    }

    /// Adds a pair unless it would break positive definiteness.
    pub(crate) fn push(&mut self, s: Vec<f64>, y: Vec<f64>) {
        let sy = dot(&s, &y);
        if sy <= 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() || sy <= 0.0 {
            return;
        }
        if self.s.len() == self.memory {
            self.s.pop_front();
            self.y.pop_front();
            self.rho.pop_front();
        }
        self.s.push_back(s);
        self.y.push_back(y);
        self.rho.push_back(1.0 / sy);
    }

    pub(crate) fn clear(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
    }

    /// γ of the initial inverse Hessian γ·diag(scale): sᵀy / yᵀ diag(scale) y of the newest
    /// pair (Nocedal & Wright's eq. 7.20, shaped), 1 before any pair.
    pub(crate) fn initial_gamma(&self) -> f64 {
        let (Some(s), Some(y)) = (self.s.back(), self.y.back()) else {
            return 1.0;
        };
        let yhy: f64 = match &self.scale {
            Some(scale) => y.iter().zip(scale).map(|(v, c)| v * v * c).sum(),
            None => dot(y, y),
        };
        dot(s, y) / yhy
    }

    /// −H·g, with H the L-BFGS inverse-Hessian approximation.
    pub(crate) fn direction(&self, g: &[f64]) -> Vec<f64> {
        let mut q = g.to_vec();
        let k = self.s.len();
        let mut alpha = vec![0.0; k];
        for i in (0..k).rev() {
            alpha[i] = self.rho[i] * dot(&self.s[i], &q);
            for (qj, yj) in q.iter_mut().zip(&self.y[i]) {
                *qj -= alpha[i] * yj;
            }
        }
        let gamma = self.initial_gamma();
        match &self.scale {
            Some(scale) => {
                for (qj, c) in q.iter_mut().zip(scale) {
                    *qj *= gamma * c;
                }
            }
            None => {
                for qj in &mut q {
                    *qj *= gamma;
                }
            }
        }
        for i in 0..k {
            let beta = self.rho[i] * dot(&self.y[i], &q);
            for (qj, sj) in q.iter_mut().zip(&self.s[i]) {
                *qj += (alpha[i] - beta) * sj;
            }
        }
        for qj in &mut q {
            *qj = -*qj;
        }
        q
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.s.is_empty()
    }
}

#[cfg(test)]
pub(crate) mod test_problems {
    use super::Smooth;

    /// An ill-conditioned convex quadratic ½ Σ cᵢ(xᵢ − aᵢ)² plus a coupling term.
    pub struct Quadratic {
        pub c: Vec<f64>,
        pub a: Vec<f64>,
        pub evals: usize,
    }

    impl Smooth for Quadratic {
        fn dim(&self) -> usize {
            self.c.len()
        }
        fn eval(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
            self.evals += 1;
            let n = x.len();
            let mut f = 0.0;
            for i in 0..n {
                let d = x[i] - self.a[i];
                f += 0.5 * self.c[i] * d * d;
                g[i] = self.c[i] * d;
            }
            // Couple neighbours: ½ (x₀ − x₁)².
            let d = x[0] - x[1];
            f += 0.5 * d * d;
            g[0] += d;
            g[1] -= d;
            f
        }
    }

    /// ½ Σ cᵢ(xᵢ − aᵢ)² + λ‖x‖₁ on 30 coordinates with λ = 4, solved from zero by `solve`
    /// (the problem, the start, λ). The first two are coupled; from index 2 on the minimizer
    /// is soft thresholding, and each is checked against it to `tolerance`. Returns the
    /// outcome and those closed-form values, (index, value), for an optimizer's own checks.
    pub fn check_soft_thresholding(
        solve: impl FnOnce(&mut Quadratic, &[f64], f64) -> super::Outcome,
        tolerance: f64,
    ) -> (super::Outcome, Vec<(usize, f64)>) {
        let n = 30;
        let c: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let a: Vec<f64> = (0..n).map(|i| ((i as f64) * 1.7).sin() * 3.0).collect();
        let lambda = 4.0;
        let mut q = Quadratic {
            c: c.clone(),
            a: a.clone(),
            evals: 0,
        };
        let out = solve(&mut q, &vec![0.0; n], lambda);
        let want: Vec<(usize, f64)> = (2..n)
            .map(|i| (i, (a[i].abs() - lambda / c[i]).max(0.0) * a[i].signum()))
            .collect();
        for &(i, w) in &want {
            assert!(
                (out.x[i] - w).abs() < tolerance,
                "x[{i}] = {} want {w}",
                out.x[i]
            );
        }
        (out, want)
    }

    /// Rosenbrock's function in n dimensions (non-convex, classic).
    pub struct Rosenbrock;

    impl Smooth for Rosenbrock {
        fn dim(&self) -> usize {
            4
        }
        fn eval(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
            let mut f = 0.0;
            g.fill(0.0);
            for i in 0..x.len() - 1 {
                let a = x[i + 1] - x[i] * x[i];
                let b = 1.0 - x[i];
                f += 100.0 * a * a + b * b;
                g[i] += -400.0 * a * x[i] - 2.0 * b;
                g[i + 1] += 200.0 * a;
            }
            f
        }
    }
}
