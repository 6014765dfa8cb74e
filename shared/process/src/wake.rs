//! How a process waits for its next frame, and how a source waits for its next deadline.
//!
//! At 60 Hz a blocking wait is a cold wake-up of a sleeping process: tens of µs per hop, more
//! than the stages' own work. The source publishes on absolute deadlines, so a subscriber can
//! know when its next frame is due. [`Wake::Predictive`] learns that phase from the frames' own
//! stamps ([`ArrivalPredictor`]), sleeps on an absolute timer until `lead` before the frame is
//! due, then spins until it comes or a budget runs out, and only then blocks. Nothing is ever
//! taken except through the caller's own receive: a wrong prediction costs latency, never a
//! frame.
//!
//! The same [`Waiter`] serves the processes' iceoryx2 subscribers and the in-process twin's
//! channels; [`Pacer`] is the source's side of it.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::realtime::{self, RealtimeStatus};

/// How a process waits for its next frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Wake {
    /// Predictive where the process got SCHED_FIFO, block where it did not (under the normal
    /// scheduler a timer wakes too late for a short lead to cover).
    Auto,
    /// Sleep until the upstream rings the doorbell.
    Block,
    /// Sleep until `lead` before the next frame is due, then spin.
    Predictive,
    /// Never sleep (benchmarks only: a core per process).
    Spin,
}

impl Wake {
    pub fn name(self) -> &'static str {
        match self {
            Wake::Auto => "auto",
            Wake::Block => "block",
            Wake::Predictive => "predictive",
            Wake::Spin => "spin",
        }
    }
}

impl std::fmt::Display for Wake {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The latency settings every process takes (the supervisor passes them per service).
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct WakeArgs {
    /// How to wait for the next frame.
    #[arg(long, env = "SEEKER_WAKE", value_enum, default_value = "block")]
    pub wake: Wake,
    /// Predictive: wake this many µs before the next frame is due. It must cover the timer's
    /// lateness (tens of µs under SCHED_FIFO, more under load).
    #[arg(long, default_value_t = DEFAULT_LEAD_US, value_parser = clap::value_parser!(u64).range(0..=MAX_LEAD_US))]
    pub wake_lead_us: u64,
    /// Predictive: spin at most this many µs for a frame before blocking instead.
    #[arg(long, default_value_t = DEFAULT_SPIN_BUDGET_US, value_parser = clap::value_parser!(u64).range(1..=MAX_LEAD_US))]
    pub spin_budget_us: u64,
    /// Run under SCHED_FIFO at this priority (1–99) and lock memory; refused, the process runs
    /// on under the normal scheduler and says why.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=99))]
    pub realtime_priority: Option<u8>,
    /// Predictive: leave out the rehearsal of the previous frame in the wait's window (the
    /// stage's code and data then meet the frame as the sleep left them): to measure what
    /// the rehearsal buys.
    #[arg(long)]
    pub no_rehearsal: bool,
}

pub const DEFAULT_LEAD_US: u64 = 300;
pub const DEFAULT_SPIN_BUDGET_US: u64 = 1_000;
/// Leads and budgets beyond a frame period at 60 Hz make no sense.
pub const MAX_LEAD_US: u64 = 16_000;

impl Default for WakeArgs {
    fn default() -> Self {
        Self {
            wake: Wake::Block,
            wake_lead_us: DEFAULT_LEAD_US,
            spin_budget_us: DEFAULT_SPIN_BUDGET_US,
            realtime_priority: None,
            no_rehearsal: false,
        }
    }
}

/// What a process runs with once it has asked for it: the wake strategy in effect (never
/// `Auto`) and what the scheduler granted.
#[derive(Debug, Clone)]
pub struct WakeInEffect {
    pub wake: Wake,
    pub lead_ns: u64,
    pub spin_budget_ns: u64,
    pub realtime: RealtimeStatus,
    /// Whether a stage rehearses the previous frame in its predictive wait's window.
    pub rehearse: bool,
}

impl WakeArgs {
    /// Asks for the real-time priority (if any), then settles the wake strategy: `auto` becomes
    /// predictive only where SCHED_FIFO was granted. Predictive waits sleep with 1 ns timer
    /// slack (the default 50 µs would eat the lead under the normal scheduler).
    pub fn enter(&self, process: &str) -> WakeInEffect {
        let realtime = match self.realtime_priority {
            Some(priority) => realtime::enter(priority),
            None => RealtimeStatus::Off,
        };
        if let RealtimeStatus::Refused { reason, .. } = &realtime {
            tracing::warn!("{process}: real-time scheduling refused ({reason}); running on");
        }
        let wake = match self.wake {
            Wake::Auto if realtime.is_fifo() => Wake::Predictive,
            Wake::Auto => Wake::Block,
            w => w,
        };
        if wake != Wake::Block {
            realtime::set_timer_slack_ns(1);
        }
        WakeInEffect {
            wake,
            lead_ns: self.wake_lead_us * 1_000,
            spin_budget_ns: self.spin_budget_us * 1_000,
            realtime,
            rehearse: !self.no_rehearsal,
        }
    }
}

/// Sleeps until CLOCK_MONOTONIC reads `deadline_ns` (an absolute timer: no drift, and a late
/// start does not push the wake-up later). Returns early when `stop` says so after a signal.
pub fn sleep_until_ns(deadline_ns: u64, stop: &impl Fn() -> bool) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR || stop() {
            return;
        }
    }
}

/// What a process's waiting cost and how well its predictions did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WakeStats {
    /// Frames taken.
    pub frames: u64,
    /// Time spent spinning, ns (the CPU predictive and spin waits burn).
    pub spin_ns: u64,
    /// Spin windows opened for an expected frame.
    pub windows: u64,
    /// Frames that came while the process spun for them: the prediction worked.
    pub caught: u64,
    /// Frames already there when the process woke: it woke too late (the lead was too short).
    pub late: u64,
    /// Windows whose budget ran out before the frame came: the process blocked instead.
    pub fallbacks: u64,
    /// Times the predictor lost the phase and learned it again (a gap, a restart, a new rate).
    pub relocks: u64,
}

impl WakeStats {
    pub fn add(&mut self, other: &WakeStats) {
        self.frames += other.frames;
        self.spin_ns += other.spin_ns;
        self.windows += other.windows;
        self.caught += other.caught;
        self.late += other.late;
        self.fallbacks += other.fallbacks;
        self.relocks += other.relocks;
    }

    /// Spin time per frame taken, µs.
    pub fn spin_us_per_frame(&self) -> f64 {
        if self.frames == 0 {
            0.0
        } else {
            self.spin_ns as f64 / self.frames as f64 / 1e3
        }
    }
}

/// Frames before a lock: enough to see that the arrivals keep a period.
const LOCK_FRAMES: u64 = 8;
/// The phase is the earliest arrival among this many recent frames.
const WINDOW: usize = 16;
/// Consecutive frames off the predicted phase before it is learned again.
const MISSES_TO_RELOCK: u32 = 3;
/// An arrival within this of the prediction keeps the lock (the source's own timer jitter
/// under load is up to a few ms).
fn tolerance_ns(period_ns: f64) -> f64 {
    (period_ns / 8.0).max(200_000.0)
}

/// Learns when frames arrive from their sequence numbers and the time their upstream published
/// them: frame `seq` is due at `phase + seq · period`. The period comes from the first frame of
/// the lock to the latest (its error shrinks as the lock ages); the phase is the earliest
/// arrival of the recent window, so a late frame does not make the next wake-up late. A frame
/// off the prediction by more than the tolerance is ignored; three in a row, or a sequence
/// number or clock that goes back, and the predictor learns the phase again.
#[derive(Debug, Clone, Default)]
pub struct ArrivalPredictor {
    /// (seq, ns) of the lock's first frame.
    anchor: Option<(u64, u64)>,
    recent: VecDeque<(u64, u64)>,
    period_ns: Option<f64>,
    misses: u32,
    relocks: u64,
}

impl ArrivalPredictor {
    pub fn observe(&mut self, seq: u64, published_ns: u64) {
        let Some(&(last_seq, last_ns)) = self.recent.back() else {
            self.start(seq, published_ns);
            return;
        };
        if seq <= last_seq || published_ns < last_ns {
            self.relearn(seq, published_ns);
            return;
        }
        if let Some(period) = self.period_ns {
            let residual = published_ns as f64 - self.due(seq, period) as f64;
            if residual.abs() > tolerance_ns(period) {
                self.misses += 1;
                if self.misses >= MISSES_TO_RELOCK {
                    self.relearn(seq, published_ns);
                }
                return;
            }
            self.misses = 0;
        }
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back((seq, published_ns));
        let (anchor_seq, anchor_ns) = self.anchor.expect("set with the first frame");
        let span = seq - anchor_seq;
        if span < LOCK_FRAMES {
            return;
        }
        let period = (published_ns - anchor_ns) as f64 / span as f64;
        if self.period_ns.is_none() {
            // Lock only on arrivals that keep the period: an irregular source (a real log
            // replayed at its capture times) never locks and its subscriber blocks.
            let anchor = self.anchor.expect("set");
            let regular = period > 0.0
                && self.recent.iter().all(|&(s, t)| {
                    let expected = anchor.1 as f64 + (s - anchor.0) as f64 * period;
                    (t as f64 - expected).abs() <= tolerance_ns(period)
                });
            if !regular {
                self.start(seq, published_ns);
                return;
            }
        }
        self.period_ns = Some(period);
    }

    /// When frame `seq` should arrive, ns on CLOCK_MONOTONIC, once the phase is known.
    pub fn due_at(&self, seq: u64) -> Option<u64> {
        self.period_ns.map(|p| self.due(seq, p))
    }

    /// The next frame after the last one seen, and when it is due.
    pub fn next(&self) -> Option<(u64, u64)> {
        let &(last, _) = self.recent.back()?;
        Some((last + 1, self.due_at(last + 1)?))
    }

    pub fn period_ns(&self) -> Option<f64> {
        self.period_ns
    }

    pub fn relocks(&self) -> u64 {
        self.relocks
    }

    fn due(&self, seq: u64, period: f64) -> u64 {
        let (anchor_seq, _) = self.anchor.expect("locked");
        let phase = self
            .recent
            .iter()
            .map(|&(s, t)| t as f64 - (s - anchor_seq) as f64 * period)
            .fold(f64::INFINITY, f64::min);
        (phase + (seq as f64 - anchor_seq as f64) * period).max(0.0) as u64
    }

    fn start(&mut self, seq: u64, ns: u64) {
        self.anchor = Some((seq, ns));
        self.recent.clear();
        self.recent.push_back((seq, ns));
        self.period_ns = None;
        self.misses = 0;
    }

    fn relearn(&mut self, seq: u64, ns: u64) {
        if self.period_ns.is_some() {
            self.relocks += 1;
        }
        self.start(seq, ns);
    }
}

/// The waiting half of a subscriber: asked before it blocks, it sleeps and spins for the frame
/// it expects. One per subscriber.
#[derive(Debug)]
pub struct Waiter {
    wake: Wake,
    lead_ns: u64,
    spin_budget_ns: u64,
    predictor: ArrivalPredictor,
    /// The frame a window was last opened for: a frame is spun for once, then blocked for.
    spun_for: Option<u64>,
    /// How long `prepare` (the rehearsal) takes: a decaying maximum of its durations. The
    /// window opens this much before the lead, so the rehearsal is over when the frame is due
    /// instead of keeping a frame that came during it waiting.
    prepare_ns: u64,
    stats: WakeStats,
}

/// The most the window opens early for the rehearsal: a preempted rehearsal's duration says
/// nothing about the next one.
const MAX_PREPARE_NS: u64 = 2_000_000;

/// When a window for a frame due at `due_ns` opens (the rehearsal's usual duration before the
/// lead) and when its spin starts (the lead before the frame).
fn window(due_ns: u64, lead_ns: u64, prepare_ns: u64) -> (u64, u64) {
    let spin_from = due_ns.saturating_sub(lead_ns);
    (spin_from.saturating_sub(prepare_ns), spin_from)
}

/// The rehearsal's estimate after one that took `took_ns`: up at once, down by 1/32 a frame.
fn decayed_max(estimate_ns: u64, took_ns: u64) -> u64 {
    took_ns
        .max(estimate_ns - estimate_ns / 32)
        .min(MAX_PREPARE_NS)
}

/// How long a spin wait runs before it lets its caller look at signals and patience.
const SPIN_SLICE_NS: u64 = 100_000_000;

impl Waiter {
    /// `wake` is the strategy in effect ([`WakeInEffect::wake`]); `Auto` blocks.
    pub fn new(latency: &WakeInEffect) -> Self {
        Self {
            wake: match latency.wake {
                Wake::Auto => Wake::Block,
                w => w,
            },
            lead_ns: latency.lead_ns,
            spin_budget_ns: latency.spin_budget_ns,
            predictor: ArrivalPredictor::default(),
            spun_for: None,
            prepare_ns: 0,
            stats: WakeStats::default(),
        }
    }

    pub fn wake(&self) -> Wake {
        self.wake
    }

    /// Every frame taken: its sequence number and when its upstream published it.
    pub fn observe(&mut self, seq: u64, published_ns: u64) {
        self.stats.frames += 1;
        if self.wake == Wake::Predictive {
            self.predictor.observe(seq, published_ns);
        }
    }

    /// Called before blocking. Predictive: sleeps until `lead` plus `prepare`'s usual duration
    /// before the next frame is due, calls `prepare` (work the frame will need, done while it
    /// is not there yet), then spins on `ready` until it holds or the budget (counted from the
    /// lead) runs out. Spin: spins on `ready` for up to
    /// 100 ms. True when a frame is ready to be taken; false means block (or, for spin, look
    /// at signals and spin again).
    pub fn anticipate(
        &mut self,
        prepare: impl FnOnce(),
        mut ready: impl FnMut() -> bool,
        stop: impl Fn() -> bool,
    ) -> bool {
        let now = seeker_frames::monotonic_ns;
        match self.wake {
            Wake::Block | Wake::Auto => false,
            Wake::Spin => {
                let start = now();
                let mut got = false;
                while !got && !stop() && now() - start < SPIN_SLICE_NS {
                    got = ready();
                    std::hint::spin_loop();
                }
                self.stats.spin_ns += now() - start;
                got
            }
            Wake::Predictive => {
                let Some((seq, due)) = self.predictor.next() else {
                    return false;
                };
                if self.spun_for == Some(seq) {
                    return false;
                }
                self.spun_for = Some(seq);
                self.stats.windows += 1;
                let (opens, spin_from) = window(due, self.lead_ns, self.prepare_ns);
                sleep_until_ns(opens, &stop);
                let began = now();
                prepare();
                let start = now();
                self.prepare_ns = decayed_max(self.prepare_ns, start - began);
                if ready() {
                    self.stats.late += 1;
                    return true;
                }
                // Spinning on from the rehearsal, not sleeping again, keeps what it warmed; the
                // budget counts from the lead, as without a rehearsal.
                let give_up = start.max(spin_from) + self.spin_budget_ns;
                loop {
                    std::hint::spin_loop();
                    if ready() {
                        self.stats.caught += 1;
                        break;
                    }
                    let t = now();
                    if t > give_up || stop() {
                        self.stats.fallbacks += 1;
                        self.stats.spin_ns += t - start;
                        return false;
                    }
                }
                self.stats.spin_ns += now() - start;
                true
            }
        }
    }

    pub fn stats(&self) -> WakeStats {
        WakeStats {
            relocks: self.predictor.relocks(),
            ..self.stats
        }
    }

    pub fn predictor(&self) -> &ArrivalPredictor {
        &self.predictor
    }

    /// How long the window opens early for the rehearsal, ns.
    pub fn prepare_ns(&self) -> u64 {
        self.prepare_ns
    }
}

/// A source's wait for its next deadline. Block and predictive both sleep on the absolute
/// timer (predictive with 1 ns slack): a source that spun to its deadline would hold one of the
/// two CPUs the stages spin on while they wait for its frame, and push the third stage off the
/// machine until it published. Its timer's lateness is the stages' to cover (their lead), and it
/// never counts in the latency, which starts when the frame is made. Spin spins the whole way.
#[derive(Debug)]
pub struct Pacer {
    wake: Wake,
    stats: WakeStats,
}

impl Pacer {
    pub fn new(latency: &WakeInEffect) -> Self {
        Self {
            wake: latency.wake,
            stats: WakeStats::default(),
        }
    }

    pub fn wait_until(&mut self, deadline_ns: u64, stop: impl Fn() -> bool) {
        let now = seeker_frames::monotonic_ns;
        self.stats.frames += 1;
        if self.wake != Wake::Spin {
            sleep_until_ns(deadline_ns, &stop);
            return;
        }
        let start = now();
        self.stats.windows += 1;
        while now() < deadline_ns && !stop() {
            std::hint::spin_loop();
        }
        self.stats.spin_ns += now().saturating_sub(start);
    }

    pub fn stats(&self) -> WakeStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 16_666_667;

    /// A source on absolute deadlines, each publish late by a jitter in [0, 80 µs).
    fn jitter(k: u64) -> u64 {
        (k.wrapping_mul(2_654_435_761) % 80) * 1_000
    }

    #[test]
    fn locks_on_a_periodic_source_and_predicts_its_earliest_arrival() {
        let mut p = ArrivalPredictor::default();
        let epoch = 5_000_000_000;
        for k in 0..7 {
            p.observe(k, epoch + k * P + jitter(k));
            assert_eq!(p.next(), None, "no lock before {LOCK_FRAMES} periods");
        }
        for k in 7..600 {
            p.observe(k, epoch + k * P + jitter(k));
        }
        let period = p.period_ns().expect("locked");
        assert!((period - P as f64).abs() < 200.0, "period {period}");
        let (seq, due) = p.next().unwrap();
        assert_eq!(seq, 600);
        // The phase is the earliest of the recent arrivals, never their average.
        let earliest = (600 - WINDOW as u64..600).map(jitter).min().unwrap();
        let expected = epoch + 600 * P + earliest;
        let err = due as i64 - expected as i64;
        assert!(
            err.abs() < 2_000,
            "due {err} ns off the earliest recent arrival"
        );
        assert_eq!(p.relocks(), 0);
    }

    #[test]
    fn a_gap_keeps_the_phase_but_a_new_rate_or_restart_relearns_it() {
        let mut p = ArrivalPredictor::default();
        let epoch = 1_000_000_000;
        for k in 0..100 {
            p.observe(k, epoch + k * P);
        }
        // Frames 100..130 lost (a restart on the same clock): still locked, still on phase.
        p.observe(130, epoch + 130 * P);
        assert_eq!(p.due_at(131), Some(epoch + 131 * P));
        // The rate halves: three frames off the phase and it learns the new one.
        let q = 2 * P;
        let base = epoch + 130 * P;
        for k in 1..=3 {
            p.observe(130 + k, base + k * q);
        }
        assert_eq!(p.relocks(), 1);
        assert_eq!(p.next(), None, "learning again");
        for k in 4..=20 {
            p.observe(130 + k, base + k * q);
        }
        let period = p.period_ns().unwrap();
        assert!((period - q as f64).abs() < 1.0, "{period}");
        // A restarted source numbering from 0 again.
        p.observe(0, base + 30 * q);
        assert_eq!(p.relocks(), 2);
    }

    #[test]
    fn a_single_late_frame_neither_breaks_the_lock_nor_moves_the_phase() {
        let mut p = ArrivalPredictor::default();
        for k in 0..50 {
            p.observe(k, k * P);
        }
        p.observe(50, 50 * P + 5_000_000); // a stalled source's frame, 5 ms late
        p.observe(51, 51 * P);
        assert_eq!(p.due_at(52), Some(52 * P));
        assert_eq!(p.relocks(), 0);
    }

    #[test]
    fn an_irregular_source_never_locks() {
        let mut p = ArrivalPredictor::default();
        let mut t = 0;
        for k in 0..500u64 {
            // Camera frames of a real log: 8 to 24 ms apart, no period.
            t += 8_000_000 + (k.wrapping_mul(40_503) % 16) * 1_000_000;
            p.observe(k, t);
            assert_eq!(p.next(), None, "frame {k}");
        }
    }

    fn latency(wake: Wake) -> WakeInEffect {
        WakeInEffect {
            wake,
            lead_ns: 300_000,
            spin_budget_ns: 1_000_000,
            realtime: RealtimeStatus::Off,
            rehearse: true,
        }
    }

    /// The waiter against a real clock: a frame due 2 ms ahead is caught by spinning, and one
    /// that never comes costs one budget and is then left to the blocking wait. (The frame
    /// "arrives" on the waiter's third look, not at a time, and the catching waiter's budget is
    /// a minute: a thread preempted on a loaded machine would otherwise find the frame already
    /// there, or its budget spent.)
    #[test]
    fn the_waiter_spins_for_a_due_frame_and_gives_up_on_a_missing_one() {
        let patient = WakeInEffect {
            spin_budget_ns: 60_000_000_000,
            ..latency(Wake::Predictive)
        };
        let mut w = Waiter::new(&patient);
        let now = seeker_frames::monotonic_ns();
        let period = 2_000_000;
        let epoch = now - 20 * period;
        for k in 0..=20 {
            w.observe(k, epoch + k * period);
        }
        let due = w.predictor().due_at(21).unwrap();
        let looks = std::cell::Cell::new(0);
        let arrived = || {
            looks.set(looks.get() + 1);
            looks.get() >= 3
        };
        assert!(w.anticipate(|| {}, arrived, || false));
        // It slept until the lead before the frame was due, never less.
        let woke = seeker_frames::monotonic_ns();
        let lead = patient.lead_ns;
        assert!(woke >= due - lead, "woke {} ns early", due - lead - woke);
        let s = w.stats();
        assert_eq!((s.windows, s.caught, s.fallbacks), (1, 1, 0));
        assert!(s.spin_ns > 0, "{s:?}");
        // Frame 21 was not taken (observe not called): the window for it is not opened twice.
        assert!(!w.anticipate(|| {}, || false, || false));

        // Frame 22 never comes: one budget spun, then the blocking wait.
        let mut w = Waiter::new(&latency(Wake::Predictive));
        for k in 0..=21 {
            w.observe(k, epoch + k * period);
        }
        let before = seeker_frames::monotonic_ns();
        assert!(!w.anticipate(|| {}, || false, || false));
        let s = w.stats();
        assert_eq!((s.windows, s.caught, s.fallbacks), (1, 0, 1));
        let spent = seeker_frames::monotonic_ns() - before;
        assert!(spent >= 1_000_000, "spun the budget: {spent} ns");
    }

    /// A rehearsal longer than the lead: the first window learns its duration, and the next
    /// one opens that much earlier, so the rehearsal is planned to end by the lead, and does
    /// not start before its time. (A loaded machine may wake the sleeper late, so
    /// the real clock is held only to "not early"; the plan itself is exact.)
    #[test]
    fn a_long_rehearsal_opens_the_window_earlier_by_its_duration() {
        let patient = WakeInEffect {
            spin_budget_ns: 60_000_000_000,
            ..latency(Wake::Predictive)
        };
        let clock = seeker_frames::monotonic_ns;
        let rehearsal_ns = 1_500_000;
        let mut w = Waiter::new(&patient);
        let period = 50_000_000;
        let epoch = clock() - 20 * period;
        for k in 0..=20 {
            w.observe(k, epoch + k * period);
        }
        let began = std::cell::Cell::new(0);
        let first_look = std::cell::Cell::new(0);
        let open_window = |w: &mut Waiter| {
            first_look.set(0);
            let rehearse = || {
                began.set(clock());
                while clock() - began.get() < rehearsal_ns {
                    std::hint::spin_loop();
                }
            };
            let arrived = || {
                if first_look.get() == 0 {
                    first_look.set(clock());
                }
                true
            };
            assert!(w.anticipate(rehearse, arrived, || false));
        };
        open_window(&mut w);
        assert!(w.prepare_ns() >= rehearsal_ns, "{} ns", w.prepare_ns());
        let due = w.predictor().due_at(21).unwrap();
        w.observe(21, due);
        let due = w.predictor().due_at(22).unwrap();
        open_window(&mut w);
        let lead = patient.lead_ns;
        let (opens, spin_from) = window(due, lead, rehearsal_ns);
        assert_eq!((opens, spin_from), (due - lead - rehearsal_ns, due - lead));
        assert!(
            began.get() >= due - lead - w.prepare_ns().max(rehearsal_ns),
            "the window opened before its time"
        );
        assert!(
            first_look.get() >= began.get() + rehearsal_ns,
            "looked for the frame during the rehearsal"
        );
        // A rehearsal estimate past the lead's start opens the window at once.
        assert_eq!(window(1_000, 300, 5_000), (0, 700));
        // The estimate decays by 1/32 a frame, rises at once, and stays below its bound.
        assert_eq!(decayed_max(32_000, 1_000), 31_000);
        assert_eq!(decayed_max(32_000, 40_000), 40_000);
        assert_eq!(decayed_max(0, u64::MAX), MAX_PREPARE_NS);
    }

    #[test]
    fn block_never_spins_and_a_late_wake_is_counted() {
        let mut w = Waiter::new(&latency(Wake::Block));
        for k in 0..20 {
            w.observe(k, k * 1_000);
        }
        assert!(!w.anticipate(|| {}, || true, || false));
        assert_eq!(w.stats().spin_ns, 0);
        // Predictive, with the frame already there when it wakes.
        let mut w = Waiter::new(&latency(Wake::Predictive));
        let now = seeker_frames::monotonic_ns();
        for k in 0..=20 {
            w.observe(k, now - (20 - k) * 1_000_000);
        }
        assert!(w.anticipate(|| {}, || true, || false));
        assert_eq!(w.stats().late, 1);
    }

    #[test]
    fn the_pacer_never_sends_before_the_deadline_and_spins_only_when_told() {
        for wake in [Wake::Block, Wake::Predictive, Wake::Spin] {
            let mut p = Pacer::new(&latency(wake));
            for _ in 0..10 {
                let deadline = seeker_frames::monotonic_ns() + 2_000_000;
                p.wait_until(deadline, || false);
                let t = seeker_frames::monotonic_ns();
                assert!(t >= deadline, "{wake}: woke {} ns early", deadline - t);
            }
            assert_eq!(p.stats().frames, 10);
            assert_eq!(p.stats().spin_ns > 0, wake == Wake::Spin, "{wake}");
        }
    }
}
