//! The space against itself: the offline table and the feature server's plan give the same
//! bits for the same frames; the memory, kept incrementally, equals the past recomputed from
//! scratch; the quantities are the geometry.

use bytemuck::Zeroable;
use seeker_frames::{MAX_AGENTS, TRACK_UNTRACKED, TRACK_UPDATED, TrackFrame, TrackedAgent};

use super::measure::{Geometry, Measurer};
use super::mod_tests::{ball_spec, tag_spec};
use super::plan::{MODEL_ORDER, PlanExtractor, Selection, masks_of_fires};
use super::synthetic::ball_game;
use super::table::SpaceTable;
use super::*;

/// A tag game of the simulator, with its cameras and tracker.
fn tag_game(robots: usize, frames: usize) -> Vec<TrackFrame> {
    let cfg =
        seeker_frontend::SourceConfig::new(seeker_frontend::SourceKind::Vision).with_robots(robots);
    seeker_frontend::dataset::generate(&cfg, 17, frames as u64)
        .expect("a valid game")
        .0
}

/// Some candidates of every family, as many as a frame carries: every `stride`th of each
/// family, then the rest of the family's budget from its start.
fn some_selection(space: &CandidateSpace, stride: usize) -> Selection {
    let mut w = vec![0.0; space.len()];
    let mut taken = [0usize; 5];
    for block in &space.blocks {
        let f = MODEL_ORDER.iter().position(|&m| m == block.family).unwrap();
        for k in 0..block.len() {
            let id = block.first + k;
            if id % stride == 0 && taken[f] < block.family.capacity() {
                w[id] = 1.0 + id as f64;
                taken[f] += 1;
            }
        }
    }
    Selection::from_weights(space, &w).unwrap().0
}

/// Every candidate of one quantity, in every family, as many as a frame carries: the plan then
/// measures only what that quantity needs, so a part it reads but does not name shows.
fn one_quantity(space: &CandidateSpace, quantity: Quantity) -> Option<Selection> {
    let mut w = vec![0.0; space.len()];
    let mut taken = [0usize; 5];
    for block in space.blocks.iter().filter(|b| b.quantity == quantity) {
        let f = MODEL_ORDER.iter().position(|&m| m == block.family).unwrap();
        for k in 0..block.len() {
            if taken[f] < block.family.capacity() {
                w[block.first + k] = 1.0;
                taken[f] += 1;
            }
        }
    }
    Selection::from_weights(space, &w)
        .ok()
        .map(|s| s.0)
        .filter(|s| !s.is_empty())
}

fn offline_and_live_agree(spec: SpaceSpec, frames: &[TrackFrame], stride: usize) {
    let space = CandidateSpace::new(spec).unwrap();
    let mut table = SpaceTable::new(&space);
    table.append_stream(&space, frames);
    assert_eq!(table.frames(), frames.len());
    let selection = some_selection(&space, stride);
    assert!(selection.len() > 20, "{}", selection.len());
    let fired = selection_agrees(&space, &table, &selection, frames);
    for (f, fired) in MODEL_ORDER.iter().zip(fired) {
        let has = !selection.lists()[MODEL_ORDER.iter().position(|m| m == f).unwrap()].is_empty();
        assert_eq!(fired, has, "{:?}: a selected family fires somewhere", f);
    }
}

/// Each quantity alone: the plan's bits are the table's.
fn each_quantity_alone_agrees(spec: SpaceSpec, frames: &[TrackFrame]) {
    let space = CandidateSpace::new(spec).unwrap();
    let mut table = SpaceTable::new(&space);
    table.append_stream(&space, frames);
    let mut quantities: Vec<Quantity> = space.blocks.iter().map(|b| b.quantity).collect();
    quantities.dedup();
    let mut checked = 0;
    for q in quantities {
        if let Some(selection) = one_quantity(&space, q) {
            selection_agrees(&space, &table, &selection, frames);
            checked += 1;
        }
    }
    assert!(checked > 20, "{checked} quantities checked");
}

/// The plan's masks against the table's fires, frame by frame; which families fired.
fn selection_agrees(
    space: &CandidateSpace,
    table: &SpaceTable,
    selection: &Selection,
    frames: &[TrackFrame],
) -> [bool; 5] {
    let mut live = PlanExtractor::new(selection).unwrap();
    // Rebuilt from the selection's spec alone, the space names the same candidates.
    assert_eq!(live.space().names(), space.names());
    let (_, ids) = selection.resolve().unwrap();
    let mut fired_somewhere = [false; 5];
    for (t, frame) in frames.iter().enumerate() {
        let online = live.masks(frame);
        let offline = masks_of_fires(space, &ids, &table.frame(t));
        let slots = online.agents as usize;
        assert_eq!(offline.agents, online.agents, "frame {t}");
        assert_eq!(offline.present, online.present, "frame {t}");
        for s in 0..slots {
            assert_eq!(
                offline.unary[s], online.unary[s],
                "frame {t} slot {s} unary"
            );
            assert_eq!(offline.stay[s], online.stay[s], "frame {t} slot {s} stay");
            assert_eq!(
                offline.enter[s], online.enter[s],
                "frame {t} slot {s} enter"
            );
            assert_eq!(
                offline.leave[s], online.leave[s],
                "frame {t} slot {s} leave"
            );
            for i in 0..slots {
                let p = s * MAX_AGENTS + i;
                assert_eq!(offline.pair[p], online.pair[p], "frame {t} pair {s}→{i}");
                fired_somewhere[1] |= online.pair[p] != 0;
            }
            fired_somewhere[0] |= online.unary[s] != 0;
            fired_somewhere[2] |= online.stay[s] != 0;
            fired_somewhere[3] |= online.enter[s] != 0;
            fired_somewhere[4] |= online.leave[s] != 0;
        }
    }
    fired_somewhere
}

#[test]
fn the_feature_servers_bits_are_the_training_tables_on_a_tag_game() {
    let frames = tag_game(4, 900);
    let sizes = Sizes {
        field_length_mm: 4000.0 * 2f64.sqrt() * 4.0 / 3.0,
        field_width_mm: 3500.0,
        agent_radius_mm: 100.0,
        rate_hz: 60.0,
    };
    let spec = SpaceSpec::of_data(AgentCatalog::Tag, sizes, &[&frames]).unwrap();
    assert!(!spec.ball && spec.teams == 1);
    for stride in [3, 7] {
        offline_and_live_agree(spec, &frames, stride);
    }
    each_quantity_alone_agrees(spec, &frames[..300]);
}

#[test]
fn the_feature_servers_bits_are_the_training_tables_in_a_ball_game() {
    let frames = ball_game(12, 1200, 5);
    for task in [AgentCatalog::Holder, AgentCatalog::Team] {
        for stride in [5, 13] {
            offline_and_live_agree(ball_spec(task), &frames, stride);
        }
        each_quantity_alone_agrees(ball_spec(task), &frames[..400]);
    }
    // Labels the other slots: the bits do not depend on them.
    let _ = tag_spec();
}

/// The memory quantities recomputed from the whole past at every frame: no state, no O(1).
mod scratch {
    use super::*;

    pub struct Past {
        pub t: Vec<f64>,
        pub geometry: Vec<Geometry>,
    }

    impl Past {
        pub fn new(scale: &Scale, frames: &[TrackFrame]) -> Self {
            let geometry = frames
                .iter()
                .map(|f| {
                    let mut g = Geometry::new(scale);
                    g.measure(f, Parts::ALL);
                    g
                })
                .collect();
            Self {
                t: frames.iter().map(|f| f.t_frame).collect(),
                geometry,
            }
        }

        /// t − the last time ≤ t that `holds`.
        pub fn since(&self, t: usize, holds: impl Fn(&Geometry) -> bool) -> f64 {
            (0..=t)
                .rev()
                .find(|&s| holds(&self.geometry[s]))
                .map_or(f64::NAN, |s| self.t[t] - self.t[s])
        }

        /// Σ over the past of (1 − e^(−Δt/τ)) x e^(−(t − s)/τ).
        pub fn share(&self, t: usize, tau: f64, x: impl Fn(&Geometry) -> bool) -> f64 {
            (0..=t)
                .filter(|&s| x(&self.geometry[s]))
                .map(|s| {
                    let dt = if s == 0 {
                        0.0
                    } else {
                        self.t[s] - self.t[s - 1]
                    };
                    (1.0 - (-dt / tau).exp()) * (-(self.t[t] - self.t[s]) / tau).exp()
                })
                .sum()
        }

        /// The last frame ≤ t whose ball is seen.
        pub fn last_sighting(&self, t: usize) -> Option<usize> {
            (0..=t).rev().find(|&s| self.geometry[s].ball_seen)
        }
    }
}

fn close(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

#[test]
fn the_memory_kept_frame_by_frame_is_the_past_recomputed_from_scratch() {
    let frames = ball_game(8, 700, 9);
    let spec = ball_spec(AgentCatalog::Team);
    let scale = spec.scale;
    let past = scratch::Past::new(&scale, &frames);
    let mut m = Measurer::new(&scale, Parts::ALL);
    let contact_mm = 3.0 * scale.agent_radius_mm;
    let still = scale.top_speed_mm_s / 32.0;
    let taus = m.geometry.derived.tau_s;
    let mut checked = 0usize;
    for (t, frame) in frames.iter().enumerate() {
        m.take(frame);
        let g = &m.geometry;
        let contact = |i: usize| {
            move |h: &Geometry| {
                h.present[i]
                    && h.neighbours[i][0] != u8::MAX
                    && h.distance(i, usize::from(h.neighbours[i][0])) <= contact_mm
            }
        };
        let nearest = |i: usize| move |h: &Geometry| h.ball_seen && h.ball_first == Some(i);
        let team_has =
            |k: u8| move |h: &Geometry| h.ball_seen && h.ball_first.is_some_and(|s| h.team[s] == k);
        for i in 0..g.n {
            if !g.present[i] {
                continue;
            }
            let value = |q| m.value(Quantity::Agent(q), i);
            // Still: since the first frame of the spell of still frames that ends now.
            let still_for = if g.speed[i] <= still {
                let first = (0..=t)
                    .rev()
                    .take_while(|&s| {
                        past.geometry[s].present[i] && past.geometry[s].speed[i] <= still
                    })
                    .last()
                    .unwrap();
                past.t[t] - past.t[first]
            } else {
                0.0
            };
            let want = [
                (AgentQ::StillFor, still_for),
                (AgentQ::SinceContact, past.since(t, contact(i))),
                (
                    AgentQ::ContactShareShort,
                    past.share(t, taus[0], contact(i)),
                ),
                (AgentQ::ContactShare, past.share(t, taus[1], contact(i))),
                (AgentQ::ContactShareLong, past.share(t, taus[2], contact(i))),
                (AgentQ::SinceNearestToBall, past.since(t, nearest(i))),
                (
                    AgentQ::SinceAtBall,
                    past.since(t, |h: &Geometry| {
                        h.ball_seen && h.present[i] && h.ball_distance[i] <= contact_mm
                    }),
                ),
                (AgentQ::BallShareShort, past.share(t, taus[0], nearest(i))),
                (AgentQ::BallShare, past.share(t, taus[1], nearest(i))),
                (AgentQ::BallShareLong, past.share(t, taus[2], nearest(i))),
                (
                    AgentQ::LastBallDistance,
                    past.last_sighting(t).map_or(f64::NAN, |s| {
                        let b = past.geometry[s].ball_pos;
                        (g.pos[i][0] - b[0]).hypot(g.pos[i][1] - b[1])
                    }),
                ),
                (
                    AgentQ::RankAtLastSighting,
                    past.last_sighting(t).map_or(f64::NAN, |s| {
                        let r = past.geometry[s].ball_rank[i];
                        if r == u8::MAX { f64::NAN } else { f64::from(r) }
                    }),
                ),
            ];
            for (q, expected) in want {
                assert!(
                    close(value(q), expected),
                    "frame {t} agent {i} {q:?}: incremental {} from scratch {expected}",
                    value(q)
                );
                checked += usize::from(!expected.is_nan());
            }
        }
        for k in 0..2u8 {
            let value = |q| m.value(Quantity::Team(q), usize::from(k));
            let last_team = past.last_sighting(t).and_then(|s| {
                past.geometry[s]
                    .ball_first
                    .map(|f| past.geometry[s].team[f])
            });
            let want = [
                (TeamQ::SinceHadNearest, past.since(t, team_has(k))),
                (
                    TeamQ::NearestShareShort,
                    past.share(t, taus[0], team_has(k)),
                ),
                (TeamQ::NearestShare, past.share(t, taus[1], team_has(k))),
                (TeamQ::NearestShareLong, past.share(t, taus[2], team_has(k))),
                (
                    TeamQ::HadNearestAtLastSighting,
                    f64::from(u8::from(last_team == Some(k))),
                ),
            ];
            for (q, expected) in want {
                assert!(
                    close(value(q), expected),
                    "frame {t} team {k} {q:?}: incremental {} from scratch {expected}",
                    value(q)
                );
            }
        }
        let since_seen = if g.ball_seen {
            0.0
        } else {
            past.since(t, |h: &Geometry| h.ball_seen)
        };
        assert!(close(
            m.value(Quantity::Global(GlobalQ::SinceBallSeen), 0),
            since_seen
        ));
    }
    assert!(checked > 10_000, "{checked} values compared");
}

#[test]
fn the_quantities_are_the_geometry() {
    // Agent 0 at the origin runs at agent 1 (300 mm to its right) at 1 m/s; agent 2 of the
    // other team stands 2 m up; the ball rolls at 4 m/s from agent 1 towards agent 2.
    let mut f = TrackFrame::zeroed();
    f.num_agents = 3;
    let place = |x: f32, y: f32, vx: f32, team: u8| TrackedAgent {
        x,
        y,
        vx,
        team,
        status: TRACK_UPDATED,
        ..Default::default()
    };
    f.agents[0] = place(0.0, 0.0, 1000.0, 0);
    f.agents[1] = place(300.0, 0.0, 0.0, 0);
    f.agents[2] = place(0.0, 2000.0, 0.0, 1);
    f.ball.x = 300.0;
    f.ball.vx = -4000.0 * 0.3 / (0.3f32.hypot(2.0));
    f.ball.vy = 4000.0 * 2.0 / (0.3f32.hypot(2.0));
    f.ball.status = TRACK_UPDATED;
    let spec = ball_spec(AgentCatalog::Holder);
    let mut m = Measurer::new(&spec.scale, Parts::ALL);
    m.take(&f);
    let a = |q, i| m.value(Quantity::Agent(q), i);
    assert_eq!(a(AgentQ::Speed, 0), 1000.0);
    assert_eq!(a(AgentQ::Nearest, 0), 300.0);
    assert!((a(AgentQ::SecondNearest, 0) - 2000.0).abs() < 1e-9);
    assert!(
        a(AgentQ::NearestMate, 2).is_nan(),
        "agent 2 has no teammate"
    );
    assert!((a(AgentQ::NearestOpponent, 0) - 2000.0).abs() < 1e-9);
    assert!((a(AgentQ::ChasesNearest, 0) - 1.0).abs() < 1e-12);
    assert!(
        a(AgentQ::ChasesNearest, 1).is_nan(),
        "agent 1 stands: no heading"
    );
    assert!((a(AgentQ::NearestHeadsHere, 1) - 1.0).abs() < 1e-12);
    assert!((a(AgentQ::ClosingNearest, 1) - 1000.0).abs() < 1e-9);
    assert!((a(AgentQ::FastestApproach, 1) - 1000.0).abs() < 1e-9);
    assert_eq!(a(AgentQ::BallDistance, 1), 0.0);
    assert_eq!(a(AgentQ::BallRank, 1), 0.0);
    assert_eq!(a(AgentQ::BallRank, 0), 1.0);
    assert!((a(AgentQ::BallHeadsHere, 2) - 1.0).abs() < 1e-6);
    assert!(
        (a(AgentQ::LineDistance, 2) - 2500.0).abs() < 1e-9,
        "9 m wide: 4.5 − 2 m"
    );
    assert!((a(AgentQ::AlongAttack, 1) - 300.0).abs() < 1e-9);
    assert!((a(AgentQ::OwnGoal, 0) - 6000.0).abs() < 1e-9);
    let r = |q, j, i| m.geometry.rel(q, j, i);
    assert_eq!(r(RelQ::Distance, 0, 1), 300.0);
    assert_eq!(r(RelQ::NewRankForOld, 0, 1), 0.0);
    assert_eq!(r(RelQ::NewRankForOld, 0, 2), 1.0);
    assert_eq!(r(RelQ::SameTeam, 0, 1), 1.0);
    assert_eq!(r(RelQ::SameTeam, 0, 2), 0.0);
    assert!(
        (r(RelQ::BallFromOldToNew, 1, 2) - 1.0).abs() < 1e-6,
        "a pass from 1 to 2"
    );
    assert!((r(RelQ::Closing, 0, 1) - 1000.0).abs() < 1e-9);
    let global = |q| m.value(Quantity::Global(q), 0);
    assert_eq!(global(GlobalQ::BallUnseen), 0.0);
    assert_eq!(global(GlobalQ::NearestToBall), 0.0);
    assert_eq!(global(GlobalQ::BallGap), 300.0);
    assert_eq!(global(GlobalQ::ClosestPair), 300.0);
    // Absent: no quantity at all, and nobody's neighbour.
    f.agents[1].status = TRACK_UNTRACKED;
    f.ball.status = TRACK_UNTRACKED;
    m.take(&f);
    assert!(m.value(Quantity::Agent(AgentQ::Speed), 1).is_nan());
    assert!((m.value(Quantity::Agent(AgentQ::Nearest), 0) - 2000.0).abs() < 1e-9);
    assert!(m.value(Quantity::Agent(AgentQ::BallDistance), 0).is_nan());
    assert_eq!(m.value(Quantity::Global(GlobalQ::BallUnseen), 0), 1.0);
    assert!(
        (m.value(Quantity::Agent(AgentQ::LastBallDistance), 0) - 300.0).abs() < 1e-9,
        "where the ball was last seen"
    );
}

#[test]
fn the_distinct_candidates_are_one_per_set_of_slots_and_never_constant() {
    let frames = ball_game(6, 900, 21);
    for spec in [
        ball_spec(AgentCatalog::Holder),
        ball_spec(AgentCatalog::Team),
    ] {
        let space = CandidateSpace::new(spec).unwrap();
        let mut table = SpaceTable::new(&space);
        table.append_stream(&space, &frames);
        let keep = table.distinct(&space);
        let (mut kept, mut dropped) = (0, 0);
        for block in &space.blocks {
            // Each candidate's firing pattern over every place the block applies, brute force.
            let mut patterns: Vec<Vec<bool>> = vec![Vec::new(); block.len()];
            for t in 0..table.frames() {
                let f = table.frame(t);
                let a0 = f.slots.saturating_sub(f.agents);
                let mut counts = Vec::new();
                match block.source {
                    Source::Pair => {
                        for j in (0..f.agents).filter(|&j| f.present(j + a0)) {
                            for i in (0..f.agents).filter(|&i| i != j && f.present(i + a0)) {
                                counts.push(f.pair(j, i)[block.row]);
                            }
                        }
                    }
                    source => {
                        for s in (0..f.slots).filter(|&s| f.present(s) && f.kind(s) == block.kind) {
                            if block.crossing.is_some_and(|c| f.team[s] != c) {
                                continue;
                            }
                            let row = if source == Source::Frame {
                                f.global
                            } else {
                                f.own(s)
                            };
                            counts.push(row[block.row]);
                        }
                    }
                }
                for (k, p) in patterns.iter_mut().enumerate() {
                    p.extend(counts.iter().map(|&c| usize::from(c) > k));
                }
            }
            let bias = block.quantity == Quantity::Global(GlobalQ::Bias);
            let live: Vec<usize> = (0..block.len())
                .filter(|&k| keep[block.first + k])
                .collect();
            for &k in &live {
                let p = &patterns[k];
                assert!(p.iter().any(|x| *x), "{} never fires", block.name(k));
                assert!(
                    bias || !p.iter().all(|x| *x),
                    "{} fires everywhere",
                    block.name(k)
                );
            }
            for (a, &k) in live.iter().enumerate() {
                for &l in &live[a + 1..] {
                    assert_ne!(
                        patterns[k],
                        patterns[l],
                        "{} and {}",
                        block.name(k),
                        block.name(l)
                    );
                }
            }
            // Every pattern the ladder can tell is kept once.
            for k in 0..block.len() {
                let p = &patterns[k];
                let informative = p.iter().any(|x| *x) && (bias || !p.iter().all(|x| *x));
                if informative {
                    assert!(
                        live.iter().any(|&l| patterns[l] == *p),
                        "{}'s pattern is lost",
                        block.name(k)
                    );
                }
            }
            kept += live.len();
            dropped += block.len() - live.len();
        }
        assert!(
            kept > 300 && dropped > 100,
            "{kept} kept, {dropped} dropped"
        );
    }
}
