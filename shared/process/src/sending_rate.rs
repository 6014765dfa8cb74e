//! The `--rate` of sources: a frame rate, or as fast as the pipeline takes frames.

use std::time::Duration;

use seeker_frames::FrameRate;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SendingRate {
    Hz(FrameRate),
    Max,
}

impl SendingRate {
    /// The frame period, or `None` at maximum rate.
    pub fn period(self) -> Option<Duration> {
        match self {
            SendingRate::Hz(rate) => Some(Duration::from_secs_f64(rate.period_s())),
            SendingRate::Max => None,
        }
    }

    pub fn name(self) -> String {
        match self {
            SendingRate::Hz(rate) => rate.to_string(),
            SendingRate::Max => "max".to_string(),
        }
    }
}

impl std::fmt::Display for SendingRate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// As its name (`"60"`, `"max"`): what `--rate` takes.
impl serde::Serialize for SendingRate {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl std::str::FromStr for SendingRate {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "max" {
            return Ok(SendingRate::Max);
        }
        s.parse()
            .map(SendingRate::Hz)
            .map_err(|e: String| format!("{e}, or \"max\""))
    }
}
