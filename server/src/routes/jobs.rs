//! `/v1/jobs`: submit (202 + Location, Idempotency-Key), list (status filter, cursor
//! pagination), get, cancel (`POST .../cancel`, idempotent), delete (finished jobs only).

use crate::error::{ApiError, ApiResult, ErrorCode, FieldError, Problem};
use crate::extract::{ApiPath, ApiQuery};
use crate::jobs::model::{Job, JobStatus};
use crate::jobs::{Deleted, SubmitError};
use crate::state::AppState;
use crate::time::now_ms;
use axum::Json;
use axum::body::Body;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;
use mlemp_api::JobPage;
use mlemp_core::Scene;
use serde::Deserialize;
use utoipa::IntoParams;

/// Scene size limits of this server (422 `scene_too_large` beyond them).
fn check_limits(state: &AppState, scene: &Scene) -> Vec<FieldError> {
    let c = &state.cfg;
    let mut errors = Vec::new();
    let cells = (scene.grid.nx as u128) * (scene.grid.ny as u128);
    if cells > u128::from(c.max_cells) {
        errors.push(FieldError {
            pointer: "/grid".into(),
            message: format!(
                "nx * ny = {cells} cells exceeds this server's limit of {}",
                c.max_cells
            ),
            value: serde_json::json!({ "nx": scene.grid.nx, "ny": scene.grid.ny }),
        });
    }
    let particles = cells * scene.particles.per_cell as u128;
    if particles > u128::from(c.max_particles) {
        errors.push(FieldError {
            pointer: "/particles/per_cell".into(),
            message: format!(
                "{particles} initial particles exceeds this server's limit of {}",
                c.max_particles
            ),
            value: serde_json::json!(scene.particles.per_cell),
        });
    }
    if scene.stop.max_steps > c.max_steps {
        errors.push(FieldError {
            pointer: "/stop/max_steps".into(),
            message: format!("exceeds this server's limit of {} steps", c.max_steps),
            value: serde_json::json!(scene.stop.max_steps),
        });
    }
    errors
}

/// Read and discard what a client still sends after an oversized body was refused (at most
/// 16 x the limit, for at most 5 s), so that it receives the 413 instead of a reset connection.
async fn drain(mut stream: axum::body::BodyDataStream, limit: usize) {
    let cap = limit.saturating_mul(16);
    let _ = tokio::time::timeout(std::time::Duration::from_secs(5), async {
        let mut seen = 0usize;
        while let Some(Ok(chunk)) = stream.next().await {
            seen += chunk.len();
            if seen > cap {
                break;
            }
        }
    })
    .await;
}

fn is_json(ct: &str) -> bool {
    let mime = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    mime == "application/json" || (mime.starts_with("application/") && mime.ends_with("+json"))
}

fn accepted(job: Job, replayed: bool) -> Response {
    let mut resp = (StatusCode::ACCEPTED, Json(&job)).into_response();
    if let Ok(v) = HeaderValue::from_str(&job.links.self_) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    if replayed {
        resp.headers_mut()
            .insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    resp
}

/// Submit a scene.
///
/// The body is a scene (DESIGN section 3). It is validated completely: a 422 lists every
/// problem by JSON pointer. With an `Idempotency-Key` header, repeating the same body returns
/// the same job (header `Idempotent-Replayed: true`); a different body with a used key is a 409.
#[utoipa::path(
    post, path = "/v1/jobs", tag = "jobs",
    request_body(content = mlemp_core::Scene, content_type = "application/json", description = "A scene (see cases/*.json); every field has a default. The gate (422) also applies the compatibility and magnitude rules of docs/scene-rules.md, which a JSON schema cannot express"),
    params(("Idempotency-Key" = Option<String>, Header, min_length = 1, max_length = 256, pattern = "^[\\x21-\\x7E]{1,256}$", description = "Makes retries safe: same key + same body -> same job. 1-256 visible ASCII characters")),
    responses(
        (status = 202, description = "Queued", body = Job, headers(("Location" = String, description = "The job's URL"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Idempotency key reused with a different body", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scene, every error by pointer", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Queue full (see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn submit(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let limit = state.cfg.max_body_bytes;
    if let Some(ct) = headers.get(header::CONTENT_TYPE)
        && !ct.to_str().is_ok_and(is_json)
    {
        return Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ErrorCode::UnsupportedMediaType,
            "the body must be application/json",
        ));
    }
    let too_large = || {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            ErrorCode::BodyTooLarge,
            format!("the body exceeds {limit} bytes"),
        )
    };
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        drain(body.into_data_stream(), limit).await;
        return Err(too_large());
    }
    let mut stream = body.into_data_stream();
    let mut bytes = Vec::new();
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|_| {
            ApiError::bad_request(
                ErrorCode::BodyUnreadable,
                "the request body could not be read in time",
            )
        })?;
        if bytes.len() + chunk.len() > limit {
            drain(stream, limit).await;
            return Err(too_large());
        }
        bytes.extend_from_slice(&chunk);
    }
    let key = match headers.get("idempotency-key") {
        None => None,
        Some(v) => match v.to_str() {
            Ok(s) if (1..=256).contains(&s.len()) && s.bytes().all(|b| b.is_ascii_graphic()) => {
                Some(s.to_string())
            }
            _ => {
                return Err(ApiError::bad_request(
                    ErrorCode::InvalidIdempotencyKey,
                    "Idempotency-Key must be 1-256 visible ASCII characters",
                ));
            }
        },
    };
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        ApiError::bad_request(
            ErrorCode::MalformedJson,
            format!("the body is not UTF-8: {e}"),
        )
    })?;
    // the raw text goes to the core's gate (it sees duplicate keys and NaN literals); a body
    // that is not even JSON syntax is a 400 carrying the gate's errors
    let scene = Scene::from_json(text).map_err(|errs| {
        let errors: Vec<FieldError> = errs.into_iter().map(FieldError::from).collect();
        if serde_json::from_str::<serde::de::IgnoredAny>(text).is_err() {
            let mut e = ApiError::bad_request(
                ErrorCode::MalformedJson,
                "the body is not valid JSON (see errors)",
            );
            e.errors = errors;
            e
        } else {
            ApiError::invalid_scene(errors)
        }
    })?;
    let limits = check_limits(&state, &scene);
    if !limits.is_empty() {
        let mut e = ApiError::invalid_scene(limits);
        e.code = ErrorCode::SceneTooLarge;
        e.detail = "the scene exceeds this server's size limits".into();
        return Err(e);
    }
    let jobs = state.jobs.clone();
    let body = bytes;
    let res = tokio::task::spawn_blocking(move || jobs.submit(&scene, &body, key.as_deref()))
        .await
        .map_err(ApiError::internal)?;
    match res {
        Ok((job, created)) => Ok(accepted(job.view(now_ms()), !created)),
        Err(SubmitError::QueueFull { queued }) => {
            let mut e = ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                ErrorCode::QueueFull,
                format!("{queued} jobs are queued (the limit); retry later"),
            );
            e.retry_after = Some(state.jobs.drain_estimate_s());
            Err(e)
        }
        Err(SubmitError::KeyReused { job_id }) => Err(ApiError::conflict(
            ErrorCode::IdempotencyKeyReused,
            format!("this Idempotency-Key was used for job {job_id} with a different body"),
        )),
        Err(SubmitError::ShuttingDown) => {
            let mut e = ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                ErrorCode::ShuttingDown,
                "the server is shutting down",
            );
            e.retry_after = Some(5);
            Err(e)
        }
        Err(SubmitError::Store(e)) => Err(ApiError::from(e)),
    }
}

/// Query of `GET /v1/jobs`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only jobs with this status (queued | running | succeeded | failed | cancelled).
    #[param(value_type = Option<JobStatus>)]
    pub status: Option<String>,
    /// Page size, 1-500. Default: 50.
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<usize>,
    /// Continue after this job id (from `next`).
    pub cursor: Option<String>,
}

/// List jobs, newest first.
#[utoipa::path(
    get, path = "/v1/jobs", tag = "jobs", params(ListQuery),
    responses(
        (status = 200, description = "A page of jobs", body = JobPage),
        (status = 400, description = "Bad query", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn list(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<ListQuery>,
) -> ApiResult<Json<JobPage>> {
    let status = match q.status.as_deref() {
        None | Some("") => None,
        Some(s) => Some(JobStatus::parse(s).ok_or_else(|| {
            ApiError::bad_request(
                ErrorCode::InvalidQuery,
                format!("unknown status `{s}` (queued | running | succeeded | failed | cancelled)"),
            )
        })?),
    };
    let limit = q.limit.unwrap_or(50);
    if !(1..=500).contains(&limit) {
        return Err(ApiError::bad_request(
            ErrorCode::InvalidQuery,
            "limit must be 1-500",
        ));
    }
    let jobs = state.jobs.clone();
    let all = tokio::task::spawn_blocking(move || jobs.list())
        .await
        .map_err(ApiError::internal)??;
    let now = now_ms();
    let mut page: Vec<Job> = all
        .iter()
        .rev()
        .filter(|j| q.cursor.as_ref().is_none_or(|c| j.id.as_str() < c.as_str()))
        .filter(|j| status.is_none_or(|s| j.status == s))
        .take(limit + 1)
        .map(|j| j.view(now))
        .collect();
    let next = (page.len() > limit).then(|| {
        page.truncate(limit);
        let last = page.last().map(|j| j.id.clone()).unwrap_or_default();
        let mut url = format!("/v1/jobs?limit={limit}&cursor={last}");
        if let Some(s) = &q.status {
            url.push_str(&format!("&status={s}"));
        }
        url
    });
    Ok(Json(JobPage { jobs: page, next }))
}

/// One job.
#[utoipa::path(
    get, path = "/v1/jobs/{id}", tag = "jobs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = Job),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn get_job(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<Job>> {
    let jobs = state.jobs.clone();
    let job = tokio::task::spawn_blocking(move || jobs.get(&id))
        .await
        .map_err(ApiError::internal)??;
    job.map(|j| Json(j.view(now_ms())))
        .ok_or_else(|| ApiError::not_found("job"))
}

/// Cancel a job.
///
/// Idempotent. A queued job is cancelled at once; a running job stops before its next step
/// (202, `cancel_requested: true` until it has); a finished job is left as it is (200).
#[utoipa::path(
    post, path = "/v1/jobs/{id}/cancel", tag = "jobs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "Cancelled, or already finished", body = Job),
        (status = 202, description = "Cancellation requested (running job)", body = Job),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn cancel(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Response> {
    let jobs = state.jobs.clone();
    let job = tokio::task::spawn_blocking(move || jobs.cancel(&id))
        .await
        .map_err(ApiError::internal)??;
    let job = job.ok_or_else(|| ApiError::not_found("job"))?;
    let code = if job.status == JobStatus::Running {
        StatusCode::ACCEPTED
    } else {
        StatusCode::OK
    };
    Ok((code, Json(job.view(now_ms()))).into_response())
}

/// Delete a finished job and everything stored for it (record, scene, files).
///
/// A queued or running job is refused with 409 `job_not_finished`: cancel it first
/// (`POST /v1/jobs/{id}/cancel`). Before this release `DELETE` cancelled; that behaviour is
/// gone, not deprecated.
#[utoipa::path(
    delete, path = "/v1/jobs/{id}", tag = "jobs", params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Queued or running: cancel it first", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = []))
)]
pub async fn delete(
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<StatusCode> {
    let jobs = state.jobs.clone();
    let out = tokio::task::spawn_blocking(move || jobs.delete(&id))
        .await
        .map_err(ApiError::internal)??;
    match out {
        Deleted::Removed => Ok(StatusCode::NO_CONTENT),
        Deleted::NotFound => Err(ApiError::not_found("job")),
        Deleted::NotFinished(s) => Err(ApiError::conflict(
            ErrorCode::JobNotFinished,
            format!(
                "the job is {}: cancel it first (POST /v1/jobs/{{id}}/cancel)",
                serde_json::to_value(s)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default()
            ),
        )),
    }
}
