//! The linear-chain CRF of the paper's §III over the three seeker labels.
//!
//! - [`chain`]: forward–backward (log Z, marginals), Viterbi, the causal filter and the
//!   fixed-lag smoother, on potentials of any number of labels; [`inference`], the same over
//!   the paper's three, as fixed arrays.
//! - [`model`]: a trained model and the per-frame [`model::Scorer`] (plan values → potentials)
//!   that the live classifier and the offline decoders share.
//! - [`objective`]: −log-likelihood (joint or the filter's) and gradient over a training table.
//! - [`optim`]: the optimizers — L-BFGS, the paper's projected conjugate gradient, OWL-QN,
//!   proximal gradient for group-ℓ1.
//! - [`train`]: a fit with no regularization, ℓ2 or ℓ1 (and group-ℓ1), from the objective and
//!   an optimizer.
//! - [`path`]: the warm-started ℓ1 regularization path and λ* by hold-out error.
//! - [`decode`]: labelling a recording — Viterbi, the causal filter, a fixed lag.
//! - [`file`]: model files (magic number, format version, bincode).
//!
//! Forward–backward and the live filter on a two-label chain whose potentials favour staying:
//!
//! ```
//! use seeker_crf::chain::{Filter, ForwardBackward};
//! let (labels, unary) = (2, [3.0, 0.0, 0.0, 0.0, 3.0, 0.0]); // three frames: A, then no say, then A
//! let stay = [2.0, 0.0, 0.0, 2.0]; // pair[i·labels + j] for i → j, every frame
//! let pair: Vec<f64> = stay.repeat(3);
//! let mut fb = ForwardBackward::default();
//! fb.run(labels, &unary, &pair);
//! let mut middle = [0.0; 2];
//! fb.marginal(1, &mut middle);
//! assert!(middle[0] > 0.8, "the smoothed middle frame is A: {middle:?}");
//! let mut filter = Filter::new(labels);
//! let live: Vec<Vec<f64>> = (0..3).map(|t| filter.step(&unary[2 * t..2 * t + 2], &stay).to_vec()).collect();
//! assert!(live[1][0] > 0.8 && (live[2][0] + live[2][1] - 1.0).abs() < 1e-12);
//! ```

// Label maths over 3 × 3 arrays reads clearest with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod activity;
pub mod agent;
pub mod chain;
pub mod inference;
pub mod model;
pub mod objective;

pub use model::{CrfModel, ModelError, Scorer, TrainingInfo};
pub use objective::{Likelihood, Objective, split_sequences};
pub mod decode;
pub mod file;
pub mod optim;
pub mod train;

pub use decode::{
    Decoder, decode, decode_model, decode_potentials, error_rate, marginals,
    marginals_of_potentials,
};
pub use seeker_features::metrics;
pub use train::{Fit, L1Optimizer, Loss, Regularizer, fit, fit_group, lambda_max};
pub mod path;
mod recognizer;
pub mod space;
pub use recognizer::{AsRecognizer, Recognizer, RecognizerRef};
