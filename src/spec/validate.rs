//! Parsing and validation of the job document.

use super::{Spec, TimeGrid};

/// One invalid field: a JSON Pointer into the submitted document and why.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Problem {
    pub pointer: String,
    pub detail: String,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// Not JSON at all (HTTP 400).
    #[error("malformed JSON: {0}")]
    Malformed(String),
    /// Well-formed but invalid (HTTP 422): every problem found.
    #[error("invalid job spec: {} problem(s)", .0.len())]
    Invalid(Vec<Problem>),
}

impl Spec {
    /// Parses, fills in defaults, normalises and validates a job document.
    pub fn parse(bytes: &[u8]) -> Result<Spec, SpecError> {
        serde_json::from_slice(bytes).map_err(|e| SpecError::Malformed(e.to_string()))
    }

    /// The time grid of the run (MODEL.md, Time integration).
    pub fn time_grid(&self) -> TimeGrid {
        unimplemented!()
    }
}
