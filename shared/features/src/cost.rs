//! What observation functions cost to compute, measured, and what a set of them costs.
//!
//! `benches/feature_costs.sh` measures every function and every shared [`Part`] of the
//! extended catalog (which holds the paper's) on the feature server's own code path, in
//! instructions (callgrind: deterministic) and in nanoseconds, and writes `costs.json` beside
//! this crate's sources. Costs are never guessed: a function missing from the table is an
//! error.
//!
//! The model: a set S of functions costs
//!
//!   base + Σ_{p ∈ parts(S)} c_p + Σ_{f ∈ S} c_f
//!
//! where base is the per-frame work of a plan of the intercept alone (taking the frame in,
//! the loop over functions), parts(S) the union of the members' [`Needs`] (each part is
//! charged once, however many members read it), c_p a part's cost (beside the intercept: the
//! plan with the part and its dependencies, less the plan with its dependencies alone) and c_f
//! a function's own cost (the plan {intercept, f}, less the intercept with f's parts; the
//! intercept's own is in base). The table records how well this predicts whole plans
//! it measured too.

use serde::{Deserialize, Serialize};

use crate::catalog::{FeatureSpace, Layout};
use crate::compute::{Needs, Part};

/// Work per frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    pub instructions: f64,
    pub ns: f64,
}

impl std::ops::Add for Cost {
    type Output = Cost;
    fn add(self, other: Cost) -> Cost {
        Cost {
            instructions: self.instructions + other.instructions,
            ns: self.ns + other.ns,
        }
    }
}

impl Cost {
    /// A difference of two measurements, kept at zero or above (nanoseconds of a one-compare
    /// function can come out below zero in noise; instructions cannot).
    pub fn difference(a: Cost, b: Cost) -> Cost {
        Cost {
            instructions: (a.instructions - b.instructions).max(0.0),
            ns: (a.ns - b.ns).max(0.0),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedCost {
    pub name: String,
    #[serde(flatten)]
    pub cost: Cost,
}

/// A whole plan measured beside the model's prediction for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    pub set: String,
    pub functions: usize,
    pub measured: Cost,
    pub predicted: Cost,
}

/// The measured costs: what the cost-aware selection reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostTable {
    /// [`FeatureSpace::fingerprint`] of the extended catalog the table was measured on.
    pub catalog_fingerprint: u64,
    /// How it was measured.
    pub method: String,
    pub base: Cost,
    pub parts: Vec<NamedCost>,
    pub functions: Vec<NamedCost>,
    pub checks: Vec<Check>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostError {
    #[error(
        "the cost table was measured on catalog {table:016x}, this build's extended catalog is {ours:016x}: rerun benches/feature_costs.sh"
    )]
    Catalog { table: u64, ours: u64 },
    #[error("the cost table has no cost for {kind} {name}: rerun benches/feature_costs.sh")]
    Missing { kind: &'static str, name: String },
    #[error("the cost table is not valid JSON: {0}")]
    Json(String),
}

/// What a set of functions costs, and of what.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetCost {
    pub total: Cost,
    pub base: Cost,
    pub parts: Cost,
    pub functions: Cost,
    pub part_names: Vec<String>,
}

/// The table measured on this build's catalog, committed beside the sources.
pub const COMMITTED: &str = include_str!("../costs.json");

impl CostTable {
    pub fn from_json(text: &str) -> Result<CostTable, CostError> {
        serde_json::from_str(text).map_err(|e| CostError::Json(e.to_string()))
    }

    /// The committed table, checked against this build's catalog.
    pub fn committed() -> Result<CostTable, CostError> {
        let table = CostTable::from_json(COMMITTED)?;
        table.check_catalog()?;
        Ok(table)
    }

    pub fn check_catalog(&self) -> Result<(), CostError> {
        let ours = FeatureSpace::new(Layout::Extended).fingerprint();
        if self.catalog_fingerprint != ours {
            return Err(CostError::Catalog {
                table: self.catalog_fingerprint,
                ours,
            });
        }
        Ok(())
    }

    pub fn part(&self, part: Part) -> Result<Cost, CostError> {
        let name = part.name();
        self.parts
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.cost)
            .ok_or(CostError::Missing { kind: "part", name })
    }

    /// A function's own cost (its parts not included), by its name in the catalog.
    pub fn function(&self, name: &str) -> Result<Cost, CostError> {
        self.functions
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.cost)
            .ok_or_else(|| CostError::Missing {
                kind: "observation function",
                name: name.to_string(),
            })
    }

    /// Own cost of every observation function of `space`, in its order.
    pub fn own_costs(&self, space: &FeatureSpace) -> Result<Vec<Cost>, CostError> {
        space
            .observations()
            .iter()
            .map(|o| self.function(&o.kind.name(o.conditioning)))
            .collect()
    }

    /// The cost of computing the observation functions `obs` of `space` each frame.
    pub fn of_set(&self, space: &FeatureSpace, obs: &[usize]) -> Result<SetCost, CostError> {
        let all = space.observations();
        let mut needs = Needs::NONE;
        let mut functions = Cost::default();
        for &i in obs {
            let o = &all[i];
            needs = needs.union(Needs::of(o.kind));
            functions = functions + self.function(&o.kind.name(o.conditioning))?;
        }
        let mut parts = Cost::default();
        for p in needs.parts() {
            parts = parts + self.part(p)?;
        }
        Ok(SetCost {
            total: self.base + parts + functions,
            base: self.base,
            parts,
            functions,
            part_names: needs.parts().map(Part::name).collect(),
        })
    }
}

impl CostTable {
    /// The cost-weighted group-ℓ1 penalty weight of each function `obs[k]` of `space`, given
    /// which of them are active: its own cost, plus each part it needs shared among the
    /// functions that would use it. A part no other active function uses is charged to this
    /// one whole; with n others it pays 1/(n + 1). So a function that brings a part in pays for
    /// it, and one that joins a part already computed pays little more than its own work.
    pub fn group_weights(
        &self,
        space: &FeatureSpace,
        obs: &[usize],
        active: &[bool],
    ) -> Result<Vec<f64>, CostError> {
        let all = space.observations();
        let needs: Vec<Needs> = obs.iter().map(|&i| Needs::of(all[i].kind)).collect();
        let mut users = std::collections::HashMap::new();
        for (n, _) in needs.iter().zip(active).filter(|(_, a)| **a) {
            for p in n.parts() {
                *users.entry(p).or_insert(0usize) += 1;
            }
        }
        obs.iter()
            .zip(&needs)
            .zip(active)
            .map(|((&i, n), &on)| {
                let own = self.function(&all[i].kind.name(all[i].conditioning))?;
                let mut w = own.instructions;
                for p in n.parts() {
                    let others = users.get(&p).copied().unwrap_or(0) - usize::from(on);
                    w += self.part(p)?.instructions / (others + 1) as f64;
                }
                Ok(w)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_function_of_every_catalog_and_every_part_has_a_measured_cost() {
        let table = CostTable::committed().expect("the committed table fits this build");
        for layout in [Layout::Full, Layout::StateOnly, Layout::Extended] {
            let space = FeatureSpace::new(layout);
            let costs = table.own_costs(&space).expect("every function has a cost");
            assert_eq!(costs.len(), space.observations().len());
        }
        for p in Part::ALL {
            let c = table.part(p).expect("every part has a cost");
            assert!(c.instructions > 0.0, "{} costs {c:?}", p.name());
        }
        // Reading a value costs instructions; only the intercept's is in base.
        let space = FeatureSpace::new(Layout::Extended);
        for (i, o) in space.observations().iter().enumerate() {
            let c = table.function(&o.kind.name(o.conditioning)).unwrap();
            if i > 0 {
                assert!(c.instructions > 0.0, "{:?} costs {c:?}", o.kind);
            }
        }
        assert!(table.base.instructions > 0.0);
    }

    #[test]
    fn a_set_is_charged_once_for_each_part_its_members_share() {
        let table = CostTable::committed().unwrap();
        let space = FeatureSpace::new(Layout::Full);
        let named = |n: &str| {
            space
                .observations()
                .iter()
                .position(|o| o.kind.name(o.conditioning) == n)
                .unwrap()
        };
        let one = table.of_set(&space, &[named("speed0<=5")]).unwrap();
        let twenty: Vec<usize> = (1..=20)
            .map(|k| named(&format!("speed0<={}", 5 * k)))
            .collect();
        let all = table.of_set(&space, &twenty).unwrap();
        let velocity = table.part(Part::Velocity).unwrap();
        assert_eq!(one.parts, velocity);
        assert_eq!(all.parts, velocity, "twenty thresholds need one speed");
        let own: f64 = twenty
            .iter()
            .map(|&i| {
                let o = &space.observations()[i];
                table
                    .function(&o.kind.name(o.conditioning))
                    .unwrap()
                    .instructions
            })
            .sum();
        let want = table.base.instructions + velocity.instructions + own;
        assert!((all.total.instructions - want).abs() < 1e-9);
        assert!(all.total.instructions < 20.0 * one.total.instructions);
    }

    #[test]
    fn a_function_pays_for_a_part_alone_and_shares_it_with_others() {
        let table = CostTable::committed().unwrap();
        let space = FeatureSpace::new(Layout::Extended);
        let named = |n: &str| {
            space
                .observations()
                .iter()
                .position(|o| o.kind.name(o.conditioning) == n)
                .unwrap()
        };
        let obs = [
            named("intercept"),
            named("speed0"),
            named("speed1<=20"),
            named("x0"),
        ];
        let own = |k: usize| {
            let o = &space.observations()[obs[k]];
            table
                .function(&o.kind.name(o.conditioning))
                .unwrap()
                .instructions
        };
        let velocity = table.part(Part::Velocity).unwrap().instructions;
        let none = table.group_weights(&space, &obs, &[false; 4]).unwrap();
        assert_eq!(none[0], 0.0, "the intercept's cost is in base");
        assert!(
            (none[1] - own(1) - velocity).abs() < 1e-9,
            "alone: the whole part"
        );
        assert_eq!(none[3], own(3), "a coordinate needs no part");
        // speed0 active: speed1<=20 would share the velocity with it, half each.
        let one = table
            .group_weights(&space, &obs, &[true, true, false, false])
            .unwrap();
        assert!(
            (one[1] - own(1) - velocity).abs() < 1e-9,
            "still its own alone"
        );
        assert!((one[2] - own(2) - velocity / 2.0).abs() < 1e-9);
        let both = table
            .group_weights(&space, &obs, &[true, true, true, false])
            .unwrap();
        assert!((both[1] - own(1) - velocity / 2.0).abs() < 1e-9);
        assert!((both[2] - own(2) - velocity / 2.0).abs() < 1e-9);
    }

    #[test]
    fn the_cost_model_predicts_the_whole_plans_it_was_checked_on() {
        let table = CostTable::committed().unwrap();
        assert!(!table.checks.is_empty());
        for c in &table.checks {
            let error = (c.predicted.instructions - c.measured.instructions).abs()
                / c.measured.instructions;
            assert!(
                error < 0.1,
                "{}: predicted {} measured {} instructions",
                c.set,
                c.predicted.instructions,
                c.measured.instructions
            );
        }
    }

    #[test]
    fn a_table_of_another_catalog_or_missing_a_function_is_refused() {
        let mut table = CostTable::committed().unwrap();
        table.catalog_fingerprint ^= 1;
        assert!(matches!(
            table.check_catalog(),
            Err(CostError::Catalog { .. })
        ));
        table.functions.retain(|f| f.name != "speed1");
        let err = table.function("speed1").unwrap_err();
        assert!(err.to_string().contains("speed1"), "{err}");
        assert!(CostTable::from_json("{").is_err());
    }
}
