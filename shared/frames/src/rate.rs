//! The frame rate: the one home of the frame period. A run's rate comes from its source (the
//! simulator's 60 Hz, a recording's or a log's own capture times) or from `--rate`; its
//! deadline, the world's step, a playback's pace and a dataset's frame count all follow from it.

use serde::{Deserialize, Serialize};

/// Frames per second of a run's data.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct FrameRate(f64);

/// The slowest and fastest rates a run may have: real data comes at 10 to 100 Hz, ssl-vision's
/// cameras at up to 75.
pub const MIN_HZ: f64 = 1.0;
pub const MAX_HZ: f64 = 1000.0;

impl FrameRate {
    /// The simulator's rate, and the paper's.
    pub const SIMULATOR: FrameRate = FrameRate(60.0);

    /// `hz`, if it is a rate a run may have.
    pub fn new(hz: f64) -> Result<Self, String> {
        if hz.is_finite() && (MIN_HZ..=MAX_HZ).contains(&hz) {
            Ok(Self(hz))
        } else {
            Err(format!(
                "expected a frame rate from {MIN_HZ} to {MAX_HZ} Hz, found {hz}"
            ))
        }
    }

    /// The rate the median spacing of `times_s` (seconds, in order) gives, where there are
    /// two or more distinct times.
    pub fn of_times(times_s: impl IntoIterator<Item = f64>) -> Option<Self> {
        let times: Vec<f64> = times_s.into_iter().collect();
        let mut spacing: Vec<f64> = times
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| d.is_finite() && *d > 0.0)
            .collect();
        if spacing.is_empty() {
            return None;
        }
        spacing.sort_by(f64::total_cmp);
        Self::new(1.0 / spacing[spacing.len() / 2]).ok()
    }

    pub const fn hz(self) -> f64 {
        self.0
    }

    /// The frame period, seconds.
    pub const fn period_s(self) -> f64 {
        1.0 / self.0
    }

    /// The frame period, ns, rounded: 16,666,667 at 60 Hz.
    pub fn period_ns(self) -> u64 {
        (1e9 / self.0).round() as u64
    }

    /// A frame not labelled within one period of its capture missed its deadline: the next one
    /// is already there.
    pub fn deadline_ns(self) -> u64 {
        self.period_ns()
    }

    /// The frames `seconds` hold.
    pub fn frames_in(self, seconds: f64) -> u64 {
        (seconds * self.0).round() as u64
    }

    /// The time of frame `k` after frame 0, seconds.
    pub fn seconds_at(self, k: u64) -> f64 {
        k as f64 / self.0
    }
}

impl TryFrom<f64> for FrameRate {
    type Error = String;
    fn try_from(hz: f64) -> Result<Self, String> {
        Self::new(hz)
    }
}

impl From<FrameRate> for f64 {
    fn from(rate: FrameRate) -> f64 {
        rate.0
    }
}

/// A rate for people: at most three decimals, trailing zeros dropped ("10", "59.94"). A rate
/// from a recording's times is a ratio of floats (9.999999999999858 Hz for a 10 Hz file);
/// `Display` keeps every digit, since the supervisor passes the rate on as text.
pub fn format_hz(hz: f64) -> String {
    let text = format!("{hz:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl std::fmt::Display for FrameRate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl std::str::FromStr for FrameRate {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let hz: f64 = text
            .parse()
            .map_err(|_| format!("expected a frame rate in Hz, found {text:?}"))?;
        Self::new(hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_for_people_has_at_most_three_decimals() {
        assert_eq!(format_hz(9.999999999999858), "10");
        assert_eq!(format_hz(60.0), "60");
        assert_eq!(format_hz(59.94006), "59.94");
        assert_eq!(format_hz(0.5), "0.5");
    }

    #[test]
    fn the_period_and_deadline_follow_from_the_rate() {
        assert_eq!(FrameRate::SIMULATOR.period_ns(), 16_666_667);
        let thirty = FrameRate::new(30.0).unwrap();
        assert_eq!(thirty.deadline_ns(), 33_333_333);
        assert_eq!(thirty.frames_in(10.0), 300);
        assert_eq!(FrameRate::SIMULATOR.frames_in(600.0), 36_000);
        assert_eq!(FrameRate::new(25.0).unwrap().seconds_at(50), 2.0);
    }

    #[test]
    fn a_rate_no_run_can_have_is_refused_by_its_value() {
        for hz in [0.0, -60.0, 0.5, 1000.5, 100_000.0, f64::NAN, f64::INFINITY] {
            let e = FrameRate::new(hz).unwrap_err();
            assert!(e.contains("from 1 to 1000 Hz"), "{e}");
        }
        assert!(
            "sixty"
                .parse::<FrameRate>()
                .unwrap_err()
                .contains("\"sixty\"")
        );
        assert!(serde_json::from_str::<FrameRate>("0").is_err());
        assert_eq!(serde_json::from_str::<FrameRate>("50").unwrap().hz(), 50.0);
    }

    #[test]
    fn the_rate_of_capture_times_is_their_median_spacing() {
        // 10 Hz with one outage (a missing frame) and a repeated time.
        let times = [0.0, 0.1, 0.2, 0.2, 0.4, 0.5, 0.6];
        let rate = FrameRate::of_times(times).unwrap();
        assert!((rate.hz() - 10.0).abs() < 1e-9, "{rate}");
        assert_eq!(FrameRate::of_times([1.0, 1.0]), None);
        assert_eq!(FrameRate::of_times([]), None);
    }
}
