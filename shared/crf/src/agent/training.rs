//! What the agent model trains on: labelled frames cut into sequences, and the objective over them.

use super::*;

/// Labelled frames as the agent model trains on them: each frame's features, the label, and
/// the sequences (consecutive frames of one recording, each as wide as its widest frame).
#[derive(Debug, Clone, Default)]
pub struct AgentData {
    pub features: Vec<AgentFeatures>,
    pub labels: Vec<u8>,
    pub sequences: Vec<Range<usize>>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentDataError {
    #[error(
        "recording {recording}, frame {index} (seq {seq}): no label; training needs labelled frames"
    )]
    Unlabelled {
        recording: usize,
        index: usize,
        seq: u64,
    },
    #[error(
        "recording {recording}, frame {index} (seq {seq}): the label is slot {label}, which is absent (or beyond the frame's {agents} slots)"
    )]
    AbsentHolder {
        recording: usize,
        index: usize,
        seq: u64,
        label: u8,
        agents: usize,
    },
    #[error("no frame has a label the {catalog} task holds: nothing to train on")]
    NoLabels { catalog: AgentCatalog },
    #[error(
        "recording {recording}, frame {index}: label {label} is none of the {catalog} task's (team: home 0, away 1 or none; holder: an agent or none)"
    )]
    NotOfTask {
        catalog: AgentCatalog,
        recording: usize,
        index: usize,
        label: u8,
    },
}

/// The runs of consecutive frames whose label `catalog` holds, as (features, slots): what a
/// ball game's training reads (its labels come and go).
pub fn labelled_runs(
    catalog: AgentCatalog,
    features: &[AgentFeatures],
    frames: &[TrackFrame],
) -> Vec<(Vec<AgentFeatures>, Vec<u8>)> {
    let mut runs = Vec::new();
    let (mut run, mut labels) = (Vec::new(), Vec::new());
    for (f, frame) in features.iter().zip(frames) {
        match catalog.slot_of_label(frame.header.truth_label) {
            Some(slot) => {
                run.push(f.clone());
                labels.push(slot);
            }
            None if !run.is_empty() => {
                runs.push((std::mem::take(&mut run), std::mem::take(&mut labels)));
            }
            None => {}
        }
    }
    if !run.is_empty() {
        runs.push((run, labels));
    }
    runs
}

impl AgentData {
    /// The features of every frame of `recordings` (each its own stream), cut into sequences
    /// of at most `length` frames.
    pub fn new(recordings: &[&[TrackFrame]], length: usize) -> Result<Self, AgentDataError> {
        let mut data = AgentData::default();
        for (recording, frames) in recordings.iter().enumerate() {
            let mut extractor = AgentExtractor::new();
            let start = data.features.len();
            for (index, f) in frames.iter().enumerate() {
                let label = f.header.truth_label;
                let seq = f.header.seq;
                if label == LABEL_UNKNOWN {
                    return Err(AgentDataError::Unlabelled {
                        recording,
                        index,
                        seq,
                    });
                }
                let features = extractor.process(f);
                if !features
                    .unary
                    .get(label as usize)
                    .is_some_and(Option::is_some)
                {
                    return Err(AgentDataError::AbsentHolder {
                        recording,
                        index,
                        seq,
                        label,
                        agents: features.agents,
                    });
                }
                data.features.push(features);
                data.labels.push(label);
            }
            data.sequences.extend(
                crate::split_sequences(frames.len(), length)
                    .into_iter()
                    .map(|r| start + r.start..start + r.end),
            );
        }
        Ok(data)
    }

    /// The features of `catalog` of every frame of `recordings` (each its own stream, the
    /// features made over all of it), trained on the runs of frames whose label is known and
    /// one the task holds, each cut into sequences of at most `length` frames. The tag
    /// catalog is [`AgentData::new`]: every frame must be labelled.
    pub fn for_catalog(
        catalog: AgentCatalog,
        recordings: &[&[TrackFrame]],
        length: usize,
    ) -> Result<Self, AgentDataError> {
        if catalog == AgentCatalog::Tag {
            return Self::new(recordings, length);
        }
        let mut runs = Vec::new();
        for (recording, frames) in recordings.iter().enumerate() {
            // A known label the task cannot hold is another task's data, not a gap.
            if let Some((index, f)) = frames.iter().enumerate().find(|(_, f)| {
                f.header.truth_label != LABEL_UNKNOWN
                    && catalog.slot_of_label(f.header.truth_label).is_none()
            }) {
                return Err(AgentDataError::NotOfTask {
                    catalog,
                    recording,
                    index,
                    label: f.header.truth_label,
                });
            }
            let mut extractor = catalog.extractor();
            let features: Vec<AgentFeatures> =
                frames.iter().map(|f| extractor.process(f)).collect();
            runs.extend(labelled_runs(catalog, &features, frames));
        }
        if runs.is_empty() {
            return Err(AgentDataError::NoLabels { catalog });
        }
        Self::from_features(runs, length)
    }

    /// Labelled features made elsewhere (another extractor of the same bit layout), one
    /// stream per entry, each cut into sequences of at most `length` frames. Every label must
    /// name a present slot.
    pub fn from_features(
        streams: Vec<(Vec<AgentFeatures>, Vec<u8>)>,
        length: usize,
    ) -> Result<Self, AgentDataError> {
        let mut data = AgentData::default();
        for (recording, (features, labels)) in streams.into_iter().enumerate() {
            let start = data.features.len();
            for (index, (f, &label)) in features.iter().zip(&labels).enumerate() {
                if !f.unary.get(label as usize).is_some_and(Option::is_some) {
                    return Err(AgentDataError::AbsentHolder {
                        recording,
                        index,
                        seq: index as u64,
                        label,
                        agents: f.agents,
                    });
                }
            }
            let frames = features.len().min(labels.len());
            data.features.extend(features.into_iter().take(frames));
            data.labels.extend(labels.into_iter().take(frames));
            data.sequences.extend(
                crate::split_sequences(frames, length)
                    .into_iter()
                    .map(|r| start + r.start..start + r.end),
            );
        }
        Ok(data)
    }

    pub fn frames(&self) -> usize {
        self.labels.len()
    }

    fn labels_of(&self, seq: &Range<usize>) -> usize {
        self.features[seq.clone()]
            .iter()
            .map(|f| f.agents)
            .max()
            .unwrap_or(1)
            .max(1)
    }
}

/// Flat potentials of a sequence of frames over `labels` slots.
pub fn sequence_potentials(
    w: BlockWeights<'_>,
    frames: &[AgentFeatures],
    labels: usize,
    unary: &mut Vec<f64>,
    pair: &mut Vec<f64>,
) {
    unary.resize(frames.len() * labels, 0.0);
    pair.resize(frames.len() * labels * labels, 0.0);
    for (t, f) in frames.iter().enumerate() {
        frame_potentials(
            w,
            f,
            labels,
            &mut unary[t * labels..(t + 1) * labels],
            &mut pair[t * labels * labels..(t + 1) * labels * labels],
        );
    }
}

/// −log-likelihood of the agent model over [`AgentData`] (joint or the filter's), and its
/// gradient: the [`Loss`] every trainer takes.
pub struct AgentObjective<'a> {
    pub data: &'a AgentData,
    pub likelihood: Likelihood,
}

#[derive(Default)]
struct Scratch {
    unary: Vec<f64>,
    pair: Vec<f64>,
    fb: ForwardBackward,
    filter: FilterLikelihood,
    marginal: Vec<f64>,
    pair_marginal: Vec<f64>,
}

impl AgentObjective<'_> {
    /// Adds the gradient of one potential, ∂loss/∂unary[t][i] = `d`, to the weights' gradient.
    fn unary_gradient(f: &AgentFeatures, i: usize, d: f64, grad: &mut [f64]) {
        if let Some(Some(bits)) = f.unary.get(i) {
            add_bits(*bits, d, &mut grad[..UNARY]);
        }
    }

    fn pair_gradient(f: &AgentFeatures, j: usize, i: usize, d: f64, grad: &mut [f64]) {
        let n = f.agents;
        if i >= n || j >= n {
            return;
        }
        if i == j {
            add_bits(f.stay[j], d, &mut grad[UNARY + PAIR..]);
        } else {
            add_bits(
                u64::from(f.pair[j * n + i]),
                d,
                &mut grad[UNARY..UNARY + PAIR],
            );
        }
    }

    fn sequence(&self, w: &[f64], seq: &Range<usize>, s: &mut Scratch, grad: &mut [f64]) -> f64 {
        let l = self.data.labels_of(seq);
        let frames = &self.data.features[seq.clone()];
        let y = &self.data.labels[seq.clone()];
        sequence_potentials(
            BlockWeights::catalog(w),
            frames,
            l,
            &mut s.unary,
            &mut s.pair,
        );
        match self.likelihood {
            Likelihood::Joint => {
                s.fb.run(l, &s.unary, &s.pair);
                let nll = s.fb.log_z - chain::score(l, &s.unary, &s.pair, y);
                s.marginal.resize(l, 0.0);
                s.pair_marginal.resize(l * l, 0.0);
                for (t, f) in frames.iter().enumerate() {
                    s.fb.marginal(t, &mut s.marginal);
                    for i in 0..l {
                        let d = s.marginal[i] - f64::from(u8::from(y[t] as usize == i));
                        Self::unary_gradient(f, i, d, grad);
                    }
                    if t == 0 {
                        continue;
                    }
                    s.fb.pair_marginal(t, &mut s.pair_marginal);
                    for j in 0..l {
                        for i in 0..l {
                            let observed = y[t - 1] as usize == j && y[t] as usize == i;
                            let d = s.pair_marginal[j * l + i] - f64::from(u8::from(observed));
                            Self::pair_gradient(f, j, i, d, grad);
                        }
                    }
                }
                nll
            }
            Likelihood::Filter => {
                s.filter.run(l, &s.unary, &s.pair, y);
                for (t, f) in frames.iter().enumerate() {
                    for i in 0..l {
                        Self::unary_gradient(f, i, s.filter.unary_gradient[t * l + i], grad);
                    }
                    if t == 0 {
                        continue;
                    }
                    for j in 0..l {
                        for i in 0..l {
                            let d = s.filter.pair_gradient[t * l * l + j * l + i];
                            Self::pair_gradient(f, j, i, d, grad);
                        }
                    }
                }
                s.filter.nll
            }
        }
    }
}

impl Loss for AgentObjective<'_> {
    fn num_features(&self) -> usize {
        WEIGHTS
    }

    fn value_and_gradient(&self, w: &[f64], grad: &mut [f64]) -> f64 {
        // Each sequence on its own, then summed in order: the same sum whatever the threads
        // did, so the same data train the same model on any machine.
        let parts: Vec<(f64, [f64; WEIGHTS])> = self
            .data
            .sequences
            .par_iter()
            .map_init(Scratch::default, |s, seq| {
                let mut g = [0.0; WEIGHTS];
                let v = self.sequence(w, seq, s, &mut g);
                (v, g)
            })
            .collect();
        grad.fill(0.0);
        let mut nll = 0.0;
        for (v, g) in &parts {
            nll += v;
            for (x, y) in grad.iter_mut().zip(g) {
                *x += y;
            }
        }
        nll
    }
}
