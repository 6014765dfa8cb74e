//! Cost against the number of agents (`benches/agents.sh`): each stage's instructions and
//! time per frame, the live pipeline's latency at 60 Hz and its frames per second at full
//! rate, for each team size; each stage's growth exponent; a table and a figure.

mod figure;

use std::path::Path;

use anyhow::Result;
use serde::{Deserialize, Serialize};

/// One team size's measurements.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CostRow {
    pub robots: usize,
    /// Instructions per frame (callgrind), per stage.
    pub tracker_instructions: f64,
    pub features_instructions: f64,
    pub classifier_instructions: f64,
    /// Median ns per frame, natively, per stage.
    pub tracker_ns: f64,
    pub features_ns: f64,
    pub classifier_ns: f64,
    /// The live pipeline at 60 Hz: end-to-end latency, µs.
    pub end_to_end_p50_us: f64,
    pub end_to_end_p99_us: f64,
    pub deadline_misses: u64,
    pub frames_lost: u64,
    /// The live pipeline on a replay at full rate.
    pub max_rate_fps: f64,
}

/// The exponent b of cost ≈ a·Nᵇ, by least squares on log cost against log N.
pub fn growth_exponent(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, c)| *n > 0.0 && *c > 0.0)
        .map(|(n, c)| (n.ln(), c.ln()))
        .collect();
    let k = logs.len() as f64;
    if logs.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / k,
        logs.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let sxy: f64 = logs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = logs.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// The bench's rows and what is fitted to them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CostReport {
    pub rows: Vec<CostRow>,
    /// Growth exponents of the instruction counts.
    pub tracker_exponent: f64,
    pub features_exponent: f64,
    pub classifier_exponent: f64,
    /// The same of end-to-end p50 above the 3-robot run's (what the agents add).
    pub note: String,
}

impl CostReport {
    pub fn new(mut rows: Vec<CostRow>, note: String) -> Self {
        rows.sort_by_key(|r| r.robots);
        let fit = |f: fn(&CostRow) -> f64| {
            growth_exponent(
                &rows
                    .iter()
                    .map(|r| (r.robots as f64, f(r)))
                    .collect::<Vec<_>>(),
            )
        };
        Self {
            tracker_exponent: fit(|r| r.tracker_instructions),
            features_exponent: fit(|r| r.features_instructions),
            classifier_exponent: fit(|r| r.classifier_instructions),
            rows,
            note,
        }
    }

    pub fn markdown(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!("{}\n\n", self.note));
        // benches/agents.sh runs the pipeline at the simulator's rate.
        s.push_str(&format!(
            "| robots | tracker Ir / ns | features Ir / ns | classifier Ir / ns | features + classifier ns | e2e p50 / p99 µs at {} Hz | misses / lost | full rate fps |\n",
            seeker_frames::FrameRate::SIMULATOR
        ));
        s.push_str("|---|---|---|---|---|---|---|---|\n");
        for r in &self.rows {
            s.push_str(&format!(
                "| {} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} | {:.0} / {:.0} | {} / {} | {:.0} |\n",
                r.robots,
                r.tracker_instructions,
                r.tracker_ns,
                r.features_instructions,
                r.features_ns,
                r.classifier_instructions,
                r.classifier_ns,
                r.features_ns + r.classifier_ns,
                r.end_to_end_p50_us,
                r.end_to_end_p99_us,
                r.deadline_misses,
                r.frames_lost,
                r.max_rate_fps
            ));
        }
        s.push_str(&format!(
            "\nGrowth exponents of the instructions per frame (cost ≈ a·Nᵇ, least squares on logs): tracker {:.2}, features {:.2}, classifier {:.2}.\n",
            self.tracker_exponent, self.features_exponent, self.classifier_exponent
        ));
        s
    }

    /// `<stem>.json`, `<stem>.md`, `<stem>.png` and `<stem>.svg`.
    pub fn write(&self, stem: &Path) -> Result<()> {
        std::fs::write(
            crate::with_ext(stem, "json"),
            serde_json::to_string_pretty(self)? + "\n",
        )?;
        std::fs::write(crate::with_ext(stem, "md"), self.markdown())?;
        figure::cost_against_agents(stem, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponent_of_a_power_law_is_its_power() {
        for b in [0.0, 1.0, 2.0, 1.37] {
            let points: Vec<(f64, f64)> = [3.0, 6.0, 11.0, 22.0, 32.0]
                .iter()
                .map(|&n: &f64| (n, 7.5 * n.powf(b)))
                .collect();
            assert!((growth_exponent(&points) - b).abs() < 1e-12, "{b}");
        }
        // A constant plus a quadratic part grows slower than N² at small N.
        let mixed: Vec<(f64, f64)> = [3.0f64, 32.0]
            .iter()
            .map(|&n| (n, 1000.0 + n * n))
            .collect();
        let e = growth_exponent(&mixed);
        assert!(e > 0.0 && e < 2.0, "{e}");
        assert!(
            growth_exponent(&[(3.0, 1.0)]).is_nan(),
            "one point fits nothing"
        );
    }
}
