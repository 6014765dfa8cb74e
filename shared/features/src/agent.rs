//! The agent model's observation functions: the paper's families seen from each agent, with
//! weights tied across agents, so one set of weights scores a game of any size.
//!
//! Every function is a threshold, so a frame's features are bit masks: per agent i a
//! [`UnaryBits`] mask ("i's speed is below 200 mm/s", "another agent is chasing i"), and per
//! ordered pair a [`PairBits`] mask on the transition from holder j to holder i ("j and i are
//! within 240 mm", "i is j's nearest"); the holder staying has its own [`StayBits`]. Relabelling
//! the slots relabels the masks: nothing depends on a slot's index. Absent agents get no
//! features (the model gives them probability 0).
//!
//! One [`AgentExtractor`] serves training and the live feature server, frame after frame: it
//! keeps, per slot, how long the agent has been still.

use bytemuck::Zeroable;
use seeker_frames::{AgentMasks, FeatureFrame, MAX_AGENTS, TrackFrame};

/// Unary bits: which functions fire for agent i.
pub type UnaryBits = u64;
/// Transition bits j → i (i ≠ j) that the two say together.
pub type PairBits = u32;
/// Staying bits j → j; and the bits of a change of holder that its new (enter) or its old
/// (leave) holder says alone.
pub type StayBits = u64;

/// EKF speed at or below which an agent is still, mm/s (the paper's catalog's).
pub const STILL_MM_S: f64 = crate::catalog::STILL_MM_S;
/// Speed above which an agent's heading means something, mm/s.
const MOVING_MM_S: f64 = 200.0;
/// Others within this distance count as near agent i, mm.
const NEAR_MM: f64 = 1500.0;
/// The longest time an agent's stillness is counted, s.
const MAX_STILL_S: f64 = 30.0;
/// "None within 1 m": no other agent is this near, mm.
const NONE_WITHIN_MM: f64 = 1000.0;
/// The new holder is slow (a tagged robot has stopped), mm/s.
const NEW_SLOW_MM_S: f64 = 200.0;

const SPEED_BELOW_MM_S: [f64; 4] = [50.0, 200.0, 500.0, 800.0];
/// A tagged robot pauses 5 s: stillness of 0.25 to 4.5 s says where in its pause it is.
const STILL_FOR_S: [f64; 4] = [0.25, 1.0, 2.5, 4.5];
const COSINE_ABOVE: [f64; 3] = [0.0, 0.7, 0.95];
const FLEE_ABOVE: [f64; 2] = [0.0, 0.5];
/// A tag is a centre distance of 240 mm: distances about it and further out.
const NEAREST_WITHIN_MM: [f64; 5] = [240.0, 400.0, 700.0, 1000.0, 1500.0];
const PAIR_WITHIN_MM: [f64; 5] = [240.0, 300.0, 400.0, 600.0, 1000.0];

/// Names of the unary functions, bit by bit.
pub const UNARY_NAMES: [&str; 22] = [
    "speed<50",
    "speed<200",
    "speed<500",
    "speed<800",
    "still>=0.25s",
    "still>=1s",
    "still>=2.5s",
    "still>=4.5s",
    "chases_nearest>0",
    "chases_nearest>0.7",
    "chases_nearest>0.95",
    "chased>0",
    "chased>0.7",
    "chased>0.95",
    "others_flee>0",
    "others_flee>0.5",
    "none_within_1m",
    "nearest<=240",
    "nearest<=400",
    "nearest<=700",
    "nearest<=1000",
    "nearest<=1500",
];

/// Names of the transition functions j → i.
pub const PAIR_NAMES: [&str; 9] = [
    "switch",
    "dist<=240",
    "dist<=300",
    "dist<=400",
    "dist<=600",
    "dist<=1000",
    "new_is_nearest_of_old",
    "old_is_nearest_of_new",
    "new_speed<200",
];

/// Names of the staying functions j → j (the reference transition: no bias of its own).
pub const STAY_NAMES: [&str; 5] = [
    "stay_nearest<=240",
    "stay_nearest<=300",
    "stay_nearest<=400",
    "stay_nearest<=600",
    "stay_nearest<=1000",
];

/// The catalog's identity: a model trained with other names or thresholds is refused.
pub fn fingerprint() -> u64 {
    // Every feature frame carries it: worked out once.
    static FINGERPRINT: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *FINGERPRINT.get_or_init(compute_fingerprint)
}

fn compute_fingerprint() -> u64 {
    // FNV-1a over the names and thresholds, stable across builds and platforms.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for name in UNARY_NAMES.iter().chain(&PAIR_NAMES).chain(&STAY_NAMES) {
        eat(name.as_bytes());
    }
    let thresholds = [
        STILL_MM_S,
        MOVING_MM_S,
        NEAR_MM,
        MAX_STILL_S,
        NONE_WITHIN_MM,
        NEW_SLOW_MM_S,
    ]
    .into_iter()
    .chain(SPEED_BELOW_MM_S)
    .chain(STILL_FOR_S)
    .chain(COSINE_ABOVE)
    .chain(FLEE_ABOVE)
    .chain(NEAREST_WITHIN_MM)
    .chain(PAIR_WITHIN_MM);
    for v in thresholds {
        eat(&v.to_le_bytes());
    }
    h
}

/// Observation functions evaluated for a frame with `present` agents (each unary and staying
/// function per agent, each transition function per ordered pair).
pub fn functions(present: usize) -> usize {
    crate::agent_catalog::AgentCatalog::Tag.functions(present)
}

/// What the model reads of a frame's features, whether held compactly for training
/// ([`AgentFeatures`]) or in a [`FeatureFrame`](seeker_frames::FeatureFrame) ([`AgentMasks`]).
pub trait AgentView {
    /// Slots described.
    fn agents(&self) -> usize;
    /// Agent i's unary bits; `None` if it is absent.
    fn unary(&self, i: usize) -> Option<UnaryBits>;
    /// The transition j → i (i ≠ j, both below `agents`).
    fn pair(&self, j: usize, i: usize) -> PairBits;
    /// The transitions from j, `[i]` for every i below `agents` (the diagonal's entry is
    /// meaningless): what a loop over a holder's row reads without an index per pair.
    fn pair_row(&self, j: usize) -> &[PairBits];
    /// Holder j staying.
    fn stay(&self, j: usize) -> StayBits;
    /// A change of holder to i, what i says alone.
    fn enter(&self, i: usize) -> StayBits;
    /// A change of holder from j, what j says alone.
    fn leave(&self, j: usize) -> StayBits;
    /// Whether any agent is present.
    fn any_present(&self) -> bool;
}

/// One frame's features: masks for the `agents` slots of the frame, as compact as the frame
/// (what training keeps for every frame).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentFeatures {
    pub agents: usize,
    /// Per slot; `None` for an absent agent.
    pub unary: Vec<Option<UnaryBits>>,
    /// `pair[j·agents + i]`, the transition j → i; the diagonal holds 0.
    pub pair: Vec<PairBits>,
    /// Per slot j.
    pub stay: Vec<StayBits>,
    /// Per slot (empty where the catalog has none: a hand-written one).
    pub enter: Vec<StayBits>,
    pub leave: Vec<StayBits>,
}

impl AgentFeatures {
    pub fn present(&self, i: usize) -> bool {
        self.unary[i].is_some()
    }

    pub fn from_masks(m: &AgentMasks) -> Self {
        let n = (m.agents as usize).min(MAX_AGENTS);
        Self {
            agents: n,
            unary: (0..n).map(|i| m.present(i).then_some(m.unary[i])).collect(),
            pair: (0..n)
                .flat_map(|j| (0..n).map(move |i| m.pair[j * MAX_AGENTS + i]))
                .collect(),
            stay: m.stay[..n].to_vec(),
            enter: trimmed(&m.enter[..n]),
            leave: trimmed(&m.leave[..n]),
        }
    }
}

/// The masks of a family, or none if they are all 0 (a hand-written catalog's enter and
/// leave): compact, and equal however they were made.
fn trimmed(masks: &[StayBits]) -> Vec<StayBits> {
    if masks.iter().all(|&m| m == 0) {
        Vec::new()
    } else {
        masks.to_vec()
    }
}

impl AgentView for AgentFeatures {
    fn agents(&self) -> usize {
        self.agents
    }
    fn unary(&self, i: usize) -> Option<UnaryBits> {
        self.unary.get(i).copied().flatten()
    }
    fn pair(&self, j: usize, i: usize) -> PairBits {
        self.pair[j * self.agents + i]
    }
    fn pair_row(&self, j: usize) -> &[PairBits] {
        &self.pair[j * self.agents..(j + 1) * self.agents]
    }
    fn stay(&self, j: usize) -> StayBits {
        self.stay[j]
    }
    fn enter(&self, i: usize) -> StayBits {
        self.enter.get(i).copied().unwrap_or(0)
    }
    fn leave(&self, j: usize) -> StayBits {
        self.leave.get(j).copied().unwrap_or(0)
    }
    fn any_present(&self) -> bool {
        self.unary.iter().any(Option::is_some)
    }
}

impl AgentView for AgentMasks {
    fn agents(&self) -> usize {
        (self.agents as usize).min(MAX_AGENTS)
    }
    fn unary(&self, i: usize) -> Option<UnaryBits> {
        self.present(i).then(|| self.unary[i])
    }
    fn pair(&self, j: usize, i: usize) -> PairBits {
        self.pair[j * MAX_AGENTS + i]
    }
    fn pair_row(&self, j: usize) -> &[PairBits] {
        let agents = self.agents();
        &self.pair[j * MAX_AGENTS..j * MAX_AGENTS + agents]
    }
    fn stay(&self, j: usize) -> StayBits {
        self.stay[j]
    }
    fn enter(&self, i: usize) -> StayBits {
        self.enter[i]
    }
    fn leave(&self, j: usize) -> StayBits {
        self.leave[j]
    }
    fn any_present(&self) -> bool {
        self.present != 0
    }
}

/// Bit k set where `d` ≤ [`PAIR_WITHIN_MM`]\[k\] (the thresholds rise, so the bits set are
/// the top ones from the first threshold at or above `d`).
fn within_bits(d: f64) -> u32 {
    if d.is_nan() {
        return 0;
    }
    let first = PAIR_WITHIN_MM.partition_point(|&within| within < d);
    let all = (1u32 << PAIR_WITHIN_MM.len()) - 1;
    all & !((1u32 << first) - 1)
}

fn set<T: From<u8> + std::ops::BitOrAssign + std::ops::Shl<usize, Output = T>>(
    bits: &mut T,
    bit: usize,
    on: bool,
) {
    if on {
        *bits |= T::from(1) << bit;
    }
}

/// Per-slot state across frames: how long each agent has been still; and a frame's pairwise
/// distances, kept to be written over rather than made (and zeroed) each frame.
#[derive(Debug, Clone)]
pub struct AgentExtractor {
    still_s: [f64; MAX_AGENTS],
    last_t: Option<f64>,
    /// `distance[i·n + j]` for the frame's n slots.
    distance: Box<[f64; MAX_AGENTS * MAX_AGENTS]>,
}

impl Default for AgentExtractor {
    fn default() -> Self {
        Self::new()
    }
}

impl AgentExtractor {
    pub fn new() -> Self {
        Self {
            still_s: [0.0; MAX_AGENTS],
            last_t: None,
            distance: Box::new([0.0; MAX_AGENTS * MAX_AGENTS]),
        }
    }

    /// Forgets the history (a new stream).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// The features of `frame`, which follows the frames given before.
    pub fn process(&mut self, frame: &TrackFrame) -> AgentFeatures {
        let mut masks = AgentMasks::zeroed();
        self.process_into(frame, &mut masks);
        AgentFeatures::from_masks(&masks)
    }

    /// The feature server's per-frame function for the agent model: `out` gets the masks,
    /// the frame's header and stamps, the catalog and the nanoseconds the masks took (no
    /// values).
    pub fn process_frame(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) -> u64 {
        let start = std::time::Instant::now();
        self.process_into(frame, &mut out.agent);
        let ns = start.elapsed().as_nanos() as u64;
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.compute_ns = ns;
        out.plan_id = fingerprint();
        out.num_values = 0;
        out.functions = functions(out.agent.present.count_ones() as usize) as u32;
        out.stamps = frame.stamps;
        ns
    }

    /// The features of `frame` into `out` (every field of it written), without allocating:
    /// the feature server's per-frame function. Costs O(N²) in the agents.
    pub fn process_into(&mut self, frame: &TrackFrame, out: &mut AgentMasks) {
        let agents = frame.agents();
        let n = agents.len();
        let dt = match self.last_t {
            Some(t) if frame.t_frame > t && frame.t_frame - t < 1.0 => frame.t_frame - t,
            _ => 0.0,
        };
        self.last_t = Some(frame.t_frame);
        let mut pos = [[0.0f64; 2]; MAX_AGENTS];
        let mut vel = [[0.0f64; 2]; MAX_AGENTS];
        let mut speed = [0.0f64; MAX_AGENTS];
        let mut present = [false; MAX_AGENTS];
        // √(x² + y²), not hypot: field coordinates in mm cannot overflow, and hypot's care
        // costs a sixth of the frame at 22 agents.
        let norm = |x: f64, y: f64| (x * x + y * y).sqrt();
        for (i, a) in agents.iter().enumerate() {
            pos[i] = [f64::from(a.x), f64::from(a.y)];
            vel[i] = [f64::from(a.vx), f64::from(a.vy)];
            speed[i] = norm(vel[i][0], vel[i][1]);
            present[i] = a.present();
        }
        for i in 0..n {
            self.still_s[i] = if present[i] && speed[i] <= STILL_MM_S {
                (self.still_s[i] + dt).min(MAX_STILL_S)
            } else {
                0.0
            };
        }
        // Distances once per pair: the rest of the frame reads them.
        let distance = &mut self.distance[..n * n];
        for i in 0..n {
            distance[i * n + i] = 0.0;
            for j in i + 1..n {
                let d = norm(pos[j][0] - pos[i][0], pos[j][1] - pos[i][1]);
                distance[i * n + j] = d;
                distance[j * n + i] = d;
            }
        }
        let distance = &self.distance[..n * n];
        let distance = |i: usize, j: usize| distance[i * n + j];
        // cos(v_a, p_b − p_a): how straight a is heading for b (0 if a is not moving).
        let heading = |a: usize, b: usize| {
            let d = distance(a, b);
            if speed[a] <= MOVING_MM_S || d <= 0.0 {
                return 0.0;
            }
            (vel[a][0] * (pos[b][0] - pos[a][0]) + vel[a][1] * (pos[b][1] - pos[a][1]))
                / (speed[a] * d)
        };
        let mut nearest = [None::<usize>; MAX_AGENTS];
        for i in (0..n).filter(|&i| present[i]) {
            nearest[i] = (0..n)
                .filter(|&j| j != i && present[j])
                .min_by(|&a, &b| distance(i, a).total_cmp(&distance(i, b)));
        }
        out.agents = n as u32;
        out.present = 0;
        out.unary = [0; MAX_AGENTS];
        out.stay = [0; MAX_AGENTS];
        out.enter = [0; MAX_AGENTS];
        out.leave = [0; MAX_AGENTS];
        for i in (0..n).filter(|&i| present[i]) {
            out.present |= 1 << i;
            let mut bits: UnaryBits = 0;
            for (k, &v) in SPEED_BELOW_MM_S.iter().enumerate() {
                set(&mut bits, k, speed[i] < v);
            }
            for (k, &s) in STILL_FOR_S.iter().enumerate() {
                set(&mut bits, 4 + k, self.still_s[i] >= s);
            }
            let chase = nearest[i].map_or(0.0, |j| heading(i, j));
            for (k, &c) in COSINE_ABOVE.iter().enumerate() {
                set(&mut bits, 8 + k, chase > c);
            }
            // The others near i: the fastest heading for it, and how they move off on average.
            let (mut chased, mut flee_sum, mut near) = (f64::NEG_INFINITY, 0.0, 0usize);
            for k in (0..n).filter(|&k| k != i && present[k] && distance(i, k) <= NEAR_MM) {
                let towards = heading(k, i);
                chased = chased.max(towards);
                flee_sum -= towards;
                near += 1;
            }
            for (k, &c) in COSINE_ABOVE.iter().enumerate() {
                set(&mut bits, 11 + k, chased > c);
            }
            // Others moving away from i: −cos(v_k, p_i − p_k), averaged over the near ones.
            let flee = if near == 0 {
                f64::NEG_INFINITY
            } else {
                flee_sum / near as f64
            };
            for (k, &c) in FLEE_ABOVE.iter().enumerate() {
                set(&mut bits, 14 + k, flee > c);
            }
            let closest = nearest[i].map_or(f64::INFINITY, |j| distance(i, j));
            set(&mut bits, 16, closest > NONE_WITHIN_MM);
            for (k, &d) in NEAREST_WITHIN_MM.iter().enumerate() {
                set(&mut bits, 17 + k, closest <= d);
            }
            out.unary[i] = bits;
            out.stay[i] = StayBits::from(within_bits(closest));
        }
        let slow_new: [bool; MAX_AGENTS] = std::array::from_fn(|i| speed[i] < NEW_SLOW_MM_S);
        for j in 0..n {
            let row = &mut out.pair[j * MAX_AGENTS..(j + 1) * MAX_AGENTS];
            row.fill(0);
            if !present[j] {
                continue;
            }
            for i in (0..n).filter(|&i| i != j && present[i]) {
                // "switch", then the distance thresholds; then who is whose nearest and
                // whether the new holder is slow. Branch-free: this runs N² times a frame.
                let bits = 1
                    | within_bits(distance(j, i)) << 1
                    | PairBits::from(nearest[j] == Some(i)) << 6
                    | PairBits::from(nearest[i] == Some(j)) << 7
                    | PairBits::from(slow_new[i]) << 8;
                row[i] = bits;
            }
        }
        // Rows beyond the frame's slots are left as they were: nothing reads them.
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use seeker_frames::{Header, TRACK_UNTRACKED, TRACK_UPDATED};

    fn frame(t: f64, agents: &[(f32, f32, f32, f32)]) -> TrackFrame {
        let mut f = TrackFrame::zeroed();
        f.header = Header::new(0, 0, 0);
        f.t_frame = t;
        f.num_agents = agents.len() as u32;
        for (slot, &(x, y, vx, vy)) in f.agents.iter_mut().zip(agents) {
            slot.x = x;
            slot.y = y;
            slot.vx = vx;
            slot.vy = vy;
            slot.status = TRACK_UPDATED;
        }
        f
    }

    #[test]
    fn the_distance_bits_are_the_thresholds_one_by_one() {
        let mut ds: Vec<f64> = vec![0.0, -1.0, 1e9, f64::INFINITY, f64::NAN];
        for &w in &PAIR_WITHIN_MM {
            ds.extend([w, w - 1e-9, w + 1e-9, w.next_up(), w.next_down()]);
        }
        for d in ds {
            let mut want = 0u32;
            for (k, &within) in PAIR_WITHIN_MM.iter().enumerate() {
                set(&mut want, k, d <= within);
            }
            assert_eq!(within_bits(d), want, "{d}");
        }
    }

    #[test]
    fn the_names_cover_the_bits() {
        assert!(UNARY_NAMES.len() <= UnaryBits::BITS as usize);
        assert!(PAIR_NAMES.len() <= PairBits::BITS as usize);
        assert!(STAY_NAMES.len() <= StayBits::BITS as usize);
    }

    #[test]
    fn a_chaser_and_its_prey_see_each_other() {
        // Agent 0 runs at agent 1, 200 mm away; agent 2 stands far off.
        let f = frame(
            0.0,
            &[
                (0.0, 0.0, 1000.0, 0.0),
                (200.0, 0.0, 0.0, 0.0),
                (3000.0, 0.0, 0.0, 0.0),
            ],
        );
        let g = AgentExtractor::new().process(&f);
        let bit = |i: usize, name: &str| {
            let k = UNARY_NAMES.iter().position(|n| *n == name).unwrap();
            g.unary[i].unwrap() >> k & 1 == 1
        };
        assert!(bit(0, "chases_nearest>0.95") && !bit(1, "chases_nearest>0"));
        assert!(bit(1, "chased>0.95") && !bit(0, "chased>0"));
        assert!(bit(1, "speed<50") && !bit(0, "speed<800"));
        assert!(bit(2, "none_within_1m") && bit(0, "nearest<=240"));
        let pair = |j: usize, i: usize, name: &str| {
            let k = PAIR_NAMES.iter().position(|n| *n == name).unwrap();
            g.pair[j * 3 + i] >> k & 1 == 1
        };
        assert!(pair(0, 1, "dist<=240") && pair(0, 1, "new_is_nearest_of_old"));
        assert!(pair(0, 1, "new_speed<200") && !pair(1, 0, "new_speed<200"));
        assert!(!pair(0, 2, "dist<=1000") && pair(0, 2, "switch"));
        assert_eq!(g.pair[0], 0, "no transition bits on the diagonal");
        assert_eq!(g.stay[0] & 1, 1, "the holder is within a tag of another");
    }

    #[test]
    fn masks_written_over_a_wider_frame_describe_only_the_new_one() {
        let wide = frame(
            0.0,
            &[
                (0.0, 0.0, 900.0, 0.0),
                (150.0, 0.0, 0.0, 0.0),
                (600.0, 0.0, 0.0, 0.0),
                (900.0, 900.0, 0.0, 0.0),
            ],
        );
        let narrow = frame(1.0 / 60.0, &[(0.0, 0.0, 0.0, 0.0), (3000.0, 0.0, 0.0, 0.0)]);
        let mut reused = AgentMasks::zeroed();
        let mut x = AgentExtractor::new();
        x.process_into(&wide, &mut reused);
        x.process_into(&narrow, &mut reused);
        let mut y = AgentExtractor::new();
        y.process(&wide);
        let fresh = y.process(&narrow);
        assert_eq!(AgentFeatures::from_masks(&reused), fresh);
        assert_eq!(reused.present, 0b11);
        assert_eq!(functions(2), 2 * 27 + 2 * 9);
    }

    #[test]
    fn stillness_is_counted_in_seconds_whatever_the_rate() {
        for hz in [30.0, 60.0, 120.0] {
            let mut x = AgentExtractor::new();
            let mut last = None;
            for k in 0..=(1.2 * hz) as usize {
                last = Some(x.process(&frame(
                    k as f64 / hz,
                    &[(0.0, 0.0, 0.0, 0.0), (900.0, 0.0, 0.0, 0.0)],
                )));
            }
            let bits = last.unwrap().unary[0].unwrap();
            assert_eq!(bits >> 5 & 1, 1, "{hz} Hz: still ≥ 1 s");
            assert_eq!(bits >> 6 & 1, 0, "{hz} Hz: not still ≥ 2.5 s");
        }
    }

    #[test]
    fn relabelling_the_slots_relabels_the_features() {
        let agents = [
            (0.0, 0.0, 800.0, 100.0),
            (350.0, 40.0, -100.0, 600.0),
            (-900.0, 700.0, 0.0, 0.0),
            (1200.0, -300.0, 300.0, -900.0),
        ];
        let order = [2, 0, 3, 1];
        let permuted: Vec<_> = order.iter().map(|&k| agents[k]).collect();
        let (mut a, mut b) = (AgentExtractor::new(), AgentExtractor::new());
        for step in 0..30 {
            let t = step as f64 / 60.0;
            let (g, h) = (
                a.process(&frame(t, &agents)),
                b.process(&frame(t, &permuted)),
            );
            for (new, &old) in order.iter().enumerate() {
                assert_eq!(h.unary[new], g.unary[old]);
                assert_eq!(h.stay[new], g.stay[old]);
                for (new_j, &old_j) in order.iter().enumerate() {
                    assert_eq!(h.pair[new_j * 4 + new], g.pair[old_j * 4 + old]);
                }
            }
        }
    }

    #[test]
    fn an_absent_agent_has_no_features_and_is_nobodys_neighbour() {
        let mut f = frame(
            0.0,
            &[
                (0.0, 0.0, 0.0, 0.0),
                (100.0, 0.0, 0.0, 0.0),
                (2000.0, 0.0, 0.0, 0.0),
            ],
        );
        f.agents[1].status = TRACK_UNTRACKED;
        let g = AgentExtractor::new().process(&f);
        assert!(!g.present(1));
        assert_eq!(
            // 1 → 0, 0 → 1, 1 → 2, 2 → 1.
            g.pair[3] | g.pair[1] | g.pair[5] | g.pair[7],
            0
        );
        let nearest_240 = 17;
        assert_eq!(
            g.unary[0].unwrap() >> nearest_240 & 1,
            0,
            "the absent neighbour is not counted"
        );
    }
}
