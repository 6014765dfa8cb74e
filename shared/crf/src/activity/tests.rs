//! The activity model against brute force and finite differences on small cases, its file
//! against itself, and the live recognizer against the offline decoders.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seeker_features::space::Scale;
use seeker_features::space::activity::{ActivityMeasurer, ActivitySpace, ActivitySpec};
use seeker_frames::{ActivityFrame, TrackFrame};
use seeker_frontend::SoccerSource;
use seeker_soccerworld::{Activity, SoccerConfig};

use super::*;
use crate::agent::argmax;
use crate::chain::ForwardBackward;
use crate::objective::Likelihood;
use crate::path::PathLoss;
use crate::train::Loss;

fn classes() -> (Vec<String>, Vec<bool>) {
    (
        Activity::ALL.iter().map(|a| a.name().to_string()).collect(),
        Activity::ALL.iter().map(|a| a.has_target()).collect(),
    )
}

/// `frames` frames of a division B game from `skip` on, with only the agents `keep`.
fn game(
    seed: u64,
    skip: usize,
    frames: usize,
    keep: &[usize],
) -> (Vec<TrackFrame>, Vec<ActivityFrame>) {
    let cfg = SoccerConfig::division_b();
    let mut source = SoccerSource::new(cfg, seed).unwrap();
    let (mut tracks, mut acts) = (Vec::new(), Vec::new());
    for k in 0..skip + frames {
        let (t, a, _) = source.next_frame(None);
        if k < skip {
            continue;
        }
        let (mut t2, mut a2) = (t, a);
        if !keep.is_empty() {
            t2.num_agents = keep.len() as u32;
            a2.num_agents = keep.len() as u32;
            for (slot, &i) in keep.iter().enumerate() {
                t2.agents[slot] = t.agents[i];
                a2.activity[slot] = a.activity[i];
                a2.target[slot] = keep
                    .iter()
                    .position(|&j| Some(j) == a.target_of(i))
                    .map_or(seeker_frames::LABEL_NONE, |p| p as u8);
            }
        }
        tracks.push(t2);
        acts.push(a2);
    }
    (tracks, acts)
}

/// Division B's space, its top speeds fixed (a short game's own would differ test to test).
fn space_of(_tracks: &[TrackFrame]) -> ActivitySpace {
    let cfg = SoccerConfig::division_b();
    ActivitySpace::new(ActivitySpec {
        scale: Scale {
            field_length_mm: cfg.field.length_mm,
            field_width_mm: cfg.field.width_mm,
            agent_radius_mm: cfg.robot_radius_mm,
            rate_hz: cfg.rate_hz,
            top_speed_mm_s: 2000.0,
            ball_top_speed_mm_s: 6500.0,
        },
        teams: 2,
        ball: true,
    })
    .unwrap()
}

fn data(tracks: &[TrackFrame], acts: &[ActivityFrame], length: usize) -> ActivityData {
    let (names, relational) = classes();
    let space = space_of(tracks);
    let field = space.spec.scale.field();
    ActivityData::new(
        space,
        names,
        relational,
        &[Labelled {
            field,
            frames: tracks,
            activities: acts,
        }],
        length,
        1,
    )
    .unwrap()
}

fn random_weights(n: usize, scale: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            if rng.random::<f64>() < 0.3 {
                rng.random_range(-scale..scale)
            } else {
                0.0
            }
        })
        .collect()
}

/// A class's unary score from the candidates' definitions, one feature at a time: what the
/// prefix sums must equal.
fn unary_by_definition(
    space: &ActivitySpace,
    w: &[f64],
    m: &ActivityMeasurer,
    i: usize,
    classes: usize,
) -> Vec<f64> {
    let r_n = space.row_candidates();
    (0..classes)
        .map(|c| {
            (0..r_n)
                .filter(|&id| {
                    let (r, k) = space.locate(id);
                    space.ladders[r].fires(m.value(space.rows[r], i), k)
                })
                .map(|id| w[c * r_n + id])
                .sum()
        })
        .collect()
}

#[test]
fn marginals_filter_and_viterbi_equal_brute_force_over_two_agents() {
    // Two agents of opposite teams, three frames, nine classes: 9⁶ joint labellings.
    let (tracks, acts) = game(3, 200, 3, &[2, 8]);
    let d = data(&tracks, &acts, 100);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    let w = random_weights(layout.len(), 1.5, 7);
    let model = CompiledActivity::new(
        d.space.clone(),
        &d.relational,
        w.clone(),
        vec![0.0; layout.target_len()],
    );
    let k = layout.classes;
    let mut m = ActivityMeasurer::new(&d.space);
    let mut unary = vec![vec![0.0; 3 * k]; 2];
    for (t, f) in tracks.iter().enumerate() {
        m.take(f);
        for (i, u) in unary.iter_mut().enumerate() {
            let by_def = unary_by_definition(&d.space, &w, &m, i, k);
            let mut row = vec![0u8; d.space.rows.len()];
            m.row_counts(&d.space, i, &mut row);
            let mut fast = vec![0.0; k];
            model.unary(&row, &mut fast);
            for c in 0..k {
                assert!((by_def[c] - fast[c]).abs() < 1e-9, "{t} {i} {c}");
            }
            u[t * k..(t + 1) * k].copy_from_slice(&by_def);
        }
    }
    let trans = model.transitions().to_vec();
    // Brute force over the joint labelling of both agents' three frames.
    let mut joint = vec![0.0; 2 * 3 * k];
    let mut filtered = vec![vec![0.0; 3 * k]; 2];
    let mut best = (f64::NEG_INFINITY, [0usize; 6]);
    let mut z = 0.0;
    let total = k.pow(6);
    for code in 0..total {
        let mut y = [0usize; 6];
        let mut c = code;
        for v in &mut y {
            *v = c % k;
            c /= k;
        }
        let mut score = 0.0;
        for a in 0..2 {
            for t in 0..3 {
                score += unary[a][t * k + y[a * 3 + t]];
                if t > 0 {
                    score += trans[y[a * 3 + t - 1] * k + y[a * 3 + t]];
                }
            }
        }
        if score > best.0 {
            best = (score, y);
        }
        let p = score.exp();
        z += p;
        for a in 0..2 {
            for t in 0..3 {
                joint[(a * 3 + t) * k + y[a * 3 + t]] += p;
            }
        }
    }
    for v in &mut joint {
        *v /= z;
    }
    // The filter at t: the chain up to t alone (one agent's; the other sums out).
    for (a, f) in filtered.iter_mut().enumerate() {
        for t in 0..3 {
            let mut zt = 0.0;
            let mut here = vec![0.0; k];
            for code in 0..k.pow(t as u32 + 1) {
                let mut y = vec![0usize; t + 1];
                let mut c = code;
                for v in &mut y {
                    *v = c % k;
                    c /= k;
                }
                let mut s = 0.0;
                for u in 0..=t {
                    s += unary[a][u * k + y[u]];
                    if u > 0 {
                        s += trans[y[u - 1] * k + y[u]];
                    }
                }
                zt += s.exp();
                here[y[t]] += s.exp();
            }
            for c in 0..k {
                f[t * k + c] = here[c] / zt;
            }
        }
    }
    for (a, stream) in d.table.streams.iter().enumerate() {
        let filter = model.marginals(&d.table, stream.rows.clone(), AgentDecoder::Filter);
        let viterbi = model.marginals(&d.table, stream.rows.clone(), AgentDecoder::Viterbi);
        let mut fb = ForwardBackward::default();
        fb.run(k, &unary[a], &trans.repeat(3));
        let mut smoothed = vec![0.0; k];
        for t in 0..3 {
            fb.marginal(t, &mut smoothed);
            for c in 0..k {
                let brute = joint[(a * 3 + t) * k + c];
                assert!((smoothed[c] - brute).abs() < 1e-9, "smoothed {a} {t} {c}");
                assert!(
                    (filter[t][c] - filtered[a][t * k + c]).abs() < 1e-9,
                    "filter {a} {t} {c}"
                );
            }
            assert_eq!(argmax(&viterbi[t]), best.1[a * 3 + t], "viterbi {a} {t}");
        }
    }
    // The joint likelihood's loss is −log P(Y | X) of the truth, by brute force too.
    let objective = ActivityObjective::new(&d, Likelihood::Joint);
    let mut g = vec![0.0; layout.len()];
    let nll = objective.value_and_gradient(&w, &mut g);
    let truth: Vec<usize> = d.labels.iter().map(|&l| usize::from(l)).collect();
    let mut score = 0.0;
    for a in 0..2 {
        for t in 0..3 {
            score += unary[a][t * k + truth[a * 3 + t]];
            if t > 0 {
                score += trans[truth[a * 3 + t - 1] * k + truth[a * 3 + t]];
            }
        }
    }
    assert!(
        (nll - (z.ln() - score)).abs() < 1e-9,
        "{nll} against {}",
        z.ln() - score
    );
}

fn check_gradient(loss: &dyn Loss, w: &[f64], probes: &[usize]) {
    let mut g = vec![0.0; w.len()];
    loss.value_and_gradient(w, &mut g);
    let mut scratch = vec![0.0; w.len()];
    for &j in probes {
        let h = 1e-5;
        let mut plus = w.to_vec();
        plus[j] += h;
        let mut minus = w.to_vec();
        minus[j] -= h;
        let numeric = (loss.value_and_gradient(&plus, &mut scratch)
            - loss.value_and_gradient(&minus, &mut scratch))
            / (2.0 * h);
        assert!(
            (numeric - g[j]).abs() <= 1e-5 * (1.0 + numeric.abs()),
            "weight {j}: analytic {} against {numeric}",
            g[j]
        );
    }
}

#[test]
fn both_likelihoods_and_the_targets_have_their_finite_difference_gradients() {
    let (tracks, acts) = game(5, 300, 40, &[]);
    let d = data(&tracks, &acts, 15);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    let w = random_weights(layout.len(), 0.3, 11);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // Probe a weight that is zero, nonzero, a transition, and random ones.
    let mut probes: Vec<usize> = (0..25).map(|_| rng.random_range(0..layout.len())).collect();
    probes.extend([layout.transition(2, 2), layout.transition(3, 5), 0]);
    for likelihood in [Likelihood::Joint, Likelihood::Filter] {
        check_gradient(&ActivityObjective::new(&d, likelihood), &w, &probes);
    }
    assert!(d.items() > 20, "{} relation items", d.items());
    let targets = TargetObjective::new(&d);
    let v = random_weights(layout.target_len(), 0.5, 13);
    let probes: Vec<usize> = (0..25)
        .map(|_| rng.random_range(0..layout.target_len()))
        .chain([layout.targets.stride - 1])
        .collect();
    check_gradient(&targets, &v, &probes);
}

#[test]
fn a_fit_view_gives_the_value_and_the_touched_gradient_of_the_whole() {
    let (tracks, acts) = game(5, 300, 30, &[]);
    let d = data(&tracks, &acts, 15);
    let objective = ActivityObjective::new(&d, Likelihood::Filter);
    let n = objective.num_features();
    let mut w = vec![0.0; n];
    w[3] = 0.4;
    w[layout_transition(&objective)] = 1.0;
    let touched: Vec<bool> = (0..n).map(|j| j % 5 == 0 || w[j] != 0.0).collect();
    let view = objective.fit_view(touched.clone());
    let (mut g, mut gv) = (vec![0.0; n], vec![0.0; n]);
    let whole = objective.value_and_gradient(&w, &mut g);
    let part = view.value_and_gradient(&w, &mut gv);
    assert!((whole - part).abs() < 1e-9 * whole.abs());
    for j in (0..n).filter(|&j| touched[j]) {
        assert!((g[j] - gv[j]).abs() < 1e-9 * (1.0 + g[j].abs()), "{j}");
    }
}

fn layout_transition(o: &ActivityObjective) -> usize {
    o.layout.transition(1, 1)
}

#[test]
fn the_file_round_trips_and_refuses_another_space() {
    let (tracks, acts) = game(5, 300, 10, &[]);
    let d = data(&tracks, &acts, 15);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    let mut model = CompiledActivity::new(
        d.space.clone(),
        &d.relational,
        random_weights(layout.len(), 1.0, 1),
        random_weights(layout.target_len(), 1.0, 2),
    );
    model.exclusive = d.relational.clone();
    let file = ActivityModel::of_compiled(&model, &d.classes, serde_json::json!({"test": 1}));
    let text = serde_json::to_string(&file).unwrap();
    let back: ActivityModel = serde_json::from_str(&text).unwrap();
    let again = back.compile().unwrap();
    assert_eq!(again.weights, model.weights);
    assert_eq!(again.target_weights, model.target_weights);
    assert_eq!(again.exclusive, model.exclusive);
    // A file from before the flags couples nothing; flags that do not fit are refused.
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    old.as_object_mut().unwrap().remove("exclusive");
    let old: ActivityModel = serde_json::from_value(old).unwrap();
    assert_eq!(
        old.compile().unwrap().exclusive,
        vec![false; d.classes.len()]
    );
    let mut other = back.clone();
    other.exclusive.pop();
    assert!(matches!(
        other.compile(),
        Err(ActivityModelError::Exclusive { .. })
    ));
    let mut other = back.clone();
    let plain = d.relational.iter().position(|r| !r).unwrap();
    other.exclusive[plain] = true;
    let e = other.compile().unwrap_err().to_string();
    assert!(e.contains("names a target"), "{e}");
    let mut other = back.clone();
    other.fingerprint ^= 1;
    assert!(matches!(
        other.compile(),
        Err(ActivityModelError::Fingerprint { .. })
    ));
    let mut other = back.clone();
    other.weights[0].1 = "agent:speed<=99m/s".into();
    let e = other.compile().unwrap_err().to_string();
    assert!(e.contains("agent:speed<=99m/s"), "{e}");
    let mut other = back;
    other.transitions.pop();
    assert!(matches!(
        other.compile(),
        Err(ActivityModelError::Transitions { .. })
    ));
}

#[test]
fn the_live_recognizer_gives_the_offline_filter_and_targets_frame_for_frame() {
    let (tracks, acts) = game(4, 100, 120, &[]);
    let d = data(&tracks, &acts, 200);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    let model = CompiledActivity::new(
        d.space.clone(),
        &d.relational,
        random_weights(layout.len(), 0.5, 21),
        random_weights(layout.target_len(), 0.5, 22),
    );
    let offline: Vec<Vec<Vec<f64>>> = d
        .table
        .streams
        .iter()
        .map(|s| model.marginals(&d.table, s.rows.clone(), AgentDecoder::Filter))
        .collect();
    let mut live = ActivityRecognizer::new(&model).expect("a live model");
    let mut measurer = ActivityMeasurer::new(&d.space);
    let mut answers = Vec::new();
    let mut pair = vec![0u8; d.space.pairs.len()];
    let mut named = 0;
    for (t, f) in tracks.iter().enumerate() {
        live.process(f, &mut answers);
        measurer.take(f);
        assert_eq!(answers.len(), 12);
        for (i, a) in answers.iter().enumerate() {
            assert_eq!(a.marginals, offline[i][t], "agent {i} frame {t}");
            assert_eq!(a.class, Some(argmax(&offline[i][t])));
            // The target by brute force over the others and none.
            let expected = layout.relational_index(argmax(&a.marginals)).and_then(|r| {
                let mut best = (model.none_score(r), None);
                for j in (0..12).filter(|&j| j != i) {
                    measurer.pair_counts(&d.space, i, j, &mut pair);
                    let s: f64 = (0..d.space.pair_candidates())
                        .filter(|&id| {
                            let (q, k) = d.space.locate_pair(id);
                            pair[q] as usize > k
                        })
                        .map(|id| model.target_weights[r * layout.targets.stride + id])
                        .sum();
                    if s > best.0 {
                        best = (s, Some(j));
                    }
                }
                best.1
            });
            assert_eq!(a.target, expected, "agent {i} frame {t}");
            named += usize::from(a.target.is_some());
        }
    }
    assert!(named > 0, "some targets are named");
}

/// An exclusive class's targets, decided together: distinct, and the best set of distinct
/// targets by brute force over every injective choice (none may be shared).
#[test]
fn coupled_targets_are_the_best_distinct_set_by_brute_force() {
    let (tracks, acts) = game(4, 100, 120, &[]);
    let d = data(&tracks, &acts, 200);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    // Flat class weights but the biases put several agents in each relational class at once,
    // and the target weights make them want the same others.
    let mut model = CompiledActivity::new(
        d.space.clone(),
        &d.relational,
        random_weights(layout.len(), 0.05, 41),
        random_weights(layout.target_len(), 0.5, 42),
    );
    model.exclusive = d.relational.clone();
    let mut alone_model = model.clone();
    alone_model.exclusive.fill(false);
    let mut live = ActivityRecognizer::new(&model).unwrap();
    let mut alone = ActivityRecognizer::new(&alone_model).unwrap();
    let mut measurer = ActivityMeasurer::new(&d.space);
    let (mut answers, mut alone_answers) = (Vec::new(), Vec::new());
    let mut pair = vec![0u8; d.space.pairs.len()];
    let (mut checked, mut conflicts) = (0, 0);
    for f in &tracks {
        live.process(f, &mut answers);
        alone.process(f, &mut alone_answers);
        measurer.take(f);
        for class in 0..layout.classes {
            let Some(r) = layout.relational_index(class) else {
                continue;
            };
            let deciders: Vec<usize> = (0..12)
                .filter(|&i| answers[i].class == Some(class))
                .collect();
            // score[a][j]: decider a naming j (12 is none).
            let score: Vec<Vec<f64>> = deciders
                .iter()
                .map(|&i| {
                    (0..=12)
                        .map(|j| {
                            if j == 12 {
                                return model.none_score(r);
                            }
                            if j == i {
                                return f64::NEG_INFINITY;
                            }
                            measurer.pair_counts(&d.space, i, j, &mut pair);
                            model.target_score(r, &pair)
                        })
                        .collect()
                })
                .collect();
            let named: Vec<Option<usize>> = deciders.iter().map(|&i| answers[i].target).collect();
            let mut seen = std::collections::HashSet::new();
            for t in named.iter().flatten() {
                assert!(
                    seen.insert(*t),
                    "class {class}: {t} named twice in {named:?}"
                );
            }
            let got: f64 = named
                .iter()
                .zip(&score)
                .map(|(t, s)| s[t.unwrap_or(12)])
                .sum();
            let alone_named: Vec<Option<usize>> =
                deciders.iter().map(|&i| alone_answers[i].target).collect();
            let mut distinct = std::collections::HashSet::new();
            if alone_named.iter().flatten().any(|t| !distinct.insert(*t)) {
                conflicts += 1;
            } else {
                // Without a conflict, deciding together changes nothing.
                assert_eq!(named, alone_named);
            }
            if deciders.len() > 5 {
                continue;
            }
            fn best(a: usize, score: &[Vec<f64>], used: &mut [bool; 12]) -> f64 {
                if a == score.len() {
                    return 0.0;
                }
                let mut b = score[a][12] + best(a + 1, score, used);
                for j in 0..12 {
                    if !used[j] && score[a][j].is_finite() {
                        used[j] = true;
                        b = b.max(score[a][j] + best(a + 1, score, used));
                        used[j] = false;
                    }
                }
                b
            }
            let want = best(0, &score, &mut [false; 12]);
            assert!(
                (got - want).abs() < 1e-9,
                "class {class}: {got} against the best {want}"
            );
            checked += usize::from(deciders.len() > 1);
        }
    }
    assert!(
        checked > 20,
        "only {checked} frames had two or more deciders to check"
    );
    assert!(
        conflicts > 0,
        "no frame had two agents wanting one target: the test tests nothing"
    );
}

#[test]
fn a_class_is_exclusive_until_two_agents_name_one_target_in_a_frame() {
    let (tracks, mut acts) = game(4, 100, 120, &[]);
    let (_, relational) = classes();
    let marking = Activity::ALL
        .iter()
        .position(|a| *a == Activity::Marking)
        .unwrap();
    let field = space_of(&tracks).spec.scale.field();
    let of = |acts: &[ActivityFrame]| {
        exclusive_of(
            &relational,
            &[Labelled {
                field,
                frames: &tracks,
                activities: acts,
            }],
        )
    };
    // The plays never put two markers on one opponent; classes without targets never are.
    let exclusive = of(&acts);
    assert!(exclusive[marking]);
    assert!(exclusive.iter().zip(&relational).all(|(e, r)| !e || *r));
    // One frame where two robots mark one opponent.
    let frame = &mut acts[60];
    let markers: Vec<usize> = (0..frame.num_agents as usize)
        .filter(|&i| frame.activity_of(i) == Some(marking))
        .collect();
    assert!(markers.len() >= 2, "frame 60 has {} markers", markers.len());
    frame.target[markers[1]] = frame.target[markers[0]];
    assert!(!of(&acts)[marking]);
}

#[test]
fn bad_recordings_are_refused_with_where_and_what() {
    let (tracks, mut acts) = game(5, 0, 10, &[]);
    let (names, relational) = classes();
    let space = space_of(&tracks);
    let make = |acts: &[ActivityFrame]| {
        ActivityData::new(
            space.clone(),
            names.clone(),
            relational.clone(),
            &[Labelled {
                field: space.spec.scale.field(),
                frames: &tracks,
                activities: acts,
            }],
            10,
            1,
        )
    };
    assert!(matches!(
        make(&acts[..9]),
        Err(ActivityDataError::Lengths {
            frames: 10,
            activities: 9,
            ..
        })
    ));
    acts[4].target[3] = 3;
    assert_eq!(
        make(&acts).unwrap_err(),
        ActivityDataError::SelfTarget {
            recording: 0,
            index: 4,
            agent: 3
        }
    );
    acts[4].target[3] = seeker_frames::LABEL_NONE;
    acts[6].t_frame += 0.5;
    assert!(make(&acts).unwrap_err().to_string().contains("frame 6"));
    acts[6].t_frame -= 0.5;
    acts[2].num_classes = 4;
    assert!(matches!(
        make(&acts),
        Err(ActivityDataError::Classes {
            index: 2,
            found: 4,
            expected: 9,
            ..
        })
    ));
    for a in &mut acts {
        a.num_classes = 9;
        a.activity.fill(seeker_frames::LABEL_UNKNOWN);
    }
    assert_eq!(make(&acts).unwrap_err(), ActivityDataError::NoLabels);
}

#[test]
fn the_feature_servers_counts_are_the_measurers_for_every_agent_and_pair() {
    let (mut tracks, acts) = game(6, 50, 300, &[]);
    // Agent 4 leaves for a while, and agent 7 for a frame: their counts are 0 then, and the
    // others' pairs and team quantities are measured without them.
    for (t, f) in tracks.iter_mut().enumerate() {
        if (100..140).contains(&t) {
            f.agents[4].status = seeker_frames::TRACK_UNTRACKED;
        }
        if t == 120 {
            f.agents[7].status = seeker_frames::TRACK_UNTRACKED;
        }
    }
    let d = data(&tracks, &acts, 300);
    let layout = ActivityLayout::new(&d.space, &d.relational);
    // Every target weight set: every pair quantity selected, those of a team and the other
    // (measured once per team) and the symmetric ones (once per unordered pair) among them.
    let model = CompiledActivity::new(
        d.space.clone(),
        &d.relational,
        random_weights(layout.len(), 0.5, 31),
        vec![0.1; layout.target_len()],
    );
    assert_eq!(model.selected_pairs(), d.space.pairs.len());
    assert!(d.space.pairs.iter().any(|q| q.of_team_and_other()));
    assert!(d.space.pairs.iter().any(|q| q.symmetric()));
    assert!(model.active.iter().any(|&q| d.space.rows[q].of_team()));
    assert!(model.active.iter().any(|&q| !d.space.rows[q].of_team()));
    let mut features = ActivityFeatures::new(&model).unwrap();
    let mut measurer = ActivityMeasurer::new(&d.space);
    let mut out: Box<ActivityFeatureFrame> = Box::new(bytemuck::Zeroable::zeroed());
    let (mut row, mut pair) = (
        vec![0u8; d.space.rows.len()],
        vec![0u8; d.space.pairs.len()],
    );
    let zeros = vec![0u8; d.space.pairs.len()];
    let mut absent = 0;
    for (t, f) in tracks.iter().enumerate() {
        features.measure(f, &mut out);
        measurer.take(f);
        assert_eq!(out.num_agents, 12);
        for i in 0..12 {
            assert_eq!(out.present(i), measurer.present(i), "frame {t} agent {i}");
            if !measurer.present(i) {
                absent += 1;
                assert!(out.row(i).iter().all(|&c| c == 0), "frame {t} agent {i}");
            }
            measurer.row_counts(&d.space, i, &mut row);
            for &q in &model.active {
                let want = if measurer.present(i) { row[q] } else { 0 };
                assert_eq!(out.row(i)[q], want, "frame {t} agent {i} row {q}");
            }
            for j in (0..12).filter(|&j| j != i) {
                if measurer.present(i) && measurer.present(j) {
                    measurer.pair_counts(&d.space, i, j, &mut pair);
                    assert_eq!(out.pair(i, j), &pair[..], "frame {t} pair ({i}, {j})");
                } else {
                    assert_eq!(out.pair(i, j), &zeros[..], "frame {t} pair ({i}, {j})");
                }
            }
        }
    }
    assert_eq!(absent, 41);
}

#[test]
fn the_activity_filter_in_probabilities_is_the_log_space_filter_up_to_rounding() {
    // Nine classes, transitions from mild to past the probability space's safe bound (there
    // the filter steps in logs), unaries with near-certain frames: against chain::Filter.
    let k = 9;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut in_logs = 0;
    for scale in [0.5, 8.0, 60.0, 400.0] {
        let transitions: Vec<f64> = (0..k * k)
            .map(|_| rng.random_range(-scale..scale))
            .collect();
        let exp: Vec<f64> = transitions.iter().map(|p| p.exp()).collect();
        let mut fast = crate::agent::AgentFilter::of_fixed_pairs(k, &transitions);
        let mut reference = crate::chain::Filter::new(k);
        in_logs += usize::from(transitions.iter().any(|p| p.abs() > 230.0));
        for t in 0..300 {
            if t == 150 {
                fast.reset();
                reference.reset();
            }
            let unary: Vec<f64> = (0..k).map(|_| rng.random_range(-30.0..30.0)).collect();
            let want = reference.step(&unary, &transitions).to_vec();
            let got = fast.step(&unary, &exp, |log| log.copy_from_slice(&transitions));
            for (c, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!(
                    (g - w).abs() <= 1e-12 + 1e-9 * w,
                    "scale {scale} frame {t} class {c}: {g} against {w}"
                );
            }
        }
    }
    assert_eq!(in_logs, 1, "one model past the bound");
}
