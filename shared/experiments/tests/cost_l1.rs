//! Cost-weighted ℓ1 on the generated space: each candidate's penalty is its quantity's measured
//! cost (relative to the cheapest), and every step of the path is optimal for that weighted
//! penalty, not for plain ℓ1.

use seeker_crf::space::{SpaceData, SpaceObjective};
use seeker_crf::train::Loss;
use seeker_crf::{L1Optimizer, Likelihood};
use seeker_experiments::agent_path::{
    AgentPathSetup, AgentPenalty, KKT_TOLERANCE, candidate_costs, candidate_groups, group_weights,
    walk,
};
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::cost::SpaceCosts;
use seeker_features::space::synthetic::ball_game;
use seeker_features::space::{CandidateSpace, Sizes, SpaceSpec};
use seeker_frames::LABEL_NONE;

fn data() -> (SpaceData, SpaceData) {
    let sizes = Sizes {
        field_length_mm: 12_000.0,
        field_width_mm: 9000.0,
        agent_radius_mm: 90.0,
        rate_hz: 60.0,
    };
    // The holder, or nobody while the holder is out of the picture.
    let game = |frames, seed| {
        let mut game = ball_game(6, frames, seed);
        for f in &mut game {
            if !f.agents[usize::from(f.header.truth_label)].present() {
                f.header.truth_label = LABEL_NONE;
            }
        }
        game
    };
    let (train, holdout) = (game(600, 7), game(400, 8));
    let spec = SpaceSpec::of_data(AgentCatalog::Holder, sizes, &[&train]).unwrap();
    let space = CandidateSpace::new(spec).unwrap();
    (
        SpaceData::new(space.clone(), &[&train], 300).unwrap(),
        SpaceData::new(space, &[&holdout], usize::MAX).unwrap(),
    )
}

#[test]
fn each_candidate_weighs_its_quantitys_cost_relative_to_the_cheapest() {
    let (train, _) = data();
    let space = &train.space;
    let live = train.live();
    let groups = candidate_groups(space, &live);
    let weights = group_weights(space, &groups, AgentPenalty::CostL1).unwrap();
    // One singleton per live candidate, each once.
    let mut members: Vec<usize> = groups.members.iter().flatten().copied().collect();
    assert!(groups.members.iter().all(|m| m.len() == 1));
    members.sort_unstable();
    let live_ids: Vec<usize> = (0..live.len()).filter(|&j| live[j]).collect();
    assert_eq!(members, live_ids);
    let table = SpaceCosts::committed().unwrap();
    let quantities = space.quantity_groups();
    let costs: Vec<f64> = groups
        .obs
        .iter()
        .map(|&k| table.of(quantities[k].0).unwrap())
        .collect();
    let cheapest = costs.iter().copied().fold(f64::INFINITY, f64::min).max(1.0);
    for (((m, &w), &c), &k) in groups
        .members
        .iter()
        .zip(&weights)
        .zip(&costs)
        .zip(&groups.obs)
    {
        assert!(quantities[k].1.contains(&m[0]), "{m:?} is of quantity {k}");
        assert!(
            (w - (c / cheapest).max(1.0)).abs() < 1e-12,
            "{m:?}: {w} for cost {c}"
        );
    }
    assert!(
        weights.iter().any(|&w| w > 10.0),
        "the space's costs differ by more than a factor of ten: {:?}",
        weights.iter().fold(0.0_f64, |a, &b| a.max(b))
    );
}

/// Both quasi-Newton optimizers a path runs: each fit ends by its optimality conditions.
#[test]
fn every_step_of_the_cost_weighted_path_meets_its_weighted_optimality_conditions() {
    for optimizer in [L1Optimizer::Owlqn, L1Optimizer::ProxQn] {
        cost_weighted_path_is_optimal(optimizer);
    }
}

fn cost_weighted_path_is_optimal(optimizer: L1Optimizer) {
    let (train, holdout) = data();
    let live = train.live();
    let groups = candidate_groups(&train.space, &live);
    let weights = group_weights(&train.space, &groups, AgentPenalty::CostL1).unwrap();
    let costs = candidate_costs(&train.space, &live).unwrap();
    for (m, &c) in groups.members.iter().zip(&weights) {
        assert_eq!(
            costs[m[0]], c,
            "the path weighs each candidate by its group's weight"
        );
    }
    let mut setup = AgentPathSetup::new(AgentCatalog::Holder, train.frames());
    setup.penalty = AgentPenalty::CostL1;
    setup.path.optimizer = optimizer;
    setup.path.max_steps = 8;
    setup.path.ratio = 0.6;
    // Each fit ends by its optimality conditions (to KKT_TOLERANCE of λ), not by a slowing
    // objective: what is checked below is what ends it.
    setup.path.termination.relative_decrease = 1e-13;
    let walked = walk(&train, &holdout, &setup, "test", &mut |s, _| {
        println!(
            "{optimizer:?} step {}: {} active, {} iterations, {} evaluations, {:.2} s",
            s.step, s.active, s.iterations, s.evaluations, s.seconds
        );
    })
    .unwrap();
    assert_eq!(walked.model.training.regularizer, "cost-l1");
    let objective = SpaceObjective::new(&train, Likelihood::Filter);
    let mut grad = vec![0.0; train.space.len()];
    let mut weighted_bound_binds = false;
    for step in &walked.path.steps {
        let w = step.dense_weights(train.space.len());
        objective.value_and_gradient(&w, &mut grad);
        for (m, &c) in groups.members.iter().zip(&weights) {
            let j = m[0];
            let bound = step.lambda * c;
            // A fit ends once each condition holds to KKT_TOLERANCE of its own penalty.
            let slack = 2.0 * KKT_TOLERANCE * bound;
            // A weight of 1e-9 (where a fit's last step left one it was taking to zero)
            // changes no probability past its rounding: it is held to the zero's condition.
            if w[j].abs() <= 1e-6 {
                assert!(
                    grad[j].abs() <= bound + slack,
                    "{optimizer:?} step {}: candidate {j} at zero with |∂| {} above λ·c {bound}",
                    step.step,
                    grad[j].abs()
                );
                // Plain ℓ1 would have let it in: only its cost keeps it out.
                weighted_bound_binds |= grad[j].abs() > 1.1 * step.lambda;
            } else {
                assert!(
                    (grad[j] + bound * w[j].signum()).abs() <= slack,
                    "{optimizer:?} step {}: candidate {j} at {} with ∂ {} against −λ·c·sign {}",
                    step.step,
                    w[j],
                    grad[j],
                    -bound * w[j].signum()
                );
            }
        }
    }
    assert!(
        weighted_bound_binds,
        "{optimizer:?}: some costly candidate is kept out by its cost alone"
    );
    assert!(
        walked.best_step().active > 0,
        "{optimizer:?}: λ* selects something"
    );
}
