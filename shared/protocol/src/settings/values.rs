//! The values the settings parse from flags: the field's size, the viewer's origin, the pace, the
//! topics.

use super::*;

/// A field's size, LENGTHxWIDTH in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldMm {
    pub length_mm: f64,
    pub width_mm: f64,
}

impl std::str::FromStr for FieldMm {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "expected LENGTHxWIDTH in millimetres, each in (0, 1e6] (e.g. 12040x9020), found {text:?}"
            )
        };
        let (l, w) = text.split_once('x').ok_or_else(bad)?;
        let (length_mm, width_mm): (f64, f64) = (
            l.trim().parse().map_err(|_| bad())?,
            w.trim().parse().map_err(|_| bad())?,
        );
        let fits = |v: f64| v.is_finite() && v > 0.0 && v <= 1e6;
        if !(fits(length_mm) && fits(width_mm)) {
            return Err(bad());
        }
        Ok(Self {
            length_mm,
            width_mm,
        })
    }
}

impl std::fmt::Display for FieldMm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.length_mm, self.width_mm)
    }
}

impl Serialize for FieldMm {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A web page's origin, `scheme://host[:port]` as a browser sends it in `Origin`: one the
/// viewer lets in besides its own page (the Foxglove app's `https://app.foxglove.dev`, the page
/// reached by another name). Kept lower-case, as browsers send scheme and host.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WebOrigin(String);

impl std::str::FromStr for WebOrigin {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let bad = |why: &str| {
            format!(
                "expected a web origin scheme://host[:port] (e.g. https://app.foxglove.dev or \
                 http://lab-pc:8080) {why}, found {text:?}"
            )
        };
        let (scheme, rest) = text
            .split_once("://")
            .ok_or_else(|| bad("with its scheme"))?;
        if !matches!(scheme, "http" | "https") {
            return Err(bad("with scheme http or https"));
        }
        if rest.is_empty() || rest.contains(['/', '?', '#', '@', ' ']) {
            return Err(bad("with no path, query or user"));
        }
        // host, [v6], host:port, [v6]:port: a port, where given, is a number.
        let port = match rest.rsplit_once(':') {
            Some((host, port)) if !port.contains(']') && !host.is_empty() => Some(port),
            _ => None,
        };
        if let Some(port) = port
            && port.parse::<u16>().is_err()
        {
            return Err(bad("with a port 0..=65535"));
        }
        Ok(WebOrigin(text.to_ascii_lowercase()))
    }
}

impl WebOrigin {
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for WebOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Serialize for WebOrigin {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A source's pace: the source's own (the simulator's 60 Hz, a recording's capture times), a
/// fixed rate, or as fast as the pipeline takes frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    Source,
    Rate(SendingRate),
}

impl Pace {
    /// Nothing keeps time: every subscriber holds up the publishers.
    pub fn is_max(self) -> bool {
        self == Pace::Rate(SendingRate::Max)
    }
}

impl std::str::FromStr for Pace {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "source" => Ok(Pace::Source),
            rate => rate
                .parse()
                .map(Pace::Rate)
                .map_err(|e| format!("{e}, or \"source\" (the source's own)")),
        }
    }
}

impl std::fmt::Display for Pace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pace::Source => f.write_str("source"),
            Pace::Rate(rate) => f.write_str(&rate.name()),
        }
    }
}

impl Serialize for Pace {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}
/// A frame service a recording can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    Vision,
    Track,
    Features,
    Labels,
    /// A live league feed's game controller messages.
    Referee,
    /// An activity model's answers: every agent's class marginals, class and target.
    Activities,
    /// Every agent's true activity and target, where the source knows it (the live soccer
    /// world).
    Activity,
}

impl Topic {
    pub const ALL: [Topic; 7] = [
        Topic::Vision,
        Topic::Track,
        Topic::Features,
        Topic::Labels,
        Topic::Referee,
        Topic::Activities,
        Topic::Activity,
    ];

    /// Its frames' service name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Vision => VisionFrame::TOPIC,
            Topic::Track => TrackFrame::TOPIC,
            Topic::Features => FeatureFrame::TOPIC,
            Topic::Labels => LabelFrame::TOPIC,
            Topic::Referee => RefereeFrame::TOPIC,
            Topic::Activities => ActivityLabelFrame::TOPIC,
            Topic::Activity => ActivityFrame::TOPIC,
        }
    }
}

/// The topics to record: at least one, each once, as `--topics` and `--record-topics` name
/// them (comma-separated).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics(Vec<Topic>);

impl Topics {
    pub fn iter(&self) -> impl Iterator<Item = Topic> + '_ {
        self.0.iter().copied()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// The same topics with the one-role classifier's labels replaced by an activity model's
    /// answers.
    pub fn with_labels_as_activities(self) -> Self {
        let mut topics: Vec<Topic> = Vec::new();
        for t in self.0 {
            let t = if t == Topic::Labels {
                Topic::Activities
            } else {
                t
            };
            if !topics.contains(&t) {
                topics.push(t);
            }
        }
        Self(topics)
    }

    /// Never: a `Topics` names at least one.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl std::str::FromStr for Topics {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let expected = || {
            let names: Vec<&str> = Topic::ALL.iter().map(|t| t.name()).collect();
            names.join(", ")
        };
        let mut topics = Vec::new();
        for word in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            let topic = Topic::ALL
                .into_iter()
                .find(|t| t.name() == word)
                .ok_or_else(|| format!("unknown topic {word:?}: expected {}", expected()))?;
            if topics.contains(&topic) {
                return Err(format!("topic {word:?} named twice in {text:?}"));
            }
            topics.push(topic);
        }
        if topics.is_empty() {
            return Err(format!(
                "{text:?} names no topic: expected some of {}",
                expected()
            ));
        }
        Ok(Self(topics))
    }
}

impl std::fmt::Display for Topics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = self.iter().map(Topic::name).collect();
        f.write_str(&names.join(","))
    }
}

impl Serialize for Topics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}
