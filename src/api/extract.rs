//! Extractors whose rejections are [`ApiError`]s (problem+json), not
//! axum's plain-text ones.

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Path, Query, Request};
use axum::http::header;
use axum::http::request::Parts;
use serde::Deserialize;
use serde::de::DeserializeOwned;

use super::ApiError;
use super::query;

/// Path parameters; a malformed one is a 400.
pub(super) struct ApiPath<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiPath<T>
where
    S: Send + Sync,
    T: DeserializeOwned + Send,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let Path(value) = Path::<T>::from_request_parts(parts, state).await?;
        Ok(ApiPath(value))
    }
}

/// Query parameters ([`query`]): an unknown or repeated one is a 400, a
/// value that does not parse a 422.
pub(super) struct ApiQuery<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiQuery<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let Query(pairs) = Query::<Vec<(String, String)>>::from_request_parts(parts, state).await?;
        Ok(ApiQuery(query::from_pairs(pairs)?))
    }
}

/// The parameters of a resource that takes none: any is a 400.
#[derive(Debug, Deserialize)]
pub(super) struct NoParams {}

/// A JSON request body, within the body limit (413 beyond it). Only
/// `application/json` is taken (415 otherwise): the types a web page may
/// send cross-origin without a CORS preflight (`text/plain`, forms) are
/// refused, so no page a user visits can submit jobs to a local server.
pub(super) struct JsonBody(pub Bytes);

impl<S> FromRequest<S> for JsonBody
where
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let content_type = req
            .headers()
            .get(header::CONTENT_TYPE)
            .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
        if !content_type.as_deref().is_some_and(is_json) {
            let given = content_type.map_or_else(|| "none".to_owned(), |t| format!("{t:?}"));
            return Err(ApiError::UnsupportedMediaType(format!(
                "the body must be sent as Content-Type: application/json, got {given}"
            )));
        }
        Ok(JsonBody(Bytes::from_request(req, state).await?))
    }
}

/// `application/json`, in any case, with or without parameters (`charset`).
fn is_json(content_type: &str) -> bool {
    let essence = content_type.split(';').next().unwrap_or_default().trim();
    essence.eq_ignore_ascii_case("application/json")
}

#[cfg(test)]
mod tests {
    use super::is_json;

    #[test]
    fn only_application_json_is_json() {
        for t in [
            "application/json",
            "Application/JSON",
            "application/json; charset=utf-8",
        ] {
            assert!(is_json(t), "{t}");
        }
        for t in [
            "text/plain",
            "application/x-www-form-urlencoded",
            "multipart/form-data; boundary=x",
            "application/problem+json",
            "application/jsonx",
            "",
        ] {
            assert!(!is_json(t), "{t}");
        }
    }
}
