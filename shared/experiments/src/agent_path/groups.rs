//! The path's groups and costs over a candidate space: per quantity, per candidate, and their
//! weights.

use super::*;

/// One group per quantity, of its live candidates.
pub fn quantity_groups(space: &CandidateSpace, live: &[bool]) -> seeker_crf::path::FunctionGroups {
    let mut obs = Vec::new();
    let mut members = Vec::new();
    for (k, (_, ids)) in space.quantity_groups().into_iter().enumerate() {
        let m: Vec<usize> = ids.into_iter().filter(|&j| live[j]).collect();
        if !m.is_empty() {
            obs.push(k);
            members.push(m);
        }
    }
    seeker_crf::path::FunctionGroups { obs, members }
}

/// Each candidate's cost-ℓ1 weight: its quantity's measured instructions per frame relative
/// to the cheapest live quantity's (at least 1); 1 for a candidate not live (it never moves).
pub fn candidate_costs(space: &CandidateSpace, live: &[bool]) -> Result<Vec<f64>> {
    let groups = candidate_groups(space, live);
    let weights = group_weights(space, &groups, AgentPenalty::CostL1)?;
    let mut costs = vec![1.0; space.len()];
    for (m, w) in groups.members.iter().zip(weights) {
        costs[m[0]] = w;
    }
    Ok(costs)
}

/// One group per live candidate (`obs`: its quantity's index in
/// [`CandidateSpace::quantity_groups`]).
pub fn candidate_groups(space: &CandidateSpace, live: &[bool]) -> seeker_crf::path::FunctionGroups {
    let mut obs = Vec::new();
    let mut members = Vec::new();
    for (k, (_, ids)) in space.quantity_groups().into_iter().enumerate() {
        for j in ids.into_iter().filter(|&j| live[j]) {
            obs.push(k);
            members.push(vec![j]);
        }
    }
    seeker_crf::path::FunctionGroups { obs, members }
}

/// The groups' penalty weights: √(candidates) for group-ℓ1 (as the paper model's), the
/// quantity's measured instructions per frame relative to the cheapest for cost-group-ℓ1
/// (times √(candidates)), and for cost-ℓ1 over singletons ([`candidate_groups`]).
pub fn group_weights(
    space: &CandidateSpace,
    groups: &seeker_crf::path::FunctionGroups,
    penalty: AgentPenalty,
) -> Result<Vec<f64>> {
    match penalty {
        AgentPenalty::CostGroupL1 | AgentPenalty::CostL1 => {
            let table = seeker_features::space::cost::SpaceCosts::committed()?;
            let quantities = space.quantity_groups();
            let costs: Vec<f64> = groups
                .obs
                .iter()
                .map(|&k| table.of(quantities[k].0))
                .collect::<Result<_, _>>()?;
            let cheapest = costs.iter().copied().fold(f64::INFINITY, f64::min).max(1.0);
            Ok(groups
                .members
                .iter()
                .zip(&costs)
                .map(|(m, c)| (m.len() as f64).sqrt() * (c / cheapest).max(1.0))
                .collect())
        }
        _ => Ok(groups
            .members
            .iter()
            .map(|m| (m.len() as f64).sqrt())
            .collect()),
    }
}
