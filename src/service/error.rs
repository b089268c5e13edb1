//! Errors as RFC 9457 problem details (`application/problem+json`).
//!
//! Every error the API returns is an [`ApiError`]; its body is a [`Problem`]. The
//! `type` is a stable URN per kind of problem (listed in the OpenAPI description), so
//! a client can branch on it; `field` is the JSON path (or query parameter) of the
//! offending input. A 5xx never carries internals: the cause goes to the log, under
//! the request id that the `x-request-id` response header also carries.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use carcass_core::contact::Drive;
use carcass_core::CoreError;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Every kind of problem the service answers or records on a job, as `(slug, status,
/// when)`: the `type` is `urn:carcass:problem:{slug}`. The OpenAPI document lists
/// them from here (its description and the `type` property's `enum`), and a test
/// holds every slug the source emits to this list.
pub const PROBLEM_TYPES: &[(&str, u16, &str)] = &[
    ("malformed-json", 400, "the body is not JSON"),
    ("invalid-body", 422, "a field of the body is wrong; `field` names it"),
    ("invalid-query", 422, "a query parameter is wrong; `field` names it"),
    ("invalid-spec", 422, "the tire spec is not a tire; `field` names the JSON path"),
    ("grid-too-large", 422, "the grid's memory bound (system, solve, report) exceeds the budget"),
    ("unrestrained", 422, "the supports leave a rigid motion free"),
    ("not-converged", 422, "a nonlinear solve did not converge"),
    ("singular", 422, "the stiffness is singular"),
    (
        "beyond-strain-range",
        422,
        "the loads strain the laminate past the model's range; names the largest pressure it carries",
    ),
    ("non-finite-answer", 422, "the answer would carry a number that is not finite"),
    ("contact-window-exceeded", 422, "the contact patch outgrows its window"),
    ("contact-lost", 422, "the tire leaves the road"),
    ("contact-not-converged", 422, "the contact patch did not settle"),
    ("singular-patch", 422, "the contact patch has no stiffness"),
    (
        "response-too-large",
        422,
        "the answer exceeds the response limit; the job route gives it",
    ),
    ("not-found", 404, "no such tire, job, result or route"),
    ("method-not-allowed", 405, "the route does not take this method"),
    ("conflict", 409, "the resource is not in a state that allows this"),
    ("body-too-large", 413, "the body exceeds the body limit"),
    ("unsupported-media-type", 415, "the body is not `application/json`"),
    ("host-not-allowed", 421, "the Host header names a host the service does not answer for"),
    (
        "unauthorized",
        401,
        "API keys are on and the request sent none, or one not known or revoked",
    ),
    ("forbidden", 403, "the API key's scopes do not include the one the request needs"),
    ("queue-full", 429, "the job queue is full; with Retry-After"),
    (
        "rate-limited",
        429,
        "the API key's rate limit, or the client address's allowance of failed authentications, is spent; with Retry-After",
    ),
    ("internal", 500, "a failure of the service; the cause is logged"),
    (
        "worker-crashed",
        500,
        "a job's error after its own worker process crashed (killed, out of memory, aborted) in each of its runs",
    ),
    ("overloaded", 503, "every solver slot and the backlog are taken; with Retry-After"),
    ("shutting-down", 503, "the service is stopping; with Retry-After"),
    ("not-ready", 503, "the service is not ready; with Retry-After"),
    ("store-unavailable", 503, "the store does not answer; with Retry-After"),
    ("timeout", 504, "the request took longer than the request timeout; with Retry-After"),
    (
        "result-too-large",
        507,
        "a job's error when its result is larger than the store keeps",
    ),
];

/// An RFC 9457 problem document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// Kind of problem, a URN such as `urn:carcass:problem:invalid-spec`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the kind of problem, the same for every occurrence.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong this time, in words a user can act on.
    pub detail: String,
    /// JSON path of the offending field of the request body (e.g.
    /// `laminate[0].abd`), or the name of the offending query parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

/// An error answer: status, problem body and, for overload, a Retry-After.
#[derive(Debug, Clone)]
pub struct ApiError {
    pub status: StatusCode,
    slug: &'static str,
    title: &'static str,
    detail: String,
    field: Option<String>,
    retry_after_s: Option<u64>,
}

impl ApiError {
    fn new(
        status: StatusCode,
        slug: &'static str,
        title: &'static str,
        detail: impl Into<String>,
    ) -> Self {
        Self {
            status,
            slug,
            title,
            detail: detail.into(),
            field: None,
            retry_after_s: None,
        }
    }

    fn at(mut self, field: impl Into<String>) -> Self {
        let field = field.into();
        self.field = (!field.is_empty() && field != ".").then_some(field);
        self
    }

    /// The body is not JSON at all (a syntax error or an empty body).
    pub fn malformed_json(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-json",
            "Malformed JSON",
            detail,
        )
    }

    /// JSON of the wrong shape: an unknown field, a missing one, a wrong type.
    pub fn invalid_body(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-body",
            "Invalid request body",
            detail,
        )
        .at(field)
    }

    /// A query parameter that does not parse or is out of range.
    pub fn invalid_query(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-query",
            "Invalid query parameter",
            detail,
        )
        .at(field)
    }

    /// A query parameter refused by its name as given, which may be one that a
    /// path would read as the whole document (`.`).
    pub fn invalid_query_parameter(name: impl Into<String>, detail: impl Into<String>) -> Self {
        let mut error = Self::invalid_query("", detail);
        error.field = Some(name.into()).filter(|n| !n.is_empty());
        error
    }

    /// A well-formed value that the physics rejects (the spec's own checks).
    pub fn invalid_spec(field: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-spec",
            "Invalid tire spec",
            detail,
        )
        .at(field)
    }

    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", "Not found", detail)
    }

    pub fn method_not_allowed() -> Self {
        Self::new(
            StatusCode::METHOD_NOT_ALLOWED,
            "method-not-allowed",
            "Method not allowed",
            "this resource does not answer that method",
        )
    }

    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::CONFLICT,
            "conflict",
            "Conflict with the resource's state",
            detail,
        )
    }

    pub fn body_too_large(limit: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "body-too-large",
            "Request body too large",
            format!("the request body is over the limit of {limit} bytes"),
        )
    }

    pub fn unsupported_media_type(got: &str) -> Self {
        Self::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
            "Unsupported media type",
            format!("the body must be JSON (Content-Type: application/json), got {got}"),
        )
    }

    /// The request named a host the service does not answer for.
    pub fn host_not_allowed(host: &str) -> Self {
        Self::new(
            StatusCode::MISDIRECTED_REQUEST,
            "host-not-allowed",
            "Host not allowed",
            format!("this service does not answer for the host {host:?}"),
        )
    }

    /// Too many requests are waiting for a solver slot.
    pub fn overloaded(retry_after_s: u64) -> Self {
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "overloaded",
            "Service overloaded",
            "every solver slot is busy and the backlog is full; retry later",
        );
        e.retry_after_s = Some(retry_after_s);
        e
    }

    /// The job queue holds as many unfinished jobs as it accepts.
    /// No API key, or one not in force (`sent`: a token came), with keys on.
    pub fn unauthorized(sent: bool) -> Self {
        Self::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "API key needed",
            if sent {
                "the API key is not known or was revoked"
            } else {
                "this service takes API keys: send one as `Authorization: Bearer <token>`"
            },
        )
    }

    /// The key lacks the scope the request needs.
    pub fn forbidden(needed: &str, scopes: &[crate::service::access::Scope]) -> Self {
        Self::new(
            StatusCode::FORBIDDEN,
            "forbidden",
            "Scope missing",
            format!(
                "this request needs the {needed} scope; the key has {}",
                crate::service::access::scopes_text(scopes)
            ),
        )
    }

    /// The key's rate limit is spent; a token is there again after `wait`.
    pub fn rate_limited(wait: std::time::Duration) -> Self {
        let mut e = Self::new(
            StatusCode::TOO_MANY_REQUESTS,
            "rate-limited",
            "Rate limit reached",
            "this API key has sent more requests than its rate limit; retry after Retry-After",
        );
        e.retry_after_s = Some(wait.as_secs_f64().ceil().max(1.0) as u64);
        e
    }

    /// Too many failed authentications from the client's address.
    pub fn auth_failures_limited(wait: std::time::Duration) -> Self {
        let mut e = Self::new(
            StatusCode::TOO_MANY_REQUESTS,
            "rate-limited",
            "Rate limit reached",
            "too many requests without a valid API key from this address; every request \
             from it is refused until Retry-After",
        );
        e.retry_after_s = Some(wait.as_secs_f64().ceil().max(1.0) as u64);
        e
    }

    pub fn queue_full(capacity: usize, retry_after_s: u64) -> Self {
        let mut e = Self::new(
            StatusCode::TOO_MANY_REQUESTS,
            "queue-full",
            "Job queue full",
            format!("the queue holds its capacity of {capacity} unfinished jobs; retry later or cancel a job"),
        );
        e.retry_after_s = Some(retry_after_s);
        e
    }

    pub fn shutting_down() -> Self {
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "shutting-down",
            "Service shutting down",
            "the service is shutting down; retry on another instance or after the restart",
        );
        e.retry_after_s = Some(1);
        e
    }

    /// Readiness failed: the store does not answer.
    pub fn not_ready(detail: impl Into<String>) -> Self {
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "not-ready",
            "Not ready",
            detail,
        );
        e.retry_after_s = Some(1);
        e
    }

    /// The request outlasted `limit`; Retry-After is that long again, about what the
    /// factorization it started still needs at most once it is under way.
    pub fn timeout(limit: std::time::Duration) -> Self {
        let mut e = Self::new(
            StatusCode::GATEWAY_TIMEOUT,
            "timeout",
            "Request timed out",
            format!(
                "the request took longer than {:.1} s; a factorization it started goes on and is cached, so retry shortly, or submit a job for a long solve",
                limit.as_secs_f64()
            ),
        );
        e.retry_after_s = Some(limit.as_secs_f64().ceil().max(1.0) as u64);
        e
    }

    /// A synchronous answer of `bytes` over the response limit of `limit` bytes.
    pub fn response_too_large(bytes: usize, limit: usize) -> Self {
        Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "response-too-large",
            "Answer too large for a synchronous response",
            format!(
                "the answer is {:.1} MiB, over the limit of {:.1} MiB of a synchronous answer: \
                 submit it as a job (POST /v1/jobs with the spec or tire_id, the grid and \
                 \"detail\": \"full\") and read GET /v1/jobs/{{id}}/result, or ask for \
                 detail=profile",
                bytes as f64 / (1 << 20) as f64,
                limit as f64 / (1 << 20) as f64
            ),
        )
    }

    /// An answer that would carry a number that is not finite (`crate::finite`):
    /// the inputs lie beyond what the model computes in double precision.
    pub fn non_finite(e: crate::finite::AnswerError) -> Self {
        match e {
            crate::finite::AnswerError::NonFinite { .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "non-finite-answer",
                "Answer not a finite number",
                format!(
                    "{e}: the inputs lie beyond the range the model computes in double \
                     precision; bring the loads or the laminate's constants closer to a tire's"
                ),
            ),
            crate::finite::AnswerError::Json(_) => Self::internal(e),
        }
    }

    /// A failure of ours: logs `cause` and answers a generic 500.
    /// The store failed (the database is down or restarting, its connections were
    /// cut): 503 with Retry-After, the cause logged.
    pub fn store(cause: crate::service::store::StoreError) -> Self {
        tracing::error!(cause = %cause, "store failed");
        let mut e = Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "store-unavailable",
            "Store unavailable",
            "the service's store does not answer; retry shortly",
        );
        e.retry_after_s = Some(1);
        e
    }

    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(cause = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            "the service failed to answer; the cause is logged under this request's x-request-id",
        )
    }

    /// Names `to` instead of `from` as the field to blame (a sweep's point,
    /// `pressures[2]`, for the `pressure` a solve of it blames).
    pub fn renamed(mut self, from: &str, to: &str) -> Self {
        if self.field.as_deref() == Some(from) {
            self.field = Some(to.to_string());
        }
        self
    }

    /// Prefixes the field path, for a value nested in a larger body (a job's `spec`).
    pub fn within(mut self, prefix: &str) -> Self {
        if let Some(f) = &self.field {
            self.field = Some(if f.starts_with('[') {
                format!("{prefix}{f}")
            } else {
                format!("{prefix}.{f}")
            });
        }
        self
    }

    pub fn problem(&self) -> Problem {
        Problem {
            kind: format!("urn:carcass:problem:{}", self.slug),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            field: self.field.clone(),
        }
    }
}

impl From<CoreError> for ApiError {
    fn from(e: CoreError) -> Self {
        let detail = e.to_string();
        match e {
            CoreError::InvalidSpec { field, message } => Self::invalid_spec(field, message),
            CoreError::GridTooLarge { .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "grid-too-large",
                "Grid too large",
                detail,
            )
            .at("grid"),
            CoreError::Unrestrained { .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "unrestrained",
                "Unrestrained rigid motion",
                detail,
            )
            .at("supports"),
            CoreError::NotConverged { .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "not-converged",
                "Nonlinear solve did not converge",
                detail,
            ),
            CoreError::Singular { .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "singular",
                "Singular stiffness",
                detail,
            ),
            CoreError::WindowExceeded { drive, .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "contact-window-exceeded",
                "Contact patch beyond its window",
                detail,
            )
            .at(drive_field(drive)),
            CoreError::ContactLost { drive } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "contact-lost",
                "Contact with the road lost",
                detail,
            )
            .at(drive_field(drive)),
            CoreError::ActiveSetNotConverged { drive, .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "contact-not-converged",
                "Contact patch did not settle",
                detail,
            )
            .at(drive_field(drive)),
            CoreError::SingularPatch { drive, .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "singular-patch",
                "Contact patch without stiffness",
                detail,
            )
            .at(drive_field(drive)),
            CoreError::StrainRange { pressure, .. } => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "beyond-strain-range",
                "Loads beyond the model's strain range",
                detail,
            )
            .at(if pressure.is_some() {
                "pressure"
            } else {
                "loads"
            }),
            CoreError::Factorization(_)
            | CoreError::Cancelled { .. }
            | CoreError::NotAxisymmetric { .. } => Self::internal(detail),
        }
    }
}

/// The request field of a contact drive.
fn drive_field(drive: Drive) -> &'static str {
    match drive {
        Drive::Load(_) => "vertical_load",
        Drive::Deflection(_) => "deflection",
    }
}

impl ApiError {
    /// A core error of a contact solve at the request's `field` (a sweep's point,
    /// `vertical_loads[3]`): a contact outcome names that field; any other error
    /// keeps its own.
    pub fn contact(e: CoreError, field: &str) -> Self {
        let outcome = matches!(
            e,
            CoreError::WindowExceeded { .. }
                | CoreError::ContactLost { .. }
                | CoreError::ActiveSetNotConverged { .. }
                | CoreError::SingularPatch { .. }
        );
        let error = Self::from(e);
        if outcome {
            error.at(field)
        } else {
            error
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::to_vec(&self.problem()).expect("a problem always serialises");
        let mut response = (
            self.status,
            [(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON))],
            body,
        )
            .into_response();
        if let Some(s) = self.retry_after_s {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if matches!(
            self.status,
            StatusCode::PAYLOAD_TOO_LARGE | StatusCode::UNSUPPORTED_MEDIA_TYPE
        ) {
            // The body was refused unread (too large, or not JSON), so this
            // connection cannot carry another request: say so, or a client's pool
            // would reuse it as the server closes it (RFC 9112, section 9.6).
            response
                .headers_mut()
                .insert(header::CONNECTION, HeaderValue::from_static("close"));
        }
        if self.status == StatusCode::UNAUTHORIZED {
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"carcass\""),
            );
        }
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_errors_keep_their_field_and_internal_ones_hide_the_cause() {
        let e: ApiError =
            CoreError::spec("laminate[0].abd", "ABD must be positive definite").into();
        let p = e.problem();
        assert_eq!(
            (p.status, p.field.as_deref(), p.kind.as_str()),
            (
                422,
                Some("laminate[0].abd"),
                "urn:carcass:problem:invalid-spec"
            )
        );
        assert_eq!(
            e.within("spec").problem().field.as_deref(),
            Some("spec.laminate[0].abd")
        );
        let e: ApiError = CoreError::Factorization("pivot 17 of faer".into()).into();
        assert_eq!(e.status, StatusCode::INTERNAL_SERVER_ERROR);
        assert!(!e.problem().detail.contains("faer"));
    }

    /// Every contact outcome is a 422 of its own problem type, naming the drive's
    /// request field (or the sweep point's, through `ApiError::contact`), with the
    /// core's words as its detail.
    #[test]
    fn contact_outcomes_are_422_each_of_its_own_type_at_the_drive() {
        let (load, deflection) = (Drive::Load(50000.0), Drive::Deflection(2.0));
        let cases = [
            (
                CoreError::WindowExceeded {
                    drive: load,
                    max_deflection: 0.3,
                },
                "contact-window-exceeded",
                "vertical_load",
            ),
            (
                CoreError::ContactLost { drive: deflection },
                "contact-lost",
                "deflection",
            ),
            (
                CoreError::ActiveSetNotConverged {
                    drive: load,
                    iterations: 100,
                },
                "contact-not-converged",
                "vertical_load",
            ),
            (
                CoreError::SingularPatch {
                    drive: deflection,
                    nodes: 1,
                },
                "singular-patch",
                "deflection",
            ),
        ];
        let mut kinds = std::collections::BTreeSet::new();
        for (core, slug, field) in cases {
            let words = core.to_string();
            let p = ApiError::from(core.clone()).problem();
            assert_eq!(
                (p.status, p.kind.as_str(), p.field.as_deref()),
                (
                    422,
                    format!("urn:carcass:problem:{slug}").as_str(),
                    Some(field)
                ),
                "{core:?}"
            );
            assert_eq!(p.detail, words);
            assert!(kinds.insert(p.kind));
            let at = ApiError::contact(core, "vertical_loads[3]").problem();
            assert_eq!(at.field.as_deref(), Some("vertical_loads[3]"));
        }
        // Any other error keeps its own field.
        let other = ApiError::contact(CoreError::spec("supports", "free"), "vertical_loads[3]");
        assert_eq!(other.problem().field.as_deref(), Some("supports"));
    }
}
