//! `/v1/jobs`: submit, list, read, cancel, delete.

use axum::Json;
use axum::extract::State;
use axum::http::{Method, StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use uuid::Uuid;

use super::extract::{ApiPath, ApiQuery, JsonBody, NoParams};
use super::{ApiError, AppState, Route, route};
use crate::jobs::{JobFailure, JobRecord, JobStatus};
use crate::spec::{Spec, Warning};

pub(super) fn routes() -> Vec<Route> {
    vec![
        route(Method::POST, "/v1/jobs", submit),
        route(Method::GET, "/v1/jobs", list),
        route(Method::GET, "/v1/jobs/{id}", get_job),
        route(Method::DELETE, "/v1/jobs/{id}", delete_job),
        route(Method::POST, "/v1/jobs/{id}/cancel", cancel),
    ]
}

/// The job resource (openapi.yaml, `Job`).
#[derive(Debug, Serialize)]
struct JobResource {
    id: Uuid,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    status: JobStatus,
    progress: f64,
    created_at: DateTime<Utc>,
    started_at: Option<DateTime<Utc>>,
    finished_at: Option<DateTime<Utc>>,
    /// Claims so far (more than one after a restart interrupted a run).
    attempts: u32,
    /// A cancel was asked for and the run has not stopped yet.
    cancel_requested: bool,
    error: Option<JobFailure>,
    /// A sweep's run count (its sweep runs and one static crawl per train)
    /// and how many are done; absent for a single run.
    #[serde(skip_serializing_if = "Option::is_none")]
    sweep: Option<SweepRuns>,
    /// The spec as run (its stored text, unparsed: a sweep's is tens of
    /// kB, read on every poll); left out of list items.
    #[serde(skip_serializing_if = "Option::is_none")]
    spec: Option<Box<serde_json::value::RawValue>>,
    /// [`Spec::warnings`] of the spec as run; left out of list items.
    #[serde(skip_serializing_if = "Option::is_none")]
    warnings: Option<Vec<Warning>>,
}

#[derive(Debug, Serialize)]
struct SweepRuns {
    runs: u32,
    runs_done: u32,
    /// Seconds until the last run is done, at the pace so far (running
    /// sweeps with a run done only).
    eta_seconds: Option<f64>,
}

impl SweepRuns {
    fn of(job: &JobRecord, runs: u32) -> SweepRuns {
        let eta_seconds = match (job.status, job.started_at) {
            (JobStatus::Running, Some(started)) if job.runs_done > 0 => {
                let elapsed = (Utc::now() - started).as_seconds_f64().max(0.0);
                let left = runs.saturating_sub(job.runs_done);
                Some(elapsed / f64::from(job.runs_done) * f64::from(left))
            }
            _ => None,
        };
        SweepRuns {
            runs,
            runs_done: job.runs_done,
            eta_seconds,
        }
    }
}

impl JobResource {
    fn summary(job: JobRecord) -> Self {
        let sweep = job.runs.map(|runs| SweepRuns::of(&job, runs));
        JobResource {
            id: job.id,
            name: job.name,
            status: job.status,
            progress: job.progress,
            created_at: job.created_at,
            started_at: job.started_at,
            finished_at: job.finished_at,
            attempts: job.attempts,
            cancel_requested: job.cancel_requested && !job.status.is_finished(),
            error: job.error,
            sweep,
            spec: None,
            warnings: None,
        }
    }

    fn full(mut job: JobRecord) -> Result<Self, ApiError> {
        let warnings = stored_spec(&job)?.warnings();
        let spec = serde_json::value::RawValue::from_string(std::mem::take(&mut job.spec))?;
        Ok(JobResource {
            spec: Some(spec),
            warnings: Some(warnings),
            ..JobResource::summary(job)
        })
    }
}

/// The spec a job runs, as stored (normalised by [`Spec::parse`] at submission).
pub(super) fn stored_spec(job: &JobRecord) -> Result<Spec, ApiError> {
    Ok(serde_json::from_str(&job.spec)?)
}

fn location(id: Uuid) -> String {
    format!("/v1/jobs/{id}")
}

/// `POST /v1/jobs`: 202 with the queued job and its `Location`.
async fn submit(
    State(state): State<AppState>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
    JsonBody(body): JsonBody,
) -> Result<Response, ApiError> {
    let spec = Spec::parse(&body)?;
    let job = state.jobs.submit(&spec).await?;
    let headers = [(header::LOCATION, location(job.id))];
    Ok((StatusCode::ACCEPTED, headers, Json(JobResource::full(job)?)).into_response())
}

/// `GET /v1/jobs/{id}`
async fn get_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
) -> Result<Json<JobResource>, ApiError> {
    Ok(Json(JobResource::full(state.jobs.get(id).await?)?))
}

/// `POST /v1/jobs/{id}/cancel`: 202 (queued: now cancelled; running:
/// stopping), 409 when it has already finished.
async fn cancel(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
) -> Result<Response, ApiError> {
    let job = state.jobs.cancel(id).await?;
    let headers = [(header::LOCATION, location(job.id))];
    Ok((StatusCode::ACCEPTED, headers, Json(JobResource::full(job)?)).into_response())
}

/// `DELETE /v1/jobs/{id}`: 204, 409 while queued or running.
async fn delete_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
) -> Result<StatusCode, ApiError> {
    state.jobs.delete(id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// Default and largest page size of `GET /v1/jobs`.
const DEFAULT_LIMIT: u32 = 20;
const MAX_LIMIT: u32 = 100;

#[derive(Debug, Deserialize)]
struct ListQuery {
    status: Option<JobStatus>,
    limit: Option<u32>,
    cursor: Option<String>,
}

#[derive(Debug, Serialize)]
struct JobList {
    jobs: Vec<JobResource>,
    /// Pass as `cursor` for the next (older) page; `null` on the last.
    next_cursor: Option<String>,
}

/// `GET /v1/jobs?status=&limit=&cursor=`: newest first.
async fn list(
    State(state): State<AppState>,
    ApiQuery(query): ApiQuery<ListQuery>,
) -> Result<Json<JobList>, ApiError> {
    let limit = query.limit.unwrap_or(DEFAULT_LIMIT);
    if !(1..=MAX_LIMIT).contains(&limit) {
        return Err(ApiError::BadQuery(format!(
            "limit must be between 1 and {MAX_LIMIT}, got {limit}"
        )));
    }
    let before = query.cursor.as_deref().map(decode_cursor).transpose()?;
    let page = state.jobs.list(query.status, before, limit).await?;
    Ok(Json(JobList {
        jobs: page.jobs.into_iter().map(JobResource::summary).collect(),
        next_cursor: page.next_before.map(encode_cursor),
    }))
}

/// Cursors are opaque to clients; inside they are a position in
/// submission order.
fn encode_cursor(before: i64) -> String {
    format!("j{before:x}")
}

fn decode_cursor(cursor: &str) -> Result<i64, ApiError> {
    cursor
        .strip_prefix('j')
        .and_then(|hex| i64::from_str_radix(hex, 16).ok())
        .filter(|seq| *seq > 0)
        .ok_or_else(|| {
            ApiError::BadQuery(format!("cursor {cursor:?} is not one this server gave out"))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cursors_round_trip_and_strangers_are_refused() {
        for seq in [1, 9, 255, 1 << 40] {
            assert_eq!(decode_cursor(&encode_cursor(seq)).unwrap(), seq);
        }
        for bad in ["", "j", "x10", "j-1", "j0", "jzz"] {
            assert!(decode_cursor(bad).is_err(), "{bad:?}");
        }
    }
}
