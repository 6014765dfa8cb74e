//! The one implementation of the observation functions: geometry of a frame (positions,
//! velocities, distances), the track history the extended catalog reads (window sums, close
//! approaches, stillness), and each function's value from them.

use seeker_frames::TrackFrame;

use crate::catalog::PAPER_ROBOTS;

use crate::catalog::{
    CLOSE_APPROACH_MM, MAX_COUNT_FRAMES, ObsKind, PAIRS, SMOOTHED_WINDOW, STILL_MM_S, WINDOWS,
    distance_threshold_mm, speed_threshold_mm_s,
};

/// The frame interval assumed when two frames' times do not give one (the first frame, or a
/// clock that stood still), seconds.
pub const DEFAULT_DT_S: f64 = seeker_frames::FrameRate::SIMULATOR.period_s();

/// A step between frames longer than this (or backwards) restarts the track history: windows
/// count frames, and across a longer gap they would mix two stretches of play. One or two lost
/// frames are bridged.
pub const HISTORY_GAP_S: f64 = 0.25;

/// Frames the history ring holds: at least the longest window plus one.
const RING: usize = 64;

/// A computation that observation functions share: twenty speed thresholds need one speed, and
/// a window mean needs its running sum. The cost model charges a set of functions for each
/// part once (see `cost`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Differenced velocities and speeds of all robots (the paper's).
    Velocity,
    /// Squared distances of the three pairs.
    Distance,
    /// Speeds of the EKF's velocity estimates.
    EkfSpeed,
    /// The EKF's velocity estimates, read from the frame.
    EkfVelocity,
    /// The ring of past differenced speeds that window means read.
    SpeedHistory,
    /// The running sum of speed over window [`WINDOWS`]\[i\].
    SpeedWindow(u8),
    /// The ring of past positions that displacements read.
    PositionHistory,
    /// Per pair: frames since the last close approach, and where it was.
    Approach,
    /// Per robot: frames it has been still.
    Stillness,
}

impl Part {
    pub const ALL: [Part; 12] = [
        Part::Velocity,
        Part::Distance,
        Part::EkfSpeed,
        Part::EkfVelocity,
        Part::SpeedHistory,
        Part::SpeedWindow(0),
        Part::SpeedWindow(1),
        Part::SpeedWindow(2),
        Part::SpeedWindow(3),
        Part::PositionHistory,
        Part::Approach,
        Part::Stillness,
    ];

    fn bit(self) -> u16 {
        // Its position in ALL (a test checks): a match, as this runs on every frame.
        1 << match self {
            Part::Velocity => 0,
            Part::Distance => 1,
            Part::EkfSpeed => 2,
            Part::EkfVelocity => 3,
            Part::SpeedHistory => 4,
            Part::SpeedWindow(w) => 5 + w.min(3),
            Part::PositionHistory => 9,
            Part::Approach => 10,
            Part::Stillness => 11,
        }
    }

    pub fn name(self) -> String {
        match self {
            Part::Velocity => "velocity".into(),
            Part::Distance => "distance".into(),
            Part::EkfSpeed => "ekf_speed".into(),
            Part::EkfVelocity => "ekf_velocity".into(),
            Part::SpeedHistory => "speed_history".into(),
            Part::SpeedWindow(w) => format!("speed_window{}", WINDOWS[w as usize]),
            Part::PositionHistory => "position_history".into(),
            Part::Approach => "approach".into(),
            Part::Stillness => "stillness".into(),
        }
    }

    /// The parts this one is computed from.
    pub fn requires(self) -> Needs {
        match self {
            Part::Velocity | Part::Distance | Part::EkfVelocity | Part::PositionHistory => {
                Needs::NONE
            }
            Part::EkfSpeed => Needs::of_part(Part::EkfVelocity),
            Part::SpeedHistory => Needs::of_part(Part::Velocity),
            Part::SpeedWindow(_) => Needs::of_part(Part::SpeedHistory),
            Part::Approach => Needs::of_part(Part::Distance),
            Part::Stillness => Needs::of_part(Part::EkfSpeed),
        }
    }

    /// Whether the part keeps state from frame to frame (beyond the previous frame).
    pub fn is_history(self) -> bool {
        !matches!(
            self,
            Part::Velocity | Part::Distance | Part::EkfSpeed | Part::EkfVelocity
        )
    }
}

/// A set of [`Part`]s, closed under [`Part::requires`] when built by [`Needs::of`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Needs(u16);

impl Needs {
    pub const NONE: Needs = Needs(0);
    pub const ALL: Needs = Needs((1 << Part::ALL.len()) - 1);

    /// A part and everything it is computed from.
    pub fn of_part(part: Part) -> Needs {
        Needs(part.bit()).union(part.requires())
    }

    pub fn has(self, part: Part) -> bool {
        self.0 & part.bit() != 0
    }

    pub fn without(self, part: Part) -> Needs {
        Needs(self.0 & !part.bit())
    }

    pub fn parts(self) -> impl Iterator<Item = Part> {
        Part::ALL.into_iter().filter(move |&p| self.has(p))
    }

    fn any_history(self) -> bool {
        const INSTANT: u16 = 0b1111;
        self.0 & !INSTANT != 0
    }

    /// What one observation function needs, dependencies included.
    pub fn of(kind: ObsKind) -> Needs {
        let part = |p| Needs::of_part(p);
        match kind {
            ObsKind::Constant | ObsKind::Coord { .. } | ObsKind::CoordSquared { .. } => Needs::NONE,
            ObsKind::Speed { .. } | ObsKind::VelCorr { .. } | ObsKind::SpeedAtMost { .. } => {
                part(Part::Velocity)
            }
            // The closest other robot is found by distance.
            ObsKind::Chase { .. } => part(Part::Velocity).union(part(Part::Distance)),
            ObsKind::DistanceAtMost { .. } | ObsKind::DistanceAbove { .. } => part(Part::Distance),
            ObsKind::EkfSpeed { .. } | ObsKind::EkfSpeedAtMost { .. } => part(Part::EkfSpeed),
            ObsKind::EkfVelCorr { .. } => part(Part::EkfVelocity),
            ObsKind::EkfChase { .. } => part(Part::EkfVelocity).union(part(Part::Distance)),
            ObsKind::MeanSpeed { window, .. } => part(Part::SpeedWindow(window)),
            ObsKind::MeanSpeedAtMost { .. } => part(Part::SpeedWindow(SMOOTHED_WINDOW)),
            ObsKind::Displacement { .. } => part(Part::PositionHistory),
            ObsKind::FramesSinceClose { .. } | ObsKind::MovedAway { .. } => part(Part::Approach),
            ObsKind::FramesStill { .. } => part(Part::Stillness),
        }
    }

    pub fn union(self, other: Needs) -> Needs {
        Needs(self.0 | other.0)
    }
}

/// The track history the extended catalog reads: what the last frames were, kept only for
/// the parts a plan needs. [`History::reset`] empties it (a new recording, a restart, a gap
/// longer than [`HISTORY_GAP_S`]); windows then cover the frames seen since.
#[derive(Debug, Clone)]
pub struct History {
    last_t: Option<f64>,
    /// Frames pushed since the reset.
    frames: usize,
    speeds: [[f64; PAPER_ROBOTS]; RING],
    positions: [[[f64; 2]; PAPER_ROBOTS]; RING],
    speed_sums: [[f64; PAPER_ROBOTS]; WINDOWS.len()],
    since_close: [u32; 3],
    approach_mid: [Option<[f64; 2]>; 3],
    still: [u32; PAPER_ROBOTS],
}

impl Default for History {
    fn default() -> Self {
        Self {
            last_t: None,
            frames: 0,
            speeds: [[0.0; PAPER_ROBOTS]; RING],
            positions: [[[0.0; 2]; PAPER_ROBOTS]; RING],
            speed_sums: [[0.0; PAPER_ROBOTS]; WINDOWS.len()],
            since_close: [MAX_COUNT_FRAMES; 3],
            approach_mid: [None; 3],
            still: [0; PAPER_ROBOTS],
        }
    }
}

impl History {
    pub fn reset(&mut self) {
        *self = History::default();
    }

    /// Frames seen since the last reset.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Takes this frame's instantaneous geometry into the history and fills in the history's
    /// quantities that `needs` asks for.
    // One robot index reads several parallel arrays: indexing says it plainest.
    #[allow(clippy::needless_range_loop)]
    fn push(&mut self, t: f64, g: &mut Geometry, needs: Needs) {
        if let Some(last) = self.last_t {
            let dt = t - last;
            if !(0.0..=HISTORY_GAP_S).contains(&dt) {
                self.reset();
            }
        }
        let n = self.frames;
        let slot = n % RING;
        if needs.has(Part::SpeedHistory) {
            self.speeds[slot] = g.speed;
        }
        for (w, &len) in WINDOWS.iter().enumerate() {
            if !needs.has(Part::SpeedWindow(w as u8)) {
                continue;
            }
            let sums = &mut self.speed_sums[w];
            for r in 0..PAPER_ROBOTS {
                sums[r] += g.speed[r];
                if n >= len {
                    sums[r] -= self.speeds[(n - len) % RING][r];
                }
                g.mean_speed[w][r] = sums[r] / (n + 1).min(len) as f64;
            }
        }
        if needs.has(Part::PositionHistory) {
            self.positions[slot] = g.pos;
            for (w, &len) in WINDOWS.iter().enumerate() {
                let then = &self.positions[n.saturating_sub(len) % RING];
                for r in 0..PAPER_ROBOTS {
                    g.displacement[w][r] = norm(g.pos[r][0] - then[r][0], g.pos[r][1] - then[r][1]);
                }
            }
        }
        if needs.has(Part::Approach) {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                if g.dist2[k] <= CLOSE_APPROACH_MM * CLOSE_APPROACH_MM {
                    self.since_close[k] = 0;
                    self.approach_mid[k] = Some([
                        0.5 * (g.pos[a][0] + g.pos[b][0]),
                        0.5 * (g.pos[a][1] + g.pos[b][1]),
                    ]);
                } else {
                    self.since_close[k] = (self.since_close[k] + 1).min(MAX_COUNT_FRAMES);
                }
                g.since_close[k] = f64::from(self.since_close[k]);
                g.moved_away[k] = match self.approach_mid[k] {
                    Some(m) => {
                        norm(g.pos[a][0] - m[0], g.pos[a][1] - m[1])
                            - norm(g.pos[b][0] - m[0], g.pos[b][1] - m[1])
                    }
                    None => 0.0,
                };
            }
        }
        if needs.has(Part::Stillness) {
            for r in 0..PAPER_ROBOTS {
                self.still[r] = if g.ekf_speed[r] < STILL_MM_S {
                    (self.still[r] + 1).min(MAX_COUNT_FRAMES)
                } else {
                    0
                };
                g.still[r] = f64::from(self.still[r]);
            }
        }
        self.frames += 1;
        self.last_t = Some(t);
    }
}

/// One frame's geometry: what every observation function is computed from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Geometry {
    /// mm.
    pub pos: [[f64; 2]; PAPER_ROBOTS],
    /// mm/s; zero without a previous frame or when not needed.
    pub vel: [[f64; 2]; PAPER_ROBOTS],
    pub speed: [f64; PAPER_ROBOTS],
    /// Squared distance of each pair of [`PAIRS`], mm².
    pub dist2: [f64; 3],
    /// The EKF's velocity estimate (mm/s) and its speed.
    pub ekf_vel: [[f64; 2]; PAPER_ROBOTS],
    pub ekf_speed: [f64; PAPER_ROBOTS],
    /// Mean differenced speed over window [`WINDOWS`]\[w\], per robot, mm/s.
    pub mean_speed: [[f64; PAPER_ROBOTS]; WINDOWS.len()],
    /// |pos now − pos [`WINDOWS`]\[w\] frames ago| per robot, mm.
    pub displacement: [[f64; PAPER_ROBOTS]; WINDOWS.len()],
    /// Per pair: frames since it was last within [`CLOSE_APPROACH_MM`].
    pub since_close: [f64; 3],
    /// Per pair (a, b): how much farther a is than b from where they last met, mm.
    pub moved_away: [f64; 3],
    /// Per robot: frames its EKF speed has stayed below [`STILL_MM_S`].
    pub still: [f64; PAPER_ROBOTS],
}

/// What the velocity of the next frame needs of this one: its time and positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Previous {
    pub t_frame: f64,
    pub pos: [[f32; 2]; PAPER_ROBOTS],
}

impl Previous {
    pub fn of(frame: &TrackFrame) -> Previous {
        Previous {
            t_frame: frame.t_frame,
            pos: std::array::from_fn(|i| [frame.agents[i].x, frame.agents[i].y]),
        }
    }
}

impl Geometry {
    /// Computes what `needs` asks for from `frame` and the frame before it. History parts
    /// stay zero: see [`Geometry::observe`].
    pub fn compute(frame: &TrackFrame, prev: Option<&TrackFrame>, needs: Needs) -> Geometry {
        let mut g = Geometry::default();
        g.update(frame, prev.map(Previous::of).as_ref(), needs);
        g
    }

    /// Overwrites the instantaneous quantities `needs` asks for (and the positions); the
    /// others keep whatever they held. The feature server reuses one geometry, frame after
    /// frame, and copies nothing it does not read.
    fn update(&mut self, frame: &TrackFrame, prev: Option<&Previous>, needs: Needs) {
        let g = self;
        for (i, r) in frame.agents[..PAPER_ROBOTS].iter().enumerate() {
            g.pos[i] = [r.x as f64, r.y as f64];
        }
        if needs.has(Part::EkfVelocity) {
            for (i, r) in frame.agents[..PAPER_ROBOTS].iter().enumerate() {
                g.ekf_vel[i] = [r.vx as f64, r.vy as f64];
            }
        }
        if needs.has(Part::Velocity) {
            match prev {
                Some(p) => {
                    let dt = frame.t_frame - p.t_frame;
                    let dt = if dt.is_finite() && dt > 0.0 {
                        dt
                    } else {
                        DEFAULT_DT_S
                    };
                    for (i, r) in p.pos.iter().enumerate() {
                        let v = [
                            (g.pos[i][0] - r[0] as f64) / dt,
                            (g.pos[i][1] - r[1] as f64) / dt,
                        ];
                        g.vel[i] = v;
                        g.speed[i] = v[0].hypot(v[1]);
                    }
                }
                None => {
                    g.vel = [[0.0; 2]; PAPER_ROBOTS];
                    g.speed = [0.0; PAPER_ROBOTS];
                }
            }
        }
        if needs.has(Part::Distance) {
            for (k, &(a, b)) in PAIRS.iter().enumerate() {
                let dx = g.pos[a][0] - g.pos[b][0];
                let dy = g.pos[a][1] - g.pos[b][1];
                g.dist2[k] = dx * dx + dy * dy;
            }
        }
        if needs.has(Part::EkfSpeed) {
            for (s, v) in g.ekf_speed.iter_mut().zip(&g.ekf_vel) {
                *s = norm(v[0], v[1]);
            }
        }
    }

    /// [`Geometry::compute`], then the frame goes into `history` and the history's quantities
    /// are filled in: the per-frame step of the training table.
    pub fn observe(
        frame: &TrackFrame,
        prev: Option<&TrackFrame>,
        history: &mut History,
        needs: Needs,
    ) -> Geometry {
        let mut g = Geometry::default();
        g.observe_into(frame, prev.map(Previous::of).as_ref(), history, needs);
        g
    }

    /// [`Geometry::observe`] into this geometry, overwriting what `needs` asks for: the
    /// feature server's per-frame step.
    pub fn observe_into(
        &mut self,
        frame: &TrackFrame,
        prev: Option<&Previous>,
        history: &mut History,
        needs: Needs,
    ) {
        self.update(frame, prev, needs);
        // A paper-catalog plan keeps no history and pays nothing for it.
        if needs.any_history() {
            history.push(frame.t_frame, self, needs);
        }
    }

    /// Squared distance between robots a and b (a ≠ b).
    pub fn pair_dist2(&self, a: usize, b: usize) -> f64 {
        let k = pair_index(a, b);
        self.dist2[k]
    }

    /// The robot closest to `k` (ties to the lower index).
    pub fn closest_to(&self, k: usize) -> usize {
        let others = (0..PAPER_ROBOTS).filter(|&j| j != k);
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
            ObsKind::EkfSpeed { robot } => self.ekf_speed[robot as usize],
            ObsKind::EkfSpeedAtMost { robot, index } => {
                indicator(self.ekf_speed[robot as usize] <= speed_threshold_mm_s(index as usize))
            }
            ObsKind::EkfVelCorr { pair } => {
                let (a, b) = PAIRS[pair as usize];
                self.ekf_vel[a][0] * self.ekf_vel[b][0] + self.ekf_vel[a][1] * self.ekf_vel[b][1]
            }
            ObsKind::EkfChase { robot } => {
                let k = robot as usize;
                let j = self.closest_to(k);
                let dx = self.pos[j][0] - self.pos[k][0];
                let dy = self.pos[j][1] - self.pos[k][1];
                dx * self.ekf_vel[k][0] + dy * self.ekf_vel[k][1]
            }
            ObsKind::MeanSpeed { robot, window } => {
                self.mean_speed[window as usize][robot as usize]
            }
            ObsKind::MeanSpeedAtMost { robot, index } => indicator(
                self.mean_speed[SMOOTHED_WINDOW as usize][robot as usize]
                    <= speed_threshold_mm_s(index as usize),
            ),
            ObsKind::Displacement { robot, window } => {
                self.displacement[window as usize][robot as usize]
            }
            ObsKind::FramesSinceClose { pair } => self.since_close[pair as usize],
            ObsKind::MovedAway { pair } => self.moved_away[pair as usize],
            ObsKind::FramesStill { robot } => self.still[robot as usize],
        }
    }

    /// How many speed thresholds lie below robot `r`'s speed: I(speed ≤ kₘ) = (m ≥ bucket).
    pub fn speed_bucket(&self, robot: usize) -> u8 {
        speed_bucket(self.speed[robot])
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

/// How many speed thresholds lie below `speed`, mm/s: the bucket of any speed family.
pub fn speed_bucket(speed: f64) -> u8 {
    (0..crate::catalog::SPEED_THRESHOLDS)
        .take_while(|&m| speed_threshold_mm_s(m) < speed)
        .count() as u8
}

/// √(x² + y²) without `hypot`'s care for overflow, which mm and mm/s never need: a fifth of
/// its instructions. (The paper's speeds keep `hypot`, so its tables do not move.)
fn norm(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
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

    #[test]
    fn each_part_has_its_own_bit_and_history_parts_are_told_apart() {
        for (i, p) in Part::ALL.iter().enumerate() {
            assert_eq!(p.bit(), 1 << i, "{}", p.name());
            assert_eq!(
                Needs::of_part(*p).any_history(),
                p.is_history() || Needs::of_part(*p).parts().any(Part::is_history)
            );
            assert_eq!(Needs(p.bit()).any_history(), p.is_history(), "{}", p.name());
        }
        assert_eq!(Needs::ALL.parts().count(), Part::ALL.len());
    }

    fn frame(t: f64, pos: [[f32; 2]; 3]) -> TrackFrame {
        let mut f = TrackFrame::zeroed();
        f.t_frame = t;
        f.num_agents = PAPER_ROBOTS as u32;
        for (r, p) in f.agents.iter_mut().zip(pos) {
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
