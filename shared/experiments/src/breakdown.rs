//! Where a decoder's errors fall in the game: in the new seeker's pause after a tag (its first
//! half second, and the rest), in the first seconds after the pause, or in the chase; by true
//! label; and how many frames after each tag the decoder first names the new seeker.

use serde::Serialize;

use seeker_features::PAPER_LABELS as NUM_LABELS;

/// The game's clock, in frames.
#[derive(Debug, Clone, Copy)]
pub struct Phases {
    /// The tagged robot's pause (the tag world's `pause_frames`: 300).
    pub pause: usize,
    /// The start of the pause reported on its own (0.5 s: 30).
    pub first: usize,
    /// After the pause, the frames reported as its aftermath (2 s: 120).
    pub after_pause: usize,
}

impl Phases {
    /// The tag world's own pause (its default configuration).
    pub fn of_the_tag_world() -> Self {
        Self::at_60_hz(seeker_tagworld::WorldConfig::default().pause_frames as usize)
    }

    pub fn at_60_hz(pause_frames: usize) -> Self {
        Self {
            pause: pause_frames,
            first: 30.min(pause_frames),
            after_pause: 120,
        }
    }
}

pub const PHASE_NAMES: [&str; 4] = [
    "first 0.5 s after a tag",
    "the rest of the pause",
    "the first 2 s after the pause",
    "the chase",
];

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseErrors {
    pub phase: String,
    pub frames: usize,
    pub wrong: usize,
    /// Of the phase's frames, the share wrong.
    pub error_rate: f64,
    /// Of all the decoder's errors, the share in this phase.
    pub share_of_errors: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelErrors {
    /// The true seeker.
    pub label: usize,
    pub frames: usize,
    pub wrong: usize,
    pub error_rate: f64,
}

/// Frames from a tag until the decoder first names the new seeker.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionDelay {
    pub tags: usize,
    /// Tags whose new seeker was named before the next tag (or the end).
    pub detected: usize,
    pub p50_frames: Option<usize>,
    pub p90_frames: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Breakdown {
    pub decoder: String,
    pub frames: usize,
    pub wrong: usize,
    pub error_rate: f64,
    pub phases: Vec<PhaseErrors>,
    pub by_true_label: Vec<LabelErrors>,
    pub detection_delay: DetectionDelay,
}

fn rate(wrong: usize, frames: usize) -> f64 {
    if frames == 0 {
        0.0
    } else {
        wrong as f64 / frames as f64
    }
}

/// Nearest-rank quantile of sorted values.
fn quantile(sorted: &[usize], q: f64) -> Option<usize> {
    if sorted.is_empty() {
        return None;
    }
    let rank = (q * sorted.len() as f64).ceil().max(1.0) as usize;
    Some(sorted[rank.min(sorted.len()) - 1])
}

/// The breakdown of `predicted` against `truth` (one label per frame of one game). A tag is a
/// frame whose true seeker differs from the frame before; frames before the first tag are
/// chase (the game starts without a pause).
pub fn breakdown(decoder: &str, truth: &[u8], predicted: &[u8], phases: Phases) -> Breakdown {
    assert_eq!(truth.len(), predicted.len(), "one prediction per frame");
    let tags: Vec<usize> = (1..truth.len())
        .filter(|&i| truth[i] != truth[i - 1])
        .collect();
    let mut phase_frames = [0usize; 4];
    let mut phase_wrong = [0usize; 4];
    // A row per label the truth names (the paper's three at least): a game of N agents has N.
    let labels = truth
        .iter()
        .map(|&l| usize::from(l) + 1)
        .max()
        .unwrap_or(0)
        .max(NUM_LABELS);
    let mut label_frames = vec![0usize; labels];
    let mut label_wrong = vec![0usize; labels];
    let mut last_tag: Option<usize> = None;
    let mut next = 0;
    for i in 0..truth.len() {
        while next < tags.len() && tags[next] <= i {
            last_tag = Some(tags[next]);
            next += 1;
        }
        let phase = match last_tag.map(|t| i - t) {
            Some(d) if d < phases.first => 0,
            Some(d) if d < phases.pause => 1,
            Some(d) if d < phases.pause + phases.after_pause => 2,
            _ => 3,
        };
        let wrong = usize::from(truth[i] != predicted[i]);
        phase_frames[phase] += 1;
        phase_wrong[phase] += wrong;
        let label = usize::from(truth[i]);
        label_frames[label] += 1;
        label_wrong[label] += wrong;
    }
    let wrong: usize = phase_wrong.iter().sum();
    let mut delays = Vec::new();
    for (k, &t) in tags.iter().enumerate() {
        let end = tags.get(k + 1).copied().unwrap_or(truth.len());
        if let Some(first) = (t..end).find(|&i| predicted[i] == truth[t]) {
            delays.push(first - t);
        }
    }
    delays.sort_unstable();
    Breakdown {
        decoder: decoder.to_string(),
        frames: truth.len(),
        wrong,
        error_rate: rate(wrong, truth.len()),
        phases: PHASE_NAMES
            .iter()
            .enumerate()
            .map(|(p, name)| PhaseErrors {
                phase: name.to_string(),
                frames: phase_frames[p],
                wrong: phase_wrong[p],
                error_rate: rate(phase_wrong[p], phase_frames[p]),
                share_of_errors: rate(phase_wrong[p], wrong),
            })
            .collect(),
        by_true_label: (0..labels)
            .map(|l| LabelErrors {
                label: l,
                frames: label_frames[l],
                wrong: label_wrong[l],
                error_rate: rate(label_wrong[l], label_frames[l]),
            })
            .collect(),
        detection_delay: DetectionDelay {
            tags: tags.len(),
            detected: delays.len(),
            p50_frames: quantile(&delays, 0.5),
            p90_frames: quantile(&delays, 0.9),
        },
    }
}

impl Breakdown {
    /// The human-readable table.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: {:.2} % wrong ({} of {} frames)",
            self.decoder,
            100.0 * self.error_rate,
            self.wrong,
            self.frames
        );
        let _ = writeln!(
            s,
            "  {:<32} {:>7} {:>8} {:>10}",
            "phase", "frames", "% wrong", "% of errors"
        );
        for p in &self.phases {
            let _ = writeln!(
                s,
                "  {:<32} {:>7} {:>8.2} {:>10.1}",
                p.phase,
                p.frames,
                100.0 * p.error_rate,
                100.0 * p.share_of_errors
            );
        }
        for l in &self.by_true_label {
            let _ = writeln!(
                s,
                "  true seeker {:<20} {:>7} {:>8.2}",
                l.label,
                l.frames,
                100.0 * l.error_rate
            );
        }
        let d = &self.detection_delay;
        let show = |v: Option<usize>| v.map_or("-".to_string(), |v| v.to_string());
        let _ = writeln!(
            s,
            "  new seeker named {} frames after a tag at p50, {} at p90 ({} of {} tags)",
            show(d.p50_frames),
            show(d.p90_frames),
            d.detected,
            d.tags
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: Phases = Phases {
        pause: 4,
        first: 2,
        after_pause: 3,
    };

    /// Worked by hand: 5 frames of seeker 0, a tag, 10 frames of seeker 1. The decoder names
    /// seeker 1 three frames late.
    #[test]
    fn a_late_detection_falls_in_the_pause() {
        let truth: Vec<u8> = [0u8; 5].into_iter().chain([1u8; 10]).collect();
        let predicted: Vec<u8> = [0u8; 8].into_iter().chain([1u8; 7]).collect();
        let b = breakdown("filter", &truth, &predicted, SMALL);
        assert_eq!((b.frames, b.wrong), (15, 3));
        let rows: Vec<(usize, usize)> = b.phases.iter().map(|p| (p.frames, p.wrong)).collect();
        // Frames 5–6 first, 7–8 the rest of the pause, 9–11 after it, 0–4 and 12–14 chase.
        assert_eq!(rows, [(2, 2), (2, 1), (3, 0), (8, 0)]);
        assert!((b.phases[0].share_of_errors - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(b.detection_delay.tags, 1);
        assert_eq!(b.detection_delay.p50_frames, Some(3));
        assert_eq!(b.by_true_label[1].wrong, 3);
        assert_eq!(b.by_true_label[0].wrong, 0);
    }

    /// Against brute force on random games: the phases and labels partition the frames and the
    /// errors, and each delay is the first frame naming the new seeker.
    #[test]
    fn phases_and_labels_partition_every_frame_and_error() {
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        for round in 0..60 {
            // The paper's three robots, and teams of 11 and 22.
            let labels = [NUM_LABELS, 11, 22][round % 3];
            let n = 20 + next() % 200;
            let mut truth = Vec::with_capacity(n);
            let mut seeker = (next() % labels) as u8;
            for _ in 0..n {
                if next() % 17 == 0 {
                    seeker = (next() % labels) as u8;
                }
                truth.push(seeker);
            }
            let predicted: Vec<u8> = truth
                .iter()
                .map(|&t| {
                    if next() % 4 == 0 {
                        (next() % labels) as u8
                    } else {
                        t
                    }
                })
                .collect();
            let b = breakdown("x", &truth, &predicted, SMALL);
            let wrong = truth.iter().zip(&predicted).filter(|(t, p)| t != p).count();
            assert_eq!(b.wrong, wrong);
            assert_eq!(b.phases.iter().map(|p| p.frames).sum::<usize>(), n);
            assert_eq!(b.phases.iter().map(|p| p.wrong).sum::<usize>(), wrong);
            assert_eq!(
                b.by_true_label.iter().map(|l| l.wrong).sum::<usize>(),
                wrong
            );
            let named = usize::from(*truth.iter().max().unwrap()) + 1;
            assert_eq!(b.by_true_label.len(), named.max(NUM_LABELS));
            for (l, row) in b.by_true_label.iter().enumerate() {
                let frames = truth.iter().filter(|&&t| usize::from(t) == l).count();
                assert_eq!(row.frames, frames, "label {l}");
            }
            let tags: Vec<usize> = (1..n).filter(|&i| truth[i] != truth[i - 1]).collect();
            assert_eq!(b.detection_delay.tags, tags.len());
            let mut delays: Vec<usize> = tags
                .iter()
                .enumerate()
                .filter_map(|(k, &t)| {
                    let end = tags.get(k + 1).copied().unwrap_or(n);
                    (t..end).position(|i| predicted[i] == truth[t])
                })
                .collect();
            delays.sort_unstable();
            assert_eq!(b.detection_delay.detected, delays.len());
            if !delays.is_empty() {
                assert!(b.detection_delay.p50_frames <= b.detection_delay.p90_frames);
                assert_eq!(
                    b.detection_delay.p90_frames,
                    delays
                        .iter()
                        .copied()
                        .nth(((0.9 * delays.len() as f64).ceil() as usize).max(1) - 1)
                );
            }
        }
    }

    #[test]
    fn a_perfect_decoder_has_no_errors_and_no_delay() {
        let truth: Vec<u8> = [2u8; 40].into_iter().chain([0u8; 40]).collect();
        let b = breakdown("viterbi", &truth, &truth, Phases::at_60_hz(300));
        assert_eq!(b.wrong, 0);
        assert!(b.phases.iter().all(|p| p.share_of_errors == 0.0));
        assert_eq!(b.detection_delay.p50_frames, Some(0));
        assert_eq!(b.detection_delay.detected, 1);
    }
}
