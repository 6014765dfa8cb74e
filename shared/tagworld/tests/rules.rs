//! The rules of the paper's §II, checked frame by frame over long games with both dynamics,
//! with the paper's three robots and with one seeker among many.

use seeker_tagworld::{ConfigError, Snapshot, World, WorldConfig};

const FRAMES: usize = 36_000; // ten minutes, one of the paper's datasets

fn game(cfg: WorldConfig, seed: u64, frames: usize) -> Vec<Snapshot> {
    let mut world = World::new(cfg, seed).expect("default config is valid");
    let mut out = vec![world.snapshot_ref().clone()];
    out.extend(world.run(frames));
    out
}

fn both_dynamics() -> [(&'static str, WorldConfig); 2] {
    [
        ("ideal", WorldConfig::ideal()),
        ("real", WorldConfig::real()),
    ]
}

/// Both dynamics with three robots, and games of a division B side, a division A side and a
/// whole division A match.
fn game_sizes() -> Vec<(String, WorldConfig)> {
    let mut sizes: Vec<(String, WorldConfig)> = both_dynamics()
        .into_iter()
        .map(|(name, cfg)| (format!("{name} 3"), cfg))
        .collect();
    for n in [6, 11, 22] {
        sizes.push((format!("ideal {n}"), WorldConfig::ideal().with_robots(n)));
    }
    sizes.push(("real 11".into(), WorldConfig::real().with_robots(11)));
    sizes
}

fn closest_distance(s: &Snapshot) -> f64 {
    let p = s.robots[s.seeker].pos;
    (0..s.robots.len())
        .filter(|&j| j != s.seeker)
        .map(|j| s.robots[j].pos.distance(p))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_tag_is_a_centre_distance_of_at_most_240_mm_by_an_active_seeker() {
    for (name, cfg) in game_sizes() {
        let g = game(cfg, 11, FRAMES);
        let mut tags = 0;
        for w in g.windows(2) {
            let (prev, now) = (&w[0], &w[1]);
            match now.tag {
                Some(tag) => {
                    tags += 1;
                    assert_eq!(
                        prev.pause_left, 0,
                        "{name}: tag by a paused seeker at {}",
                        now.frame
                    );
                    assert_eq!(tag.by, prev.seeker);
                    assert_eq!(now.seeker, tag.tagged);
                    assert_ne!(tag.by, tag.tagged);
                    let d = now.robots[tag.by].pos.distance(now.robots[tag.tagged].pos);
                    assert!(d <= 240.0, "{name}: tag at {d} mm, frame {}", now.frame);
                }
                None => {
                    assert_eq!(
                        now.seeker, prev.seeker,
                        "{name}: seeker changed without a tag"
                    );
                    if prev.pause_left == 0 {
                        let d = closest_distance(now);
                        assert!(
                            d > 240.0,
                            "{name}: active seeker within {d} mm and no tag at {}",
                            now.frame
                        );
                    }
                }
            }
        }
        assert!(tags > 20, "{name}: only {tags} tags in ten minutes");
    }
}

#[test]
fn the_tagged_robot_pauses_in_place_for_300_frames() {
    for n in [3, 11] {
        the_tagged_robot_pauses_in_place(n);
    }
}

fn the_tagged_robot_pauses_in_place(n: usize) {
    let g = game(WorldConfig::ideal().with_robots(n), 5, FRAMES);
    let mut checked = 0;
    for (t, s) in g.iter().enumerate() {
        let Some(tag) = s.tag else { continue };
        if t + 302 > g.len() {
            break;
        }
        let here = s.robots[tag.tagged].pos;
        for k in 1..=300 {
            let later = &g[t + k];
            assert_eq!(later.pause_left, 300 - k as u32);
            assert!(
                later.tag.is_none(),
                "tag during the pause at {}",
                later.frame
            );
            assert_eq!(later.seeker, tag.tagged);
            assert_eq!(
                later.robots[tag.tagged].pos, here,
                "seeker moved during its pause (frame {})",
                later.frame
            );
        }
        // Frame 301 after the tag it is free to chase again.
        assert_ne!(
            g[t + 301].robots[tag.tagged].pos,
            here,
            "seeker still frozen after the pause"
        );
        checked += 1;
    }
    assert!(checked > 20, "{n} robots: only {checked} pauses checked");
}

#[test]
fn with_real_dynamics_the_tagged_robot_brakes_to_a_stop_and_stays() {
    let cfg = WorldConfig::real();
    let g = game(cfg, 5, FRAMES);
    let mut checked = 0;
    for (t, s) in g.iter().enumerate() {
        let Some(tag) = s.tag else { continue };
        if t + 301 > g.len() {
            break;
        }
        // Latency (4 frames) plus braking from 1 m/s at 1.5 m/s² (40 frames), with margin.
        for k in 60..=300 {
            let later = &g[t + k];
            assert!(
                later.robots[tag.tagged].vel.length() < 1e-9,
                "still moving {k} frames into the pause"
            );
        }
        checked += 1;
    }
    assert!(checked > 20);
}

#[test]
fn the_old_seeker_turns_passive_with_a_target_away_from_the_new_seeker() {
    for (name, cfg) in game_sizes() {
        let g = game(cfg, 3, FRAMES);
        for s in &g {
            if let Some(tag) = s.tag {
                let at = s.drew_target[tag.by].unwrap_or_else(|| {
                    panic!("{name}: the old seeker drew no target at the hand-over")
                });
                assert_eq!(
                    at, s.robots[tag.tagged].pos,
                    "{name}: drawn away from the wrong seeker"
                );
            }
        }
    }
}

#[test]
fn targets_are_never_within_one_metre_of_the_seeker_and_lie_in_the_field() {
    for (name, cfg) in game_sizes() {
        let g = game(cfg, 9, FRAMES);
        let mut draws = 0;
        for s in &g {
            for i in 0..cfg.robots {
                if let Some(seeker_pos) = s.drew_target[i] {
                    draws += 1;
                    let d = s.targets[i].distance(seeker_pos);
                    assert!(d >= 1000.0, "{name}: target {d} mm from the seeker");
                    assert!(
                        s.targets[i].x.abs() <= cfg.x_limit()
                            && s.targets[i].y.abs() <= cfg.y_limit()
                    );
                }
            }
        }
        assert!(draws > 100, "{name}: {draws} draws");
    }
}

#[test]
fn passive_robots_draw_a_new_target_on_arrival() {
    for n in [3, 11] {
        passive_robots_of_a_game_draw_on_arrival(n);
    }
}

fn passive_robots_of_a_game_draw_on_arrival(n: usize) {
    let cfg = WorldConfig::ideal().with_robots(n);
    let g = game(cfg, 21, FRAMES);
    let (mut arrivals, mut give_ups) = (0, 0);
    for w in g.windows(2) {
        let (prev, now) = (&w[0], &w[1]);
        for i in 0..n {
            let at_tag = now.tag.is_some_and(|t| t.by == i);
            if now.drew_target[i].is_some() && !at_tag {
                // The arrival check sees the position at the start of the frame.
                if prev.robots[i].pos.distance(prev.targets[i]) <= cfg.arrival_tolerance_mm {
                    arrivals += 1;
                } else {
                    give_ups += 1;
                }
            }
        }
    }
    assert!(arrivals > 200, "{n} robots: {arrivals} arrivals");
    assert!(
        give_ups * 20 < arrivals,
        "{n} robots: {give_ups} give-ups against {arrivals} arrivals"
    );
}

#[test]
fn robots_stay_in_the_field_and_never_overlap() {
    for (name, cfg) in game_sizes() {
        for seed in [1, 2, 3] {
            for s in game(cfg, seed, FRAMES) {
                for (i, r) in s.robots.iter().enumerate() {
                    assert!(
                        r.pos.x.abs() <= cfg.x_limit() + 1e-9
                            && r.pos.y.abs() <= cfg.y_limit() + 1e-9,
                        "{name}: robot {i} out of the field at {:?}, frame {}",
                        r.pos,
                        s.frame
                    );
                    assert!(
                        r.vel.length() <= cfg.max_speed_mm_s * 1.3,
                        "{name}: speed {}",
                        r.vel.length()
                    );
                    for j in (i + 1)..s.robots.len() {
                        let d = r.pos.distance(s.robots[j].pos);
                        assert!(
                            d >= 200.0 - 1e-6,
                            "{name} seed {seed}: robots {i},{j} overlap at {d} mm, frame {}",
                            s.frame
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_seed_gives_a_bit_identical_game_and_another_seed_another() {
    for (name, cfg) in game_sizes() {
        let a = game(cfg, 42, 5_000);
        let b = game(cfg, 42, 5_000);
        let c = game(cfg, 43, 5_000);
        let bits = |g: &[Snapshot]| -> Vec<u64> {
            g.iter()
                .flat_map(|s| {
                    s.robots
                        .iter()
                        .flat_map(|r| [r.pos.x, r.pos.y, r.vel.x, r.vel.y, r.theta])
                })
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&a), bits(&b), "{name}: same seed, different game");
        assert_ne!(bits(&a), bits(&c), "{name}: different seeds, same game");
    }
}

#[test]
fn every_robot_gets_to_be_seeker() {
    let g = game(WorldConfig::ideal(), 8, FRAMES);
    let mut frames_as_seeker = [0usize; 3];
    for s in &g {
        frames_as_seeker[s.seeker] += 1;
    }
    for (i, n) in frames_as_seeker.iter().enumerate() {
        assert!(*n > FRAMES / 10, "robot {i} was seeker for only {n} frames");
    }
    // Among six, in half an hour.
    let g = game(WorldConfig::ideal().with_robots(6), 8, 3 * FRAMES);
    let mut frames_as_seeker = [0usize; 6];
    for s in &g {
        frames_as_seeker[s.seeker] += 1;
    }
    assert!(
        frames_as_seeker.iter().all(|&n| n > 0),
        "of six robots some were never seeker: {frames_as_seeker:?}"
    );
}

#[test]
fn three_robots_play_the_papers_game_and_more_play_on_a_field_of_the_same_density() {
    assert_eq!(WorldConfig::ideal().with_robots(3), WorldConfig::ideal());
    assert_eq!(WorldConfig::real().with_robots(3), WorldConfig::real());
    let paper = WorldConfig::ideal();
    for n in [6, 11, 22, 32] {
        let cfg = WorldConfig::ideal().with_robots(n);
        let area = |c: &WorldConfig| c.field_length_mm * c.field_width_mm / c.robots as f64;
        assert!(
            (area(&cfg) / area(&paper) - 1.0).abs() < 1e-12,
            "{n} robots"
        );
        let g = game(cfg, 1, 10);
        assert_eq!(g[0].robots.len(), n);
        assert!(g[0].seeker < n);
    }
}

#[test]
fn unplayable_parameters_are_refused_with_the_name_of_the_parameter() {
    let mut cfg = WorldConfig::ideal();
    cfg.max_speed_mm_s = f64::NAN;
    match World::new(cfg, 1) {
        Err(ConfigError::NotPositive { name, .. }) => assert_eq!(name, "max_speed_mm_s"),
        other => panic!("expected NotPositive, got {other:?}"),
    }
    let mut cfg = WorldConfig::ideal();
    cfg.tag_distance_mm = 150.0;
    let err = World::new(cfg, 1).unwrap_err();
    assert!(err.to_string().contains("150"), "{err}");
    for robots in [0, 1, 33] {
        let err = World::new(WorldConfig::ideal().with_robots(robots), 1).unwrap_err();
        assert!(
            matches!(err, ConfigError::Robots { found, max: 32 } if found == robots),
            "{err}"
        );
        assert!(err.to_string().contains(&robots.to_string()), "{err}");
    }
    // 32 robots on the paper's field would never find a start: refused, naming the field.
    let cfg = WorldConfig {
        robots: 32,
        ..WorldConfig::ideal()
    };
    let err = World::new(cfg, 1).unwrap_err();
    assert!(
        matches!(err, ConfigError::Crowded { robots: 32, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("4000 × 3500 mm"), "{err}");
}
