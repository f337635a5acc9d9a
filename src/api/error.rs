//! The one error type of the HTTP layer, rendered as RFC 9457
//! `application/problem+json`. A 5xx is logged here, once, and its cause
//! never reaches the client.

use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::query::QueryError;
use crate::jobs::JobError;
use crate::plots::PlotError;
use crate::spec::{Problem, SpecError};

/// Why a request failed.
#[derive(Debug)]
pub enum ApiError {
    /// 400: the body is not JSON.
    MalformedBody(String),
    /// 400: a path parameter is malformed (a job id that is not a UUID).
    MalformedPath(String),
    /// 400: a query parameter the resource does not take, or one given twice.
    MalformedQuery(String),
    /// 415: a body that is not sent as `application/json`.
    UnsupportedMediaType(String),
    /// 413
    PayloadTooLarge(String),
    /// 422: a well-formed spec that fails validation.
    InvalidSpec(Vec<Problem>),
    /// 422: a query parameter whose value does not parse or is out of range.
    BadQuery(String),
    /// 422: the job's results cannot be drawn as the plot asked for (an
    /// acceleration map of a beam job).
    Unplottable(String),
    /// 404
    NotFound(String),
    /// 405
    MethodNotAllowed,
    /// 409: the request does not fit the job's state.
    Conflict(String),
    /// 503: the store does not answer.
    Unavailable(String),
    /// 500: a bug or a broken store; the text is logged, not sent.
    Internal(String),
}

/// The problem document.
#[derive(Debug, Serialize)]
struct ProblemBody<'a> {
    #[serde(rename = "type")]
    kind: String,
    title: &'a str,
    status: u16,
    detail: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    errors: Option<&'a [Problem]>,
}

impl ApiError {
    /// Status, problem type slug and title.
    fn describe(&self) -> (StatusCode, &'static str, &'static str) {
        use ApiError::*;
        match self {
            MalformedBody(_) => (StatusCode::BAD_REQUEST, "malformed-json", "Malformed JSON"),
            MalformedPath(_) => (
                StatusCode::BAD_REQUEST,
                "malformed-path",
                "Malformed path parameter",
            ),
            MalformedQuery(_) => (
                StatusCode::BAD_REQUEST,
                "malformed-query",
                "Query parameter not taken",
            ),
            UnsupportedMediaType(_) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
            ),
            PayloadTooLarge(_) => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "payload-too-large",
                "Request body too large",
            ),
            InvalidSpec(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-spec",
                "Invalid job spec",
            ),
            BadQuery(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-query",
                "Invalid query parameter",
            ),
            Unplottable(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "unplottable",
                "These results cannot be drawn as this plot",
            ),
            NotFound(_) => (StatusCode::NOT_FOUND, "not-found", "Not found"),
            MethodNotAllowed => (
                StatusCode::METHOD_NOT_ALLOWED,
                "method-not-allowed",
                "Method not allowed",
            ),
            Conflict(_) => (
                StatusCode::CONFLICT,
                "conflict",
                "Conflict with the job's state",
            ),
            Unavailable(_) => (
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "Service unavailable",
            ),
            Internal(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal server error",
            ),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, slug, title) = self.describe();
        let detail = match &self {
            ApiError::Internal(cause) => {
                tracing::error!(cause = %cause, "internal error");
                "an internal error occurred; it has been logged".to_owned()
            }
            ApiError::Unavailable(cause) => {
                tracing::error!(cause = %cause, "store unavailable");
                "the job store is not reachable".to_owned()
            }
            ApiError::InvalidSpec(problems) => format!(
                "the job spec has {} problem(s); see `errors`",
                problems.len()
            ),
            ApiError::MethodNotAllowed => "this method is not allowed on this path".to_owned(),
            ApiError::MalformedBody(d)
            | ApiError::MalformedPath(d)
            | ApiError::MalformedQuery(d)
            | ApiError::UnsupportedMediaType(d)
            | ApiError::PayloadTooLarge(d)
            | ApiError::BadQuery(d)
            | ApiError::Unplottable(d)
            | ApiError::NotFound(d)
            | ApiError::Conflict(d) => d.clone(),
        };
        let errors = match &self {
            ApiError::InvalidSpec(problems) => Some(problems.as_slice()),
            _ => None,
        };
        let body = ProblemBody {
            kind: format!("urn:tbis:problem:{slug}"),
            title,
            status: status.as_u16(),
            detail,
            errors,
        };
        let json = serde_json::to_vec(&body).expect("a problem body serialises");
        (
            status,
            [(header::CONTENT_TYPE, "application/problem+json")],
            json,
        )
            .into_response()
    }
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> Self {
        match e {
            SpecError::Malformed(detail) => ApiError::MalformedBody(detail),
            SpecError::Invalid(problems) => ApiError::InvalidSpec(problems),
        }
    }
}

impl From<JobError> for ApiError {
    fn from(e: JobError) -> Self {
        match e {
            e @ (JobError::NotFound(_)
            | JobError::UnknownSeries { .. }
            | JobError::NotASweep(_)) => ApiError::NotFound(e.to_string()),
            JobError::Conflict(detail) => ApiError::Conflict(detail),
            e @ (JobError::Store(_) | JobError::Internal(_)) => ApiError::Internal(e.to_string()),
        }
    }
}

impl From<PlotError> for ApiError {
    fn from(e: PlotError) -> Self {
        match e {
            e @ (PlotError::UnknownColumn { .. }
            | PlotError::BadColumnList { .. }
            | PlotError::InvalidWindow { .. }
            | PlotError::EmptyWindow { .. }) => ApiError::BadQuery(e.to_string()),
            e @ (PlotError::NoColumns
            | PlotError::NoProbes { .. }
            | PlotError::NotAcrossTheWidth { .. }
            | PlotError::NoCurves { .. }) => ApiError::Unplottable(e.to_string()),
            // Stored data that do not match themselves: a broken store.
            e @ (PlotError::MismatchedLengths { .. }
            | PlotError::MismatchedSpeeds { .. }
            | PlotError::NotFinite { .. }) => ApiError::Internal(e.to_string()),
        }
    }
}

/// Only stored data is parsed outside the extractors: a failure is ours.
impl From<serde_json::Error> for ApiError {
    fn from(e: serde_json::Error) -> Self {
        ApiError::Internal(format!("stored JSON: {e}"))
    }
}

impl From<QueryError> for ApiError {
    fn from(e: QueryError) -> Self {
        match e {
            QueryError::Unknown { .. } | QueryError::Repeated(_) => {
                ApiError::MalformedQuery(e.to_string())
            }
            QueryError::Invalid(detail) => ApiError::BadQuery(detail),
        }
    }
}

impl From<PathRejection> for ApiError {
    fn from(e: PathRejection) -> Self {
        ApiError::MalformedPath(e.body_text())
    }
}

/// A query string that does not decode as `name=value` pairs.
impl From<QueryRejection> for ApiError {
    fn from(e: QueryRejection) -> Self {
        ApiError::MalformedQuery(e.body_text())
    }
}

impl From<BytesRejection> for ApiError {
    fn from(e: BytesRejection) -> Self {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::PayloadTooLarge(e.body_text())
        } else {
            ApiError::MalformedBody(e.body_text())
        }
    }
}

/// Fallback for a path no route serves.
pub(super) async fn not_found() -> ApiError {
    ApiError::NotFound("no such resource".to_owned())
}

/// Fallback for a known path with a method it does not serve.
pub(super) async fn method_not_allowed() -> ApiError {
    ApiError::MethodNotAllowed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(e: impl Into<ApiError>) -> StatusCode {
        e.into().describe().0
    }

    #[test]
    fn plot_errors_are_the_requests_fault_unless_the_store_is_broken() {
        let unprocessable = StatusCode::UNPROCESSABLE_ENTITY;
        for e in [
            PlotError::UnknownColumn {
                series: "s".into(),
                index: 9,
                count: 2,
            },
            PlotError::BadColumnList { input: "x".into() },
            PlotError::InvalidWindow { from: 2.0, to: 1.0 },
            PlotError::EmptyWindow { from: 5.0, to: 6.0 },
            PlotError::NoColumns,
            PlotError::NoProbes { span: 0 },
            PlotError::NotAcrossTheWidth {
                series: "bridge_acceleration".into(),
                span: 0,
                rows: 1,
            },
        ] {
            assert_eq!(status(e), unprocessable);
        }
        let broken = PlotError::MismatchedLengths {
            label: "c".into(),
            values: 1,
            times: 2,
        };
        assert_eq!(status(broken), StatusCode::INTERNAL_SERVER_ERROR);
    }
}
