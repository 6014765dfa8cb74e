//! The nearest-player heuristics a reader would try first, each tuned on the training half.

use super::*;

/// "Nearest to the ball", the rule a user would try first, in three strengths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Nearest {
    /// Nobody holds the ball when the nearest player is further than this, mm (holder task;
    /// infinite for the team task's plain rule).
    pub within_mm: f64,
    /// Keep the last answer while the ball is unseen (and, for a holder, on the broadcast).
    pub carry: bool,
    /// Hysteresis: keep the current holder (team) while it is at most this much further from
    /// the ball than the nearest other, mm.
    pub margin_mm: f64,
}

impl Nearest {
    /// One label per frame of `stream`.
    pub fn predict(&self, stream: &Stream) -> Vec<u8> {
        let mut out = Vec::with_capacity(stream.frames.len());
        let mut current = LABEL_NONE;
        for f in &stream.frames {
            let agents = f.agents();
            let present = |s: u8| agents.get(usize::from(s)).is_some_and(|a| a.present());
            let Some(relative) = ball_relative(f) else {
                let keep = self.carry
                    && match stream.task {
                        Task::Holder => current != LABEL_NONE && present(current),
                        Task::Team => current != LABEL_NONE,
                    };
                if !keep {
                    current = LABEL_NONE;
                }
                out.push(current);
                continue;
            };
            let distance = |s: usize| relative.agents[s].map_or(f64::INFINITY, |a| a.distance_mm);
            let nearest_where = |keep: &dyn Fn(usize) -> bool| {
                (0..agents.len())
                    .filter(|&s| agents[s].present() && keep(s))
                    .map(|s| (distance(s), s))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
            };
            current = match stream.task {
                Task::Holder => match nearest_where(&|_| true) {
                    Some((d, s)) if d <= self.within_mm => {
                        let held = current != LABEL_NONE
                            && present(current)
                            && distance(usize::from(current)) <= self.within_mm
                            && distance(usize::from(current)) <= d + self.margin_mm;
                        if held { current } else { s as u8 }
                    }
                    _ => LABEL_NONE,
                },
                Task::Team => {
                    let class = |s: usize| stream.class_of(agents[s].team);
                    match nearest_where(&|_| true) {
                        Some((d, s)) if d <= self.within_mm => {
                            let own = (current != LABEL_NONE)
                                .then(|| nearest_where(&|k| class(k) == current))
                                .flatten();
                            match own {
                                Some((own_d, _)) if own_d <= d + self.margin_mm => current,
                                _ => class(s),
                            }
                        }
                        _ => LABEL_NONE,
                    }
                }
            };
            out.push(current);
        }
        out
    }
}

/// The heuristics' variants, each tuned on the training half over these grids.
const WITHIN_MM: [f64; 8] = [
    500.0,
    1000.0,
    1500.0,
    2000.0,
    3000.0,
    5000.0,
    10_000.0,
    f64::INFINITY,
];
const MARGIN_MM: [f64; 6] = [250.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0];

/// The heuristic methods, from plain to the strongest: (name, carry-forward, radii tried,
/// margins tried). "Any distance" is the rule as a user states it (the nearest player always
/// holds a seen ball); the others choose their radius on the training half.
pub const HEURISTICS: [(&str, bool, &[f64], &[f64]); 4] = [
    ("nearest to ball", false, &WITHIN_MM, &[0.0]),
    ("nearest + carry-forward", true, &WITHIN_MM, &[0.0]),
    (
        "nearest + carry-forward, any distance",
        true,
        &[f64::INFINITY],
        &[0.0],
    ),
    ("nearest + carry + hysteresis", true, &WITHIN_MM, &MARGIN_MM),
];

/// The best parameters of heuristic `which` (an index of [`HEURISTICS`]) on `train`.
pub fn tune(which: usize, train: &[&Stream]) -> Nearest {
    let (_, carry, radii, margins) = HEURISTICS[which];
    let mut best = (f64::NEG_INFINITY, None);
    for &within_mm in radii {
        for &margin_mm in margins {
            let rule = Nearest {
                within_mm,
                carry,
                margin_mm,
            };
            let (agree, frames) = train.iter().fold((0, 0), |(a, n), s| {
                let b = score(s, &rule.predict(s)).all;
                (a + b.agree, n + b.frames)
            });
            let rate = agree as f64 / frames.max(1) as f64;
            if rate > best.0 {
                best = (rate, Some(rule));
            }
        }
    }
    best.1.expect("the grids are not empty")
}
/// The heuristics on both tasks: tuned on one half, tested on the other (both ways), and for
/// the team task on Hawk-Eye's windows as well (tuned on the whole SkillCorner match).
pub fn heuristic_rows(data: &RealData) -> Vec<Row> {
    let mut rows = Vec::new();
    for (which, (method, ..)) in HEURISTICS.iter().enumerate() {
        for streams in [&data.holder, &data.team] {
            for (train, test) in [(&streams[0], &streams[1]), (&streams[1], &streams[0])] {
                let start = Instant::now();
                let rule = tune(which, &[train]);
                let fit_s = start.elapsed().as_secs_f64();
                let predicted = rule.predict(test);
                rows.push(Row {
                    task: train.task,
                    method: method.to_string(),
                    trained_on: train.name.clone(),
                    tested_on: test.name.clone(),
                    train: score(train, &rule.predict(train)),
                    test: score(test, &predicted),
                    fit_s,
                    fitted: describe(&rule),
                    test_scores: Some(class_scores(test, &predicted)),
                });
            }
        }
        let start = Instant::now();
        let rule = tune(which, &[&data.team[0], &data.team[1]]);
        let fit_s = start.elapsed().as_secs_f64();
        for test in &data.hawkeye {
            let predicted = rule.predict(test);
            rows.push(Row {
                task: Task::Team,
                method: method.to_string(),
                trained_on: "skillcorner".into(),
                tested_on: test.name.clone(),
                train: Breakdown::default(),
                test: score(test, &predicted),
                fit_s,
                fitted: describe(&rule),
                test_scores: Some(class_scores(test, &predicted)),
            });
        }
    }
    rows
}
fn describe(rule: &Nearest) -> String {
    let mut s = if rule.within_mm.is_finite() {
        format!("within {:.1} m", rule.within_mm / 1000.0)
    } else {
        "any distance".to_string()
    };
    if rule.margin_mm > 0.0 {
        s += &format!(", margin {:.2} m", rule.margin_mm / 1000.0);
    }
    s
}
