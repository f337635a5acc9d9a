//! HTTP only (`openapi.yaml`): one router per resource, wire types, and one
//! [`ApiError`] mapped to `application/problem+json`. Handlers are thin:
//! extract, call [`crate::jobs`], shape the response.
//!
//! Every route is declared once, in [`routes`]: the router is built from
//! that list and the OpenAPI contract test reads it through [`route_table`].

mod error;
mod events;
mod extract;
mod jobs;
mod meta;
mod page;
mod plots;
mod query;
mod results;
mod sweeps;
mod trains;

use std::time::Duration;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::handler::Handler;
use axum::http::{HeaderValue, Method, header};
use axum::routing::{MethodFilter, MethodRouter};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::trace::{DefaultMakeSpan, DefaultOnResponse, TraceLayer};
use tracing::Level;

pub use error::ApiError;

use crate::jobs::Jobs;

/// What every handler can reach.
#[derive(Debug, Clone)]
pub struct AppState {
    pub jobs: Jobs,
}

/// HTTP settings, validated by [`Cors::parse`] and the config.
#[derive(Debug, Clone)]
pub struct HttpSettings {
    /// Largest accepted request body, bytes.
    pub body_limit: usize,
    pub cors: Cors,
}

/// Which browser origins may call the API.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Cors {
    /// No CORS headers at all (same-origin or non-browser clients only).
    Off,
    /// `*`
    Any,
    Origins(Vec<HeaderValue>),
}

impl Cors {
    /// From `--cors-origin` values: none, `*`, or a list of origins.
    pub fn parse(origins: &[String]) -> Result<Cors, String> {
        let origins: Vec<&str> = origins
            .iter()
            .map(|o| o.trim())
            .filter(|o| !o.is_empty())
            .collect();
        if origins.is_empty() {
            return Ok(Cors::Off);
        }
        if origins.contains(&"*") {
            return Ok(Cors::Any);
        }
        origins
            .into_iter()
            .map(|o| {
                HeaderValue::from_str(o.trim_end_matches('/'))
                    .map_err(|_| format!("invalid CORS origin {o:?}"))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Cors::Origins)
    }

    fn layer(&self) -> Option<CorsLayer> {
        let allow = match self {
            Cors::Off => return None,
            Cors::Any => AllowOrigin::any(),
            Cors::Origins(list) => AllowOrigin::list(list.clone()),
        };
        Some(
            CorsLayer::new()
                .allow_origin(allow)
                .allow_methods([Method::GET, Method::POST, Method::DELETE])
                .allow_headers([header::CONTENT_TYPE, header::ACCEPT])
                .expose_headers([header::LOCATION])
                .max_age(Duration::from_secs(3600)),
        )
    }
}

/// One route: method, path (axum and OpenAPI syntax) and handler.
pub(crate) struct Route {
    method: Method,
    path: &'static str,
    handler: MethodRouter<AppState>,
}

/// A route for one method.
fn route<H, T>(method: Method, path: &'static str, handler: H) -> Route
where
    H: Handler<T, AppState>,
    T: 'static,
{
    let filter = MethodFilter::try_from(method.clone()).expect("a standard HTTP method");
    Route {
        method,
        path,
        handler: axum::routing::on(filter, handler),
    }
}

/// Every route the server serves, by resource.
fn routes() -> Vec<Route> {
    [
        jobs::routes(),
        events::routes(),
        results::routes(),
        plots::routes(),
        sweeps::routes(),
        meta::routes(),
        page::routes(),
        trains::routes(),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// `(method, path)` of every route the server serves.
pub fn route_table() -> Vec<(Method, &'static str)> {
    routes().into_iter().map(|r| (r.method, r.path)).collect()
}

/// The whole HTTP application.
pub fn router(state: AppState, settings: &HttpSettings) -> Router {
    let mut router = Router::new();
    for r in routes() {
        router = router.route(r.path, r.handler);
    }
    let router = router
        .fallback(error::not_found)
        .method_not_allowed_fallback(error::method_not_allowed)
        .layer(DefaultBodyLimit::max(settings.body_limit))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(DefaultMakeSpan::new().level(Level::INFO))
                .on_response(DefaultOnResponse::new().level(Level::INFO))
                // A 5xx is logged once, by ApiError.
                .on_failure(()),
        );
    let router = match settings.cors.layer() {
        Some(cors) => router.layer(cors),
        None => router,
    };
    router.with_state(state)
}
