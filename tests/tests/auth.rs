//! With `--token`, every protected route (taken from the OpenAPI document, so a new route
//! cannot be forgotten) answers 401 without or with a wrong token; health and docs stay open.

use mlemp_tests::{TestServer, cavity};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn protected_routes_need_the_token() {
    let srv = TestServer::start_with(|c| c.token = Some("s3cret".into())).await;
    let api = serde_json::to_value(mlemp_server::openapi()).unwrap();
    let mut checked = 0;
    for (path, item) in api["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let url = srv.url(&path.replace("{id}", "jx").replace("{name}", "scene.json"));
            let protected = op.get("security").is_some();
            for auth in [None, Some("Bearer wrong"), Some("Basic czNjcmV0")] {
                let mut req = srv
                    .http
                    .request(method.to_uppercase().parse().unwrap(), &url);
                if let Some(a) = auth {
                    req = req.header("authorization", a);
                }
                let r = req.send().await.unwrap();
                let s = r.status().as_u16();
                if protected {
                    assert_eq!(s, 401, "{method} {path} with {auth:?}");
                    assert_eq!(r.headers()["www-authenticate"], "Bearer");
                    let p: serde_json::Value = r.json().await.unwrap();
                    assert_eq!(p["code"], "unauthorized");
                } else {
                    assert_ne!(s, 401, "{method} {path} is public");
                }
            }
            checked += usize::from(protected);
        }
    }
    assert!(checked >= 12, "{checked} protected operations");
    for open in ["/healthz", "/openapi.json", "/docs/"] {
        let r = srv.http.get(srv.url(open)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200, "{open}");
    }
    // with the token it works
    let r = srv
        .http
        .post(srv.url("/v1/jobs"))
        .bearer_auth("s3cret")
        .json(&cavity(8, 0.01))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 202);
    let r = srv
        .http
        .get(srv.url("/v1/version"))
        .bearer_auth("s3cret")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn docs_are_offline_and_cors_is_configurable() {
    let srv = TestServer::start_with(|c| c.cors_origins = vec!["http://example.test".into()]).await;
    let (s, ct, page) = srv.get_bytes("/docs/").await;
    assert_eq!(s, 200);
    assert!(ct.starts_with("text/html"));
    let html = String::from_utf8(page).unwrap();
    assert!(
        !html.contains("https://"),
        "docs page loads nothing from the network"
    );
    let (s, _, js) = srv.get_bytes("/docs/swagger-ui-bundle.js").await;
    assert_eq!(s, 200, "bundled assets are served locally");
    assert!(js.len() > 100_000);
    let (s, api) = srv.get_json("/openapi.json").await;
    assert_eq!(s, 200);
    assert!(api["openapi"].as_str().unwrap().starts_with("3.1"));
    let r = srv
        .http
        .request(reqwest::Method::OPTIONS, srv.url("/v1/jobs"))
        .header("origin", "http://example.test")
        .header("access-control-request-method", "POST")
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["access-control-allow-origin"],
        "http://example.test"
    );
    let r = srv
        .http
        .get(srv.url("/healthz"))
        .header("origin", "http://evil.test")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    srv.stop().await;
}
