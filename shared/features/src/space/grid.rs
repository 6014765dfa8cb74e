//! Threshold ladders: a quantity's thresholds, on a grid scaled by the recording, and which of
//! them a value passes.
//!
//! A ladder's features are ordered so that the ones a value fires are always a prefix: for
//! "q ≤ t" the largest threshold first, for "q > t" the smallest first. A frame then stores,
//! per quantity, one small count (how many fire) instead of a bit per threshold, and a weight
//! vector's effect is a prefix sum: the training table stays as small as the frames, and a
//! potential costs one lookup per quantity however many thresholds the ladder has.

use serde::{Deserialize, Serialize};

/// Which side of a threshold fires.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// "q ≤ t": near, slow, recent.
    AtMost,
    /// "q > t": far, fast, aligned, a share above t.
    Above,
}

/// The kind of grid a quantity's thresholds come from: each is scaled by the recording's
/// [`Scale`], none by one sport's constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grid {
    /// From the agent's radius to the field's length, ×√2 a step, mm.
    Distance,
    /// ± the distance grid from the agent's radius to half the field, and 0, mm.
    SignedDistance,
    /// From a 32nd of the fastest agent in the data to it, ×√2, mm/s.
    Speed,
    /// ± the speed grid, and 0, mm/s.
    SignedSpeed,
    /// From a 32nd of the fastest ball in the data to it, ×√2, mm/s.
    BallSpeed,
    /// From two frames to four crossings of the field at top speed, ×2, s.
    Time,
    /// Cosines of an angle: −0.7 … 0.97.
    Cosine,
    /// A share in [0, 1] (a decayed average of an indicator).
    Share,
    /// 0 for the first, 1 for the second, …: ranks 0 to 3.
    Rank,
    /// A small signed count: thresholds at ±0.5 and ±1.5.
    Count,
    /// 0 or 1: one threshold at ½.
    Binary,
}

/// What a recording says of its own sizes: the thresholds' scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scale {
    /// Field extent along x (the attack direction of a ball game), mm.
    pub field_length_mm: f64,
    pub field_width_mm: f64,
    /// An agent's radius, mm.
    pub agent_radius_mm: f64,
    /// Frames per second.
    pub rate_hz: f64,
    /// The fastest agent in the data (its 99.9th percentile of speed), mm/s.
    pub top_speed_mm_s: f64,
    /// The fastest ball in the data (99.9th percentile), mm/s; 0 without a ball.
    pub ball_top_speed_mm_s: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScaleError {
    #[error("the scale's {name} must be finite and above 0, found {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error(
        "the scale's agent radius ({radius} mm) must be below half the field's width ({width} mm)"
    )]
    RadiusTooLarge { radius: f64, width: f64 },
}

/// The field a game is played on, mm: where its goals and lines are. A model's [`Scale`] keeps
/// the field it was trained on (its distance ladders and decay times are tied to its weights);
/// a measurement on another field reads that field's geometry with the model's thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Field {
    pub length_mm: f64,
    pub width_mm: f64,
}

impl Field {
    /// A field of positive, finite sides.
    pub fn new(length_mm: f64, width_mm: f64) -> Result<Self, ScaleError> {
        for (name, value) in [("field length", length_mm), ("field width", width_mm)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ScaleError::NotPositive { name, value });
            }
        }
        Ok(Self {
            length_mm,
            width_mm,
        })
    }
}

impl Scale {
    /// The field the scale was read from.
    pub fn field(&self) -> Field {
        Field {
            length_mm: self.field_length_mm,
            width_mm: self.field_width_mm,
        }
    }

    /// Refuses a scale no grid can be built on.
    pub fn validate(&self) -> Result<(), ScaleError> {
        for (name, value) in [
            ("field length", self.field_length_mm),
            ("field width", self.field_width_mm),
            ("agent radius", self.agent_radius_mm),
            ("rate", self.rate_hz),
            ("top speed", self.top_speed_mm_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ScaleError::NotPositive { name, value });
            }
        }
        if !(self.ball_top_speed_mm_s.is_finite() && self.ball_top_speed_mm_s >= 0.0) {
            return Err(ScaleError::NotPositive {
                name: "ball top speed",
                value: self.ball_top_speed_mm_s,
            });
        }
        if self.agent_radius_mm * 2.0 >= self.field_width_mm {
            return Err(ScaleError::RadiusTooLarge {
                radius: self.agent_radius_mm,
                width: self.field_width_mm,
            });
        }
        Ok(())
    }

    /// The thresholds of `grid`, ascending.
    pub fn thresholds(&self, grid: Grid) -> Vec<f64> {
        let geometric = |lo: f64, hi: f64, ratio: f64| {
            let mut out = Vec::new();
            let mut t = lo;
            // A hair over hi, so that a grid whose last step lands on hi keeps it.
            while t <= hi * (1.0 + 1e-9) {
                out.push(t);
                t *= ratio;
            }
            out
        };
        let signed = |half: Vec<f64>| {
            let mut out: Vec<f64> = half.iter().rev().map(|t| -t).collect();
            out.push(0.0);
            out.extend(half);
            out
        };
        let sqrt2 = std::f64::consts::SQRT_2;
        let speed_grid = |top: f64| {
            if top > 0.0 {
                geometric(top / 32.0, top, sqrt2)
            } else {
                Vec::new()
            }
        };
        match grid {
            Grid::Distance => geometric(self.agent_radius_mm, self.field_length_mm, sqrt2),
            Grid::SignedDistance => signed(geometric(
                self.agent_radius_mm,
                self.field_length_mm / 2.0,
                sqrt2,
            )),
            Grid::Speed => speed_grid(self.top_speed_mm_s),
            Grid::SignedSpeed => signed(speed_grid(self.top_speed_mm_s)),
            Grid::BallSpeed => speed_grid(self.ball_top_speed_mm_s),
            Grid::Time => geometric(
                2.0 / self.rate_hz,
                4.0 * self.field_length_mm / self.top_speed_mm_s,
                2.0,
            ),
            Grid::Cosine => vec![-0.7, -0.3, 0.0, 0.3, 0.7, 0.9, 0.97],
            Grid::Share => vec![0.05, 0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 0.95],
            Grid::Rank => vec![0.0, 1.0, 2.0, 3.0],
            Grid::Count => vec![-1.5, -0.5, 0.5, 1.5],
            Grid::Binary => vec![0.5],
        }
    }
}

/// One quantity's thresholds in firing order (see the module's doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    pub direction: Direction,
    /// In firing order: descending for [`Direction::AtMost`], ascending for
    /// [`Direction::Above`].
    pub thresholds: Vec<f64>,
}

impl Ladder {
    /// A ladder over `ascending` thresholds.
    pub fn new(direction: Direction, ascending: Vec<f64>) -> Self {
        let mut thresholds = ascending;
        if direction == Direction::AtMost {
            thresholds.reverse();
        }
        Self {
            direction,
            thresholds,
        }
    }

    pub fn len(&self) -> usize {
        self.thresholds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.thresholds.is_empty()
    }

    /// Whether feature k (in firing order) fires at `value`; an unknown value (NaN) fires
    /// none. The one comparison training and the feature server both make.
    #[inline]
    pub fn fires(&self, value: f64, k: usize) -> bool {
        threshold_fires(self.direction, value, self.thresholds[k])
    }

    /// How many features fire at `value`: they are the first that many.
    #[inline]
    pub fn count(&self, value: f64) -> u8 {
        // In firing order the comparison `fires` makes holds for a prefix (NaN: for none), so
        // a binary search finds its end: fewer branches than a scan of a few dozen.
        let t = &self.thresholds;
        let n = match self.direction {
            Direction::AtMost => t.partition_point(|&x| value <= x),
            Direction::Above => t.partition_point(|&x| value > x),
        };
        n as u8
    }
}

/// "value ≤ t" or "value > t"; NaN fires neither.
#[inline]
pub fn threshold_fires(direction: Direction, value: f64, threshold: f64) -> bool {
    match direction {
        Direction::AtMost => value <= threshold,
        Direction::Above => value > threshold,
    }
}

/// A threshold as a name writes it: three significant digits in the grid's unit (m, m/s, s).
pub fn format_threshold(grid: Grid, t: f64) -> String {
    let (value, unit) = match grid {
        Grid::Distance | Grid::SignedDistance => (t / 1000.0, "m"),
        Grid::Speed | Grid::SignedSpeed | Grid::BallSpeed => (t / 1000.0, "m/s"),
        Grid::Time => (t, "s"),
        Grid::Cosine | Grid::Share | Grid::Rank | Grid::Count | Grid::Binary => (t, ""),
    };
    format!("{}{unit}", significant(value, 3))
}

/// `v` to `digits` significant digits, without trailing zeros.
fn significant(v: f64, digits: i32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tag_scale() -> Scale {
        Scale {
            field_length_mm: 4000.0,
            field_width_mm: 3500.0,
            agent_radius_mm: 100.0,
            rate_hz: 60.0,
            top_speed_mm_s: 1000.0,
            ball_top_speed_mm_s: 0.0,
        }
    }

    #[test]
    fn a_ladder_fires_a_prefix_and_counts_it() {
        for direction in [Direction::AtMost, Direction::Above] {
            let ladder = Ladder::new(direction, vec![1.0, 2.0, 4.0, 8.0]);
            for v in [-1.0, 0.5, 1.0, 1.5, 2.0, 3.9, 4.0, 8.0, 8.1, 1e9, f64::NAN] {
                let fired: Vec<bool> = (0..ladder.len()).map(|k| ladder.fires(v, k)).collect();
                let n = usize::from(ladder.count(v));
                assert!(
                    fired[..n].iter().all(|f| *f),
                    "{direction:?} {v}: {fired:?}"
                );
                assert!(
                    fired[n..].iter().all(|f| !*f),
                    "{direction:?} {v}: {fired:?}"
                );
                // The same as the comparison, threshold by threshold.
                let brute = [1.0, 2.0, 4.0, 8.0]
                    .iter()
                    .filter(|&&t| threshold_fires(direction, v, t))
                    .count();
                assert_eq!(n, brute, "{direction:?} {v}");
            }
        }
    }

    #[test]
    fn grids_span_the_recordings_own_sizes() {
        let s = tag_scale();
        let d = s.thresholds(Grid::Distance);
        assert_eq!(d.first(), Some(&100.0));
        assert!(*d.last().unwrap() <= 4000.0 && *d.last().unwrap() > 4000.0 / 1.5);
        assert!(
            d.windows(2)
                .all(|w| (w[1] / w[0] - 2f64.sqrt()).abs() < 1e-12)
        );
        let v = s.thresholds(Grid::Speed);
        assert!((v[0] - 1000.0 / 32.0).abs() < 1e-9 && (v.last().unwrap() - 1000.0).abs() < 1e-6);
        let signed = s.thresholds(Grid::SignedSpeed);
        assert_eq!(signed.len(), 2 * v.len() + 1);
        assert!(signed.windows(2).all(|w| w[0] < w[1]));
        let t = s.thresholds(Grid::Time);
        assert!((t[0] - 2.0 / 60.0).abs() < 1e-12 && *t.last().unwrap() <= 16.0);
        assert!(
            s.thresholds(Grid::BallSpeed).is_empty(),
            "no ball, no ball grid"
        );
        // A football pitch in the same code: the grid follows the sizes.
        let pitch = Scale {
            field_length_mm: 105_000.0,
            field_width_mm: 68_000.0,
            agent_radius_mm: 500.0,
            ..s
        };
        let d = pitch.thresholds(Grid::Distance);
        assert_eq!(d[0], 500.0);
        assert!(d.len() > s.thresholds(Grid::Distance).len());
    }

    #[test]
    fn thresholds_are_named_in_the_grids_unit() {
        assert_eq!(format_threshold(Grid::Distance, 141.42135), "0.141m");
        assert_eq!(format_threshold(Grid::Distance, 4000.0), "4m");
        assert_eq!(format_threshold(Grid::Speed, 31.25), "0.0312m/s");
        assert_eq!(format_threshold(Grid::Time, 2.0 / 60.0), "0.0333s");
        assert_eq!(format_threshold(Grid::SignedDistance, -1414.2), "-1.41m");
        assert_eq!(format_threshold(Grid::Cosine, 0.97), "0.97");
        assert_eq!(format_threshold(Grid::Rank, 0.0), "0");
    }

    #[test]
    fn a_scale_without_sizes_is_refused() {
        let mut s = tag_scale();
        s.agent_radius_mm = 0.0;
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("agent radius")
        );
        let mut s = tag_scale();
        s.agent_radius_mm = 2000.0;
        assert!(matches!(
            s.validate(),
            Err(ScaleError::RadiusTooLarge { .. })
        ));
        assert_eq!(tag_scale().validate(), Ok(()));
    }
}
