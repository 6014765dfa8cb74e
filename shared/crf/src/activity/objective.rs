//! The activity model's two losses: the classes' chains (−log-likelihood, joint or the
//! filter's, summed over every agent's sequences) and the targets' choice (−log-likelihood of
//! the true target among the others and none). Both are [`PathLoss`]es whose fits skip the
//! quantities whose weights are all zero and untouched.

use rayon::prelude::*;

use seeker_frames::LABEL_UNKNOWN;

use super::{ActivityData, ActivityLayout};
use crate::chain::{self, FilterLikelihood, ForwardBackward};
use crate::objective::Likelihood;
use crate::path::PathLoss;
use crate::train::Loss;

/// −log-likelihood of every agent's chain of classes.
#[derive(Clone)]
pub struct ActivityObjective<'a> {
    pub data: &'a ActivityData,
    pub likelihood: Likelihood,
    pub layout: ActivityLayout,
    touched: Option<Vec<bool>>,
}

#[derive(Default)]
struct Scratch {
    unary: Vec<f64>,
    pair: Vec<f64>,
    fb: ForwardBackward,
    filter: FilterLikelihood,
    marginal: Vec<f64>,
    pair_marginal: Vec<f64>,
    du: Vec<f64>,
    histogram: Vec<f64>,
    transitions: Vec<f64>,
    nll: f64,
}

impl Scratch {
    fn new(histogram: usize, classes: usize) -> Self {
        Self {
            histogram: vec![0.0; histogram],
            transitions: vec![0.0; classes * classes],
            du: vec![0.0; classes],
            marginal: vec![0.0; classes],
            pair_marginal: vec![0.0; classes * classes],
            ..Default::default()
        }
    }

    fn merge(mut self, other: Scratch) -> Scratch {
        for (a, b) in self.histogram.iter_mut().zip(&other.histogram) {
            *a += b;
        }
        for (a, b) in self.transitions.iter_mut().zip(&other.transitions) {
            *a += b;
        }
        self.nll += other.nll;
        self
    }
}

impl<'a> ActivityObjective<'a> {
    pub fn new(data: &'a ActivityData, likelihood: Likelihood) -> Self {
        Self {
            data,
            likelihood,
            layout: ActivityLayout::new(&data.space, &data.relational),
            touched: None,
        }
    }

    fn sequence(
        &self,
        prefix: &[f64],
        active: &[usize],
        transitions: &[f64],
        seq: std::ops::Range<usize>,
        s: &mut Scratch,
    ) {
        let k = self.layout.classes;
        let n = seq.len();
        let table = &self.data.table;
        let ladders = &self.layout.ladders;
        s.unary.clear();
        s.unary.resize(n * k, 0.0);
        for (t, r) in seq.clone().enumerate() {
            ladders.add(
                prefix,
                table.row(r),
                active,
                &mut s.unary[t * k..(t + 1) * k],
            );
        }
        s.pair.clear();
        for _ in 0..n {
            s.pair.extend_from_slice(transitions);
        }
        let y = &self.data.labels[seq.clone()];
        debug_assert!(y.iter().all(|&c| c != LABEL_UNKNOWN));
        match self.likelihood {
            Likelihood::Joint => {
                s.fb.run(k, &s.unary, &s.pair);
                s.nll += s.fb.log_z - chain::score(k, &s.unary, &s.pair, y);
                for (t, r) in seq.enumerate() {
                    s.fb.marginal(t, &mut s.marginal);
                    for c in 0..k {
                        s.du[c] = s.marginal[c] - f64::from(u8::from(usize::from(y[t]) == c));
                    }
                    ladders.accumulate(table.row(r), active, &s.du, &mut s.histogram);
                    if t > 0 {
                        s.fb.pair_marginal(t, &mut s.pair_marginal);
                        for (x, (g, p)) in
                            s.transitions.iter_mut().zip(&s.pair_marginal).enumerate()
                        {
                            let observed =
                                usize::from(y[t - 1]) == x / k && usize::from(y[t]) == x % k;
                            *g += p - f64::from(u8::from(observed));
                        }
                    }
                }
            }
            Likelihood::Filter => {
                s.filter.run(k, &s.unary, &s.pair, y);
                s.nll += s.filter.nll;
                for (t, r) in seq.enumerate() {
                    ladders.accumulate(
                        table.row(r),
                        active,
                        &s.filter.unary_gradient[t * k..(t + 1) * k],
                        &mut s.histogram,
                    );
                    if t > 0 {
                        for (g, p) in s
                            .transitions
                            .iter_mut()
                            .zip(&s.filter.pair_gradient[t * k * k..(t + 1) * k * k])
                        {
                            *g += p;
                        }
                    }
                }
            }
        }
    }
}

impl Loss for ActivityObjective<'_> {
    fn num_features(&self) -> usize {
        self.layout.len()
    }

    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        let ladders = &self.layout.ladders;
        // The whole loss's gradient is over every quantity; a fit's view, over those it touches
        // or has moved.
        let active = match &self.touched {
            None => ladders.all(),
            Some(t) => ladders.active(w, Some(t)),
        };
        let mut prefix = Vec::new();
        ladders.prefix(w, &active, &mut prefix);
        let k = self.layout.classes;
        let transitions: Vec<f64> = (0..k * k)
            .map(|x| w[self.layout.transition(x / k, x % k)])
            .collect();
        let total = self
            .data
            .sequences
            .par_iter()
            .fold(
                || Scratch::new(ladders.histogram_len(), k),
                |mut s, seq| {
                    self.sequence(&prefix, &active, &transitions, seq.clone(), &mut s);
                    s
                },
            )
            .reduce(|| Scratch::new(ladders.histogram_len(), k), Scratch::merge);
        grad.fill(0.0);
        ladders.gradient(&total.histogram, &active, grad);
        for x in 0..k * k {
            grad[self.layout.transition(x / k, x % k)] = total.transitions[x];
        }
        total.nll
    }
}

impl PathLoss for ActivityObjective<'_> {
    fn fit_view(&self, touched: Vec<bool>) -> Box<dyn Loss + '_> {
        let mut view = self.clone();
        view.touched = Some(touched);
        Box::new(view)
    }
}

/// −log-likelihood of each relation item's true target (or none) among its others.
#[derive(Clone)]
pub struct TargetObjective<'a> {
    pub data: &'a ActivityData,
    pub layout: ActivityLayout,
    touched: Option<Vec<bool>>,
}

impl<'a> TargetObjective<'a> {
    pub fn new(data: &'a ActivityData) -> Self {
        Self {
            data,
            layout: ActivityLayout::new(&data.space, &data.relational),
            touched: None,
        }
    }

    /// Per relation item trained on: whether `v` names its true target.
    pub fn right(&self, v: &[f64]) -> Vec<bool> {
        let targets = &self.layout.targets;
        let active = targets.active(v, None);
        let mut prefix = Vec::new();
        targets.prefix(v, &active, &mut prefix);
        let table = &self.data.table;
        (0..self.data.item_class.len())
            .filter(|&i| self.data.item_class[i] != u8::MAX)
            .map(|i| {
                let r = usize::from(self.data.item_class[i]);
                let item = &table.items[i];
                let mut best = (v[r * targets.stride + targets.stride - 1], None);
                for k in item.others.clone() {
                    let s = targets.score(&prefix, table.pair_row(k), &active, r);
                    if s > best.0 {
                        best = (s, Some(k - item.others.start));
                    }
                }
                best.1 == self.data.item_target[i]
            })
            .collect()
    }
}

impl Loss for TargetObjective<'_> {
    fn num_features(&self) -> usize {
        self.layout.target_len()
    }

    fn value_and_gradient(&self, v: &[f64], grad: &mut [f64]) -> f64 {
        let targets = &self.layout.targets;
        let groups = self.layout.relational.iter().filter(|r| **r).count();
        let active = match &self.touched {
            None => targets.all(),
            Some(t) => targets.active(v, Some(t)),
        };
        let mut prefix = Vec::new();
        targets.prefix(v, &active, &mut prefix);
        let table = &self.data.table;
        let stride = targets.stride;
        let empty = || (vec![0.0; targets.histogram_len()], vec![0.0; groups], 0.0);
        let (histogram, none, nll) = (0..self.data.item_class.len())
            .into_par_iter()
            .filter(|&i| self.data.item_class[i] != u8::MAX)
            .fold(empty, |(mut h, mut none, mut nll), i| {
                let r = usize::from(self.data.item_class[i]);
                let item = &table.items[i];
                let scores: Vec<f64> = std::iter::once(v[r * stride + stride - 1])
                    .chain(
                        item.others
                            .clone()
                            .map(|k| targets.score(&prefix, table.pair_row(k), &active, r)),
                    )
                    .collect();
                let z = chain::log_sum_exp(&scores);
                // Place 0 is none; place k + 1 the item's k-th other.
                let truth = self.data.item_target[i].map_or(0, |k| k + 1);
                nll += z - scores[truth];
                let mut d = vec![0.0; groups];
                for (place, s) in scores.iter().enumerate() {
                    let p = (s - z).exp() - f64::from(u8::from(place == truth));
                    if place == 0 {
                        none[r] += p;
                    } else {
                        d[r] = p;
                        let k = item.others.start + place - 1;
                        targets.accumulate(table.pair_row(k), &active, &d, &mut h);
                    }
                }
                (h, none, nll)
            })
            .reduce(empty, |(mut h, mut n, a), (h2, n2, b)| {
                for (x, y) in h.iter_mut().zip(&h2) {
                    *x += y;
                }
                for (x, y) in n.iter_mut().zip(&n2) {
                    *x += y;
                }
                (h, n, a + b)
            });
        grad.fill(0.0);
        targets.gradient(&histogram, &active, grad);
        for (r, g) in none.iter().enumerate() {
            grad[r * stride + stride - 1] = *g;
        }
        nll
    }
}

impl PathLoss for TargetObjective<'_> {
    fn fit_view(&self, touched: Vec<bool>) -> Box<dyn Loss + '_> {
        let mut view = self.clone();
        view.touched = Some(touched);
        Box::new(view)
    }
}
