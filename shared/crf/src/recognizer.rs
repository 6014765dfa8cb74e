//! What a model file holds: the paper's parametrization ([`CrfModel`], three labels, one
//! weight vector per label) or the agent model ([`AgentModel`], weights tied across any
//! number of agents). The live services and the offline tools take either.

use serde::{Deserialize, Serialize};

use crate::agent::AgentModel;
use crate::model::{CrfModel, ModelError, TrainingInfo};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Recognizer {
    Paper(CrfModel),
    Agent(AgentModel),
}

/// A borrowed [`Recognizer`]: serializes exactly as the owned one (same variants), so a model
/// is saved without being copied.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum RecognizerRef<'a> {
    Paper(&'a CrfModel),
    Agent(&'a AgentModel),
}

impl Recognizer {
    pub fn as_ref(&self) -> RecognizerRef<'_> {
        match self {
            Recognizer::Paper(m) => RecognizerRef::Paper(m),
            Recognizer::Agent(m) => RecognizerRef::Agent(m),
        }
    }

    /// Checks the model against this build's catalog.
    pub fn check(&self) -> Result<(), ModelError> {
        match self {
            Recognizer::Paper(m) => m.check(),
            Recognizer::Agent(m) => m.check(),
        }
    }

    pub fn training(&self) -> &TrainingInfo {
        match self {
            Recognizer::Paper(m) => &m.training,
            Recognizer::Agent(m) => &m.training,
        }
    }

    /// "paper" or "agent".
    pub fn kind(&self) -> &'static str {
        match self {
            Recognizer::Paper(_) => "paper",
            Recognizer::Agent(_) => "agent",
        }
    }

    /// Weights that are not zero.
    pub fn active_features(&self) -> usize {
        match self {
            Recognizer::Paper(m) => m.active_features(),
            Recognizer::Agent(m) => m.active_features(),
        }
    }
}

impl From<CrfModel> for Recognizer {
    fn from(m: CrfModel) -> Self {
        Recognizer::Paper(m)
    }
}

impl From<AgentModel> for Recognizer {
    fn from(m: AgentModel) -> Self {
        Recognizer::Agent(m)
    }
}

/// Anything a model file can hold.
pub trait AsRecognizer {
    fn as_recognizer(&self) -> RecognizerRef<'_>;
}

impl AsRecognizer for Recognizer {
    fn as_recognizer(&self) -> RecognizerRef<'_> {
        self.as_ref()
    }
}

impl AsRecognizer for CrfModel {
    fn as_recognizer(&self) -> RecognizerRef<'_> {
        RecognizerRef::Paper(self)
    }
}

impl AsRecognizer for AgentModel {
    fn as_recognizer(&self) -> RecognizerRef<'_> {
        RecognizerRef::Agent(self)
    }
}
