//! `GET /`: the page a browser shows of the run, without Foxglove: the terrain, trail and
//! coverage as a picture that refreshes, the robots, the cover times as a plot, the
//! status and controls. It is three files compiled into the binary (`page/`) and uses
//! the HTTP API as any client does: with an access token set it asks for the token and
//! sends it as `Authorization: Bearer`, never in a URL.
//!
//! What it asks for is bounded in rate and size: `GET /status` every
//! [`STATUS_EVERY_MS`] ms and `GET /snapshot/view.png` (at most
//! [`VIEW_MAX_SIDE`](super::snapshot::VIEW_MAX_SIDE) pixels a side) every
//! [`VIEW_EVERY_MS`] ms, one request of each at a time, none while the page is hidden.

use axum::http::header;
use axum::response::{IntoResponse, Response};

/// How often the page reads the status, milliseconds.
pub const STATUS_EVERY_MS: u32 = 500;

/// How often the page reads its picture, milliseconds.
pub const VIEW_EVERY_MS: u32 = 2000;

const INDEX: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/page.js");
const STYLE: &str = include_str!("page/page.css");

/// Only the page's own files and the API: no inline script, nothing from elsewhere, no
/// framing (a token is typed into this page).
const POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
     img-src 'self' blob:; connect-src 'self'; form-action 'none'; frame-ancestors 'none'; \
     base-uri 'none'";

fn file(content_type: &'static str, body: String) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, POLICY),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            (header::REFERRER_POLICY, "no-referrer"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// `GET /`.
pub async fn index() -> Response {
    file("text/html; charset=utf-8", INDEX.to_owned())
}

/// `GET /page.js`, with the poll intervals filled in.
pub async fn script() -> Response {
    file(
        "text/javascript; charset=utf-8",
        SCRIPT
            .replace("__STATUS_EVERY_MS__", &STATUS_EVERY_MS.to_string())
            .replace("__VIEW_EVERY_MS__", &VIEW_EVERY_MS.to_string()),
    )
}

/// `GET /page.css`.
pub async fn style() -> Response {
    file("text/css; charset=utf-8", STYLE.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_gets_its_intervals_and_the_page_loads_only_its_own_files() {
        assert!(SCRIPT.contains("__STATUS_EVERY_MS__") && SCRIPT.contains("__VIEW_EVERY_MS__"));
        assert!(INDEX.contains(r#"src="/page.js""#) && INDEX.contains(r#"href="/page.css""#));
        for text in [INDEX, SCRIPT, STYLE] {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
        // A token typed in goes in a header only: the field has no name, so no form
        // submission can carry it.
        assert!(!INDEX.contains(r#"name="token""#));
    }
}
