//! `/healthz` and `/openapi.yaml`.

use axum::Json;
use axum::extract::State;
use axum::http::{Method, header};
use axum::response::IntoResponse;
use serde_json::{Value, json};

use super::{ApiError, AppState, Route, route};

/// The contract this server implements (checked against [`super::route_table`] by a test).
const OPENAPI_YAML: &str = include_str!("../../openapi.yaml");

pub(super) fn routes() -> Vec<Route> {
    vec![
        route(Method::GET, "/healthz", healthz),
        route(Method::GET, "/openapi.yaml", openapi),
    ]
}

/// `GET /healthz`: 200 with the database's size and the queue's depth when
/// the store answers, 503 otherwise.
async fn healthz(State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let stats = state
        .jobs
        .health()
        .await
        .map_err(|e| ApiError::Unavailable(e.to_string()))?;
    Ok(Json(json!({
        "status": "ok",
        "database": { "backend": stats.backend, "size_bytes": stats.size_bytes },
        "queue": { "queued": stats.queued, "running": stats.running },
    })))
}

/// `GET /openapi.yaml`
async fn openapi() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/yaml")], OPENAPI_YAML)
}
