//! What a path walks on: a loss that knows its zero-weight gradient bound, and its cost-weighted
//! form.

use super::*;

/// A loss a path walks: the paper's [`Objective`] or the agent model's over a generated space
/// ([`crate::space::SpaceObjective`]).
pub trait PathLoss: Loss {
    /// The loss as a fit sees it that moves only some features: `touched` marks those it moves
    /// and those at a nonzero weight, and every other weight is 0 throughout. The view gives
    /// the same value, and the same gradient on `touched` (what the optimizer reads). A loss
    /// that can skip the rest says so here: the strong rule's screened features then cost
    /// nothing in the fit.
    fn fit_view(&self, touched: Vec<bool>) -> Box<dyn Loss + '_>;

    /// Moves weights onto features that say the same at a lower penalty (the paper's negated
    /// distance twins); the likelihood and its gradient are unchanged.
    fn merge_negated_twins(&self, _w: &mut [f64]) {}

    /// Pairs (above, at_most) of exactly negated features.
    fn negated_pairs(&self) -> &[(usize, usize)] {
        &[]
    }

    fn value(&self, w: &[f64]) -> f64 {
        let mut g = vec![0.0; self.num_features()];
        self.value_and_gradient(w, &mut g)
    }

    /// The shape of the loss's inverse curvature along each feature, where the loss knows it:
    /// a warm-started quasi-Newton starts from it.
    fn curvature_scale(&self) -> Option<Vec<f64>> {
        None
    }
}

impl PathLoss for Objective<'_> {
    fn fit_view(&self, _touched: Vec<bool>) -> Box<dyn Loss + '_> {
        Box::new(Whole(self))
    }

    fn merge_negated_twins(&self, w: &mut [f64]) {
        Objective::merge_negated_twins(self, w);
    }

    fn negated_pairs(&self) -> &[(usize, usize)] {
        Objective::negated_pairs(self)
    }

    fn value(&self, w: &[f64]) -> f64 {
        Objective::value(self, w)
    }
}

/// A loss whose ℓ1 penalty weighs each feature by its own cost: λ Σ cⱼ |wⱼ|, walked as the
/// plain ℓ1 path in the variables vⱼ = cⱼ wⱼ (the loss at w = v / c, its gradient ∂ℓ/∂wⱼ / cⱼ).
/// λ_max, the strong rule and the optimality check then hold for the weighted penalty, and
/// OWL-QN solves it as it solves ℓ1. Steps' weights are in v: [`CostWeighted::weights`]
/// turns them back.
pub struct CostWeighted<'a, L: PathLoss> {
    inner: &'a L,
    /// cⱼ, each > 0.
    costs: Vec<f64>,
}

impl<'a, L: PathLoss> CostWeighted<'a, L> {
    /// `costs[j]` weighs feature j's penalty; each must be finite and positive.
    pub fn new(inner: &'a L, costs: Vec<f64>) -> Self {
        assert_eq!(costs.len(), inner.num_features(), "a cost per feature");
        assert!(
            costs.iter().all(|c| c.is_finite() && *c > 0.0),
            "costs are positive"
        );
        Self { inner, costs }
    }

    /// w = v / c: the model's weights of the walked variables.
    pub fn weights(&self, v: &[f64]) -> Vec<f64> {
        divided(v, &self.costs)
    }

    /// A path walked in v, its steps' weights turned to w (each step's `l1_norm` stays the
    /// weighted one, Σ cⱼ |wⱼ|: the penalty λ multiplies).
    pub fn unscale(&self, mut path: Path) -> Path {
        for step in &mut path.steps {
            for (j, v) in &mut step.weights {
                *v /= self.costs[*j];
            }
        }
        path
    }
}

/// vⱼ / cⱼ.
pub(super) fn divided(v: &[f64], costs: &[f64]) -> Vec<f64> {
    v.iter().zip(costs).map(|(v, c)| v / c).collect()
}

/// A loss read in scaled variables: ℓ(v / c), ∂/∂vⱼ = ∂ℓ/∂wⱼ / cⱼ.
pub(super) struct Scaled<'a> {
    inner: Box<dyn Loss + 'a>,
    costs: &'a [f64],
}

impl Loss for Scaled<'_> {
    fn num_features(&self) -> usize {
        self.inner.num_features()
    }
    fn value_and_gradient(&self, v: &[f64], grad: &mut [f64]) -> f64 {
        let value = self.inner.value_and_gradient(&divided(v, self.costs), grad);
        for (g, c) in grad.iter_mut().zip(self.costs) {
            *g /= c;
        }
        value
    }
}

impl<L: PathLoss> Loss for CostWeighted<'_, L> {
    fn num_features(&self) -> usize {
        self.inner.num_features()
    }
    fn value_and_gradient(&self, v: &[f64], grad: &mut [f64]) -> f64 {
        Scaled {
            inner: Box::new(Whole(self.inner)),
            costs: &self.costs,
        }
        .value_and_gradient(v, grad)
    }
}

impl<L: PathLoss> PathLoss for CostWeighted<'_, L> {
    fn fit_view(&self, touched: Vec<bool>) -> Box<dyn Loss + '_> {
        Box::new(Scaled {
            inner: self.inner.fit_view(touched),
            costs: &self.costs,
        })
    }

    fn merge_negated_twins(&self, v: &mut [f64]) {
        let mut w = self.weights(v);
        self.inner.merge_negated_twins(&mut w);
        for ((v, w), c) in v.iter_mut().zip(&w).zip(&self.costs) {
            *v = w * c;
        }
    }

    fn negated_pairs(&self) -> &[(usize, usize)] {
        self.inner.negated_pairs()
    }

    fn value(&self, v: &[f64]) -> f64 {
        self.inner.value(&self.weights(v))
    }

    /// The curvature along vⱼ is that along wⱼ over cⱼ²: its inverse scales by cⱼ².
    fn curvature_scale(&self) -> Option<Vec<f64>> {
        self.inner
            .curvature_scale()
            .map(|d| d.iter().zip(&self.costs).map(|(d, c)| d * c * c).collect())
    }
}

/// A loss seen whole.
pub(super) struct Whole<'a, L: Loss>(&'a L);

impl<L: Loss> Loss for Whole<'_, L> {
    fn num_features(&self) -> usize {
        self.0.num_features()
    }
    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        self.0.value_and_gradient(w, grad)
    }
}
