//! Labelling a recording: offline (Viterbi), online (the causal filter), or with a fixed lag.

use seeker_frames::{MAX_LAG, TrackFrame};

use crate::inference::{Pair, PaperFilter, PaperFixedLag, PaperForwardBackward, Unary, viterbi};
use crate::model::{CrfModel, ModelError};

/// How labels are decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decoder {
    /// The most likely labelling of the whole recording (offline).
    Viterbi,
    /// argmax P(yₜ | x₁..ₜ): what the live classifier can say at frame t.
    Filter,
    /// argmax P(yₜ | x₁..ₜ₊ₙ): the live answer n frames late.
    Lag(usize),
}

impl Decoder {
    pub fn name(self) -> String {
        match self {
            Decoder::Viterbi => "viterbi".to_string(),
            Decoder::Filter => "filter".to_string(),
            Decoder::Lag(n) => format!("lag:{n}"),
        }
    }
}

impl std::str::FromStr for Decoder {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "viterbi" => Ok(Decoder::Viterbi),
            "filter" => Ok(Decoder::Filter),
            _ => match s.strip_prefix("lag:").map(str::parse::<usize>) {
                Some(Ok(n)) if n <= MAX_LAG => Ok(Decoder::Lag(n)),
                _ => Err(format!(
                    "unknown decoder {s:?}: expected \"viterbi\", \"filter\" or \"lag:N\" with N in 0..={MAX_LAG} frames"
                )),
            },
        }
    }
}

/// The look-ahead of a live decoder ("filter" is 0, "lag:N" is N): the live classifier runs
/// these two; Viterbi needs the whole recording.
pub fn live_lag(s: &str) -> Result<usize, String> {
    match s.parse()? {
        Decoder::Filter => Ok(0),
        Decoder::Lag(n) => Ok(n),
        Decoder::Viterbi => Err(format!(
            "decoder {s:?} is offline only: a live decoder is \"filter\" or \"lag:N\" with N in 0..={MAX_LAG}"
        )),
    }
}

fn argmax(m: &Unary) -> u8 {
    let mut best = 0;
    for j in 1..m.len() {
        if m[j] > m[best] {
            best = j;
        }
    }
    best as u8
}

/// Labels from a sequence's potentials.
pub fn decode_potentials(unary: &[Unary], pair: &[Pair], decoder: Decoder) -> Vec<u8> {
    match decoder {
        Decoder::Viterbi => viterbi(unary, pair).0,
        Decoder::Filter | Decoder::Lag(_) => marginals_of_potentials(unary, pair, decoder)
            .iter()
            .map(argmax)
            .collect(),
    }
}

/// Each frame's label probabilities from a sequence's potentials, as `decoder` sees the
/// sequence: forward–backward's P(yₜ | x₁..ₜ) for Viterbi (the whole sequence), the filter's
/// P(yₜ | x₁..ₜ), or the fixed lag's P(yₜ | x₁..ₜ₊ₙ). The filter and the lag label each frame
/// by the argmax of these.
pub fn marginals_of_potentials(unary: &[Unary], pair: &[Pair], decoder: Decoder) -> Vec<Unary> {
    match decoder {
        Decoder::Viterbi => {
            let mut fb = PaperForwardBackward::default();
            fb.run(unary, pair);
            (0..unary.len()).map(|t| fb.marginal(t)).collect()
        }
        Decoder::Filter => {
            let mut filter = PaperFilter::new();
            unary
                .iter()
                .zip(pair)
                .map(|(u, p)| filter.step(u, p))
                .collect()
        }
        Decoder::Lag(n) => {
            let mut smoother = PaperFixedLag::new(n);
            let mut out: Vec<Unary> = unary
                .iter()
                .zip(pair)
                .filter_map(|(u, p)| smoother.step(u, p))
                .collect();
            out.extend(smoother.flush());
            out
        }
    }
}

/// Each frame's label probabilities under `model` through the live path (see
/// [`marginals_of_potentials`]).
pub fn marginals(
    model: &CrfModel,
    frames: &[TrackFrame],
    decoder: Decoder,
) -> Result<Vec<Unary>, ModelError> {
    let (unary, pair) = model.potentials(frames)?;
    Ok(marginals_of_potentials(&unary, &pair, decoder))
}

/// Labels a recording with `model` through the live path (plan, scorer, decoder).
pub fn decode(
    model: &CrfModel,
    frames: &[TrackFrame],
    decoder: Decoder,
) -> Result<Vec<u8>, ModelError> {
    let (unary, pair) = model.potentials(frames)?;
    Ok(decode_potentials(&unary, &pair, decoder))
}

/// Share of frames whose label differs from the truth.
pub fn error_rate(predicted: &[u8], truth: &[u8]) -> f64 {
    assert_eq!(predicted.len(), truth.len());
    if truth.is_empty() {
        return 0.0;
    }
    let wrong = predicted.iter().zip(truth).filter(|(a, b)| a != b).count();
    wrong as f64 / truth.len() as f64
}

impl From<Decoder> for crate::agent::AgentDecoder {
    fn from(d: Decoder) -> Self {
        match d {
            Decoder::Viterbi => Self::Viterbi,
            Decoder::Filter => Self::Filter,
            Decoder::Lag(n) => Self::Lag(n),
        }
    }
}

/// Labels a recording with a model of either kind through the live path.
pub fn decode_model(
    model: &crate::Recognizer,
    frames: &[TrackFrame],
    decoder: Decoder,
) -> Result<Vec<u8>, ModelError> {
    match model {
        crate::Recognizer::Paper(m) => decode(m, frames, decoder),
        crate::Recognizer::Agent(m) => {
            m.check()?;
            Ok(m.decode(frames, decoder.into()))
        }
    }
}
