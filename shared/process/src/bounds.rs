//! Numbers a user gives (flags, config keys) checked against the range where they mean
//! something, so that NaN, infinities, negatives and absurd sizes get an error naming the flag
//! or key, the value and the range, and never reach a `Duration` or a cast that would panic or
//! wrap.

use std::time::Duration;

/// The accepted range of a number: `lo < value` (or `lo ≤ value`) and `value ≤ hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    /// Whether `lo` itself is accepted.
    pub lo_inclusive: bool,
    pub hi: f64,
    /// The unit the range is given in, for the message ("s", "ms", "").
    pub unit: &'static str,
}

/// One day: no wait, give-up time or timeout of a live run means anything longer.
pub const DAY_S: f64 = 86_400.0;
/// One year: the longest run.
pub const YEAR_S: f64 = 365.0 * DAY_S;

impl Range {
    /// `(0, hi]`.
    pub const fn positive(hi: f64, unit: &'static str) -> Self {
        Self {
            lo: 0.0,
            lo_inclusive: false,
            hi,
            unit,
        }
    }

    /// `[0, hi]`.
    pub const fn non_negative(hi: f64, unit: &'static str) -> Self {
        Self {
            lo: 0.0,
            lo_inclusive: true,
            hi,
            unit,
        }
    }

    /// A positive number of seconds no longer than a day: timeouts, give-up times.
    pub const SECONDS_UP_TO_A_DAY: Range = Range::positive(DAY_S, "s");

    pub fn contains(&self, value: f64) -> bool {
        let above = if self.lo_inclusive {
            value >= self.lo
        } else {
            value > self.lo
        };
        // NaN fails both comparisons.
        above && value <= self.hi
    }

    /// `value` if it is in range, else an error naming `name`.
    pub fn check(&self, name: &str, value: f64) -> Result<f64, OutOfRange> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(OutOfRange {
                name: name.to_string(),
                value,
                range: *self,
            })
        }
    }

    /// A number of seconds as a `Duration`, checked first.
    pub fn seconds(&self, name: &str, value: f64) -> Result<Duration, OutOfRange> {
        self.check(name, value).map(Duration::from_secs_f64)
    }

    /// Parses and checks a command-line value (clap names the flag in its message).
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let value: f64 = text
            .trim()
            .parse()
            .map_err(|_| format!("expected a number {self}, found {text:?}"))?;
        if self.contains(value) {
            Ok(value)
        } else {
            Err(format!("expected a number {self}, found {value}"))
        }
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let open = if self.lo_inclusive { '[' } else { '(' };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        write!(f, "in {open}{}, {}]{unit}", self.lo, self.hi)
    }
}

/// A number outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} must be a number {range}, found {value}")]
pub struct OutOfRange {
    pub name: String,
    pub value: f64,
    pub range: Range,
}

/// `--give-up-s` of every stage: seconds without a frame before it gives up on its upstream.
pub fn give_up_seconds(text: &str) -> Result<f64, String> {
    Range::SECONDS_UP_TO_A_DAY.parse(text)
}

/// A fraction strictly between 0 and 1 (a relative decrease, a ratio).
pub fn fraction(text: &str) -> Result<f64, String> {
    let value = Range::positive(1.0, "").parse(text)?;
    if value < 1.0 {
        Ok(value)
    } else {
        Err(format!("expected a number in (0, 1), found {value}"))
    }
}

/// A length above 0 and below 10⁹ (an agent's radius, in a file's units).
pub fn length(text: &str) -> Result<f64, String> {
    Range::positive(1e9, "").parse(text)
}

/// A count of at least 1 (frames, iterations, steps) no larger than 10⁹.
pub fn count(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=1_000_000_000).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number in [1, 1000000000], found {text:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One row per class of bad number, and the edges that are good.
    #[test]
    fn every_class_of_bad_number_is_refused_by_name() {
        let r = Range::SECONDS_UP_TO_A_DAY;
        let rows: [(f64, bool); 10] = [
            (f64::NAN, false),
            (f64::INFINITY, false),
            (f64::NEG_INFINITY, false),
            (-1.0, false),
            (-0.0, false),
            (0.0, false),
            (1e300, false),
            (DAY_S + 1.0, false),
            (1e-9, true),
            (DAY_S, true),
        ];
        for (value, good) in rows {
            let checked = r.check("--give-up-s", value);
            assert_eq!(checked.is_ok(), good, "{value}");
            if let Err(e) = checked {
                let text = e.to_string();
                assert!(
                    text.contains("--give-up-s") && text.contains("(0, 86400] s"),
                    "{text}"
                );
            }
            assert_eq!(r.seconds("x", value).is_ok(), good, "{value}");
        }
        assert!(Range::non_negative(1.0, "").check("k", 0.0).is_ok());
        assert!(give_up_seconds("nan").is_err());
        assert!(give_up_seconds("ten").unwrap_err().contains("\"ten\""));
        assert_eq!(give_up_seconds("2.5"), Ok(2.5));
        for bad in ["0", "1", "-0.5", "nan", "inf", "x"] {
            assert!(fraction(bad).is_err(), "{bad}");
        }
        assert_eq!(fraction("1e-5"), Ok(1e-5));
        for bad in ["0", "-1", "1.5", "x", "10000000000"] {
            assert!(count(bad).is_err(), "{bad}");
        }
        assert_eq!(count("1000"), Ok(1000));
    }
}
