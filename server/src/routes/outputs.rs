//! Outputs of a job: fields (json | npy | vtk), particles (json | npy), result.json, probes and
//! the run-directory files (DESIGN sections 5 and 7). Finished jobs are served from the store
//! (byte-identical to a local run directory); running jobs from a snapshot taken after the
//! next step.

use crate::error::{ApiError, ApiResult, ErrorCode, Problem};
use crate::extract::{ApiPath, ApiQuery};
use crate::jobs::{FIELDS_BIN, FieldSource, FieldsError, PARTICLES_BIN, from_msgpack};
use crate::state::AppState;
use crate::store::StoreError;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use mlemp_api::FileList;
use mlemp_core::fields::FIELD_NAMES;
use mlemp_core::particles::Particles;
use mlemp_core::{Fields, format, output};
use serde::Deserialize;
use std::sync::Arc;
use utoipa::IntoParams;

/// Content type of JSON outputs.
pub const CT_JSON: &str = "application/json";
/// Content type of NumPy `.npy` outputs.
pub const CT_NPY: &str = "application/x-npy";
/// Content type of legacy VTK outputs.
pub const CT_VTK: &str = "application/x-vtk";
/// Content type of CSV outputs.
pub const CT_CSV: &str = "text/csv; charset=utf-8";

fn bytes(ct: &'static str, filename: Option<&str>, body: Vec<u8>) -> Response {
    let mut r = (StatusCode::OK, body).into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(ct));
    if let Some(f) = filename
        && let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{f}\""))
    {
        r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
    }
    r
}

/// Content type of a run-directory file.
pub fn content_type(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("json") => CT_JSON,
        Some("npy") => CT_NPY,
        Some("vtk") => CT_VTK,
        Some("csv") => CT_CSV,
        _ => "application/octet-stream",
    }
}

async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> ApiResult<T> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(ApiError::internal)
}

/// A store error for job `id`: a failed checksum marks the job damaged (410 `corrupt_result`).
fn store_error(state: &AppState, id: &str, e: StoreError) -> ApiError {
    if matches!(e, StoreError::Corrupt(_)) {
        state.jobs.mark_damaged(id);
    }
    ApiError::from(e)
}

/// A damaged job answers 410 for every stored output, even those whose own bytes still pass.
fn refuse_damaged(state: &AppState, id: &str) -> ApiResult<()> {
    if state.jobs.is_damaged(id) {
        return Err(ApiError::corrupt("a stored value of this job"));
    }
    Ok(())
}

async fn stored_file(state: &AppState, id: &str, name: &'static str) -> ApiResult<Option<Vec<u8>>> {
    refuse_damaged(state, id)?;
    let store = state.jobs.store().clone();
    let jid = id.to_string();
    blocking(move || store.get_file(&jid, name))
        .await?
        .map_err(|e| store_error(state, id, e))
}

/// Decode a stored MessagePack file; undecodable bytes that passed the checksum are a bug,
/// but are still refused as corrupt rather than served.
async fn decode<T: serde::de::DeserializeOwned + Send + 'static>(
    state: &AppState,
    id: &str,
    b: Vec<u8>,
) -> ApiResult<T> {
    blocking(move || from_msgpack::<T>(&b))
        .await?
        .map_err(|e| store_error(state, id, StoreError::Corrupt(e.to_string())))
}

/// Middleware for the output routes: a strong `ETag` (the quoted SHA-256 of the body) on every
/// 200, and 304 when `If-None-Match` lists it (or is `*`).
pub async fn etag(req: Request, next: Next) -> Response {
    let inm = req
        .headers()
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let resp = next.run(req).await;
    if resp.status() != StatusCode::OK {
        return resp;
    }
    let (mut parts, body) = resp.into_parts();
    let Ok(bytes) = axum::body::to_bytes(body, usize::MAX).await else {
        return ApiError::internal("buffering a response body").into_response();
    };
    let tag = format!("\"{}\"", crate::store::sha256_hex(&bytes));
    let matched = inm.is_some_and(|v| {
        v.split(',')
            .map(str::trim)
            .any(|t| t == "*" || t == tag || t.strip_prefix("W/") == Some(tag.as_str()))
    });
    if let Ok(v) = HeaderValue::from_str(&tag) {
        parts.headers.insert(header::ETAG, v);
    }
    if matched {
        let mut r = StatusCode::NOT_MODIFIED.into_response();
        for h in [
            header::ETAG,
            header::CONTENT_TYPE,
            header::CONTENT_DISPOSITION,
        ] {
            if let Some(v) = parts.headers.get(&h) {
                r.headers_mut().insert(h, v.clone());
            }
        }
        return r;
    }
    Response::from_parts(parts, axum::body::Body::from(bytes))
}

fn fields_error(e: FieldsError) -> ApiError {
    match e {
        FieldsError::NotFound => ApiError::not_found("job"),
        FieldsError::NotStarted => ApiError::conflict(
            ErrorCode::NotStarted,
            "the job has not started yet: no fields",
        ),
        FieldsError::Store(e) => ApiError::from(e),
    }
}

fn no_output() -> ApiError {
    ApiError::conflict(
        ErrorCode::NoOutput,
        "the job ended without output fields (see its result)",
    )
}

/// Encodings of the fields route.
#[derive(Debug, utoipa::ToSchema)]
#[schema(rename_all = "snake_case")]
#[allow(dead_code)]
pub enum FieldFormat {
    /// `{grid, t, step, averaged, fields}` JSON.
    Json,
    /// One field, NumPy .npy (needs `name`).
    Npy,
    /// Legacy VTK STRUCTURED_POINTS.
    Vtk,
}

/// Encodings of the particles route.
#[derive(Debug, utoipa::ToSchema)]
#[schema(rename_all = "snake_case")]
#[allow(dead_code)]
pub enum ParticleFormat {
    /// `{x, y, u, v}` JSON.
    Json,
    /// NumPy .npy, N x 4.
    Npy,
}

/// Query of the fields route.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FieldsQuery {
    /// json | npy | vtk. Default: json.
    #[param(value_type = Option<FieldFormat>)]
    pub format: Option<String>,
    /// u | v | p | speed | vorticity: required for npy; for json and vtk it selects one field
    /// (default: all).
    #[param(value_type = Option<mlemp_core::fields::FieldKind>)]
    pub name: Option<String>,
}

/// Fields of a job, sampled at cell centres (DESIGN section 5).
///
/// `json`: `{grid:{nx,ny,x0,y0,dx,dy}, t, step, averaged, fields:{u,v,p,speed,vorticity}}`
/// (solid cells null); `npy`: one field, little-endian float64, shape (ny, nx); `vtk`: legacy
/// STRUCTURED_POINTS. A finished job serves its final (run-directory) fields, a running job
/// the state after its next step.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/fields", tag = "outputs",
    params(("id" = String, Path, description = "Job id"), FieldsQuery),
    responses(
        (status = 200, description = "Fields", content(
            (Object = "application/json"),
            (Vec<u8> = "application/x-npy"),
            (String = "application/x-vtk"),
        )),
        (status = 400, description = "Bad format or name", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "No fields yet (queued) or none (job ended without output)", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn fields(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<FieldsQuery>,
) -> ApiResult<Response> {
    let fmt = fmt_static(q.format.as_deref().unwrap_or("json"));
    if q.format
        .as_deref()
        .is_some_and(|f| !["json", "npy", "vtk"].contains(&f))
    {
        return Err(ApiError::bad_request(
            ErrorCode::InvalidFormat,
            "format must be json, npy or vtk",
        ));
    }
    let name: Option<&'static str> = match q.name.as_deref() {
        None | Some("") => None,
        Some(n) => Some(
            FIELD_NAMES
                .iter()
                .copied()
                .find(|f| *f == n)
                .ok_or_else(|| {
                    ApiError::bad_request(
                        ErrorCode::InvalidField,
                        format!("unknown field `{n}` (u | v | p | speed | vorticity)"),
                    )
                })?,
        ),
    };
    if fmt == "npy" && name.is_none() {
        return Err(ApiError::bad_request(
            ErrorCode::MissingField,
            "format=npy needs name=u|v|p|speed|vorticity",
        ));
    }
    let src = state.jobs.field_source(&id).await.map_err(fields_error)?;
    let fields: Arc<Fields> = match src {
        FieldSource::Snapshot(s) => Arc::new(s.fields.clone()),
        FieldSource::Stored(_) => {
            // the run-directory files themselves where they are what was asked for
            let file: Option<&'static str> = match (fmt, name) {
                ("json", None) => Some("fields.json"),
                ("vtk", None) => Some("fields.vtk"),
                ("npy", Some("u")) => Some("u.npy"),
                ("npy", Some("v")) => Some("v.npy"),
                ("npy", Some("p")) => Some("p.npy"),
                _ => None,
            };
            if let Some(f) = file {
                let body = stored_file(&state, &id, f).await?.ok_or_else(no_output)?;
                return Ok(bytes(content_type(f), (fmt != "json").then_some(f), body));
            }
            let b = stored_file(&state, &id, FIELDS_BIN)
                .await?
                .ok_or_else(no_output)?;
            Arc::new(decode::<Fields>(&state, &id, b).await?)
        }
    };
    blocking(move || encode_fields(&fields, fmt, name)).await?
}

fn fmt_static(f: &str) -> &'static str {
    match f {
        "npy" => "npy",
        "vtk" => "vtk",
        _ => "json",
    }
}

fn encode_fields(f: &Fields, fmt: &'static str, name: Option<&'static str>) -> ApiResult<Response> {
    match (fmt, name) {
        ("npy", Some(n)) => {
            let b = format::field_npy(f, n).ok_or_else(|| {
                ApiError::bad_request(ErrorCode::InvalidField, format!("no field `{n}`"))
            })?;
            Ok(bytes(CT_NPY, Some(&format!("{n}.npy")), b))
        }
        ("vtk", n) => {
            let names: Vec<&str> = n.into_iter().collect();
            Ok(bytes(
                CT_VTK,
                Some("fields.vtk"),
                format::vtk(f, &names).into_bytes(),
            ))
        }
        (_, None) => Ok(bytes(CT_JSON, None, output::fields_json(f).into_bytes())),
        (_, Some(n)) => {
            let mut v = serde_json::to_value(f).map_err(ApiError::internal)?;
            if let Some(obj) = v.get_mut("fields").and_then(|x| x.as_object_mut()) {
                obj.retain(|k, _| k == n);
            }
            Ok(bytes(
                CT_JSON,
                None,
                serde_json::to_vec(&v).map_err(ApiError::internal)?,
            ))
        }
    }
}

/// Query of the particles route.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ParticlesQuery {
    /// json | npy. Default: json.
    #[param(value_type = Option<ParticleFormat>)]
    pub format: Option<String>,
}

/// Particles of a job: JSON `{x:[], y:[], u:[], v:[]}` or npy (N x 4: x, y, u, v).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/particles", tag = "outputs",
    params(("id" = String, Path, description = "Job id"), ParticlesQuery),
    responses(
        (status = 200, description = "Particles", content((Object = "application/json"), (Vec<u8> = "application/x-npy"))),
        (status = 400, description = "Bad format", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "No particles yet, or none", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn particles(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<ParticlesQuery>,
) -> ApiResult<Response> {
    let fmt = fmt_static(q.format.as_deref().unwrap_or("json"));
    if q.format
        .as_deref()
        .is_some_and(|f| f != "json" && f != "npy")
    {
        return Err(ApiError::bad_request(
            ErrorCode::InvalidFormat,
            "format must be json or npy",
        ));
    }
    let src = state.jobs.field_source(&id).await.map_err(fields_error)?;
    let parts: Arc<Particles> = match src {
        FieldSource::Snapshot(s) => Arc::new(s.particles.clone()),
        FieldSource::Stored(_) => {
            let b = stored_file(&state, &id, PARTICLES_BIN)
                .await?
                .ok_or_else(no_output)?;
            Arc::new(decode::<Particles>(&state, &id, b).await?)
        }
    };
    blocking(move || {
        if fmt == "npy" {
            Ok(bytes(
                CT_NPY,
                Some("particles.npy"),
                format::particles_npy(&parts),
            ))
        } else {
            let body = serde_json::to_vec(
                &serde_json::json!({ "x": parts.x, "y": parts.y, "u": parts.u, "v": parts.v }),
            )
            .map_err(ApiError::internal)?;
            Ok(bytes(CT_JSON, None, body))
        }
    })
    .await?
}

async fn finished_file(state: &AppState, id: &str, name: &'static str) -> ApiResult<Vec<u8>> {
    let jobs = state.jobs.clone();
    let jid = id.to_string();
    let job = blocking(move || jobs.get(&jid))
        .await?
        .map_err(|e| store_error(state, id, e))?
        .ok_or_else(|| ApiError::not_found("job"))?;
    if !job.status.is_final() {
        return Err(ApiError::conflict(
            ErrorCode::JobNotFinished,
            "the job has not finished yet",
        ));
    }
    stored_file(state, id, name)
        .await?
        .ok_or_else(|| ApiError::not_found(name))
}

/// result.json of a finished job (DESIGN section 7).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/result", tag = "outputs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "result.json", body = Object),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn result(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Response> {
    Ok(bytes(
        CT_JSON,
        None,
        finished_file(&state, &id, "result.json").await?,
    ))
}

/// Line probes of a finished job: `{name: {x:[], y:[], u:[], v:[], p:[]}}` (result.json `probes`).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/probes", tag = "outputs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "Probes", body = Object),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn probes(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Response> {
    let b = finished_file(&state, &id, "result.json").await?;
    let v: serde_json::Value = serde_json::from_slice(&b)
        .map_err(|e| store_error(&state, &id, StoreError::Corrupt(e.to_string())))?;
    let probes = v
        .get("probes")
        .cloned()
        .unwrap_or_else(|| serde_json::json!({}));
    Ok(bytes(
        CT_JSON,
        None,
        serde_json::to_vec(&probes).map_err(ApiError::internal)?,
    ))
}

/// List the run-directory files of a finished job.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/files", tag = "outputs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "File names", body = FileList),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn files(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<axum::Json<FileList>> {
    refuse_damaged(&state, &id)?;
    let jobs = state.jobs.clone();
    let jid = id.clone();
    let names = blocking(
        move || -> Result<Option<Vec<String>>, crate::store::StoreError> {
            let id = jid;
            let Some(job) = jobs.get(&id)? else {
                return Ok(None);
            };
            if !job.status.is_final() {
                return Ok(Some(Vec::new()));
            }
            let stored = jobs.store().list_files(&id)?;
            Ok(Some(
                output::ALL_RUN_FILES
                    .iter()
                    .filter(|f| stored.iter().any(|s| s == *f))
                    .map(|f| f.to_string())
                    .collect(),
            ))
        },
    )
    .await?
    .map_err(|e| store_error(&state, &id, e))?
    .ok_or_else(|| ApiError::not_found("job"))?;
    Ok(axum::Json(FileList { files: names }))
}

/// One run-directory file of a finished job, byte-identical to what a local
/// `mlemp-client run` writes for the same scene.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/files/{name}", tag = "outputs",
    params(("id" = String, Path, description = "Job id"), ("name" = String, Path, description = "scene.json | result.json | diagnostics.csv | fields.json | fields.vtk | u.npy | v.npy | p.npy | points.csv (scenes with output.points)")),
    responses(
        (status = 200, description = "The file", content((Object = "application/json"), (String = "text/csv"), (String = "application/x-vtk"), (Vec<u8> = "application/x-npy"))),
        (status = 404, description = "No such job or file", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn file(
    State(state): State<AppState>,
    ApiPath((id, name)): ApiPath<(String, String)>,
) -> ApiResult<Response> {
    let Some(n) = output::ALL_RUN_FILES.iter().copied().find(|f| *f == name) else {
        return Err(ApiError::not_found("file"));
    };
    let body = finished_file(&state, &id, n).await?;
    Ok(bytes(content_type(n), Some(n), body))
}
