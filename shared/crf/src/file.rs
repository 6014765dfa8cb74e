//! Model files: a magic number, a format version, then the model in bincode.

use std::path::Path;

use crate::activity::{ActivityModel, ActivityModelError, CompiledActivity};
use crate::model::{CrfModel, ModelError};
use crate::recognizer::{AsRecognizer, Recognizer};

pub const MAGIC: &[u8; 8] = b"SEEKRCRF";
/// Bumped on every change to the serialized form. Version 4 holds a [`Recognizer`] whose agent
/// model may carry a selection from a generated space; version 3 is the same without it (every
/// such agent model is a hand-written catalog's); versions 1 and 2 hold a paper model. All are
/// still read (version 1 lacked `TrainingInfo::likelihood`: every such model was trained on
/// the joint likelihood).
pub const FORMAT_VERSION: u32 = 4;

#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a Seeker model: expected the magic \"SEEKRCRF\", found {found:?}")]
    BadMagic { path: String, found: String },
    #[error(
        "{path}: model format version {found}, this build reads versions 1 to {FORMAT_VERSION}"
    )]
    Version { path: String, found: u32 },
    #[error("{path}: truncated or corrupt model: {detail}")]
    Corrupt { path: String, detail: String },
    #[error("{path}: {source}")]
    Model { path: String, source: ModelError },
    #[error(
        "{path}: an agent model (weights tied across agents); {what} takes the paper's three-label models only"
    )]
    NotPaper { path: String, what: &'static str },
    #[error("{path}: not an activity model file: {detail}")]
    NotActivity { path: String, detail: String },
    #[error("{path}: cannot load the activity model: {source}")]
    Activity {
        path: String,
        source: ActivityModelError,
    },
}

pub fn to_bytes(model: &impl AsRecognizer) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    let body = bincode::serde::encode_to_vec(model.as_recognizer(), bincode::config::standard())
        .expect("a model always serializes");
    out.extend_from_slice(&body);
    out
}

/// The largest model body the loader decodes.
pub const MAX_MODEL_BYTES: usize = 64 << 20;

/// A paper model from a file's bytes; an agent model is refused, naming `what` (the tool that
/// takes paper models only).
pub fn paper_from_bytes(
    bytes: &[u8],
    path: &str,
    what: &'static str,
) -> Result<CrfModel, ModelFileError> {
    match from_bytes(bytes, path)? {
        Recognizer::Paper(m) => Ok(m),
        Recognizer::Agent(_) => Err(ModelFileError::NotPaper {
            path: path.to_string(),
            what,
        }),
    }
}

pub fn from_bytes(bytes: &[u8], path: &str) -> Result<Recognizer, ModelFileError> {
    let head = &bytes[..bytes.len().min(MAGIC.len())];
    if head != MAGIC {
        return Err(ModelFileError::BadMagic {
            path: path.to_string(),
            found: head.escape_ascii().to_string(),
        });
    }
    let Some(version) = bytes.get(8..12) else {
        return Err(ModelFileError::Corrupt {
            path: path.to_string(),
            detail: format!("{} bytes, the header alone is 12", bytes.len()),
        });
    };
    let version = u32::from_le_bytes(version.try_into().expect("4 bytes"));
    // The limit bounds what a corrupt length prefix can make the decoder allocate (a fuzzer
    // found a 6 KB file that asked for exabytes): no model comes near it.
    let config = bincode::config::standard().with_limit::<MAX_MODEL_BYTES>();
    let corrupt = |e: bincode::error::DecodeError| ModelFileError::Corrupt {
        path: path.to_string(),
        detail: e.to_string(),
    };
    let (model, used): (Recognizer, usize) = match version {
        1 => {
            let (v1, used): (v1::CrfModel, usize) =
                bincode::serde::decode_from_slice(&bytes[12..], config).map_err(corrupt)?;
            (Recognizer::Paper(v1.into()), used)
        }
        2 => {
            let (v2, used): (CrfModel, usize) =
                bincode::serde::decode_from_slice(&bytes[12..], config).map_err(corrupt)?;
            (Recognizer::Paper(v2), used)
        }
        3 => {
            let (v3, used): (v3::Recognizer, usize) =
                bincode::serde::decode_from_slice(&bytes[12..], config).map_err(corrupt)?;
            (v3.into(), used)
        }
        FORMAT_VERSION => {
            bincode::serde::decode_from_slice(&bytes[12..], config).map_err(corrupt)?
        }
        found => {
            return Err(ModelFileError::Version {
                path: path.to_string(),
                found,
            });
        }
    };
    if used != bytes.len() - 12 {
        return Err(ModelFileError::Corrupt {
            path: path.to_string(),
            detail: format!("{} bytes after the model", bytes.len() - 12 - used),
        });
    }
    model.check().map_err(|source| ModelFileError::Model {
        path: path.to_string(),
        source,
    })?;
    Ok(model)
}

pub fn save(model: &impl AsRecognizer, path: &Path) -> Result<(), ModelFileError> {
    // Write beside and rename: a crash never leaves half a model under the real name.
    let partial = path.with_extension("model.partial");
    let io = |source| ModelFileError::Io {
        path: path.display().to_string(),
        source,
    };
    std::fs::write(&partial, to_bytes(model)).map_err(io)?;
    std::fs::rename(&partial, path).map_err(io)
}

/// A model file of either kind.
pub fn load(path: &Path) -> Result<Recognizer, ModelFileError> {
    let bytes = std::fs::read(path).map_err(|source| ModelFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    from_bytes(&bytes, &path.display().to_string())
}

/// An activity model's file (JSON, `seeker activities train`'s), with the model compiled.
pub fn load_activity(path: &Path) -> Result<(ActivityModel, CompiledActivity), ModelFileError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
        path: name.clone(),
        source,
    })?;
    let file: ActivityModel =
        serde_json::from_str(&text).map_err(|e| ModelFileError::NotActivity {
            path: name.clone(),
            detail: e.to_string(),
        })?;
    let compiled = file
        .compile()
        .map_err(|source| ModelFileError::Activity { path: name, source })?;
    Ok((file, compiled))
}

/// What the live pipeline runs: a recognizer of one role (a binary model file), or every
/// agent's activity (an activity model's JSON file).
#[derive(Debug, Clone)]
pub enum LiveModel {
    Recognizer(Recognizer),
    /// Not boxed, as the recognizer is not: one is loaded per process.
    Activity(CompiledActivity),
}

/// A model file of any kind, told apart by its first byte: an activity model is JSON.
pub fn load_live(path: &Path) -> Result<LiveModel, ModelFileError> {
    let bytes = std::fs::read(path).map_err(|source| ModelFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    if bytes.trim_ascii_start().first() == Some(&b'{') {
        let (_, model) = load_activity(path)?;
        return Ok(LiveModel::Activity(model));
    }
    Ok(LiveModel::Recognizer(from_bytes(
        &bytes,
        &path.display().to_string(),
    )?))
}

/// A paper model file; an agent model is refused, naming `what` takes paper models only.
pub fn load_paper(path: &Path, what: &'static str) -> Result<CrfModel, ModelFileError> {
    match load(path)? {
        Recognizer::Paper(m) => Ok(m),
        Recognizer::Agent(_) => Err(ModelFileError::NotPaper {
            path: path.display().to_string(),
            what,
        }),
    }
}

/// SHA-256 of a file, hex: how a model names the data it was trained on.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    Ok(sha256_bytes(&std::fs::read(path)?))
}

/// SHA-256 of bytes, hex: how a model names data given in memory (Python's sequences).
pub fn sha256_bytes(bytes: &[u8]) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The version 3 layout: an agent model without a selection.
mod v3 {
    use serde::Deserialize;

    use crate::model::{CrfModel, TrainingInfo};

    #[derive(Deserialize)]
    pub struct AgentModel {
        catalog_fingerprint: u64,
        weights: Vec<f64>,
        training: TrainingInfo,
    }

    #[derive(Deserialize)]
    pub enum Recognizer {
        Paper(CrfModel),
        Agent(AgentModel),
    }

    impl From<Recognizer> for crate::Recognizer {
        fn from(r: Recognizer) -> Self {
            match r {
                Recognizer::Paper(m) => crate::Recognizer::Paper(m),
                Recognizer::Agent(m) => crate::Recognizer::Agent(crate::agent::AgentModel {
                    catalog_fingerprint: m.catalog_fingerprint,
                    weights: m.weights,
                    training: m.training,
                    selection: None,
                }),
            }
        }
    }
}

/// The version 1 layout, read and converted.
mod v1 {
    use serde::Deserialize;

    use seeker_features::{Layout, Standardization};

    #[derive(Deserialize)]
    pub struct TrainingInfo {
        regularizer: String,
        lambda: f64,
        optimizer: String,
        iterations: usize,
        evaluations: usize,
        objective: f64,
        seconds: f64,
        data_sha256: Vec<String>,
        frames: usize,
        sequence_length: usize,
        note: String,
    }

    #[derive(Deserialize)]
    pub struct CrfModel {
        layout: Layout,
        catalog_fingerprint: u64,
        standardization: Standardization,
        weights: Vec<f64>,
        training: TrainingInfo,
    }

    impl From<CrfModel> for crate::CrfModel {
        fn from(m: CrfModel) -> Self {
            let t = m.training;
            crate::CrfModel {
                layout: m.layout,
                catalog_fingerprint: m.catalog_fingerprint,
                standardization: m.standardization,
                weights: m.weights,
                training: crate::TrainingInfo {
                    regularizer: t.regularizer,
                    lambda: t.lambda,
                    optimizer: t.optimizer,
                    iterations: t.iterations,
                    evaluations: t.evaluations,
                    objective: t.objective,
                    seconds: t.seconds,
                    data_sha256: t.data_sha256,
                    frames: t.frames,
                    sequence_length: t.sequence_length,
                    note: t.note,
                    likelihood: "joint".to_string(),
                },
            }
        }
    }
}
