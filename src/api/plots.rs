//! `/v1/jobs/{id}/plots/...`: SVG plots of a succeeded job's results, drawn
//! by [`crate::plots`] from the data the results routes serve.

use axum::extract::State;
use axum::http::{Method, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use uuid::Uuid;

use super::extract::{ApiPath, ApiQuery};
use super::{ApiError, AppState, Route, route};
use crate::plots::{
    self, EnvelopeRequest, HistoryRequest, MapRequest, Size, SpeedCurve, SweepPlotRequest, Window,
};
use crate::sweep::{self as sweeps, QUANTITIES};

/// The series the acceleration map is drawn from.
const MAP_SERIES: &str = "bridge_acceleration";

pub(super) fn routes() -> Vec<Route> {
    vec![
        // The fixed names are matched before the `{file}` capture.
        route(Method::GET, "/v1/jobs/{id}/plots/envelope.svg", envelope),
        route(Method::GET, "/v1/jobs/{id}/plots/sweep.svg", sweep),
        route(
            Method::GET,
            "/v1/jobs/{id}/plots/acceleration_map.svg",
            acceleration_map,
        ),
        route(Method::GET, "/v1/jobs/{id}/plots/{file}", time_history),
    ]
}

/// An SVG document.
fn svg(body: String) -> Response {
    ([(header::CONTENT_TYPE, "image/svg+xml")], body).into_response()
}

/// `from`/`to`, s: the time window of a map.
#[derive(Debug, Deserialize)]
struct WindowQuery {
    from: Option<f64>,
    to: Option<f64>,
}

/// `columns=0,2` (all when absent) and the time window `from`/`to`, s.
/// (Not `WindowQuery` flattened: `serde(flatten)` reads query numbers as
/// strings and refuses them.)
#[derive(Debug, Deserialize)]
struct HistoryQuery {
    columns: Option<String>,
    from: Option<f64>,
    to: Option<f64>,
}

/// `GET /v1/jobs/{id}/plots/{series}.svg?columns=0,2&from=t0&to=t1`: a time
/// history of one series; a file name without `.svg` is a 404, a series
/// without columns a 422.
async fn time_history(
    State(state): State<AppState>,
    ApiPath((id, file)): ApiPath<(Uuid, String)>,
    ApiQuery(query): ApiQuery<HistoryQuery>,
) -> Result<Response, ApiError> {
    let name = file
        .strip_suffix(".svg")
        .ok_or_else(|| ApiError::NotFound(format!("no plot {file:?}; plots end in .svg")))?;
    let columns = query
        .columns
        .as_deref()
        .map(plots::parse_columns)
        .transpose()?;
    let input = state.jobs.plot_series(id, name).await?;
    // The carbody series of a moving-force train: nothing to draw (422, as
    // for a map of a beam job), not a failure.
    if input.data.columns.is_empty() {
        return Err(ApiError::Unplottable(format!(
            "series `{name}` of this job has no columns to plot{}",
            if name == "carbody_acceleration" {
                " (a moving-force train has no carbodies)"
            } else {
                ""
            }
        )));
    }
    let request = HistoryRequest {
        columns: columns.as_deref(),
        window: Window {
            from: query.from,
            to: query.to,
        },
        ..HistoryRequest::new(&input.label)
    };
    Ok(svg(plots::time_history(&input.data, &request)?))
}

/// `GET /v1/jobs/{id}/plots/envelope.svg`: displacement and acceleration
/// envelopes of the first span, across the width at mid-span (a plate) or
/// along the span (a beam).
async fn envelope(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Response, ApiError> {
    let input = state.jobs.plot_envelopes(id).await?;
    let request = EnvelopeRequest {
        beam_span_length: beam_span_length(&state.jobs.get(id).await?.spec),
        ..EnvelopeRequest::new(&input.label)
    };
    Ok(svg(plots::envelope(&input.data, &request)?))
}

/// The span length of a beam job's spec as run (stored normalised, so every
/// field is present); `None` for a plate.
fn beam_span_length(spec: &str) -> Option<f64> {
    let spec: serde_json::Value = serde_json::from_str(spec).ok()?;
    let bridge = spec.get("bridge")?;
    (bridge.get("model")?.as_str()? == "beam")
        .then(|| bridge.get("span_length")?.as_f64())
        .flatten()
}

/// `GET /v1/jobs/{id}/plots/acceleration_map.svg?from=t0&to=t1`: mid-span
/// acceleration across the width against time (plate jobs; a beam job has
/// one probe across the width and is a 422).
async fn acceleration_map(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(query): ApiQuery<WindowQuery>,
) -> Result<Response, ApiError> {
    let input = state.jobs.plot_series(id, MAP_SERIES).await?;
    let request = MapRequest {
        window: Window {
            from: query.from,
            to: query.to,
        },
        ..MapRequest::new(&input.label)
    };
    Ok(svg(plots::acceleration_map(&input.data, &request)?))
}

/// `quantity=`, one of the row quantities.
#[derive(Debug, Deserialize)]
struct SweepQuery {
    quantity: Option<String>,
}

/// A curve from its `(speed, value)` points.
fn speed_curve(label: &str, points: impl Iterator<Item = (f64, f64)>) -> SpeedCurve<'_> {
    let (speeds, values) = points.unzip();
    SpeedCurve {
        label,
        speeds,
        values,
    }
}

/// `GET /v1/jobs/{id}/plots/sweep.svg?quantity=max_deck_acceleration`: a
/// sweep's peaks against speed over the runs finished so far: a curve per
/// train, the envelope, the limit of the check on that quantity and the
/// resonance speeds. 422 when no run has the quantity.
async fn sweep(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(query): ApiQuery<SweepQuery>,
) -> Result<Response, ApiError> {
    let quantity = query
        .quantity
        .unwrap_or_else(|| "max_deck_acceleration".to_owned());
    let Some(&quantity) = QUANTITIES.iter().find(|q| **q == quantity) else {
        return Err(ApiError::BadQuery(format!(
            "quantity must be one of {}, got {quantity:?}",
            QUANTITIES.join(", ")
        )));
    };
    let sweep = state.jobs.sweep(id).await?;
    let report = &sweep.report;
    let mut trains: Vec<&str> = Vec::new();
    for row in &report.rows {
        if !trains.contains(&row.train.as_str()) {
            trains.push(&row.train);
        }
    }
    let curves: Vec<SpeedCurve<'_>> = trains
        .iter()
        .map(|&train| {
            speed_curve(
                train,
                report
                    .rows
                    .iter()
                    .filter(|r| r.train == train)
                    .filter_map(|r| Some((r.speed_kmh, r.quantity(quantity)?))),
            )
        })
        .filter(|c| !c.values.is_empty())
        .collect();
    let envelope = speed_curve(
        "envelope",
        report
            .envelope
            .iter()
            .filter_map(|e| Some((e.speed_kmh, e.quantity(quantity)?))),
    );
    let (title, unit) = sweeps::quantity_title(quantity);
    let check = report.checks.iter().find(|c| c.quantity == Some(quantity));
    let limit_label = check.map(|c| format!("limit {}, {}", c.limit, c.clause));
    let request = SweepPlotRequest {
        label: &sweep.label,
        quantity_title: title,
        unit,
        curves,
        envelope: (!envelope.values.is_empty()).then_some(envelope),
        limit: check.zip(limit_label.as_deref()).map(|(c, l)| (c.limit, l)),
        resonances: report
            .resonances
            .iter()
            .map(|r| (r.speed_kmh, format!("{} i={}", r.train, r.i)))
            .collect(),
        size: Size::default(),
    };
    Ok(svg(plots::sweep_plot(&request)?))
}
