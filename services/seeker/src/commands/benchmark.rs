//! `seeker benchmark`: Seeker against the methods a user would otherwise pick, on the same
//! frames.

use std::path::PathBuf;

use anyhow::{Context, Result};

#[derive(clap::Subcommand)]
pub enum Command {
    /// Real labelled football (tests/data/real): the ball holder and the team in possession,
    /// trained on one half and tested on the other; writes <out>/real-data.{json,md,png,svg}.
    Real(RealArgs),
    /// Simulated robot soccer: every robot's activity and target on unseen games, judged per
    /// class; writes <out>/soccer-activities-<division>.{json,md}.
    Soccer(SoccerArgs),
}

#[derive(clap::Args)]
pub struct SoccerArgs {
    /// The division: b (6 against 6) or a (11 against 11).
    #[arg(long, default_value = "b", value_parser = ["b", "a"])]
    division: String,
    /// The games' seeds (unseen by any model trained on other seeds).
    #[arg(long, value_delimiter = ',', default_value = "101,102,103")]
    seeds: Vec<u64>,
    /// Seconds of each game.
    #[arg(long, default_value_t = 300.0, value_parser = seeker_process::bounds::give_up_seconds)]
    seconds: f64,
    /// The test games' tracks: the true states (sim) or the cameras, the EKF and the ball
    /// filter (vision).
    #[arg(long, value_enum, default_value = "sim")]
    source: super::dataset::Source,
    /// The training and hold-out games' source (default: --source's); --train-source sim
    /// --source vision is the paper's Table II transfer, for activities.
    #[arg(long, value_enum)]
    train_source: Option<super::dataset::Source>,
    /// The activity CRF's training games' seeds.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    train_seeds: Vec<u64>,
    /// The games both λ* are chosen on (macro-F1 for the classes, right targets for the
    /// relations).
    #[arg(long, value_delimiter = ',', default_value = "4,5")]
    holdout_seeds: Vec<u64>,
    /// Seconds of each training and hold-out game.
    #[arg(long, default_value_t = 300.0, value_parser = seeker_process::bounds::give_up_seconds)]
    train_seconds: f64,
    /// Score this trained activity model (a `--save-model` file) instead of training one.
    #[arg(long, value_name = "FILE", conflicts_with = "rules_only")]
    model: Option<PathBuf>,
    /// Write the trained activity model here (JSON).
    #[arg(long, value_name = "FILE")]
    save_model: Option<PathBuf>,
    /// Score the rules alone (no activity CRF).
    #[arg(long)]
    rules_only: bool,
    /// A Python with python-crfsuite (`pip install -r tools/real-data/requirements.txt`): adds
    /// its rows, one sequence per robot in the activity model's space, fitted on the training
    /// games (c1 chosen on the hold-out games) by benches/crfsuite_real.py.
    #[arg(long, value_name = "PYTHON", conflicts_with = "rules_only")]
    crfsuite: Option<PathBuf>,
    /// Directory for the report.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
pub struct RealArgs {
    /// The converted data (tests/data/real/README.md).
    #[arg(long, default_value = "tests/data/real")]
    data: PathBuf,
    /// Directory for real-data.{json,md,png,svg}.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// The smoke test: the first 1,800 frames of each stream.
    #[arg(long)]
    quick: bool,
    /// A Python with python-crfsuite (`pip install -r tools/real-data/requirements.txt`): adds
    /// its rows, fitted by benches/crfsuite_real.py on the same frames and bits. Without it
    /// they are missing, and the report says so.
    #[arg(long, value_name = "PYTHON")]
    crfsuite: Option<PathBuf>,
    /// Also write Seeker's models here, one per task and training half
    /// (`team-skillcorner-p1.model`, …): the live classifier runs them
    /// (`deploy/pipeline.sh --model`).
    #[arg(long, value_name = "DIR")]
    save_models: Option<PathBuf>,
    /// Seeker's agent models to run: the hand-written catalogs (ℓ2), the spaces generated
    /// from each stream's sizes (the ℓ1 path selects; the holder's takes minutes a half), or
    /// both.
    #[arg(long, value_enum, default_value = "both")]
    space: SpacesArg,
    /// An earlier report of the same frames (its real-data.json): every method this run has no
    /// rows of keeps that report's rows, named as kept in the table (python-crfsuite's tuned
    /// grid need not be fitted again to re-score Seeker). Repeat it; the first file that has a
    /// method gives its rows.
    #[arg(long, value_name = "REPORT")]
    keep_rows_from: Vec<PathBuf>,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SpacesArg {
    Catalog,
    Generated,
    Both,
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Soccer(args) => soccer(args),
        Command::Real(args) => {
            // The peer's data files live only as long as the run.
            let work = tempfile::Builder::new()
                .prefix("seeker-crfsuite-")
                .tempdir()
                .context("cannot make a directory for python-crfsuite's files")?;
            let peer = args.crfsuite.map(|python| seeker_experiments::real::Peer {
                python,
                work: work.path().to_path_buf(),
            });
            use seeker_experiments::real::Spaces;
            let spaces = match args.space {
                SpacesArg::Catalog => Spaces::Catalog,
                SpacesArg::Generated => Spaces::Generated,
                SpacesArg::Both => Spaces::Both,
            };
            // Read first: a bad file fails before the benchmark's minutes.
            let earlier = args
                .keep_rows_from
                .iter()
                .map(|path| Ok((path, seeker_experiments::real::RealReport::read(path)?)))
                .collect::<Result<Vec<_>>>()?;
            let mut report = seeker_experiments::real::benchmark_of(
                &args.data,
                args.quick,
                peer.as_ref(),
                spaces,
            )?;
            for (path, earlier) in &earlier {
                report.keep_rows_from(earlier, &path.display().to_string())?;
            }
            report.write(&args.out)?;
            if let Some(dir) = &args.save_models {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
                for (name, model) in &report.models {
                    seeker_crf::file::save(model, &dir.join(format!("{name}.model")))?;
                }
            }
            if args.json {
                return super::print_json(&report);
            }
            print!("{}", report.markdown());
            Ok(())
        }
    }
}

/// The activity model the benchmark scores: a saved one, one trained now (and saved where
/// asked), or none.
fn soccer_model(
    args: &SoccerArgs,
    config: &seeker_soccerworld::SoccerConfig,
) -> Result<(
    Option<seeker_crf::activity::CompiledActivity>,
    Option<seeker_experiments::soccer::TrainingSummary>,
)> {
    use seeker_crf::activity::ActivityModel;
    use seeker_experiments::soccer::{TrainGames, activity_model};
    if args.rules_only {
        return Ok((None, None));
    }
    let unseen = |games: &TrainGames| match games
        .train_seeds
        .iter()
        .chain(&games.holdout_seeds)
        .find(|s| args.seeds.contains(s))
    {
        Some(seed) => anyhow::bail!(
            "seed {seed} is both a test game and a training or hold-out game: the test games must be unseen"
        ),
        None => Ok(()),
    };
    if let Some(path) = &args.model {
        let (file, model) = seeker_crf::file::load_activity(path)?;
        // What the file says of its training, where it is the soccer world's.
        let summary: Option<activity_model::TrainingSummary> =
            serde_json::from_value(file.training).ok();
        if let Some(games) = summary.as_ref().and_then(|s| s.games.as_ref()) {
            unseen(games)?;
        }
        return Ok((Some(model), summary));
    }
    let games = TrainGames {
        train_seeds: args.train_seeds.clone(),
        holdout_seeds: args.holdout_seeds.clone(),
        seconds: args.train_seconds,
        source: args.train_source.unwrap_or(args.source).into(),
    };
    unseen(&games)?;
    let bar = crate::progress::bar(
        2 * seeker_crf::activity::training::MAX_STEPS as u64,
        "activity path",
    );
    let (fit, summary) = activity_model::train(config, &games, &mut |what, step| {
        crate::progress::activity_step(&bar, what, step);
    })
    .context("training the activity model")?;
    bar.finish_and_clear();
    if let Some(path) = &args.save_model {
        let file = ActivityModel::of_compiled(
            &fit.model,
            &activity_model::class_names(),
            serde_json::to_value(&summary)?,
        );
        std::fs::write(path, serde_json::to_string_pretty(&file)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok((Some(fit.model), Some(summary)))
}

fn soccer(args: SoccerArgs) -> Result<()> {
    use seeker_experiments::soccer;
    let config = match args.division.as_str() {
        "a" => seeker_soccerworld::SoccerConfig::division_a(),
        _ => seeker_soccerworld::SoccerConfig::division_b(),
    };
    if args.seeds.is_empty() {
        anyhow::bail!("--seeds: expected at least one seed");
    }
    let games = soccer::SoccerGames {
        config,
        seeds: args.seeds.clone(),
        seconds: args.seconds,
        source: args.source.into(),
    };
    let (model, training) = soccer_model(&args, &config)?;
    let mut report = soccer::benchmark(&games, model.as_ref()).context("the test games")?;
    report.training = training;
    if let (Some(python), Some(model)) = (&args.crfsuite, &model) {
        // The peer's data files live only as long as the run.
        let work = tempfile::Builder::new()
            .prefix("seeker-crfsuite-")
            .tempdir()
            .context("cannot make a directory for python-crfsuite's files")?;
        let train_source = args.train_source.unwrap_or(args.source).into();
        let peer = seeker_experiments::real::Peer {
            python: python.clone(),
            work: work.path().to_path_buf(),
        };
        let play = |seeds: &[u64], seconds: f64, source: seeker_frontend::SourceKind| {
            seeds
                .iter()
                .map(|&seed| soccer::activity_model::play(&config, source, seed, seconds))
                .collect::<Result<Vec<_>, _>>()
                .context("playing the games")
        };
        let rows = soccer::crfsuite::scores(
            &peer,
            &model.space,
            soccer::activity_model::field(&config),
            &play(&args.train_seeds, args.train_seconds, train_source)?,
            &play(&args.holdout_seeds, args.train_seconds, train_source)?,
            &play(&args.seeds, args.seconds, games.source)?,
        )
        .context("python-crfsuite")?;
        report.methods.extend(rows);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    soccer::write_report(&args.out, &soccer::report_stem(&report), &report)?;
    let md = soccer::markdown(&report);
    if args.json {
        return super::print_json(&report);
    }
    print!("{md}");
    Ok(())
}
