//! What each fuzz target checks of one input, a function a target: it panics on what
//! the target fails on. The targets call them; the normal test suite runs the
//! checked-in corpus and seeds through them too (`tests/input_properties.rs`), so
//! that the inputs a run found keep being tried by every `cargo test`.

use axum::extract::FromRequestParts;
use carcass::service::axle::AxleForceQuery;
use carcass::service::error::ApiError;
use carcass::service::extract::{parse_body, Query};
use carcass::service::inflation::{InflationQuery, PlotQuery};
use carcass::service::jobs::{JobListQuery, JobRequest};
use carcass::service::tires::{page_limit, Page, TireEntry};
use carcass::service::Settings;
use carcass::spec::TireSpec;
use carcass_core::error::CoreError;
use std::sync::OnceLock;

/// A tire spec from any bytes: parsing and validation never panic, and every
/// refusal names a field (`tests/input_properties.rs` checks that it is a field of
/// the document, on edits of real specs).
pub fn spec(data: &[u8]) {
    let spec = match TireSpec::from_json(data) {
        Ok(spec) => spec,
        Err(e) => {
            assert!(!e.path.is_empty(), "a parse error without a path: {e}");
            return;
        }
    };
    // The content address is taken of every stored spec.
    assert_eq!(spec.id().len(), 32);
    for outcome in [spec.validate().map(|_| ()), spec.grid().map(|_| ())] {
        match outcome {
            Ok(()) => {}
            Err(CoreError::InvalidSpec { field, message }) => {
                assert!(!field.is_empty(), "refused with an empty field: {message}")
            }
            Err(other) => panic!("refused without a field: {other}"),
        }
    }
}

/// A job request body from any bytes, read and checked as `POST /v1/jobs` does
/// (the default job budget): never a panic, and a refusal is a 4xx that names its
/// field when it is a 422 (unless the document is not an object at all).
pub fn job_request(data: &[u8]) {
    let budget = Settings::default().job_memory_bytes;
    let refusal = match parse_body::<JobRequest>(data) {
        Ok(request) => match request.check(budget) {
            Ok(_) => return,
            Err(e) => e,
        },
        Err(e) => e,
    };
    let status = refusal.status.as_u16();
    assert!(
        (400..500).contains(&status),
        "a refusal with status {status}: {}",
        refusal.problem().detail
    );
    if status == 422 {
        let problem = refusal.problem();
        // The document itself of the wrong type (not an object) has no field to
        // name; its path is the root's, ".".
        assert!(
            problem.field.as_deref().is_some_and(|f| !f.is_empty())
                || problem.kind.ends_with("grid-too-large")
                || problem.detail.starts_with(".: "),
            "a 422 that names no field: {}",
            problem.detail
        );
    }
}

fn brewer() -> &'static TireEntry {
    static TIRE: OnceLock<TireEntry> = OnceLock::new();
    TIRE.get_or_init(|| {
        let bytes = include_bytes!("../cases/brewer-32x8.8.json");
        TireEntry::validated(TireSpec::from_json(bytes).unwrap()).unwrap()
    })
}

fn extract<T: serde::de::DeserializeOwned>(uri: &axum::http::Uri) -> Result<T, ApiError> {
    let (mut parts, ()) = axum::http::Request::builder()
        .uri(uri.clone())
        .body(())
        .unwrap()
        .into_parts();
    let runtime = tokio::runtime::Builder::new_current_thread()
        .build()
        .unwrap();
    runtime
        .block_on(Query::<T>::from_request_parts(&mut parts, &()))
        .map(|q| q.0)
}

fn assert_names_its_field(outcome: Result<(), ApiError>) {
    let Err(e) = outcome else {
        return;
    };
    let problem = e.problem();
    assert!(
        (400..500).contains(&problem.status),
        "a refusal with status {}: {}",
        problem.status,
        problem.detail
    );
    // A parameter with an empty name (`?=2`) has no name to give: its refusal
    // says "unknown field ``" and names none.
    let nameless = problem.detail.contains("unknown field ``");
    if problem.status == 422 && !problem.kind.ends_with("grid-too-large") && !nameless {
        assert!(
            problem.field.as_deref().is_some_and(|f| !f.is_empty()),
            "a 422 that names no parameter: {}",
            problem.detail
        );
    }
}

/// A query string from any bytes, read by each route's query extractor and, when it
/// reads, checked against a stored tire (the Brewer case) as the route checks it:
/// never a panic, and every refusal is a 4xx; a 422 names its parameter, unless it
/// is the grid's memory bound or the parameter has no name.
pub fn query(data: &[u8]) {
    let Ok(query) = std::str::from_utf8(data) else {
        return;
    };
    // What cannot be a request's URI never reaches an extractor.
    let Ok(uri) = format!("/v1/tires/x?{query}").parse::<axum::http::Uri>() else {
        return;
    };
    let settings = Settings::default();
    let tire = brewer();
    assert_names_its_field(
        extract::<InflationQuery>(&uri)
            .and_then(|q| q.check(tire, settings.cache_bytes).map(|_| ())),
    );
    assert_names_its_field(
        extract::<PlotQuery>(&uri).and_then(|q| q.check(tire, settings.cache_bytes).map(|_| ())),
    );
    assert_names_its_field(
        extract::<AxleForceQuery>(&uri)
            .and_then(|q| q.check(tire, settings.contact_cache_bytes).map(|_| ())),
    );
    assert_names_its_field(
        extract::<JobListQuery>(&uri).and_then(|q| page_limit(q.limit).map(|_| ())),
    );
    assert_names_its_field(extract::<Page>(&uri).and_then(|p| page_limit(p.limit).map(|_| ())));
}
