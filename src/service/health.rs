//! Probes, metrics and the API description: `/healthz`, `/readyz`, `/metrics`,
//! `/openapi.yaml`.

use super::error::{ApiError, Problem};
use super::AppState;
use axum::body::Body;
use axum::extract::State;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use utoipa::ToSchema;

/// How long readiness waits for the store to answer.
const STORE_PING_TIMEOUT: Duration = Duration::from_secs(2);

#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// "ok".
    pub status: String,
}

#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct Readiness {
    /// "ready".
    pub status: String,
    /// Jobs queued, not yet running.
    pub queued_jobs: u64,
    pub running_jobs: u64,
    pub tires: usize,
}

const HEALTHY: &[u8] = br#"{"status":"ok"}"#;

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations", responses((status = 200, body = Health)))]
pub async fn healthz() -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        Body::from(HEALTHY),
    )
        .into_response()
}

/// Readiness: the store answers and the service is not shutting down.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, body = Readiness),
        (status = 503, description = "Not ready: shutting down, or the store does not answer", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Readiness>, ApiError> {
    if state.is_shutting_down() {
        return Err(ApiError::shutting_down());
    }
    let counts = match tokio::time::timeout(STORE_PING_TIMEOUT, state.jobs.counts()).await {
        Ok(Ok(c)) => c,
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "store does not answer");
            return Err(ApiError::not_ready("the job store fails"));
        }
        Err(_) => return Err(ApiError::not_ready("the job store does not answer in time")),
    };
    Ok(Json(Readiness {
        status: "ready".into(),
        queued_jobs: counts.queued,
        running_jobs: counts.running,
        tires: state.tires.count(),
    }))
}

/// Prometheus text exposition.
#[utoipa::path(get, path = "/metrics", tag = "operations", responses((status = 200, description = "Prometheus text format", content_type = "text/plain", body = String)))]
pub async fn metrics(State(state): State<AppState>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        state.metrics.render(),
    )
        .into_response()
}

/// This API's OpenAPI 3.1 description.
#[utoipa::path(get, path = "/openapi.yaml", tag = "operations", responses((status = 200, description = "OpenAPI document", content_type = "application/yaml", body = String)))]
pub async fn openapi() -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/yaml"),
        )],
        super::openapi::yaml(),
    )
        .into_response()
}
