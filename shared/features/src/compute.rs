//! The one implementation of the observation functions: geometry of a frame (positions,
//! velocities, distances) and each function's value from it.

use seeker_frames::{NUM_ROBOTS, TrackFrame};

use crate::catalog::{ObsKind, PAIRS, distance_threshold_mm, speed_threshold_mm_s};

/// The frame interval assumed when two frames' times do not give one (the first frame, or a
/// clock that stood still), seconds.
pub const DEFAULT_DT_S: f64 = 1.0 / 60.0;

/// Which intermediate quantities a set of observation functions needs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Needs {
    /// Velocities (and speeds) of all robots: needs the previous frame.
    pub velocity: bool,
    /// Squared distances of the three pairs.
    pub distance: bool,
}

impl Needs {
    pub const ALL: Needs = Needs {
        velocity: true,
        distance: true,
    };

    pub fn of(kind: ObsKind) -> Needs {
        match kind {
            ObsKind::Constant | ObsKind::Coord { .. } | ObsKind::CoordSquared { .. } => {
                Needs::default()
            }
            ObsKind::Speed { .. } | ObsKind::VelCorr { .. } | ObsKind::SpeedAtMost { .. } => {
                Needs {
                    velocity: true,
                    distance: false,
                }
            }
            // The closest other robot is found by distance.
            ObsKind::Chase { .. } => Needs::ALL,
            ObsKind::DistanceAtMost { .. } | ObsKind::DistanceAbove { .. } => Needs {
                velocity: false,
                distance: true,
            },
        }
    }

    pub fn union(self, other: Needs) -> Needs {
        Needs {
            velocity: self.velocity || other.velocity,
            distance: self.distance || other.distance,
        }
    }
}

/// One frame's geometry: what every observation function is computed from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Geometry {
    /// mm.
    pub pos: [[f64; 2]; NUM_ROBOTS],
    /// mm/s; zero without a previous frame or when not needed.
    pub vel: [[f64; 2]; NUM_ROBOTS],
    pub speed: [f64; NUM_ROBOTS],
    /// Squared distance of each pair of [`PAIRS`], mm².
    pub dist2: [f64; 3],
}

impl Geometry {
    /// Computes what `needs` asks for from `frame` and the frame before it.
    pub fn compute(frame: &TrackFrame, prev: Option<&TrackFrame>, needs: Needs) -> Geometry {
        let mut g = Geometry::default();
        for (i, r) in frame.robots.iter().enumerate() {
            g.pos[i] = [r.x as f64, r.y as f64];
        }
        if needs.velocity
            && let Some(p) = prev
        {
            let dt = frame.t_frame - p.t_frame;
            let dt = if dt.is_finite() && dt > 0.0 {
                dt
            } else {
                DEFAULT_DT_S
            };
            for (i, r) in p.robots.iter().enumerate() {
                let v = [
                    (g.pos[i][0] - r.x as f64) / dt,
                    (g.pos[i][1] - r.y as f64) / dt,
                ];
                g.vel[i] = v;
                g.speed[i] = v[0].hypot(v[1]);
            }
        }
        if needs.distance {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                let dx = g.pos[a][0] - g.pos[b][0];
                let dy = g.pos[a][1] - g.pos[b][1];
                g.dist2[k] = dx * dx + dy * dy;
            }
        }
        g
    }

    /// Squared distance between robots a and b (a ≠ b).
    pub fn pair_dist2(&self, a: usize, b: usize) -> f64 {
        let k = pair_index(a, b);
        self.dist2[k]
    }

    /// The robot closest to `k` (ties to the lower index).
    pub fn closest_to(&self, k: usize) -> usize {
        let others = (0..NUM_ROBOTS).filter(|&j| j != k);
        let mut best = (usize::MAX, f64::INFINITY);
        for j in others {
            let d = self.pair_dist2(k, j);
            if d < best.1 {
                best = (j, d);
            }
        }
        best.0
    }

    /// The value of one observation function.
    pub fn value(&self, kind: ObsKind) -> f64 {
        match kind {
            ObsKind::Constant => 1.0,
            ObsKind::Coord { robot, axis } => self.pos[robot as usize][axis as usize],
            ObsKind::CoordSquared { robot, axis } => {
                self.pos[robot as usize][axis as usize].powi(2)
            }
            ObsKind::Speed { robot } => self.speed[robot as usize],
            ObsKind::Chase { robot } => {
                let k = robot as usize;
                let j = self.closest_to(k);
                let dx = self.pos[j][0] - self.pos[k][0];
                let dy = self.pos[j][1] - self.pos[k][1];
                dx * self.vel[k][0] + dy * self.vel[k][1]
            }
            ObsKind::VelCorr { pair } => {
                let (a, b) = PAIRS[pair as usize];
                self.vel[a][0] * self.vel[b][0] + self.vel[a][1] * self.vel[b][1]
            }
            ObsKind::SpeedAtMost { robot, index } => {
                indicator(self.speed[robot as usize] <= speed_threshold_mm_s(index as usize))
            }
            ObsKind::DistanceAtMost { pair, index } => indicator(
                self.dist2[pair as usize] <= distance_threshold_mm(index as usize).powi(2),
            ),
            ObsKind::DistanceAbove { pair, index } => {
                indicator(self.dist2[pair as usize] > distance_threshold_mm(index as usize).powi(2))
            }
        }
    }

    /// How many speed thresholds lie below robot `r`'s speed: I(speed ≤ kₘ) = (m ≥ bucket).
    pub fn speed_bucket(&self, robot: usize) -> u8 {
        let s = self.speed[robot];
        (0..crate::catalog::SPEED_THRESHOLDS)
            .take_while(|&m| speed_threshold_mm_s(m) < s)
            .count() as u8
    }

    /// How many distance thresholds lie below pair `p`'s distance: I(d ≤ kₘ) = (m ≥ bucket),
    /// I(d > kₘ) = (m < bucket).
    pub fn distance_bucket(&self, pair: usize) -> u8 {
        let d2 = self.dist2[pair];
        (0..crate::catalog::DISTANCE_THRESHOLDS)
            .take_while(|&m| distance_threshold_mm(m).powi(2) < d2)
            .count() as u8
    }
}

fn indicator(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Index into [`PAIRS`] of the unordered pair {a, b}.
pub fn pair_index(a: usize, b: usize) -> usize {
    match (a.min(b), a.max(b)) {
        (0, 1) => 0,
        (0, 2) => 1,
        (1, 2) => 2,
        _ => panic!("no robot pair ({a}, {b})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bytemuck::Zeroable;

    fn frame(t: f64, pos: [[f32; 2]; 3]) -> TrackFrame {
        let mut f = TrackFrame::zeroed();
        f.t_frame = t;
        for (r, p) in f.robots.iter_mut().zip(pos) {
            r.x = p[0];
            r.y = p[1];
        }
        f
    }

    #[test]
    fn velocity_is_the_difference_of_adjacent_positions() {
        let a = frame(1.0, [[0.0, 0.0], [1000.0, 0.0], [0.0, 500.0]]);
        let b = frame(1.0 + 1.0 / 60.0, [[1.0, 0.0], [1000.0, 0.0], [0.0, 499.5]]);
        let g = Geometry::compute(&b, Some(&a), Needs::ALL);
        assert!((g.vel[0][0] - 60.0).abs() < 1e-6 && g.vel[0][1] == 0.0);
        assert!((g.speed[2] - 30.0).abs() < 1e-3);
        assert_eq!(g.speed[1], 0.0);
        // First frame: no velocity.
        assert_eq!(Geometry::compute(&a, None, Needs::ALL).speed, [0.0; 3]);
    }

    #[test]
    fn chasing_projects_on_the_closest_other_robot() {
        // Robot 0 moves at robot 1 (300 mm away); robot 2 is farther.
        let a = frame(0.0, [[0.0, 0.0], [300.0, 0.0], [0.0, -900.0]]);
        let b = frame(1.0 / 60.0, [[10.0, 0.0], [300.0, 0.0], [0.0, -900.0]]);
        let g = Geometry::compute(&b, Some(&a), Needs::ALL);
        assert_eq!(g.closest_to(0), 1);
        let chase = g.value(ObsKind::Chase { robot: 0 });
        assert!((chase - 290.0 * 600.0).abs() < 1e-3, "{chase}");
        assert_eq!(g.value(ObsKind::Chase { robot: 1 }), 0.0);
    }

    #[test]
    fn buckets_agree_with_the_indicators_at_and_around_every_threshold() {
        for speed in [0.0, 4.99, 5.0, 5.01, 47.5, 100.0, 100.01, 1e4] {
            let mut g = Geometry::default();
            g.speed[1] = speed;
            let b = g.speed_bucket(1);
            for m in 0..crate::catalog::SPEED_THRESHOLDS as u8 {
                let v = g.value(ObsKind::SpeedAtMost { robot: 1, index: m });
                assert_eq!(v == 1.0, m >= b, "speed {speed}, threshold {m}");
            }
        }
        for d in [0.0, 199.9, 200.0, 200.1, 640.0, 1000.0, 1000.1, 5000.0] {
            let mut g = Geometry::default();
            g.dist2[2] = d * d;
            let b = g.distance_bucket(2);
            for m in 0..crate::catalog::DISTANCE_THRESHOLDS as u8 {
                let le = g.value(ObsKind::DistanceAtMost { pair: 2, index: m });
                let gt = g.value(ObsKind::DistanceAbove { pair: 2, index: m });
                assert_eq!(le == 1.0, m >= b, "distance {d}, threshold {m}");
                assert_eq!(le + gt, 1.0);
            }
        }
    }
}
