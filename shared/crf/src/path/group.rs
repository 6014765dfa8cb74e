//! The group-ℓ1 path: one group per observation function, so a zero group is a function not
//! computed.

use super::*;

/// One group per observation function: every label-conditioned weight of it, so a group at
/// zero is a function the feature server need not compute. Functions with no free feature
/// (dead on the training data) have no group.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionGroups {
    /// The observation function of each group.
    pub obs: Vec<usize>,
    /// Its free feature ids.
    pub members: Vec<Vec<usize>>,
}

impl FunctionGroups {
    pub fn new(space: &FeatureSpace, free: &[bool]) -> Self {
        let mut obs = Vec::new();
        let mut members = Vec::new();
        for (i, o) in space.observations().iter().enumerate() {
            let m: Vec<usize> = (o.first_feature..o.first_feature + o.conditioning.features())
                .filter(|&j| free[j])
                .collect();
            if !m.is_empty() {
                obs.push(i);
                members.push(m);
            }
        }
        Self { obs, members }
    }

    /// Which observation functions (by index into `obs`) have a non-zero weight.
    pub fn active(&self, w: &[f64]) -> Vec<bool> {
        self.members
            .iter()
            .map(|m| m.iter().any(|&j| w[j] != 0.0))
            .collect()
    }
}

/// Walks the group-ℓ1 path: λ from the smallest with every penalized group at zero down by
/// `opts.ratio`, each fit warm-started from the last, the hold-out error at each step.
/// `weights` gives each group's penalty weight given which groups the previous step left
/// active (fixed weights ignore it; cost weights charge a shared part to the functions that
/// use it). A group of weight 0 is not penalized: it is fitted from the first step on.
pub fn group_path(
    objective: &impl PathLoss,
    holdout: &dyn Fn(&[f64]) -> f64,
    free: &[bool],
    groups: &FunctionGroups,
    weights: &dyn Fn(&[bool]) -> Vec<f64>,
    opts: &PathOptions,
    progress: &mut dyn FnMut(&PathStep),
) -> Path {
    let began = Instant::now();
    let n = objective.num_features();
    let live = free.iter().filter(|f| **f).count();
    let mut w = vec![0.0; n];
    let mut grad = vec![0.0; n];
    let first = weights(&vec![false; groups.members.len()]);
    // The empty model: the unpenalized groups (and any free feature in no group) fitted alone.
    let mut penalized = vec![false; n];
    for (m, &wt) in groups.members.iter().zip(&first) {
        for &j in m {
            penalized[j] = wt > 0.0;
        }
    }
    let unpenalized: Vec<bool> = (0..n).map(|j| free[j] && !penalized[j]).collect();
    if unpenalized.iter().any(|u| *u) {
        let fit = train::fit(
            objective,
            Regularizer::None,
            L1Optimizer::Pcg,
            &w,
            &unpenalized,
            &opts.termination,
        );
        w = fit.weights;
    }
    objective.value_and_gradient(&w, &mut grad);
    let lambda_max = groups
        .members
        .iter()
        .zip(&first)
        .filter(|(_, wt)| **wt > 0.0)
        .map(|(m, wt)| crate::optim::group_norm(&grad, m) / wt)
        .fold(0.0, f64::max);
    let group_of: Vec<Option<usize>> = {
        let mut g = vec![None; n];
        for (k, m) in groups.members.iter().enumerate() {
            for &j in m {
                g[j] = Some(k);
            }
        }
        g
    };
    let mut steps: Vec<PathStep> = Vec::new();
    for k in 0..opts.max_steps {
        let step_began = Instant::now();
        let lambda = lambda_max * opts.ratio.powi(k as i32);
        let step_weights = if k == 0 {
            first.clone()
        } else {
            weights(&groups.active(&w))
        };
        let problem = Groups {
            members: groups.members.clone(),
            weights: step_weights.clone(),
        };
        let fit = train::fit_group(objective, lambda, &problem, &w, free, &opts.termination);
        w = fit.weights;
        // A (d > k) group's weights move onto its (d ≤ k) twin when that costs no more
        // penalty (weight no larger): the same predictions, one function fewer.
        let mut merged = w.clone();
        let mut changed = false;
        for &(above, at_most) in objective.negated_pairs() {
            if let (Some(ga), Some(gb)) = (group_of[above], group_of[at_most])
                && step_weights[gb] <= step_weights[ga]
                && merged[above] != 0.0
            {
                merged[at_most] -= merged[above];
                merged[above] = 0.0;
                changed = true;
            }
        }
        if changed && problem.norm(&merged) <= problem.norm(&w) * (1.0 + 1e-12) {
            w = merged;
        }
        let nll = objective.value(&w);
        let active = w.iter().filter(|v| **v != 0.0).count();
        let step = PathStep {
            step: k,
            lambda,
            active,
            l1_norm: w.iter().map(|v| v.abs()).sum(),
            objective: nll + lambda * problem.norm(&w),
            nll,
            holdout_error: holdout(&w),
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            seconds: step_began.elapsed().as_secs_f64(),
            screened: 0,
            readmitted: 0,
            weights: nonzero(&w),
        };
        progress(&step);
        steps.push(step);
        if walked_far_enough(&steps, live, opts) {
            break;
        }
    }
    finish(lambda_max, live, steps, began)
}
