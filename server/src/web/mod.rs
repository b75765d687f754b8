//! The browser app: `GET /` (job list and submit form), `GET /jobs/{id}` (one job, live; a
//! bookmarkable URL), `GET /assets/{name}` (its script and style), `GET /cases` and
//! `GET /cases/{name}` (the shipped scenes) and `GET /reference/ghia1982/{re}` (the published
//! centreline table the probe plot compares with). Every byte is embedded in the binary: no
//! CDN, no files beside it. The app itself calls the `/v1` API with the user's token.
//!
//! These routes are public (they serve no job data) and are not part of the OpenAPI
//! description; `docs/live-frames.md` documents what the job page reads from the websocket.

pub mod cases;

use crate::error::ApiError;
use crate::state::AppState;
use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// The page (one document for every app URL; the script picks the view from the path).
const INDEX_HTML: &str = include_str!("../../web/index.html");

/// An embedded static file.
struct Asset {
    name: &'static str,
    content_type: &'static str,
    body: &'static str,
}

/// The app's assets, served at `/assets/{name}`.
const ASSETS: &[Asset] = &[
    Asset {
        name: "app.css",
        content_type: "text/css; charset=utf-8",
        body: include_str!("../../web/app.css"),
    },
    Asset {
        name: "errors.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../../web/errors.js"),
    },
    Asset {
        name: "plot.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../../web/plot.js"),
    },
    Asset {
        name: "app.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../../web/app.js"),
    },
];

/// Scripts and styles only from this server, no inline code, connections to this server
/// (websocket included), images from canvases.
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; connect-src 'self' ws: wss:; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The app routes (merged into the main router in `app`).
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/", get(page))
        .route("/jobs/{id}", get(page))
        .route("/assets/{name}", get(asset))
        .route("/cases", get(case_list))
        .route("/cases/{name}", get(case))
        .route("/reference/ghia1982/{re}", get(ghia))
}

fn with_type(content_type: &'static str, body: impl IntoResponse) -> Response {
    let mut r = body.into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    r.headers_mut().insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    r
}

async fn page() -> Response {
    let mut r = with_type("text/html; charset=utf-8", INDEX_HTML);
    r.headers_mut().insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CSP),
    );
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    r
}

async fn asset(Path(name): Path<String>) -> Result<Response, ApiError> {
    let a = ASSETS
        .iter()
        .find(|a| a.name == name)
        .ok_or_else(|| ApiError::not_found("asset"))?;
    let mut r = with_type(a.content_type, a.body);
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    Ok(r)
}

/// One entry of `GET /cases`.
#[derive(serde::Serialize)]
struct CaseEntry<'a> {
    name: &'a str,
    description: String,
    url: String,
}

async fn case_list() -> Response {
    let list: Vec<CaseEntry> = cases::CASES
        .iter()
        .map(|c| CaseEntry {
            name: c.name,
            description: serde_json::from_str::<serde_json::Value>(c.json)
                .ok()
                .and_then(|v| v.get("description")?.as_str().map(str::to_string))
                .unwrap_or_default(),
            url: format!("/cases/{}", c.name),
        })
        .collect();
    axum::Json(list).into_response()
}

async fn case(Path(name): Path<String>) -> Result<Response, ApiError> {
    let name = name.strip_suffix(".json").unwrap_or(&name);
    let c = cases::get(name).ok_or_else(|| ApiError::not_found("case"))?;
    Ok(with_type("application/json", c.json))
}

/// Ghia, Ghia & Shin (1982) centrelines at `re`: `{label, u: {coord, value}, v: {coord, value}}`
/// (u(y) on x = 0.5, v(x) on y = 0.5, lid speed 1).
async fn ghia(Path(re): Path<String>) -> Result<Response, ApiError> {
    let table = re.parse::<u32>().ok().and_then(|re| {
        Some((
            mlemp_core::reference::ghia(re, 'u')?,
            mlemp_core::reference::ghia(re, 'v')?,
        ))
    });
    let (u, v) = table.ok_or_else(|| ApiError::not_found("Ghia et al. (1982) table at this Re"))?;
    Ok(axum::Json(serde_json::json!({
        "label": "Ghia et al. 1982",
        "u": { "coord": u.coord, "value": u.value },
        "v": { "coord": v.coord, "value": v.value },
    }))
    .into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_loads_only_embedded_assets() {
        for src in [
            "/assets/errors.js",
            "/assets/plot.js",
            "/assets/app.js",
            "/assets/app.css",
        ] {
            assert!(INDEX_HTML.contains(src), "index.html does not load {src}");
            let name = src.trim_start_matches("/assets/");
            assert!(ASSETS.iter().any(|a| a.name == name));
        }
        // nothing from another origin
        for text in std::iter::once(INDEX_HTML).chain(ASSETS.iter().map(|a| a.body)) {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
    }
}
