//! A rare label: one team's players carry a role on under 5 % of frames, the other team's
//! never. A model that never names the role errs on under 5 % of frames and wins a contest of
//! error rates; picked by macro-F1 on the same hold-out, the path's model finds the role.

use seeker_crf::agent::AgentDecoder;
use seeker_crf::metrics::{Criterion, score};
use seeker_crf::space::SpaceData;
use seeker_experiments::agent_path::{AgentPathSetup, Selector, holdout_scores, walk};
use seeker_features::agent_catalog::AgentCatalog;
use seeker_features::space::synthetic::ball_game;
use seeker_features::space::{CandidateSpace, Sizes, SpaceSpec};
use seeker_frames::{LABEL_NONE, TrackFrame};

/// The role: team 0's holder in the box it attacks (within 2 m of the goal at +x); the
/// synthetic game's players wander the whole field, so it holds on a few percent of frames.
const BOX_MM: f32 = 2000.0;
const GOAL_X_MM: f32 = 6000.0;

fn rare_game(frames: usize, seed: u64) -> Vec<TrackFrame> {
    let mut game = ball_game(6, frames, seed);
    for f in &mut game {
        let holder = usize::from(f.header.truth_label);
        let a = f.agents[holder];
        let in_box = a.present() && (a.x - GOAL_X_MM).hypot(a.y) <= BOX_MM;
        f.header.truth_label = if in_box && a.team == 0 {
            holder as u8
        } else {
            LABEL_NONE
        };
    }
    game
}

#[test]
fn macro_f1_finds_a_rare_role_that_the_error_rate_hides() {
    let sizes = Sizes {
        field_length_mm: 12_000.0,
        field_width_mm: 9000.0,
        agent_radius_mm: 90.0,
        rate_hz: 60.0,
    };
    let (train, holdout, test) = (
        rare_game(4800, 41),
        rare_game(4800, 42),
        rare_game(4800, 43),
    );
    let share = |g: &[TrackFrame]| {
        g.iter()
            .filter(|f| f.header.truth_label != LABEL_NONE)
            .count() as f64
            / g.len() as f64
    };
    for g in [&train, &holdout, &test] {
        let s = share(g);
        assert!(s > 0.005 && s < 0.05, "the role is rare but present: {s}");
        assert!(
            g.iter()
                .filter(|f| f.header.truth_label != LABEL_NONE)
                .all(|f| f.agents[usize::from(f.header.truth_label)].team == 0),
            "team 1 never holds it"
        );
    }
    let task = AgentCatalog::Holder;
    let spec = SpaceSpec::of_data(task, sizes, &[&train]).unwrap();
    let space = CandidateSpace::new(spec).unwrap();
    let train_data = SpaceData::new(space.clone(), &[&train], 600).unwrap();
    let holdout_data = SpaceData::new(space.clone(), &[&holdout], usize::MAX).unwrap();
    let test_data = SpaceData::new(space, &[&test], usize::MAX).unwrap();
    // One path, λ* picked on the hold-out by either criterion.
    let mut setup = AgentPathSetup::new(task, train_data.frames());
    // Coarse steps, and no further than five past the best hold-out figure: a test's path.
    setup.path.max_steps = 30;
    setup.path.ratio = 0.7;
    setup.path.patience = Some(5);
    setup.select = Selector {
        criterion: Criterion::MacroF1,
        ..setup.select
    };
    let walked = walk(
        &train_data,
        &holdout_data,
        &setup,
        "rare label",
        &mut |_, _| {},
    )
    .expect("a path");
    let mut rows = Vec::new();
    for criterion in [Criterion::MacroF1, Criterion::Error] {
        let best = walked.best_by(criterion);
        let step = &walked.path.steps[best];
        let w = step.dense_weights(walked.candidates);
        let scores = holdout_scores(&test_data, setup.likelihood, &w, AgentDecoder::Filter);
        rows.push((criterion, scores, step.active));
    }
    assert_eq!(walked.best, walked.best_by(Criterion::MacroF1));
    // The live model from the path's selection says what the table's weights say.
    let truth: Vec<u8> = test.iter().map(|f| f.header.truth_label).collect();
    let live = walked.model.decode(&test, AgentDecoder::Filter);
    assert_eq!(score(task, &truth, &live), rows[0].1);
    eprintln!("| picked by | error % | F1 of the role | macro-F1 | selected |");
    for (c, s, active) in &rows {
        eprintln!(
            "| {} | {:.2} | {:.3} | {:.3} | {active} |",
            c.name(),
            100.0 * s.error_rate,
            s.classes[1].f1,
            s.macro_f1
        );
    }
    let (by_f1, by_error) = (&rows[0].1, &rows[1].1);
    let role = &by_f1.classes[1];
    assert_eq!(role.class, "an agent");
    assert!(
        role.f1 >= 0.8,
        "picked by macro-F1, the role's F1 is {}",
        role.f1
    );
    assert!(
        by_error.classes[1].f1 <= role.f1,
        "the error's pick finds the role no better"
    );
}
