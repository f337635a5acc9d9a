//! `/v1/jobs/{id}/sweep`: the report of a sweep job (JSON, or its rows as
//! CSV), from the runs stored so far.

use std::fmt::Write as _;

use axum::Json;
use axum::extract::State;
use axum::http::{Method, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use uuid::Uuid;

use super::extract::{ApiPath, ApiQuery};
use super::{ApiError, AppState, Route, route};
use crate::sweep::{QUANTITIES, SweepRow};

pub(super) fn routes() -> Vec<Route> {
    vec![route(Method::GET, "/v1/jobs/{id}/sweep", sweep)]
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Format {
    #[default]
    Json,
    Csv,
}

#[derive(Debug, Deserialize)]
struct SweepQuery {
    format: Option<Format>,
}

/// `GET /v1/jobs/{id}/sweep?format=json|csv`: 404 for a single-run job.
async fn sweep(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    ApiQuery(query): ApiQuery<SweepQuery>,
) -> Result<Response, ApiError> {
    let sweep = state.jobs.sweep(id).await?;
    Ok(match query.format.unwrap_or_default() {
        Format::Json => Json(sweep.document).into_response(),
        Format::Csv => (
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_owned()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("inline; filename=\"sweep-{id}.csv\""),
                ),
            ],
            rows_csv(&sweep.report.rows),
        )
            .into_response(),
    })
}

/// `train,speed_kmh` and the [`QUANTITIES`]; an empty field where a
/// quantity does not apply.
fn rows_csv(rows: &[SweepRow]) -> String {
    let mut out = String::from("train,speed_kmh");
    for q in QUANTITIES {
        out.push(',');
        out.push_str(q);
    }
    out.push('\n');
    for row in rows {
        out.push_str(&csv_field(&row.train));
        let _ = write!(out, ",{}", row.speed_kmh);
        for q in QUANTITIES {
            out.push(',');
            if let Some(v) = row.quantity(q) {
                let _ = write!(out, "{v:e}");
            }
        }
        out.push('\n');
    }
    out
}

/// RFC 4180: quoted when it holds a comma, quote or line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_csv_with_empty_fields_for_what_does_not_apply() {
        let row = SweepRow {
            train: "my \"fast\", train".into(),
            speed_kmh: 250.0,
            max_deck_displacement: 0.0125,
            max_deck_acceleration: 2.5,
            max_deck_twist: None,
            max_carbody_acceleration: None,
            min_contact_force: None,
            dynamic_factor: Some(0.25),
        };
        let csv = rows_csv(&[row]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "train,speed_kmh,max_deck_displacement,max_deck_acceleration,max_deck_twist,\
             max_carbody_acceleration,min_contact_force,dynamic_factor"
        );
        assert_eq!(
            lines[1],
            "\"my \"\"fast\"\", train\",250,1.25e-2,2.5e0,,,,2.5e-1"
        );
    }
}
