//! The web page (`assets/`), compiled into the binary so that the server
//! needs no files at run time. Plain HTML, CSS and JavaScript: no build
//! step, no external resources.

/// `GET /`: the page.
pub const INDEX_HTML: &str = include_str!("../../assets/index.html");
/// `GET /app.js`
pub const APP_JS: &str = include_str!("../../assets/app.js");
/// `GET /style.css`
pub const STYLE_CSS: &str = include_str!("../../assets/style.css");

/// One static file of the page.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Asset {
    /// The path it is served at, as referenced by the page.
    pub path: &'static str,
    /// The `Content-Type` to serve it with.
    pub content_type: &'static str,
    pub body: &'static str,
}

/// Every asset, for a router to serve in one loop.
pub const ASSETS: [Asset; 3] = [
    Asset {
        path: "/",
        content_type: "text/html; charset=utf-8",
        body: INDEX_HTML,
    },
    Asset {
        path: "/app.js",
        content_type: "text/javascript; charset=utf-8",
        body: APP_JS,
    },
    Asset {
        path: "/style.css",
        content_type: "text/css; charset=utf-8",
        body: STYLE_CSS,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_references_exactly_the_served_assets_and_nothing_external() {
        assert!(INDEX_HTML.contains("src=\"/app.js\""));
        assert!(INDEX_HTML.contains("href=\"/style.css\""));
        for asset in ASSETS {
            assert!(
                !asset.body.contains("http://") && !asset.body.contains("https://"),
                "{} loads something from outside",
                asset.path
            );
        }
    }

    #[test]
    fn the_form_is_prefilled_with_the_paper_plate_example() {
        assert!(INDEX_HTML.contains(r#"{"bridge": {"model": "plate"}}"#));
        assert!(APP_JS.contains(r#"{"bridge": {"model": "beam"}}"#));
    }
}
