//! What each quantity of the agent model's generated space costs the feature server, counted by
//! callgrind (`benches/space_costs.sh`): a plan that selects one candidate of the quantity,
//! over a synthetic ball game of 22 players (two teams, a ball that goes unseen), against the
//! plan that selects nothing. The quantity's parts (distances, neighbours, the ball's order,
//! memory) are included: what computing it alone costs.
//!
//! - `space_cost list`: the quantities, one a line.
//! - `space_cost measure QUANTITY FRAMES` (`none` for the empty plan): the plan over FRAMES
//!   frames; callgrind counts the `measured` call at two frame counts, and the difference is
//!   the per-frame count.
//! - `space_cost report ROWS OUT`: ROWS (lines `QUANTITY INSTRUCTIONS`, `none` first) into the
//!   committed table's JSON.
//!
//! `cargo run --release --example space_cost -- …`

use std::hint::black_box;

use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::cost::{QuantityCost, SpaceCosts};
use seeker_features::space::plan::{PlanExtractor, Selection};
use seeker_features::space::synthetic::ball_game;
use seeker_features::space::{CandidateSpace, Quantity, Sizes, SpaceSpec};
use seeker_frames::{AgentMasks, TrackFrame};

/// The team size the costs are counted at.
const AGENTS: usize = 22;

fn sizes() -> Sizes {
    Sizes {
        field_length_mm: 12_000.0,
        field_width_mm: 9000.0,
        agent_radius_mm: 90.0,
        rate_hz: 60.0,
    }
}

/// The task whose space holds `q` (team quantities are the team task's).
fn task_of(q: Quantity) -> AgentCatalog {
    match q {
        Quantity::Team(_) => AgentCatalog::Team,
        _ => AgentCatalog::Holder,
    }
}

/// Every quantity of the ball spaces.
fn quantities(frames: &[TrackFrame]) -> Vec<Quantity> {
    let mut out = Vec::new();
    for task in [AgentCatalog::Holder, AgentCatalog::Team] {
        let spec = SpaceSpec::of_data(task, sizes(), &[frames]).expect("a ball game");
        let space = CandidateSpace::new(spec).expect("a space");
        for (q, _) in space.quantity_groups() {
            if task_of(q) == task && !out.contains(&q) {
                out.push(q);
            }
        }
    }
    out
}

/// The plan of one candidate of `q` (the middle of its first ladder), or of none.
fn plan(q: Option<Quantity>, frames: &[TrackFrame]) -> PlanExtractor {
    let task = q.map_or(AgentCatalog::Holder, task_of);
    let spec = SpaceSpec::of_data(task, sizes(), &[frames]).expect("a ball game");
    let space = CandidateSpace::new(spec).expect("a space");
    let mut w = vec![0.0; space.len()];
    if let Some(q) = q {
        let block = space
            .blocks
            .iter()
            .find(|b| b.quantity == q)
            .expect("the quantity has a block");
        w[block.first + block.len() / 2] = 1.0;
    }
    let (selection, _) = Selection::from_weights(&space, &w).expect("one candidate fits");
    PlanExtractor::new(&selection).expect("a plan")
}

/// The plan over the game: what callgrind counts.
#[inline(never)]
fn measured(plan: &mut PlanExtractor, frames: &[TrackFrame]) -> u64 {
    let mut out: AgentMasks = bytemuck::Zeroable::zeroed();
    let mut sum = 0u64;
    for f in frames {
        plan.process_into(black_box(f), &mut out);
        sum = sum.wrapping_add(black_box(&out).unary[1]);
    }
    sum
}

fn parse_quantity(name: &str, frames: &[TrackFrame]) -> Option<Quantity> {
    (name != "none").then(|| {
        quantities(frames)
            .into_iter()
            .find(|q| q.name() == name)
            .unwrap_or_else(|| panic!("no quantity {name:?}: `space_cost list` lists them"))
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        [_, "list"] => {
            let frames = ball_game(AGENTS, 300, 1);
            for q in quantities(&frames) {
                println!("{}", q.name());
            }
        }
        [_, "measure", name, frames] => {
            let game = ball_game(AGENTS, frames.parse().expect("a frame count"), 1);
            let mut p = plan(parse_quantity(name, &game), &game);
            println!(
                "{name} {} frames, checksum {}",
                game.len(),
                measured(&mut p, &game)
            );
        }
        [_, "report", rows, out] => {
            let text = std::fs::read_to_string(rows).expect("the rows file");
            let mut rows = text.lines().filter(|l| !l.trim().is_empty()).map(|l| {
                let (name, ir) = l.split_once(' ').expect("QUANTITY INSTRUCTIONS");
                (name.to_string(), ir.trim().parse::<f64>().expect("a count"))
            });
            let (none, base) = rows.next().expect("the empty plan first");
            assert_eq!(none, "none", "the empty plan's row comes first");
            let table = SpaceCosts {
                method: format!(
                    "benches/space_costs.sh: callgrind, instructions per frame of a plan selecting one candidate of the quantity (its parts included) less the empty plan's, a synthetic ball game of {AGENTS} players"
                ),
                agents: AGENTS,
                base_instructions: base,
                quantities: rows
                    .map(|(quantity, ir)| QuantityCost {
                        quantity,
                        instructions: (ir - base).max(0.0),
                    })
                    .collect(),
            };
            std::fs::write(
                out,
                serde_json::to_string_pretty(&table).expect("JSON") + "\n",
            )
            .expect("the table is written");
            eprintln!("wrote {out}");
        }
        _ => {
            eprintln!("usage: space_cost list | measure QUANTITY|none FRAMES | report ROWS OUT");
            std::process::exit(2);
        }
    }
}
