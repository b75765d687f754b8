//! The committed `openapi/openapi.json` must equal the document generated from the handlers.
//! Regenerate with `UPDATE_OPENAPI=1 cargo test -p mlemp-server --test openapi` (or
//! `mlemp-server --print-openapi > openapi/openapi.json`).

use std::path::PathBuf;

#[test]
fn committed_openapi_is_current() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../openapi/openapi.json");
    let generated = mlemp_server::openapi()
        .to_pretty_json()
        .expect("serialises")
        + "\n";
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(&path, &generated).expect("write openapi.json");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.json is stale: run `UPDATE_OPENAPI=1 cargo test -p mlemp-server --test openapi` and commit it"
    );
}

#[test]
fn diagnostics_schema_matches_the_core_record() {
    let api = serde_json::to_value(mlemp_server::openapi()).unwrap();
    let mut doc: Vec<String> = api["components"]["schemas"]["Diagnostics"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let mut core: Vec<String> = serde_json::to_value(mlemp_core::Diagnostics::default())
        .unwrap()
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    doc.sort();
    core.sort();
    assert_eq!(doc, core);
    let header: Vec<String> = mlemp_core::Diagnostics::CSV_HEADER
        .split(',')
        .map(str::to_string)
        .collect();
    let mut header_sorted = header.clone();
    header_sorted.sort();
    assert_eq!(header_sorted, core);
}

#[test]
fn openapi_is_3_1_with_bearer_security() {
    let api = serde_json::to_value(mlemp_server::openapi()).unwrap();
    assert!(api["openapi"].as_str().unwrap().starts_with("3.1"));
    assert_eq!(
        api["components"]["securitySchemes"]["bearer"]["scheme"],
        "bearer"
    );
    assert!(api["paths"]["/healthz"]["get"].get("security").is_none());
}
