//! `seeker model show`: what a model holds.

use std::path::{Path, PathBuf};

use anyhow::Result;
use serde::Serialize;

use seeker_crf::agent::AgentModel;
use seeker_crf::{Recognizer, TrainingInfo};

use super::training::load_model;

#[derive(clap::Subcommand)]
pub enum Command {
    /// The non-zero weights with their feature names, and how the model was trained.
    Show {
        model: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct Weight {
    id: usize,
    name: String,
    family: String,
    weight: f64,
}

#[derive(Serialize)]
struct Shown<'a> {
    /// "paper" or "agent".
    kind: &'static str,
    /// The agent model's task: tag, team or holder (tag for the paper's).
    catalog: seeker_features::agent_catalog::AgentCatalog,
    feature_set: &'static str,
    active_features: usize,
    total_features: usize,
    l1_norm: f64,
    observation_functions: Vec<String>,
    training: &'a TrainingInfo,
    weights: Vec<Weight>,
}

pub fn run(command: Command) -> Result<()> {
    let Command::Show { model: path, json } = command;
    let model = match load_model(&path)? {
        Recognizer::Paper(m) => m,
        Recognizer::Agent(m) => return show_agent(&path, &m, json),
    };
    let space = model.space();
    let mut weights: Vec<Weight> = model
        .weights
        .iter()
        .enumerate()
        .filter(|(_, w)| **w != 0.0)
        .map(|(id, &weight)| Weight {
            id,
            name: space.feature_name(id),
            family: space
                .feature_family(id)
                .map_or("?", |f| f.name())
                .to_string(),
            weight,
        })
        .collect();
    weights.sort_by(|a, b| b.weight.abs().total_cmp(&a.weight.abs()));
    let shown = Shown {
        kind: "paper",
        catalog: Default::default(),
        feature_set: model.layout.name(),
        active_features: model.active_features(),
        total_features: model.weights.len(),
        l1_norm: model.l1_norm(),
        observation_functions: model
            .used_observations()
            .iter()
            .map(|&o| {
                let obs = &space.observations()[o];
                obs.kind.name(obs.conditioning)
            })
            .collect(),
        training: &model.training,
        weights,
    };
    if json {
        return super::print_json(&shown);
    }
    let t = &model.training;
    println!(
        "{}: {} of {} features ({}), ‖w‖₁ = {:.3}",
        path.display(),
        shown.active_features,
        shown.total_features,
        shown.feature_set,
        shown.l1_norm
    );
    println!("{}", trained(t));
    println!(
        "observation functions computed ({}): {}",
        shown.observation_functions.len(),
        shown.observation_functions.join(" ")
    );
    for w in &shown.weights {
        println!("{:>12.6}  {:<22} {}", w.weight, w.family, w.name);
    }
    Ok(())
}

/// How a model was trained, in a line.
fn trained(t: &TrainingInfo) -> String {
    format!(
        "trained: {} likelihood, {} λ = {} by {} in {} iterations, {} frames; {}",
        t.likelihood, t.regularizer, t.lambda, t.optimizer, t.iterations, t.frames, t.note
    )
}

/// The agent model: every weight by name (there are few), and how it was trained. Its
/// functions are computed for every agent, whatever the weights.
fn show_agent(path: &Path, model: &AgentModel, json: bool) -> Result<()> {
    let mut weights: Vec<Weight> = model
        .weights
        .iter()
        .enumerate()
        .filter(|(_, w)| **w != 0.0)
        .map(|(id, &weight)| {
            let name = model.weight_name(id);
            Weight {
                id,
                family: name.split(':').next().unwrap_or("?").to_string(),
                name,
                weight,
            }
        })
        .collect();
    weights.sort_by(|a, b| b.weight.abs().total_cmp(&a.weight.abs()));
    let shown = Shown {
        kind: "agent",
        catalog: model.catalog(),
        feature_set: "agent",
        active_features: model.active_features(),
        total_features: model.weights.len(),
        l1_norm: model.weights.iter().map(|w| w.abs()).sum(),
        observation_functions: (0..model.weights.len())
            .map(|k| model.weight_name(k))
            .collect(),
        training: &model.training,
        weights,
    };
    if json {
        return super::print_json(&shown);
    }
    let t = &model.training;
    println!(
        "{}: agent model (weights tied across agents) of the {} task, {} of {} weights, ‖w‖₁ = {:.3}",
        path.display(),
        shown.catalog,
        shown.active_features,
        shown.total_features,
        shown.l1_norm
    );
    println!("{}", trained(t));
    match &model.selection {
        Some(s) => {
            let [unary, pair, stay, enter, leave] = s.sizes();
            println!(
                "selected from the generated space (v{}): {} per agent, {} per ordered pair, {} on staying, {} on entering, {} on leaving",
                s.version, unary, pair, stay, enter, leave
            );
        }
        None => {
            let (unary, pair, stay) = model.catalog().names();
            println!(
                "observation functions per frame: {} per agent and {} per ordered pair",
                unary.len() + stay.len(),
                pair.len()
            );
        }
    }
    for w in &shown.weights {
        println!("{:>12.6}  {:<8} {}", w.weight, w.family, w.name);
    }
    Ok(())
}
