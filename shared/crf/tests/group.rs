//! Group-ℓ1 on real CRF objectives: the group optimality conditions at its solutions, plain
//! ℓ1 when every group is one weight, and the group path's shape.

use seeker_crf::optim::{Groups, Termination, group_optimality};
use seeker_crf::path::{FunctionGroups, PathOptions, group_path};
use seeker_crf::{L1Optimizer, Likelihood, Objective, Regularizer, fit, fit_group};
use seeker_features::{FeatureSpace, Layout, ObservationTable, Standardization};
use seeker_frontend::{SourceConfig, SourceKind, dataset};

struct Data {
    space: FeatureSpace,
    table: ObservationTable,
    std: Standardization,
}

fn data(layout: Layout, seed: u64, frames: u64) -> Data {
    let space = FeatureSpace::new(layout);
    let (frames, _) =
        dataset::generate(&SourceConfig::new(SourceKind::Vision), seed, frames).unwrap();
    let table = ObservationTable::new(&space, &frames).unwrap();
    let std = Standardization::from_table(&space, &table);
    Data { space, table, std }
}

fn lambda_max(objective: &Objective, groups: &Groups) -> f64 {
    let w = vec![0.0; objective.num_features()];
    let mut g = vec![0.0; w.len()];
    objective.value_and_gradient(&w, &mut g);
    groups
        .members
        .iter()
        .zip(&groups.weights)
        .map(|(m, wt)| seeker_crf::optim::group_norm(&g, m) / wt)
        .fold(0.0, f64::max)
}

#[test]
fn group_l1_solutions_meet_the_group_optimality_conditions_for_both_likelihoods() {
    let d = data(Layout::Extended, 31, 4000);
    let free = d.std.live_features(&d.space);
    let fg = FunctionGroups::new(&d.space, &free);
    // Weights that differ from group to group, as cost weights do.
    let groups = Groups {
        members: fg.members.clone(),
        weights: (0..fg.members.len())
            .map(|g| 1.0 + (g % 7) as f64 * 0.5)
            .collect(),
    };
    for likelihood in Likelihood::ALL {
        let objective =
            Objective::new(&d.space, &d.table, &d.std, 1000).with_likelihood(likelihood);
        let lambda = 0.05 * lambda_max(&objective, &groups);
        let zero = vec![0.0; objective.num_features()];
        let f = fit_group(
            &objective,
            lambda,
            &groups,
            &zero,
            &free,
            &Termination::tight(4000),
        );
        let mut grad = vec![0.0; zero.len()];
        objective.value_and_gradient(&f.weights, &mut grad);
        let optimality = group_optimality(&f.weights, &grad, lambda, &groups, &free);
        let active = groups.active(&f.weights);
        let on = active.iter().filter(|a| **a).count();
        println!(
            "{likelihood}: {on} of {} groups active, optimality {optimality:.2e} (λ {lambda:.3}), {} iterations",
            active.len(),
            f.iterations
        );
        assert!(
            optimality <= 1e-3 * lambda,
            "{likelihood}: optimality {optimality} at λ {lambda}"
        );
        assert!(on > 3 && on < active.len() / 2, "{on} groups active");
        // A group is all zero or has no zero it could not explain: whole functions drop.
        for (m, a) in groups.members.iter().zip(&active) {
            if !a {
                assert!(m.iter().all(|&j| f.weights[j] == 0.0));
            }
        }
    }
}

#[test]
fn singleton_groups_of_weight_one_give_the_plain_l1_optimum() {
    let d = data(Layout::Full, 32, 4000);
    let free = d.std.live_features(&d.space);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let groups = Groups {
        members: (0..objective.num_features())
            .filter(|&j| free[j])
            .map(|j| vec![j])
            .collect(),
        weights: vec![1.0; free.iter().filter(|f| **f).count()],
    };
    let lambda = 0.1 * seeker_crf::lambda_max(&objective, &free);
    let zero = vec![0.0; objective.num_features()];
    let stop = Termination::tight(4000);
    let group = fit_group(&objective, lambda, &groups, &zero, &free, &stop);
    let l1 = fit(
        &objective,
        Regularizer::L1 { lambda },
        L1Optimizer::Owlqn,
        &zero,
        &free,
        &stop,
    );
    let rel = (group.objective - l1.objective).abs() / l1.objective;
    assert!(
        rel < 1e-6,
        "group {} against ℓ1 {}",
        group.objective,
        l1.objective
    );
    let max_diff = group
        .weights
        .iter()
        .zip(&l1.weights)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(max_diff < 1e-2, "weights differ by up to {max_diff}");
}

#[test]
fn the_group_path_starts_empty_and_drops_whole_functions() {
    let d = data(Layout::Extended, 33, 4000);
    let free = d.std.live_features(&d.space);
    let fg = FunctionGroups::new(&d.space, &free);
    let objective = Objective::new(&d.space, &d.table, &d.std, 1000);
    let sizes: Vec<f64> = fg.members.iter().map(|m| (m.len() as f64).sqrt()).collect();
    let mut opts = PathOptions::new(4000);
    opts.max_steps = 12;
    opts.ratio = 0.7;
    let mut seen = 0;
    let path = group_path(
        &objective,
        &|_| 0.5,
        &free,
        &fg,
        &|_| sizes.clone(),
        &opts,
        &mut |_| seen += 1,
    );
    assert_eq!(seen, path.steps.len());
    assert_eq!(path.steps[0].active, 0, "at λ₀ every group is zero");
    let last = path.steps.last().unwrap();
    let w = last.dense_weights(objective.num_features());
    let active = fg.active(&w);
    assert!(active.iter().filter(|a| **a).count() > 5);
    // Active functions carry (almost always) all their weights: a group is in or out whole.
    let partial = fg
        .members
        .iter()
        .zip(&active)
        .filter(|(m, a)| **a && m.iter().any(|&j| w[j] == 0.0))
        .count();
    assert_eq!(partial, 0, "{partial} groups with some weights at zero");
}
