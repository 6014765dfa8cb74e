//! The soccer world's rules checked against their stated constants, and its labels against
//! the plays' roles, frame by frame over games of both divisions and both dynamics.

use std::collections::HashMap;
use std::sync::OnceLock;

use glam::DVec2;
use seeker_soccerworld::field_geometry::{attack_sign, team_of_side};
use seeker_soccerworld::referee::restart_after;
use seeker_soccerworld::skills::dribbler_point;
use seeker_soccerworld::tactics::FOLLOW_THROUGH_FRAMES;
use seeker_soccerworld::{
    Activity, Crossing, GameEvent, KickKind, Phase, Restart, SoccerConfig, SoccerConfigError,
    SoccerSnapshot, SoccerWorld,
};

const FRAMES: usize = 3 * 60 * 60; // three minutes

/// A game of each division on ideal robots and of division B on real ones, with the frame
/// before the first step at the front.
fn games() -> &'static [(String, SoccerConfig, Vec<SoccerSnapshot>)] {
    static GAMES: OnceLock<Vec<(String, SoccerConfig, Vec<SoccerSnapshot>)>> = OnceLock::new();
    GAMES.get_or_init(|| {
        let configs = [
            ("b ideal", SoccerConfig::division_b(), 1),
            ("a ideal", SoccerConfig::division_a(), 2),
            ("b real", SoccerConfig::division_b().real(), 3),
        ];
        std::thread::scope(|scope| {
            let runs: Vec<_> = configs
                .into_iter()
                .map(|(name, cfg, seed)| {
                    scope.spawn(move || {
                        let mut world =
                            SoccerWorld::new(cfg, seed).expect("the stated config is valid");
                        let mut frames = vec![world.snapshot_ref().clone()];
                        frames.extend(world.run(FRAMES));
                        (name.to_string(), cfg, frames)
                    })
                })
                .collect();
            runs.into_iter()
                .map(|r| r.join().expect("a game runs"))
                .collect()
        })
    })
}

fn kicks(s: &SoccerSnapshot) -> impl Iterator<Item = (usize, f64, KickKind)> + '_ {
    s.events.iter().filter_map(|e| match *e {
        GameEvent::Kick {
            robot,
            speed_mm_s,
            kind,
        } => Some((robot, speed_mm_s, kind)),
        _ => None,
    })
}

#[test]
fn a_kick_leaves_at_most_the_top_speed_and_a_rolling_ball_loses_the_deceleration_each_frame() {
    for (name, cfg, game) in games() {
        let dv = cfg.ball_deceleration_mm_s2 * cfg.dt();
        let mut rolling_steps = 0;
        for w in game.windows(2) {
            let (before, after) = (&w[0], &w[1]);
            for (robot, speed, kind) in kicks(after) {
                assert!(
                    speed > 0.0 && speed <= cfg.max_kick_speed_mm_s,
                    "{name}: a kick at {speed}"
                );
                if kind == KickKind::Shot {
                    // Shots go at the top speed, less the kick's error (5 σ).
                    assert!(
                        speed >= cfg.max_kick_speed_mm_s * (1.0 - 5.0 * cfg.kick_speed_sigma),
                        "{name}: shot at {speed}"
                    );
                }
                assert_eq!(
                    before.ball_holder,
                    Some(robot),
                    "{name}: only the holder kicks"
                );
                assert_ne!(
                    after.ball_holder,
                    Some(robot),
                    "{name}: the kicker lets the ball go"
                );
            }
            let free = before.ball_holder.is_none() && after.ball_holder.is_none();
            let quiet =
                after.events.is_empty() && before.phase.is_running() && after.phase.is_running();
            let speed = before.ball.vel.length();
            if free && quiet && speed > dv {
                rolling_steps += 1;
                let next = after.ball.vel.length();
                assert!(
                    (speed - next - dv).abs() < 1e-6,
                    "{name} frame {}: {speed} -> {next}",
                    after.frame
                );
                let travelled = after.ball.pos.distance(before.ball.pos);
                let mean = 0.5 * (speed + next) * cfg.dt();
                assert!(
                    (travelled - mean).abs() < 1e-6,
                    "{name}: travelled {travelled}, expected {mean}"
                );
            }
        }
        assert!(
            rolling_steps > 1000,
            "{name}: only {rolling_steps} frames of a rolling ball"
        );
    }
}

#[test]
fn a_passes_speed_brings_it_to_the_receiver_at_the_arrival_speed() {
    for (name, cfg, game) in games() {
        let mut passes = 0;
        for w in game.windows(2) {
            for (robot, speed, kind) in kicks(&w[1]) {
                let KickKind::Pass { to } = kind else {
                    continue;
                };
                passes += 1;
                assert_ne!(to, robot, "{name}");
                assert_eq!(
                    w[1].team_of(to),
                    w[1].team_of(robot),
                    "{name}: a pass goes to a teammate"
                );
                let d = w[0].ball.pos.distance(w[0].robots[to].pos);
                let planned = seeker_soccerworld::skills::pass_speed(cfg, d);
                // The kick's speed error is 3 % (σ); five of them bound it.
                assert!(
                    (speed / planned - 1.0).abs() <= 5.0 * cfg.kick_speed_sigma,
                    "{name}: {speed} for {planned}"
                );
            }
        }
        assert!(
            passes >= 20,
            "{name}: only {passes} passes in three minutes"
        );
    }
}

#[test]
fn the_dribbler_holds_the_ball_at_the_robots_front_and_no_further_than_the_rules_allow() {
    for (name, cfg, game) in games() {
        let mut caught_at: Option<(usize, DVec2)> = None;
        let mut held = 0;
        for s in game {
            match s.ball_holder {
                Some(h) => {
                    held += 1;
                    let front = dribbler_point(cfg, &s.robots[h]);
                    assert!(
                        s.ball.pos.distance(front) < 1e-9,
                        "{name} frame {}: ball off the dribbler",
                        s.frame
                    );
                    assert_eq!(
                        s.ball.vel, s.robots[h].vel,
                        "{name}: a held ball moves with its robot"
                    );
                    if caught_at.is_none_or(|(k, _)| k != h) {
                        let caught = s
                            .events
                            .iter()
                            .any(|e| matches!(*e, GameEvent::Catch { robot, .. } if robot == h));
                        assert!(
                            caught,
                            "{name} frame {}: robot {h} holds the ball without catching it",
                            s.frame
                        );
                        caught_at = Some((h, s.ball.pos));
                    }
                    let (_, at) = caught_at.expect("set above");
                    let carried = s.ball.pos.distance(at);
                    assert!(
                        carried <= cfg.max_dribble_mm,
                        "{name}: carried {carried} mm"
                    );
                }
                None => caught_at = None,
            }
            let fouls = s
                .events
                .iter()
                .filter(|e| matches!(e, GameEvent::ExcessiveDribbling { .. }))
                .count();
            if fouls > 0 {
                assert!(
                    matches!(
                        s.phase,
                        Phase::Stop {
                            restart: Restart::FreeKick,
                            ..
                        }
                    ),
                    "{name}: {:?}",
                    s.phase
                );
            }
        }
        assert!(
            held > 1000,
            "{name}: the ball was held on only {held} frames"
        );
    }
}

#[test]
fn a_ball_out_of_play_stops_the_game_and_the_other_team_restarts_from_the_rules_spot() {
    for (name, cfg, game) in games() {
        let mut outs = 0;
        for w in game.windows(2) {
            let (before, after) = (&w[0], &w[1]);
            for e in &after.events {
                let GameEvent::Out { crossing } = *e else {
                    continue;
                };
                outs += 1;
                let last_team = after.last_touch.map(|t| after.team_of(t));
                let (restart, team, spot) = restart_after(crossing, last_team, cfg);
                assert_eq!(
                    after.phase,
                    Phase::Stop {
                        frames_left: cfg.stop_frames(),
                        restart,
                        team: Some(team)
                    },
                    "{name} frame {}",
                    after.frame
                );
                assert_eq!(
                    after.ball.pos, spot,
                    "{name}: the ball is placed on the restart's spot"
                );
                assert_eq!(after.ball.vel, DVec2::ZERO);
                assert_eq!(after.ball_holder, None);
                // The ball was wholly over the line.
                let f = &cfg.field;
                let r = cfg.ball_radius_mm;
                match crossing {
                    Crossing::Goal { .. } | Crossing::GoalLine { .. } => {
                        assert!(before.ball.pos.x.abs() <= f.half_length() + r + 1e-9);
                    }
                    Crossing::TouchLine { .. } => {
                        assert!(before.ball.pos.y.abs() <= f.half_width() + r + 1e-9);
                    }
                }
            }
        }
        assert!(
            outs >= 3,
            "{name}: the ball left the field only {outs} times"
        );
    }
}

#[test]
fn a_goal_scores_for_the_attackers_and_the_conceding_team_kicks_off_from_the_centre() {
    let mut goals = 0;
    for (name, _, game) in games() {
        for w in game.windows(2) {
            let (before, after) = (&w[0], &w[1]);
            let scored: Vec<usize> = after
                .events
                .iter()
                .filter_map(|e| match *e {
                    GameEvent::Goal { team } => Some(team),
                    _ => None,
                })
                .collect();
            let mut expected = before.score;
            for &team in &scored {
                expected[team] += 1;
            }
            assert_eq!(
                after.score, expected,
                "{name}: the score changes only by goals"
            );
            if let [team] = scored[..] {
                goals += 1;
                let side = after.events.iter().find_map(|e| match *e {
                    GameEvent::Out {
                        crossing: Crossing::Goal { side },
                    } => Some(side),
                    _ => None,
                });
                let conceding = team_of_side(side.expect("a goal is the ball over a goal line"));
                assert_eq!(
                    conceding,
                    1 - team,
                    "{name}: the ball went into the other team's goal"
                );
                assert!(
                    matches!(after.phase, Phase::Stop { restart: Restart::KickOff, team: Some(t), .. } if t == conceding)
                );
                assert_eq!(
                    after.ball.pos,
                    DVec2::ZERO,
                    "{name}: kick-off from the centre spot"
                );
            }
        }
    }
    assert!(
        goals >= 2,
        "only {goals} goals in three games of three minutes"
    );
}

#[test]
fn a_restart_is_ready_only_once_every_robot_keeps_the_stop_distance_and_a_kick_off_the_halves() {
    for (name, cfg, game) in games() {
        let mut restarts = 0;
        for w in game.windows(2) {
            let (before, after) = (&w[0], &w[1]);
            let Phase::Ready { restart, team } = after.phase else {
                continue;
            };
            if matches!(before.phase, Phase::Ready { .. }) {
                continue;
            }
            assert!(
                matches!(
                    before.phase,
                    Phase::Stop {
                        frames_left: 1 | 0,
                        ..
                    }
                ),
                "{name}: {:?}",
                before.phase
            );
            restarts += 1;
            let timed_out = game
                .iter()
                .rev()
                .skip_while(|s| s.frame >= before.frame)
                .take_while(|s| matches!(s.phase, Phase::Stop { .. }))
                .count()
                >= 599;
            if timed_out {
                continue;
            }
            for (i, p) in after.robots.iter().enumerate() {
                let d = p.pos.distance(after.ball.pos);
                // A robot kept the distance at the stop's last frame; it may close in one frame.
                let step = cfg.motion.max_speed_mm_s * cfg.dt();
                assert!(
                    d >= cfg.stop_distance_mm + cfg.robot_radius_mm - step - 1e-6,
                    "{name} frame {}: robot {i} at {d} mm",
                    after.frame
                );
                if restart == Restart::KickOff {
                    let own = -attack_sign(after.team_of(i));
                    assert!(
                        p.pos.x * own >= cfg.robot_radius_mm - step - 1e-6,
                        "{name}: robot {i} out of its half at {}",
                        p.pos
                    );
                    if after.team_of(i) != team {
                        assert!(
                            p.pos.length()
                                >= cfg.field.centre_circle_radius_mm + cfg.robot_radius_mm
                                    - step
                                    - 1e-6
                        );
                    }
                }
            }
        }
        assert!(restarts >= 3, "{name}: only {restarts} restarts");
    }
}

#[test]
fn the_labels_are_the_plays_roles_frame_for_frame() {
    for (name, cfg, game) in games() {
        let n = cfg.robots_per_team;
        let mut pass_in_flight: Option<(usize, usize)> = None;
        let mut counts: HashMap<Activity, usize> = HashMap::new();
        for w in game.windows(2) {
            let (before, s) = (&w[0], &w[1]);
            assert_eq!(s.activities.len(), 2 * n);
            for (i, a) in s.activities.iter().enumerate() {
                *counts.entry(a.activity).or_default() += 1;
                let team = s.team_of(i);
                let is_goalie = i % n == 0;
                assert_eq!(
                    a.activity == Activity::Goalie,
                    is_goalie,
                    "{name} frame {}: robot {i} is {a:?}",
                    s.frame
                );
                assert_eq!(a.target.is_some(), a.activity.has_target(), "{name}: {a:?}");
                match a.activity {
                    Activity::Dribbling => {
                        assert_eq!(
                            before.ball_holder,
                            Some(i),
                            "{name} frame {}: robot {i} dribbles without the ball",
                            s.frame
                        )
                    }
                    Activity::Marking => {
                        let t = a.target.expect("checked");
                        assert_ne!(s.team_of(t), team, "{name}: marks a teammate");
                        assert_ne!(t % n, 0, "{name}: marks the goalie");
                    }
                    Activity::Passing => {
                        let t = a.target.expect("checked");
                        assert!(t != i && s.team_of(t) == team, "{name}: passes to {t}");
                    }
                    Activity::Receiving => {
                        let t = a.target.expect("checked");
                        assert_eq!(
                            pass_in_flight,
                            Some((t, i)),
                            "{name} frame {}: robot {i} receives from {t}",
                            s.frame
                        );
                    }
                    _ => {}
                }
            }
            // The holder (a field player) dribbles, or aims to pass or shoot.
            if let Some(h) = before.ball_holder.filter(|h| h % n != 0) {
                let a = s.activities[h].activity;
                assert!(
                    matches!(
                        a,
                        Activity::Dribbling | Activity::Passing | Activity::Shooting
                    ),
                    "{name}: holder {h} is {a:?}"
                );
            }
            // A field player kicks under the label of its kick.
            for (robot, _, kind) in kicks(s) {
                if robot % n == 0 {
                    continue;
                }
                let a = s.activities[robot];
                match kind {
                    KickKind::Pass { to } => assert_eq!(
                        (a.activity, a.target),
                        (Activity::Passing, Some(to)),
                        "{name}"
                    ),
                    KickKind::Shot => assert_eq!(a.activity, Activity::Shooting, "{name}"),
                }
            }
            // One marker an opponent, one robot a team on the ball.
            for team in 0..2 {
                let members = team * n..(team + 1) * n;
                let mut marked: Vec<usize> = members
                    .clone()
                    .map(|i| s.activities[i])
                    .filter(|a| a.activity == Activity::Marking)
                    .map(|a| a.target.expect("checked"))
                    .collect();
                let marks = marked.len();
                marked.sort_unstable();
                marked.dedup();
                assert_eq!(marked.len(), marks, "{name}: an opponent marked twice");
                let on_ball = members
                    .filter(|&i| {
                        matches!(
                            s.activities[i].activity,
                            Activity::GoingForBall | Activity::Dribbling
                        )
                    })
                    .count();
                assert!(
                    on_ball <= 1,
                    "{name} frame {}: {on_ball} robots of team {team} on the ball",
                    s.frame
                );
            }
            // The pass in flight after this frame, as the world's events tell it.
            for (robot, _, kind) in kicks(s) {
                pass_in_flight = match kind {
                    KickKind::Pass { to } => Some((robot, to)),
                    KickKind::Shot => None,
                };
            }
            let ended = s.ball_holder.is_some()
                || !s.phase.is_running()
                || s.events.iter().any(|e| matches!(*e, GameEvent::Touch { robot } if Some(robot) != pass_in_flight.map(|p| p.0)))
                || s.ball.vel == DVec2::ZERO;
            if ended {
                pass_in_flight = None;
            }
        }
        for activity in Activity::ALL {
            let frames = counts.get(&activity).copied().unwrap_or(0);
            assert!(
                frames >= FOLLOW_THROUGH_FRAMES as usize,
                "{name}: {activity} on only {frames} robot-frames"
            );
        }
    }
}

#[test]
fn robots_stay_on_the_field_and_never_overlap() {
    for (name, cfg, game) in games() {
        let bounds = seeker_soccerworld::field_geometry::robot_bounds(cfg);
        for s in game {
            for (i, a) in s.robots.iter().enumerate() {
                assert!(
                    a.pos.x.abs() <= bounds.x_limit + 1e-6
                        && a.pos.y.abs() <= bounds.y_limit + 1e-6,
                    "{name}: robot {i} at {}",
                    a.pos
                );
                assert!(a.pos.is_finite() && a.vel.is_finite() && a.theta.is_finite());
                for b in &s.robots[i + 1..] {
                    assert!(
                        a.pos.distance(b.pos) >= 2.0 * cfg.robot_radius_mm - 1e-6,
                        "{name} frame {}: robots overlap",
                        s.frame
                    );
                }
            }
        }
    }
}

#[test]
fn a_seed_gives_a_bit_identical_game_and_another_seed_another() {
    let (_, cfg, game) = &games()[2];
    let again = {
        let mut world = SoccerWorld::new(*cfg, 3).expect("valid");
        let mut frames = vec![world.snapshot_ref().clone()];
        frames.extend(world.run(3000));
        frames
    };
    assert_eq!(&game[..again.len()], &again[..]);
    let other = SoccerWorld::new(*cfg, 4).expect("valid").run(3000);
    assert_ne!(&game[1..3001], &other[..]);
}

#[test]
fn unplayable_parameters_are_refused_with_the_name_of_the_parameter() {
    let mut cfg = SoccerConfig::division_b();
    cfg.ball_deceleration_mm_s2 = 0.0;
    match SoccerWorld::new(cfg, 1) {
        Err(
            e @ SoccerConfigError::NotPositive {
                name: "ball_deceleration_mm_s2",
                ..
            },
        ) => {
            assert!(e.to_string().contains("ball_deceleration_mm_s2"), "{e}");
        }
        other => panic!(
            "expected the deceleration refused, found {:?}",
            other.map(|_| ())
        ),
    }
    let mut cfg = SoccerConfig::division_a();
    cfg.robots_per_team = 17;
    let err = SoccerWorld::new(cfg, 1).map(|_| ()).unwrap_err();
    assert_eq!(err, SoccerConfigError::RobotsPerTeam { found: 17, max: 16 });
    let mut cfg = SoccerConfig::division_b();
    cfg.ball_restitution = 1.5;
    assert_eq!(
        SoccerWorld::new(cfg, 1).map(|_| ()).unwrap_err(),
        SoccerConfigError::Restitution(1.5)
    );
}

#[test]
fn a_robot_that_carries_the_ball_too_far_gives_the_other_team_a_free_kick() {
    // Under a 0.3 m limit the plays (which carry the ball up to 0.55 m) break the rule.
    let mut cfg = SoccerConfig::division_b();
    cfg.max_dribble_mm = 300.0;
    let mut world = SoccerWorld::new(cfg, 5).expect("valid");
    let game = world.run(60 * 60);
    let mut fouls = 0;
    let mut caught_at: Option<(usize, DVec2)> = None;
    for w in game.windows(2) {
        let (before, after) = (&w[0], &w[1]);
        if let Some(h) = after.ball_holder {
            if caught_at.is_none_or(|(k, _)| k != h) {
                caught_at = Some((h, after.ball.pos));
            }
            let (_, at) = caught_at.expect("set above");
            assert!(
                after.ball.pos.distance(at) <= cfg.max_dribble_mm,
                "frame {}",
                after.frame
            );
        } else {
            caught_at = None;
        }
        for e in &after.events {
            let GameEvent::ExcessiveDribbling { robot } = *e else {
                continue;
            };
            fouls += 1;
            assert_eq!(before.ball_holder, Some(robot));
            let other = 1 - after.team_of(robot);
            assert!(
                matches!(after.phase, Phase::Stop { restart: Restart::FreeKick, team: Some(t), .. } if t == other),
                "{:?}",
                after.phase
            );
            assert_eq!(after.ball_holder, None);
        }
    }
    assert!(fouls >= 3, "only {fouls} fouls in a minute");
}
