//! What a generated space's quantities cost the feature server, measured: instructions per
//! frame at a team's size (`benches/space_costs.sh`, callgrind: deterministic), for a plan
//! that reads the quantity alone (its shared parts included) beyond the plan that reads
//! nothing. Committed beside this crate's sources; a quantity missing from the table is an
//! error, never a guess.

use serde::{Deserialize, Serialize};

use super::Quantity;

/// The committed measurements.
pub const COMMITTED: &str = include_str!("../../space-costs.json");

/// One quantity's cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantityCost {
    /// `agent:ball_distance`, as [`Quantity::name`] writes it.
    pub quantity: String,
    /// Instructions per frame beyond the empty plan's.
    pub instructions: f64,
}

/// The table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpaceCosts {
    /// How it was measured.
    pub method: String,
    /// Agents in the measured frames.
    pub agents: usize,
    /// The empty plan's instructions per frame (taking the frame in, writing the masks).
    pub base_instructions: f64,
    pub quantities: Vec<QuantityCost>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceCostError {
    #[error("the space's cost table has no cost for {0}: rerun benches/space_costs.sh")]
    Missing(String),
    #[error("the space's cost table is not valid JSON: {0}")]
    Json(String),
}

impl SpaceCosts {
    pub fn committed() -> Result<Self, SpaceCostError> {
        serde_json::from_str(COMMITTED).map_err(|e| SpaceCostError::Json(e.to_string()))
    }

    /// The instructions per frame `q` costs alone.
    pub fn of(&self, q: Quantity) -> Result<f64, SpaceCostError> {
        let name = q.name();
        self.quantities
            .iter()
            .find(|c| c.quantity == name)
            .map(|c| c.instructions)
            .ok_or(SpaceCostError::Missing(name))
    }
}
