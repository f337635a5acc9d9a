//! The web page: `/`, `/app.js` and `/style.css`, compiled into the binary
//! ([`crate::plots::assets`]).

use axum::http::{Method, header};

use super::{Route, route};
use crate::plots::assets::ASSETS;

pub(super) fn routes() -> Vec<Route> {
    ASSETS
        .into_iter()
        .map(|asset| {
            route(Method::GET, asset.path, move || async move {
                ([(header::CONTENT_TYPE, asset.content_type)], asset.body)
            })
        })
        .collect()
}
