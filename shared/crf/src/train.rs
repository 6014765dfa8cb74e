//! Training: no regularization and ℓ2 (eq. 5) by L-BFGS; ℓ1 (eqs. 6–8) by the paper's
//! projected conjugate gradient or by OWL-QN. All penalize every feature, intercept and
//! transitions included, as the paper does.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::objective::Objective;
pub use crate::objective::merge_negated_twins;
use crate::optim::{self, Outcome, Smooth, StopReason, Termination};

/// The penalty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Regularizer {
    None,
    /// λ‖w‖² (the paper's eq. 5: λ wᵀw, not λ/2).
    L2 {
        lambda: f64,
    },
    /// λ‖w‖₁.
    L1 {
        lambda: f64,
    },
}

impl Regularizer {
    pub fn name(self) -> &'static str {
        match self {
            Regularizer::None => "none",
            Regularizer::L2 { .. } => "l2",
            Regularizer::L1 { .. } => "l1",
        }
    }

    pub fn lambda(self) -> f64 {
        match self {
            Regularizer::None => 0.0,
            Regularizer::L2 { lambda } | Regularizer::L1 { lambda } => lambda,
        }
    }

    /// The penalty's value at `w`.
    pub fn penalty(self, w: &[f64]) -> f64 {
        match self {
            Regularizer::None => 0.0,
            Regularizer::L2 { lambda } => lambda * w.iter().map(|v| v * v).sum::<f64>(),
            Regularizer::L1 { lambda } => lambda * w.iter().map(|v| v.abs()).sum::<f64>(),
        }
    }
}

/// The ℓ1 optimizers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum L1Optimizer {
    /// The paper's: projected conjugate gradient on w = w⁺ − w⁻.
    Pcg,
    /// Orthant-wise L-BFGS.
    Owlqn,
    /// Proximal quasi-Newton: each step minimizes the L-BFGS model plus the ℓ1 term by
    /// coordinate descent (fewer evaluations than OWL-QN where many weights sit near zero).
    ProxQn,
}

impl L1Optimizer {
    pub const ALL: [L1Optimizer; 3] = [L1Optimizer::Pcg, L1Optimizer::Owlqn, L1Optimizer::ProxQn];

    pub fn name(self) -> &'static str {
        match self {
            L1Optimizer::Pcg => "pcg",
            L1Optimizer::Owlqn => "owlqn",
            L1Optimizer::ProxQn => "proxqn",
        }
    }
}

impl std::str::FromStr for L1Optimizer {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        L1Optimizer::ALL
            .into_iter()
            .find(|o| o.name() == s)
            .ok_or_else(|| format!("expected pcg, owlqn or proxqn, found {s:?}"))
    }
}

/// L-BFGS and OWL-QN memory (CRFsuite uses 6).
pub const MEMORY: usize = 10;

/// What a fit returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub weights: Vec<f64>,
    /// Negative log-likelihood at the weights (no penalty).
    pub nll: f64,
    /// The penalized objective.
    pub objective: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub stop: StopReason,
    /// The optimizer's optimality measure at the end.
    pub optimality: f64,
    pub seconds: f64,
    pub optimizer: &'static str,
}

/// A negative log-likelihood over a training set and its gradient: the paper's parametrization
/// ([`Objective`]) or the agent model's ([`crate::agent::AgentObjective`]). Every trainer and
/// penalty below takes either.
pub trait Loss: Sync {
    fn num_features(&self) -> usize;
    /// The loss at `w`, with its gradient written to `grad`.
    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64;
}

impl Loss for Objective<'_> {
    fn num_features(&self) -> usize {
        Objective::num_features(self)
    }
    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        Objective::value_and_gradient(self, w, grad)
    }
}

/// The negative log-likelihood, plus λ‖w‖² for ℓ2.
struct Penalized<'a> {
    objective: &'a dyn Loss,
    l2: f64,
}

impl Smooth for Penalized<'_> {
    fn dim(&self) -> usize {
        self.objective.num_features()
    }
    fn eval(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let mut f = self.objective.value_and_gradient(x, grad);
        if self.l2 > 0.0 {
            for (g, w) in grad.iter_mut().zip(x) {
                *g += 2.0 * self.l2 * w;
                f += self.l2 * w * w;
            }
        }
        f
    }
}

/// Fits `objective` under `regularizer` from `start`, moving only `free` features (the others
/// keep their start value: dead functions, and features the strong rule screened out).
pub fn fit(
    objective: &dyn Loss,
    regularizer: Regularizer,
    l1_optimizer: L1Optimizer,
    start: &[f64],
    free: &[bool],
    termination: &Termination,
) -> Fit {
    let began = Instant::now();
    let l2 = match regularizer {
        Regularizer::L2 { lambda } => lambda,
        _ => 0.0,
    };
    let mut smooth = Penalized { objective, l2 };
    let (outcome, optimizer): (Outcome, &'static str) = match regularizer {
        Regularizer::None | Regularizer::L2 { .. } => (
            optim::lbfgs(&mut smooth, start, free, MEMORY, termination),
            "lbfgs",
        ),
        Regularizer::L1 { lambda } => match l1_optimizer {
            L1Optimizer::Pcg => (
                optim::projected_cg(&mut smooth, start, lambda, free, termination),
                "pcg",
            ),
            L1Optimizer::Owlqn => (
                optim::owlqn(&mut smooth, start, lambda, free, MEMORY, termination),
                "owlqn",
            ),
            L1Optimizer::ProxQn => (
                optim::proximal_qn(
                    &mut smooth,
                    start,
                    lambda,
                    free,
                    &mut optim::Curvature::new(MEMORY),
                    termination,
                ),
                "proxqn",
            ),
        },
    };
    let nll = outcome.objective - regularizer.penalty(&outcome.x);
    Fit {
        nll,
        objective: outcome.objective,
        iterations: outcome.iterations,
        evaluations: outcome.evaluations,
        stop: outcome.stop,
        optimality: outcome.optimality,
        seconds: began.elapsed().as_secs_f64(),
        optimizer,
        weights: outcome.x,
    }
}

/// An ℓ1 fit by OWL-QN or proximal quasi-Newton from `start`, starting from (and leaving in)
/// `curvature`: a path's warm start of the quasi-Newton's memory as well as of the weights.
/// The paper's projected conjugate gradient keeps no curvature and leaves it as it is.
pub fn fit_l1_warm(
    objective: &dyn Loss,
    lambda: f64,
    optimizer: L1Optimizer,
    start: &[f64],
    free: &[bool],
    termination: &Termination,
    curvature: &mut optim::Curvature,
) -> Fit {
    let began = Instant::now();
    let mut smooth = Penalized { objective, l2: 0.0 };
    let outcome = match optimizer {
        L1Optimizer::Owlqn => {
            optim::owlqn_warm(&mut smooth, start, lambda, free, curvature, termination)
        }
        L1Optimizer::ProxQn => {
            optim::proximal_qn(&mut smooth, start, lambda, free, curvature, termination)
        }
        L1Optimizer::Pcg => optim::projected_cg(&mut smooth, start, lambda, free, termination),
    };
    let regularizer = Regularizer::L1 { lambda };
    Fit {
        nll: outcome.objective - regularizer.penalty(&outcome.x),
        objective: outcome.objective,
        iterations: outcome.iterations,
        evaluations: outcome.evaluations,
        stop: outcome.stop,
        optimality: outcome.optimality,
        seconds: began.elapsed().as_secs_f64(),
        optimizer: optimizer.name(),
        weights: outcome.x,
    }
}

/// Fits `objective` + λ Σ_g w_g ‖w_g‖₂ (group-ℓ1) from `start` by proximal gradient, moving
/// only `free` features.
pub fn fit_group(
    objective: &dyn Loss,
    lambda: f64,
    groups: &optim::Groups,
    start: &[f64],
    free: &[bool],
    termination: &Termination,
) -> Fit {
    let began = Instant::now();
    let mut smooth = Penalized { objective, l2: 0.0 };
    let outcome = optim::group_lasso(&mut smooth, start, lambda, groups, free, termination);
    Fit {
        nll: outcome.objective - lambda * groups.norm(&outcome.x),
        objective: outcome.objective,
        iterations: outcome.iterations,
        evaluations: outcome.evaluations,
        stop: outcome.stop,
        optimality: outcome.optimality,
        seconds: began.elapsed().as_secs_f64(),
        optimizer: "proximal_bb",
        weights: outcome.x,
    }
}

/// The largest |∂ℓ/∂wⱼ| at w = 0 over the free features: the smallest λ at which the empty
/// model is the ℓ1 optimum.
pub fn lambda_max(objective: &dyn Loss, free: &[bool]) -> f64 {
    let w = vec![0.0; objective.num_features()];
    let mut g = vec![0.0; w.len()];
    objective.value_and_gradient(&w, &mut g);
    g.iter()
        .zip(free)
        .filter(|(_, f)| **f)
        .fold(0.0, |m, (v, _)| m.max(v.abs()))
}
