//! The activity space's quantities against the geometry they describe, its names, and its
//! table against the measurer it is built from.

use bytemuck::Zeroable;
use seeker_frames::{TRACK_UPDATED, TrackFrame, TrackedAgent};

use super::*;
use crate::space::mod_tests::ball_spec;

fn spec() -> ActivitySpec {
    let s = ball_spec(crate::agent_catalog::AgentCatalog::Holder);
    ActivitySpec {
        scale: s.scale,
        teams: 2,
        ball: true,
    }
}

fn place(x: f32, y: f32, theta: f32, team: u8) -> TrackedAgent {
    TrackedAgent {
        x,
        y,
        theta,
        team,
        status: TRACK_UPDATED,
        ..Default::default()
    }
}

/// Team 0 defends the goal at x = −6 m. Its agent 0 stands 400 mm goal-side of opponent 2
/// (at −3 m), facing it; agent 1 stands further up. Opponent 3 is at −1 m; the ball rolls
/// from opponent 3 towards opponent 2.
fn marking_frame(t: f64) -> TrackFrame {
    let mut f = TrackFrame::zeroed();
    f.t_frame = t;
    f.num_agents = 4;
    f.agents[0] = place(-3400.0, 0.0, 0.0, 0);
    f.agents[1] = place(1000.0, 2000.0, std::f32::consts::PI, 0);
    f.agents[2] = place(-3000.0, 0.0, std::f32::consts::PI, 1);
    f.agents[3] = place(-1000.0, 500.0, 0.0, 1);
    f.ball.x = -1200.0;
    f.ball.y = 400.0;
    f.ball.vx = -3000.0;
    f.ball.vy = -600.0;
    f.ball.status = TRACK_UPDATED;
    f
}

#[test]
fn every_candidate_has_a_unique_name_and_the_space_has_relations() {
    let space = ActivitySpace::new(spec()).unwrap();
    let names = space.names();
    assert_eq!(names.len(), space.row_candidates());
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len());
    assert!(names.iter().any(|n| n == "frame:bias"));
    assert!(
        names
            .iter()
            .any(|n| n.starts_with("opponents:ball_distance<="))
    );
    assert!(names.iter().any(|n| n.starts_with("agent:faces_ball>")));
    let pairs = space.pair_names();
    assert_eq!(pairs.len(), space.pair_candidates());
    assert!(pairs.iter().any(|n| n == "pair:goal_side>0.9"));
    for id in [0, names.len() / 2, names.len() - 1] {
        let (r, k) = space.locate(id);
        assert_eq!(space.first[r] + k, id);
    }
    // Without a ball or a second team, what reads them is gone.
    let mut bare = spec();
    bare.ball = false;
    bare.teams = 1;
    let bare = ActivitySpace::new(bare).unwrap();
    assert!(!bare.names().iter().any(|n| n.contains("ball")));
    assert!(!bare.names().iter().any(|n| n.starts_with("team:")));
    assert!(!bare.pair_names().iter().any(|n| n.contains("goal")));
    assert_ne!(bare.fingerprint(), space.fingerprint());
    assert_eq!(
        space.fingerprint(),
        ActivitySpace::new(spec()).unwrap().fingerprint()
    );
}

#[test]
fn the_pair_quantities_are_the_geometry() {
    let space = ActivitySpace::new(spec()).unwrap();
    let mut m = ActivityMeasurer::new(&space);
    m.take(&marking_frame(0.0));
    let v = |q: PairQ, i: usize, j: usize| m.pair_value(q, i, j);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    assert!(close(v(PairQ::Distance, 0, 2), 400.0));
    assert_eq!(v(PairQ::SameTeam, 0, 2), 0.0);
    assert_eq!(v(PairQ::SameTeam, 0, 1), 1.0);
    // Agent 0 is exactly on opponent 2's line to team 0's goal.
    assert!(close(v(PairQ::GoalSide, 0, 2), 1.0));
    assert!(close(v(PairQ::OtherToOwnGoal, 0, 2), 3000.0));
    // Opponent 2 is nearer team 0's goal than opponent 3: the first threat.
    assert_eq!(v(PairQ::ThreatRank, 0, 2), 0.0);
    assert_eq!(v(PairQ::ThreatRank, 0, 3), 1.0);
    assert_eq!(v(PairQ::OtherRank, 0, 2), 0.0);
    assert_eq!(v(PairQ::OtherRank, 0, 3), 1.0);
    // Of team 0, agent 0 is nearest opponent 2.
    assert_eq!(v(PairQ::AgentRank, 0, 2), 0.0);
    assert_eq!(v(PairQ::AgentRank, 1, 2), 1.0);
    // Agent 0 faces +x, straight at opponent 2, which faces it back.
    assert!(close(v(PairQ::FacesOther, 0, 2), 1.0));
    assert!(close(v(PairQ::OtherFacesAgent, 0, 2), 1.0));
    // Still agents have no heading.
    assert!(v(PairQ::HeadsToOther, 0, 2).is_nan());
    // The ball rolls away from opponent 3 towards opponent 2: (-3000, -600) against the way
    // from the ball to 2, (-1800, -400).
    let expected =
        (3000.0 * 1800.0 + 600.0 * 400.0) / (3000f64.hypot(600.0) * 1800f64.hypot(400.0));
    assert!(close(v(PairQ::BallToOther, 0, 2), expected));
    assert!(v(PairQ::BallFromOther, 0, 3) > 0.9);
    assert!(close(
        v(PairQ::OtherBallDistance, 0, 3),
        200f64.hypot(100.0)
    ));
    assert_eq!(v(PairQ::OtherBallRank, 0, 3), 0.0);
    // Opponent 3 is at the ball now; its nearest opponent is agent 0.
    assert_eq!(v(PairQ::OtherSinceAtBall, 0, 3), 0.0);
    assert!(
        v(PairQ::OtherSinceAtBall, 0, 2).is_nan(),
        "never at the ball"
    );
    assert!(close(
        v(PairQ::OtherNearestOpponent, 0, 3),
        2400f64.hypot(500.0)
    ));
    // An agent is not its own other; an absent one is unknown.
    assert!(v(PairQ::Distance, 0, 0).is_nan());
    assert!(v(PairQ::Distance, 0, 7).is_nan());
    // Facing: agent 0 faces the ball's side of the field; agent 1 faces its own goal.
    assert!(m.value(ActivityQ::Actor(ActorQ::FacesBall), 0) > 0.98);
    assert!(close(
        m.value(ActivityQ::Actor(ActorQ::FacesOpponentGoal), 0),
        1.0
    ));
    assert!(m.value(ActivityQ::Actor(ActorQ::FacesOpponentGoal), 1) < -0.9);
    // The teams' quantities are seen from the agent: its own team, then the other.
    let has = |q: ActivityQ, i| m.value(q, i);
    assert_eq!(has(ActivityQ::Team(TeamQ::HasNearest), 3), 1.0);
    assert_eq!(has(ActivityQ::Opponents(TeamQ::HasNearest), 0), 1.0);
    assert_eq!(has(ActivityQ::Team(TeamQ::HasNearest), 0), 0.0);
}

/// A model trained on one field measures a game on another: the goals and the lines are the
/// game's, the thresholds and decay times the model's.
#[test]
fn on_another_field_the_goals_and_lines_move_and_the_thresholds_do_not() {
    let space = ActivitySpace::new(spec()).unwrap();
    assert_eq!(
        space.spec.scale.field(),
        Field::new(12_000.0, 9000.0).unwrap()
    );
    let mut own = ActivityMeasurer::new(&space);
    let mut other = ActivityMeasurer::new(&space).on_field(Field::new(9000.0, 6000.0).unwrap());
    let frame = marking_frame(0.0);
    own.take(&frame);
    other.take(&frame);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    // Team 0's goal is at x = −6 m on the space's field, at −4.5 m on the other.
    assert!(close(own.pair_value(PairQ::OtherToOwnGoal, 0, 2), 3000.0));
    assert!(close(other.pair_value(PairQ::OtherToOwnGoal, 0, 2), 1500.0));
    let agent = |m: &ActivityMeasurer, q: AgentQ, i: usize| m.value(ActivityQ::Agent(q), i);
    assert!(close(agent(&own, AgentQ::OwnGoal, 0), 2600.0));
    assert!(close(agent(&other, AgentQ::OwnGoal, 0), 1100.0));
    // Agent 1 at (1 m, 2 m): 2.5 m from the side line of a 9 m wide field, 1 m of a 6 m one.
    assert!(close(agent(&own, AgentQ::LineDistance, 1), 2500.0));
    assert!(close(agent(&other, AgentQ::LineDistance, 1), 1000.0));
    // What does not read the field is the same.
    assert!(close(
        own.pair_value(PairQ::Distance, 0, 3),
        other.pair_value(PairQ::Distance, 0, 3)
    ));
    let (a, b) = (own.geometry().derived, other.geometry().derived);
    assert_eq!((a.tau_s, a.contact_mm), (b.tau_s, b.contact_mm));
    // A field must have sides.
    let e = Field::new(0.0, 6000.0).unwrap_err().to_string();
    assert!(e.contains("field length") && e.contains('0'), "{e}");
    assert!(Field::new(9000.0, f64::NAN).is_err());
}

#[test]
fn the_nearest_share_remembers_and_decays_as_its_recurrence_says() {
    let space = ActivitySpace::new(spec()).unwrap();
    let tau = Measurer::new(&space.spec.scale, Parts::ALL)
        .geometry
        .derived
        .tau_s[1];
    let mut m = ActivityMeasurer::new(&space);
    let dt = 1.0 / 60.0;
    let mut expected = 0.0;
    for k in 0..120 {
        m.take(&marking_frame(k as f64 * dt));
        if k > 0 {
            let a = (-dt / tau).exp();
            expected = expected * a + (1.0 - a);
        }
        assert!((m.pair_value(PairQ::NearestShare, 0, 2) - expected).abs() < 1e-12);
        // Opponent 3 is never the nearest of its team to agent 0.
        assert_eq!(m.pair_value(PairQ::NearestShare, 0, 3), 0.0);
    }
    // A frame from the past starts a new stream.
    m.take(&marking_frame(0.0));
    assert_eq!(m.pair_value(PairQ::NearestShare, 0, 2), 0.0);
}

#[test]
fn the_table_holds_each_agent_as_one_run_and_the_pairs_asked_for() {
    let space = ActivitySpace::new(spec()).unwrap();
    let frames: Vec<TrackFrame> = (0..30)
        .map(|k| {
            let mut f = marking_frame(k as f64 / 60.0);
            f.agents[3].x += 20.0 * k as f32;
            if k == 10 {
                f.agents[1].status = seeker_frames::TRACK_UNTRACKED;
            }
            f
        })
        .collect();
    let mut table = ActivityTable::new(&space);
    let streams = table.append_recording(&space, space.spec.scale.field(), &frames, &mut |t, i| {
        i == 0 && t % 7 == 0
    });
    assert_eq!(streams, 0..4);
    let mut m = ActivityMeasurer::new(&space);
    let mut row = vec![0u8; table.width];
    let mut pair = vec![0u8; table.pair_width];
    for (t, f) in frames.iter().enumerate() {
        m.take(f);
        for s in &table.streams {
            let r = s.rows.start + t;
            assert_eq!(table.present(r), m.present(s.agent), "{t} {}", s.agent);
            m.row_counts(&space, s.agent, &mut row);
            if m.present(s.agent) {
                assert_eq!(table.row(r), &row[..]);
            }
        }
    }
    assert_eq!(table.items.len(), 5);
    let item = &table.items[2];
    assert_eq!((item.frame, item.agent), (14, 0));
    assert_eq!(item.row, table.streams[0].rows.start + 14);
    let mut m = ActivityMeasurer::new(&space);
    for f in &frames[..=14] {
        m.take(f);
    }
    let others: Vec<usize> = item.others.clone().map(|k| table.other(k)).collect();
    assert_eq!(others, vec![1, 2, 3]);
    for k in item.others.clone() {
        m.pair_counts(&space, 0, table.other(k), &mut pair);
        assert_eq!(table.pair_row(k), &pair[..]);
    }
}

/// The places as their definitions say, by brute force: j's place among its team (`except`
/// left out) by `by`, ties to the lower index.
fn place_by_definition(g: &Geometry, of: usize, by: &dyn Fn(usize) -> f64, except: usize) -> f64 {
    let d = by(of);
    (0..g.n)
        .filter(|&k| {
            k != of && k != except && g.present[k] && g.team[k] == g.team[of] && {
                let dk = by(k);
                dk < d || (dk == d && k < of)
            }
        })
        .count() as f64
}

#[test]
fn the_pairs_places_computed_once_a_frame_are_their_definitions() {
    use seeker_frontend::SoccerSource;
    use seeker_soccerworld::SoccerConfig;
    let mut checked = 0;
    for (config, seed) in [
        (SoccerConfig::division_b(), 3),
        (SoccerConfig::division_a(), 4),
    ] {
        let mut source = SoccerSource::new(config, seed).unwrap();
        let mut m = ActivityMeasurer::new(&ActivitySpace::new(spec()).unwrap());
        for t in 0..900 {
            let (mut frame, _, _) = source.next_frame(None);
            // Agents leave and come back: the places are ranked again without them.
            if (200..260).contains(&t) {
                frame.agents[2].status = seeker_frames::TRACK_UNTRACKED;
            }
            if t % 97 == 0 {
                frame.agents[5].status = seeker_frames::TRACK_UNTRACKED;
            }
            m.take(&frame);
            if t % 15 != 0 && !(199..=261).contains(&t) && t % 97 > 1 {
                continue;
            }
            let g = m.geometry().clone();
            for i in (0..g.n).filter(|&i| g.present[i]) {
                let own_goal = [-attack_sign(g.team[i]) * g.derived.half_length_mm, 0.0];
                let to_goal = |k: usize| {
                    let (dx, dy) = (own_goal[0] - g.pos[k][0], own_goal[1] - g.pos[k][1]);
                    (dx * dx + dy * dy).sqrt()
                };
                for j in (0..g.n).filter(|&j| j != i && g.present[j]) {
                    let want = [
                        place_by_definition(&g, j, &to_goal, usize::MAX),
                        place_by_definition(&g, j, &|k| g.distance(i, k), i),
                        place_by_definition(&g, i, &|k| g.distance(j, k), j),
                    ];
                    let got = [PairQ::ThreatRank, PairQ::OtherRank, PairQ::AgentRank]
                        .map(|q| m.pair_value(q, i, j));
                    assert_eq!(got, want, "frame {t}, pair ({i}, {j})");
                    let faces = [g.theta[i].cos(), g.theta[i].sin()];
                    let to = [g.pos[j][0] - g.pos[i][0], g.pos[j][1] - g.pos[i][1]];
                    let cos = (faces[0] * to[0] + faces[1] * to[1])
                        / ((faces[0] * faces[0] + faces[1] * faces[1]).sqrt()
                            * (to[0] * to[0] + to[1] * to[1]).sqrt());
                    assert_eq!(m.pair_value(PairQ::FacesOther, i, j), cos);
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 20_000, "{checked} pairs checked");
}
