//! `/v1/trains` and `/v1/trains/{name}`: the train presets (docs/design-check-api.md).

use axum::Json;
use axum::http::Method;
use serde::Serialize;

use super::extract::ApiPath;
use super::{ApiError, Route, route};
use crate::model::presets::{self, Preset, PresetTrain};
use crate::model::train::CarParameters;
use crate::spec::{CarSpec, CarType};

pub(super) fn routes() -> Vec<Route> {
    vec![
        route(Method::GET, "/v1/trains", list),
        route(Method::GET, "/v1/trains/{name}", one),
    ]
}

/// One preset in the list.
#[derive(Debug, Serialize)]
struct Summary {
    name: &'static str,
    /// `moving_forces` or `sprung`.
    kind: &'static str,
    axle_count: usize,
    /// First to last axle, m.
    length: f64,
    /// Sum of the static axle loads, N.
    total_load: f64,
    source: &'static str,
}

#[derive(Debug, Serialize)]
struct Axle {
    offset: f64,
    force: f64,
}

/// One preset in full.
#[derive(Debug, Serialize)]
struct Full {
    #[serde(flatten)]
    summary: Summary,
    /// Moving forces: the forces as a spec gives them; sprung: the derived
    /// axle positions and static axle loads.
    axles: Vec<Axle>,
    #[serde(skip_serializing_if = "Option::is_none")]
    coach_length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    car_length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cars: Option<Vec<CarSpec>>,
}

fn summary(p: &Preset, loads: &[(f64, f64)]) -> Summary {
    Summary {
        name: p.name,
        kind: match p.train {
            PresetTrain::MovingForces(_) => "moving_forces",
            PresetTrain::Sprung { .. } => "sprung",
        },
        axle_count: loads.len(),
        length: loads.last().map_or(0.0, |l| l.0) - loads.first().map_or(0.0, |l| l.0),
        total_load: loads.iter().map(|l| l.1).sum(),
        source: p.source,
    }
}

#[derive(Debug, Serialize)]
struct List {
    trains: Vec<Summary>,
}

/// `GET /v1/trains`
async fn list() -> Json<List> {
    Json(List {
        trains: presets::all()
            .iter()
            .map(|p| summary(p, &p.axle_loads()))
            .collect(),
    })
}

/// `GET /v1/trains/{name}`: 404 for an unknown name.
async fn one(ApiPath(name): ApiPath<String>) -> Result<Json<Full>, ApiError> {
    let p = presets::preset(&name).ok_or_else(|| {
        ApiError::NotFound(format!(
            "no train preset `{name}`; presets: {}",
            presets::NAMES.join(", ")
        ))
    })?;
    let loads = p.axle_loads();
    let (car_length, cars) = match &p.train {
        PresetTrain::MovingForces(_) => (None, None),
        PresetTrain::Sprung { cars, car_length } => (
            Some(*car_length),
            Some(
                cars.iter()
                    .map(|&c: &CarParameters| CarSpec::explicit(CarType::Trailer, c))
                    .collect(),
            ),
        ),
    };
    Ok(Json(Full {
        summary: summary(&p, &loads),
        axles: loads
            .iter()
            .map(|&(offset, force)| Axle { offset, force })
            .collect(),
        coach_length: presets::hslm_coach_length(p.name),
        car_length,
        cars,
    }))
}
