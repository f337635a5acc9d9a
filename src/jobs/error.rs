//! Errors of the job layer; the HTTP layer maps them to problem responses.

use uuid::Uuid;

use crate::store::StoreError;

#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error("no job with id {0}")]
    NotFound(Uuid),
    #[error("job {job} has no series {name:?}")]
    UnknownSeries { job: Uuid, name: String },
    #[error("job {0} is a single run, not a sweep: it has no sweep report")]
    NotASweep(Uuid),
    /// The request does not fit the job's state (cancel a finished job,
    /// delete a running one, results of an unfinished one).
    #[error("{0}")]
    Conflict(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("internal error: {0}")]
    Internal(String),
}

/// Only stored JSON (written by this program) is parsed in the job layer:
/// failing to read it back is an internal error.
impl From<serde_json::Error> for JobError {
    fn from(e: serde_json::Error) -> Self {
        JobError::Internal(format!("stored JSON: {e}"))
    }
}
