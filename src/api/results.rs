//! `/v1/jobs/{id}/results`, `/v1/jobs/{id}/results/{series}` (JSON or CSV,
//! decimated and windowed) and `/v1/jobs/{id}/envelopes`.

use std::fmt::Write as _;

use axum::Json;
use axum::extract::State;
use axum::http::{Method, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use uuid::Uuid;

use super::extract::{ApiPath, ApiQuery, NoParams};
use super::jobs::stored_spec;
use super::{ApiError, AppState, Route, route};
use crate::jobs::{JobError, StoredSeries};

pub(super) fn routes() -> Vec<Route> {
    vec![
        route(Method::GET, "/v1/jobs/{id}/results", results_index),
        route(Method::GET, "/v1/jobs/{id}/results/{series}", series),
        route(Method::GET, "/v1/jobs/{id}/envelopes", envelopes),
    ]
}

/// A stored JSON document, sent as it is.
fn json_text(body: String) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

/// `GET /v1/jobs/{id}/results`: 409 unless the job succeeded. The stored
/// index with the `warnings` of the spec as run, the same the job resource
/// gives (both are [`crate::spec::Spec::warnings`] of the stored spec).
async fn results_index(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
) -> Result<Response, ApiError> {
    let index = state.jobs.results(id).await?;
    let warnings = stored_spec(&state.jobs.get(id).await?)?.warnings();
    let mut index: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&index)?;
    index.insert("warnings".to_owned(), serde_json::to_value(warnings)?);
    Ok(Json(index).into_response())
}

/// The series names of a result index.
#[derive(Debug, Deserialize)]
struct SeriesNames {
    series: Vec<String>,
}

/// A 404 for a series the job does not have, listing the ones it has.
async fn unknown_series(state: &AppState, id: Uuid, name: &str) -> ApiError {
    let index = match state.jobs.results(id).await {
        Ok(index) => index,
        Err(e) => return e.into(),
    };
    match serde_json::from_str::<SeriesNames>(&index) {
        Ok(names) => ApiError::NotFound(format!(
            "job {id} has no series {name:?}; its series are {}",
            names.series.join(", ")
        )),
        Err(e) => e.into(),
    }
}

/// `GET /v1/jobs/{id}/envelopes`: 409 unless the job succeeded.
async fn envelopes(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(NoParams {}): ApiQuery<NoParams>,
) -> Result<Response, ApiError> {
    Ok(json_text(state.jobs.envelopes(id).await?))
}

/// `format=json|csv` of the routes that offer CSV.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum Format {
    #[default]
    Json,
    Csv,
}

#[derive(Debug, Deserialize)]
struct SeriesQuery {
    format: Option<Format>,
    every: Option<usize>,
    from: Option<f64>,
    to: Option<f64>,
}

/// Which stored steps a request keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Selection {
    every: usize,
    from: f64,
    to: f64,
}

impl TryFrom<&SeriesQuery> for Selection {
    type Error = ApiError;
    fn try_from(q: &SeriesQuery) -> Result<Self, ApiError> {
        let every = q.every.unwrap_or(1);
        if every == 0 {
            return Err(ApiError::BadQuery("every must be at least 1".to_owned()));
        }
        let from = q.from.unwrap_or(f64::NEG_INFINITY);
        let to = q.to.unwrap_or(f64::INFINITY);
        if from.is_nan() || to.is_nan() {
            return Err(ApiError::BadQuery("from and to must be numbers".to_owned()));
        }
        if from > to {
            return Err(ApiError::BadQuery(format!(
                "from ({from}) must not be after to ({to})"
            )));
        }
        Ok(Selection { every, from, to })
    }
}

impl Selection {
    /// Indices of the steps with `from <= t <= to`, then every `every`-th
    /// of those, starting with the first.
    fn indices(&self, t: &[f64]) -> Vec<usize> {
        t.iter()
            .enumerate()
            .filter(|(_, t)| (self.from..=self.to).contains(*t))
            .map(|(i, _)| i)
            .step_by(self.every)
            .collect()
    }
}

#[derive(Debug, Serialize)]
struct SeriesBody<'a> {
    name: &'a str,
    unit: &'a str,
    t: Vec<f64>,
    columns: Vec<ColumnBody<'a>>,
}

#[derive(Debug, Serialize)]
struct ColumnBody<'a> {
    label: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    probe: Option<&'a serde_json::Value>,
    values: Vec<f64>,
}

/// `GET /v1/jobs/{id}/results/{series}?format=json|csv&every=k&from=t0&to=t1`
/// (`format` in any case)
async fn series(
    State(state): State<AppState>,
    ApiPath((id, name)): ApiPath<(Uuid, String)>,
    ApiQuery(query): ApiQuery<SeriesQuery>,
) -> Result<Response, ApiError> {
    let selection = Selection::try_from(&query)?;
    let stored = match state.jobs.series(id, &name).await {
        Err(JobError::UnknownSeries { .. }) => return Err(unknown_series(&state, id, &name).await),
        stored => stored?,
    };
    let keep = selection.indices(&stored.t);
    Ok(match query.format.unwrap_or_default() {
        Format::Json => Json(series_body(&stored, &keep)).into_response(),
        Format::Csv => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_owned()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("inline; filename=\"{}.csv\"", stored.name),
                ),
            ],
            series_csv(&stored, &keep),
        )
            .into_response(),
    })
}

fn pick(values: &[f64], keep: &[usize]) -> Vec<f64> {
    keep.iter()
        .filter_map(|&i| values.get(i).copied())
        .collect()
}

fn series_body<'a>(s: &'a StoredSeries, keep: &[usize]) -> SeriesBody<'a> {
    SeriesBody {
        name: &s.name,
        unit: &s.unit,
        t: pick(&s.t, keep),
        columns: s
            .columns
            .iter()
            .map(|c| ColumnBody {
                label: &c.label,
                probe: c.probe.as_ref(),
                values: pick(&c.values, keep),
            })
            .collect(),
    }
}

/// `t,<label>,...` then one row per kept step (RFC 4180 quoting).
fn series_csv(s: &StoredSeries, keep: &[usize]) -> String {
    let mut out = String::with_capacity(keep.len() * (s.columns.len() + 1) * 14 + 64);
    out.push('t');
    for c in &s.columns {
        out.push(',');
        out.push_str(&csv_field(&c.label));
    }
    out.push('\n');
    for &i in keep {
        write_number(&mut out, s.t[i]);
        for c in &s.columns {
            out.push(',');
            write_number(&mut out, c.values.get(i).copied().unwrap_or(f64::NAN));
        }
        out.push('\n');
    }
    out
}

/// RFC 4180: quoted when it holds a comma, quote or line break.
pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Shortest round-tripping text; exponent form for very small or large values.
pub(super) fn write_number(out: &mut String, v: f64) {
    let a = v.abs();
    if v == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobs::StoredColumn;
    use proptest::prelude::*;

    fn sel(every: usize, from: f64, to: f64) -> Selection {
        Selection { every, from, to }
    }

    #[test]
    fn window_then_every_kth() {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.5).collect();
        assert_eq!(
            sel(1, f64::NEG_INFINITY, f64::INFINITY).indices(&t).len(),
            10
        );
        assert_eq!(
            sel(3, f64::NEG_INFINITY, f64::INFINITY).indices(&t),
            [0, 3, 6, 9]
        );
        assert_eq!(sel(2, 1.0, 3.0).indices(&t), [2, 4, 6]);
        assert!(sel(1, 10.0, 20.0).indices(&t).is_empty());
    }

    #[test]
    fn bad_queries_are_refused() {
        let q = |every, from, to| SeriesQuery {
            format: None,
            every,
            from,
            to,
        };
        assert!(Selection::try_from(&q(Some(0), None, None)).is_err());
        assert!(Selection::try_from(&q(None, Some(2.0), Some(1.0))).is_err());
        assert!(Selection::try_from(&q(None, Some(f64::NAN), None)).is_err());
        assert!(Selection::try_from(&q(Some(5), Some(1.0), Some(1.0))).is_ok());
    }

    #[test]
    fn csv_has_a_header_and_one_row_per_kept_step() {
        let s = StoredSeries {
            name: "contact_force".into(),
            unit: "N".into(),
            t: vec![0.0, 0.1, 0.2],
            columns: vec![
                StoredColumn {
                    label: "car0 axle0 left".into(),
                    probe: None,
                    values: vec![1.0, 2.5, -3e-7],
                },
                StoredColumn {
                    label: "odd, \"label\"".into(),
                    probe: None,
                    values: vec![4.0, 5.0, 6.0],
                },
            ],
        };
        let csv = series_csv(&s, &[0, 2]);
        assert_eq!(
            csv,
            "t,car0 axle0 left,\"odd, \"\"label\"\"\"\n0,1,4\n0.2,-3e-7,6\n"
        );
    }

    proptest! {
        #[test]
        fn numbers_round_trip_through_csv(v in proptest::num::f64::NORMAL | proptest::num::f64::ZERO) {
            let mut s = String::new();
            write_number(&mut s, v);
            prop_assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }

        #[test]
        fn every_keeps_ceil_n_over_k(n in 0usize..500, k in 1usize..50) {
            let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let kept = sel(k, f64::NEG_INFINITY, f64::INFINITY).indices(&t);
            prop_assert_eq!(kept.len(), n.div_ceil(k));
            prop_assert!(kept.iter().all(|i| i % k == 0));
        }
    }
}
