//! `seeker features`: the feature catalog.

use anyhow::Result;
use serde::Serialize;

use seeker_features::FeatureSpace;

use super::training::FeatureSet;

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, value_enum, default_value = "full")]
    feature_set: FeatureSet,
    /// The catalog of observation functions.
    #[arg(long, value_enum, default_value = "paper")]
    catalog: super::training::CatalogArg,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Catalog {
    feature_set: &'static str,
    total: usize,
    observation_functions: usize,
    families: Vec<(String, usize)>,
    features: Vec<Feature>,
}

#[derive(Serialize)]
struct Feature {
    id: usize,
    name: String,
    family: String,
}

pub fn run(args: Args) -> Result<()> {
    let space = FeatureSpace::new(super::training::layout(args.feature_set, args.catalog)?);
    let catalog = Catalog {
        feature_set: space.layout.name(),
        total: space.num_features(),
        observation_functions: space.observations().len(),
        families: space
            .family_counts()
            .into_iter()
            .map(|(f, n)| (f.name().to_string(), n))
            .collect(),
        features: (0..space.num_features())
            .map(|id| Feature {
                id,
                name: space.feature_name(id),
                family: space
                    .feature_family(id)
                    .map_or("?", |f| f.name())
                    .to_string(),
            })
            .collect(),
    };
    if args.json {
        return super::print_json(&catalog);
    }
    for f in &catalog.features {
        println!("{:>5}  {:<22} {}", f.id, f.family, f.name);
    }
    println!();
    for (family, n) in &catalog.families {
        println!("{family:<22} {n:>5}");
    }
    println!(
        "{:<22} {:>5} features from {} observation functions ({})",
        "total", catalog.total, catalog.observation_functions, catalog.feature_set
    );
    Ok(())
}
