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

/// The committed document's request body for `POST /v1/jobs` is the full scene schema: every
/// shipped case validates against it (so a client generated from `openapi.json` can submit
/// them), and a wrongly typed field does not.
#[test]
fn every_shipped_case_validates_as_the_submit_request_body() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let api: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("openapi/openapi.json")).expect("openapi.json"),
    )
    .expect("json");
    let body =
        &api["paths"]["/v1/jobs"]["post"]["requestBody"]["content"]["application/json"]["schema"];
    assert_eq!(body["$ref"], "#/components/schemas/Scene", "{body}");
    let schema = serde_json::json!({
        "$ref": "#/components/schemas/Scene",
        "components": api["components"].clone(),
    });
    let validator = jsonschema::validator_for(&schema).expect("a valid JSON schema");
    let mut n = 0;
    for entry in std::fs::read_dir(root.join("cases")).expect("cases/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let case: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("json");
        let errors: Vec<String> = validator
            .iter_errors(&case)
            .map(|e| e.to_string())
            .collect();
        assert!(errors.is_empty(), "{}: {errors:#?}", path.display());
        n += 1;
    }
    assert!(n >= 18, "only {n} cases found");
    assert!(!validator.is_valid(&serde_json::json!({"grid": {"nx": "many"}})));
    assert!(!validator.is_valid(&serde_json::json!({"schemes": {"g2p": "nearest"}})));
    assert!(!validator.is_valid(&serde_json::json!({"unknown_section": 1})));
}
