//! The `--rate` of sources: a frequency, or as fast as the pipeline takes frames.

use std::time::Duration;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    Hz(f64),
    Max,
}

impl Rate {
    /// The frame period, or `None` at maximum rate.
    pub fn period(self) -> Option<Duration> {
        match self {
            Rate::Hz(hz) => Some(Duration::from_secs_f64(1.0 / hz)),
            Rate::Max => None,
        }
    }

    pub fn name(self) -> String {
        match self {
            Rate::Hz(hz) => format!("{hz}"),
            Rate::Max => "max".to_string(),
        }
    }
}

/// As its name (`"60"`, `"max"`): what `--rate` takes.
impl serde::Serialize for Rate {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl std::str::FromStr for Rate {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "max" {
            return Ok(Rate::Max);
        }
        match s.parse::<f64>() {
            Ok(hz) if hz.is_finite() && hz > 0.0 && hz <= 100_000.0 => Ok(Rate::Hz(hz)),
            _ => Err(format!(
                "expected a rate in Hz (0 < rate ≤ 100000) or \"max\", found {s:?}"
            )),
        }
    }
}
