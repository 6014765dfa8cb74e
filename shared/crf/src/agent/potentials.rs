//! A frame's potentials from the tied weights: sums over feature bits, and their exponentials as
//! tables.

use super::*;

#[inline]
pub(super) fn sum_bits(bits: u64, w: &[f64]) -> f64 {
    let mut s = 0.0;
    let mut b = bits;
    while b != 0 {
        let k = b.trailing_zeros() as usize;
        s += w[k];
        b &= b - 1;
    }
    s
}

/// Adds `v` to `grad[k]` for every bit k of `bits`.
pub(super) fn add_bits(bits: u64, v: f64, grad: &mut [f64]) {
    let mut b = bits;
    while b != 0 {
        let k = b.trailing_zeros() as usize;
        grad[k] += v;
        b &= b - 1;
    }
}

/// A model's weights by family, in the order a model file lays them out: unary, pair, stay,
/// then (a generated space's only) enter and leave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockWeights<'a> {
    pub unary: &'a [f64],
    pub pair: &'a [f64],
    pub stay: &'a [f64],
    pub enter: &'a [f64],
    pub leave: &'a [f64],
}

impl<'a> BlockWeights<'a> {
    /// A hand-written catalog's 22 unary, 9 switch and 5 staying weights.
    pub fn catalog(w: &'a [f64]) -> Self {
        Self::of_sizes(w, [UNARY, PAIR, STAY, 0, 0])
    }

    /// `w` cut into families of these sizes (unary, pair, stay, enter, leave).
    pub fn of_sizes(w: &'a [f64], sizes: [usize; 5]) -> Self {
        let mut rest = w;
        let mut take = |n: usize| {
            let (head, tail) = rest.split_at(n);
            rest = tail;
            head
        };
        Self {
            unary: take(sizes[0]),
            pair: take(sizes[1]),
            stay: take(sizes[2]),
            enter: take(sizes[3]),
            leave: take(sizes[4]),
        }
    }
}

/// One frame's potentials over `labels` slots (≥ the frame's agents; the rest are absent):
/// `unary[i]`, `pair[j·labels + i]`. A frame with no agent present says nothing: its unary
/// potentials are all 0.
pub fn frame_potentials(
    w: BlockWeights<'_>,
    f: &impl AgentView,
    labels: usize,
    unary: &mut [f64],
    pair: &mut [f64],
) {
    frame_unary(w, f, labels, unary);
    frame_pairs(w, f, labels, pair);
}

/// One frame's pair potentials over `labels` slots, `pair[j·labels + i]` (what
/// [`frame_potentials`] writes into `pair`): a change j → i scores what j says alone (leave),
/// what i says alone (enter) and what the two say together (pair); staying scores stay.
pub fn frame_pairs(w: BlockWeights<'_>, f: &impl AgentView, labels: usize, pair: &mut [f64]) {
    let n = f.agents().min(labels);
    let mut enter = [0.0; chain::MAX_LABELS];
    if !w.enter.is_empty() {
        for (i, e) in enter[..n].iter_mut().enumerate() {
            *e = sum_bits(f.enter(i), w.enter);
        }
    }
    fill_pairs(
        f,
        labels,
        pair,
        0.0,
        |j| sum_bits(f.stay(j), w.stay),
        |j| {
            if w.leave.is_empty() {
                0.0
            } else {
                sum_bits(f.leave(j), w.leave)
            }
        },
        |leave, j, row| {
            for ((p, &bits), e) in row.iter_mut().zip(f.pair_row(j)).zip(&enter) {
                *p = leave + e + sum_bits(u64::from(bits), w.pair);
            }
        },
    );
}

/// Fills `out[j·labels + i]` over a frame's slots: `switch(row(j), j, line)` writes the
/// changes from j into the frame's slots of j's line, `stay(j)` then takes the diagonal, and
/// `none` is written where holder j is absent or beyond the frame (the row is never taken: its
/// belief is 0) and for i beyond the frame.
pub(super) fn fill_pairs(
    f: &impl AgentView,
    labels: usize,
    out: &mut [f64],
    none: f64,
    stay: impl Fn(usize) -> f64,
    row: impl Fn(usize) -> f64,
    switch: impl Fn(f64, usize, &mut [f64]),
) {
    let n = f.agents().min(labels);
    for j in 0..labels {
        let line = &mut out[j * labels..(j + 1) * labels];
        if j >= n || f.unary(j).is_none() {
            line.fill(none);
            continue;
        }
        let r = row(j);
        // The frame's slots, then the diagonal over its switch, then the slots beyond: no
        // branch per pair (the classifier's inner loop at 22 agents).
        let (frame, beyond) = line.split_at_mut(n);
        switch(r, j, frame);
        frame[j] = stay(j);
        beyond.fill(none);
    }
}

/// exp(w · bits) of one family: a table of every pattern where the family has at most
/// [`WHOLE_TABLE_BITS`] bits (one lookup), else one table of 256 products per byte of its bits
/// (a product of a few lookups); no exp is taken per slot or per pair at run time.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct ExpTable {
    whole: Vec<f64>,
    bytes: Vec<[f64; 256]>,
}

/// The most bits a family's exponentials are tabled for whole (8 KB).
pub(super) const WHOLE_TABLE_BITS: usize = 10;

impl ExpTable {
    fn new(w: &[f64]) -> Self {
        if w.len() <= WHOLE_TABLE_BITS {
            return Self {
                whole: (0..1u64 << w.len()).map(|b| sum_bits(b, w).exp()).collect(),
                bytes: Vec::new(),
            };
        }
        let bytes = w
            .chunks(8)
            .map(|chunk| {
                std::array::from_fn(|pattern| {
                    let mut s = 0.0;
                    for (k, v) in chunk.iter().enumerate() {
                        if pattern >> k & 1 == 1 {
                            s += v;
                        }
                    }
                    f64::exp(s)
                })
            })
            .collect();
        Self {
            whole: Vec::new(),
            bytes,
        }
    }

    fn is_empty(&self) -> bool {
        self.bytes.is_empty() && self.whole.len() <= 1
    }

    /// `out[i] = scale · factor[i] · exp(w · bits[i])` along a row, the table's kind chosen
    /// once for the row.
    #[inline]
    fn exp_row(&self, scale: f64, factor: &[f64], bits: &[u32], out: &mut [f64]) {
        let cells = out.iter_mut().zip(factor).zip(bits);
        if self.whole.is_empty() {
            for ((p, e), &b) in cells {
                *p = scale * e * self.exp(u64::from(b));
            }
        } else {
            let whole = &self.whole[..];
            for ((p, e), &b) in cells {
                *p = scale * e * whole[b as usize];
            }
        }
    }

    #[inline]
    fn exp(&self, bits: u64) -> f64 {
        if !self.whole.is_empty() {
            return self.whole[bits as usize];
        }
        let mut e = 1.0;
        let mut b = bits;
        let mut k = 0;
        while b != 0 {
            let byte = (b & 0xff) as usize;
            if byte != 0 {
                e *= self.bytes[k][byte];
            }
            b >>= 8;
            k += 1;
        }
        e
    }
}

/// exp of the transition potentials, by their families' bits: the causal filter's transition
/// matrix at no exp per pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Transitions {
    pair: ExpTable,
    stay: ExpTable,
    enter: ExpTable,
    leave: ExpTable,
    /// The largest |pair potential| any bits can give.
    bound: f64,
}

/// The largest |pair potential| the probability-space filter takes: e^±230 keeps every
/// product it forms far from underflow and overflow, so it is the log-space filter's answer
/// to rounding. A model beyond it (no trained one comes near: they stay within ±60) is
/// filtered in logs.
pub const EXP_SAFE_POTENTIAL: f64 = 230.0;

impl Transitions {
    pub fn new(w: BlockWeights<'_>) -> Self {
        // The most any bits can add up to, either way.
        let reach = |w: &[f64]| {
            let up: f64 = w.iter().filter(|v| **v > 0.0).sum();
            let down: f64 = w.iter().filter(|v| **v < 0.0).sum();
            up.max(-down)
        };
        Self {
            pair: ExpTable::new(w.pair),
            stay: ExpTable::new(w.stay),
            enter: ExpTable::new(w.enter),
            leave: ExpTable::new(w.leave),
            bound: reach(w.stay).max(reach(w.pair) + reach(w.enter) + reach(w.leave)),
        }
    }

    /// Whether every transition potential is within ±[`EXP_SAFE_POTENTIAL`].
    pub fn exp_safe(&self) -> bool {
        self.bound <= EXP_SAFE_POTENTIAL
    }

    /// One frame's exp(pair potentials) over `labels` slots, `out[j·labels + i]`: what
    /// [`frame_potentials`] writes into `pair`, exponentiated.
    pub fn frame(&self, f: &impl AgentView, labels: usize, out: &mut [f64]) {
        let n = f.agents().min(labels);
        let mut enter = [1.0; chain::MAX_LABELS];
        if !self.enter.is_empty() {
            for (i, e) in enter[..n].iter_mut().enumerate() {
                *e = self.enter.exp(f.enter(i));
            }
        }
        fill_pairs(
            f,
            labels,
            out,
            1.0,
            |j| self.stay.exp(f.stay(j)),
            |j| {
                if self.leave.is_empty() {
                    1.0
                } else {
                    self.leave.exp(f.leave(j))
                }
            },
            |leave, j, row| self.pair.exp_row(leave, &enter, f.pair_row(j), row),
        );
    }
}

/// One frame's unary potentials over `labels` slots (what [`frame_potentials`] writes into
/// `unary`).
pub fn frame_unary(w: BlockWeights<'_>, f: &impl AgentView, labels: usize, unary: &mut [f64]) {
    let wu = w.unary;
    let n = f.agents();
    let any = f.any_present();
    for (i, u) in unary[..labels].iter_mut().enumerate() {
        *u = match (i < n).then(|| f.unary(i)).flatten() {
            Some(bits) => sum_bits(bits, wu),
            None if any => f64::NEG_INFINITY,
            None => 0.0,
        };
    }
}
