//! Properties of every input, over inputs generated at random: a tire spec edited
//! anywhere (a number scaled to the edge of what a double holds or of another
//! sign, a value of another type, a field removed or added, an array cut or grown)
//! and query strings of the solve routes with any values.
//!
//! - Parsing and validating never panic, and every refusal names a field of the
//!   document it refuses (for a missing field, a field of an object that is there).
//! - A spec that validates either solves on a small grid to a report whose every
//!   number is finite, or is refused by the solve with the core's reason; never a
//!   report with a NaN or an infinity that only the writer would catch.
//! - A query string is read or refused naming one of the route's parameters.
//!
//! `tests/spec_errors.rs` holds the hand-made cases, each with its exact message.

use axum::extract::FromRequestParts;
use carcass::report::{Detail, SolveReport};
use carcass::service::axle::AxleForceQuery;
use carcass::service::extract::Query;
use carcass::service::inflation::InflationQuery;
use carcass::service::jobs::JobListQuery;
use carcass::spec::TireSpec;
use carcass_core::error::CoreError;
use carcass_core::grid::{Grid, Route};
use carcass_core::progress::Silent;
use carcass_core::solution::Solution;
use carcass_core::solve::System;
use proptest::prelude::*;
use serde_json::{json, Value};

const CASES: [&str; 5] = [
    "brewer-32x8.8",
    "clamped-cylinder",
    "pinched-cylinder",
    "pinched-hemisphere",
    "sphere-zone",
];

fn case(name: &str) -> Value {
    let path = format!("{}/cases/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// One step of a path into a JSON document.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// The paths of every value below the root of `doc`, parents before children.
fn paths(doc: &Value) -> Vec<Vec<Step>> {
    fn walk(v: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
        let children: Vec<(Step, &Value)> = match v {
            Value::Object(m) => m.iter().map(|(k, v)| (Step::Key(k.clone()), v)).collect(),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .map(|(i, v)| (Step::Index(i), v))
                .collect(),
            _ => Vec::new(),
        };
        for (step, child) in children {
            at.push(step);
            out.push(at.clone());
            walk(child, at, out);
            at.pop();
        }
    }
    let mut out = Vec::new();
    walk(doc, &mut Vec::new(), &mut out);
    out
}

fn get_mut<'a>(doc: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    path.iter().try_fold(doc, |v, step| match step {
        Step::Key(k) => v.get_mut(k),
        Step::Index(i) => v.get_mut(*i),
    })
}

/// An edit of one value of a document.
#[derive(Debug, Clone)]
enum Edit {
    /// A number multiplied by this (any sign, from 1e-300 to 1e300).
    Scale(f64),
    /// The value replaced by this one, of any type.
    Set(Value),
    /// The value removed from its object or array.
    Remove,
    /// An array's first element repeated `n` more times, or an array cut to its
    /// first `n` elements.
    Grow(usize),
    Cut(usize),
    /// A key that no spec has added beside the value's key.
    Unknown,
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(1.0),
        Just(-1.0),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(1e300),
        Just(-1e300),
        Just(0.5),
        Just(2.0),
        Just(4e9),
        (-1e6..1e6f64),
        any::<f64>().prop_filter("JSON numbers are finite", |x| x.is_finite()),
    ]
}

fn value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        number().prop_map(|x| json!(x)),
        any::<u64>().prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        Just(json!(u64::MAX)),
        Just(json!("")),
        Just(json!("ccw")),
        Just(json!("hinged")),
        Just(json!("fixed")),
        Just(json!("SI")),
        "\\PC{0,12}".prop_map(Value::String),
    ];
    leaf.prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..3)
                .prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
}

fn edit() -> impl Strategy<Value = Edit> {
    let scale = (
        prop_oneof![Just(1.0), Just(-1.0)],
        prop_oneof![
            Just(0.0),
            Just(1e-300),
            Just(1e-12),
            Just(1e-3),
            Just(0.5),
            Just(0.999),
            Just(1.001),
            Just(2.0),
            Just(1e3),
            Just(1e12),
            Just(1e300),
        ],
    )
        .prop_map(|(sign, s)| Edit::Scale(sign * s));
    prop_oneof![
        4 => scale,
        3 => value().prop_map(Edit::Set),
        1 => Just(Edit::Remove),
        1 => (1..4usize).prop_map(Edit::Grow),
        1 => (0..3usize).prop_map(Edit::Cut),
        1 => Just(Edit::Unknown),
    ]
}

fn apply(doc: &mut Value, path: &[Step], edit: &Edit) {
    let Some((last, parent_path)) = path.split_last() else {
        return;
    };
    match edit {
        Edit::Remove | Edit::Unknown => {
            let Some(parent) = get_mut(doc, parent_path) else {
                return;
            };
            match (parent, last, edit) {
                (Value::Object(m), Step::Key(k), Edit::Remove) => {
                    m.remove(k);
                }
                (Value::Array(a), Step::Index(i), Edit::Remove) if *i < a.len() => {
                    a.remove(*i);
                }
                (Value::Object(m), _, Edit::Unknown) => {
                    m.insert("colour".into(), json!("red"));
                }
                _ => {}
            }
        }
        _ => {
            let Some(v) = get_mut(doc, path) else {
                return;
            };
            match edit {
                Edit::Scale(s) => {
                    if let Some(x) = v.as_f64() {
                        *v = json!(x * s);
                    }
                }
                Edit::Set(new) => *v = new.clone(),
                Edit::Grow(n) => {
                    if let Some(a) = v.as_array_mut() {
                        if let Some(first) = a.first().cloned() {
                            a.extend(std::iter::repeat_n(first, *n));
                        }
                    }
                }
                Edit::Cut(n) => {
                    if let Some(a) = v.as_array_mut() {
                        a.truncate(*n);
                    }
                }
                Edit::Remove | Edit::Unknown => unreachable!(),
            }
        }
    }
}

/// The steps of a field path as errors write it: `laminate[0].abd[4][3]`.
fn field_steps(field: &str) -> Vec<Step> {
    let mut steps = Vec::new();
    for part in field.split('.').filter(|p| !p.is_empty()) {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            steps.push(Step::Key(key.to_string()));
        }
        for index in rest.split('[') {
            let index = index.trim_end_matches(']');
            if let Ok(i) = index.parse() {
                steps.push(Step::Index(i));
            }
        }
    }
    steps
}

/// Whether `field` names a value of `doc`, or a missing member of an object of it.
fn names_a_field_of(doc: &Value, field: &str) -> bool {
    let steps = field_steps(field);
    let Some((_, parent)) = steps.split_last() else {
        return false;
    };
    let mut doc = doc.clone();
    get_mut(&mut doc, parent).is_some_and(|p| p.is_object() || p.is_array())
}

/// The checks of one edited spec; `Err` says which property failed.
fn check_spec(doc: &Value) -> Result<(), String> {
    let bytes = serde_json::to_vec(doc).unwrap();
    let spec = match TireSpec::from_json(&bytes) {
        Ok(spec) => spec,
        Err(e) if names_a_field_of(doc, &e.path) => return Ok(()),
        Err(e) => return Err(format!("parse error names no field of the document: {e}")),
    };
    let tire = match spec.validate().and_then(|t| spec.grid().map(|_| t)) {
        Ok(tire) => tire,
        Err(CoreError::InvalidSpec { field, message }) => {
            return if names_a_field_of(doc, &field) {
                Ok(())
            } else {
                Err(format!(
                    "validation error names no field of the document: {field}: {message}"
                ))
            };
        }
        Err(other) => return Err(format!("validation error without a field: {other}")),
    };
    // A small grid keeps a solve in the debug build to milliseconds.
    let grid = Grid::new(21, 8, "grid").unwrap();
    let Ok(system) = System::build(&tire, grid, Route::Fourier, &mut Silent) else {
        return Ok(());
    };
    let Ok(solution) = Solution::solve(&system, &tire.loads)
        .and_then(|s| s.within_strain_range(&system, &tire.loads))
    else {
        return Ok(());
    };
    let report = SolveReport::new(
        &system,
        tire.units,
        tire.loads.pressure,
        &solution,
        Detail::Summary,
    );
    carcass::finite::check_finite(&report)
        .map_err(|e| format!("a solve within the strain range answered {e}"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    #[test]
    fn an_edited_spec_is_refused_by_a_field_or_solves_to_finite_numbers(
        which in 0..CASES.len(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), edit()), 1..4),
    ) {
        let mut doc = case(CASES[which]);
        for (at, edit) in &edits {
            let all = paths(&doc);
            if all.is_empty() {
                break;
            }
            apply(&mut doc, &all[at.index(all.len())], edit);
        }
        if let Err(why) = check_spec(&doc) {
            prop_assert!(false, "{}\nspec: {}", why, doc);
        }
    }
}

/// A query string's parameters as they come: any of the solve routes' names (and
/// one no route has), with values of any kind, repeated or not.
fn query() -> impl Strategy<Value = Vec<(String, String)>> {
    let name = prop_oneof![
        Just("pressure"),
        Just("n_phi"),
        Just("n_xi"),
        Just("route"),
        Just("detail"),
        Just("model"),
        Just("vertical_load"),
        Just("deflection"),
        Just("tread_offset"),
        Just("max_deflection"),
        Just("state"),
        Just("limit"),
        Just("colour"),
    ]
    .prop_map(str::to_string);
    let value = prop_oneof![
        number().prop_map(|x| x.to_string()),
        any::<u64>().prop_map(|x| x.to_string()),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("18446744073709551616".to_string()),
        Just("1e999".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-0".to_string()),
        Just("".to_string()),
        Just("fourier".to_string()),
        Just("direct".to_string()),
        Just("full".to_string()),
        Just("nonlinear".to_string()),
        Just("queued".to_string()),
        "\\PC{0,8}",
    ];
    prop::collection::vec((name, value), 0..6)
}

/// What the extractor of `T` says of `query`: `Ok`, or the refusal's field.
fn extract<T: serde::de::DeserializeOwned>(query: &str) -> Result<(), (u16, Option<String>)> {
    let request = axum::http::Request::builder()
        .uri(format!("/v1/x?{query}"))
        .body(())
        .unwrap();
    let (mut parts, ()) = request.into_parts();
    let runtime = tokio::runtime::Builder::new_current_thread()
        .build()
        .unwrap();
    runtime
        .block_on(Query::<T>::from_request_parts(&mut parts, &()))
        .map(|_| ())
        .map_err(|e| (e.status.as_u16(), e.problem().field))
}

const INFLATION: &[&str] = &["pressure", "n_phi", "n_xi", "route", "detail", "model"];
const AXLE: &[&str] = &[
    "pressure",
    "vertical_load",
    "deflection",
    "n_phi",
    "n_xi",
    "route",
    "tread_offset",
    "max_deflection",
    "detail",
    "model",
];
const JOBS: &[&str] = &["state", "limit"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    #[test]
    fn a_query_is_read_or_refused_naming_a_parameter(params in query()) {
        let query = form_urlencoded::Serializer::new(String::new())
            .extend_pairs(&params)
            .finish();
        for (route, names, outcome) in [
            ("inflation", INFLATION, extract::<InflationQuery>(&query)),
            ("axle-force", AXLE, extract::<AxleForceQuery>(&query)),
            ("jobs", JOBS, extract::<JobListQuery>(&query)),
        ] {
            if let Err((status, field)) = outcome {
                prop_assert_eq!(status, 422);
                let field = field.unwrap_or_default();
                let given = params.iter().any(|(n, _)| *n == field);
                prop_assert!(
                    names.contains(&field.as_str()) || given,
                    "{} refused {:?} naming {:?}, neither a parameter of it nor one given",
                    route, query, field
                );
            }
        }
    }
}

/// The checks of the fuzz targets (`fuzz/fuzz_targets/`), one function a target.
#[path = "../fuzz/checks.rs"]
mod fuzz_checks;

/// The inputs of a fuzz target checked in: its minimized corpus (`fuzz/corpus/`,
/// which must hold some) and its hand-written seeds (`fuzz/seeds/`), by name.
fn fuzz_inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let mut inputs = Vec::new();
    for kind in ["corpus", "seeds"] {
        let dir = format!("{}/fuzz/{kind}/{target}", env!("CARGO_MANIFEST_DIR"));
        let mut found: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|entry| entry.unwrap().path())
            .collect();
        assert!(!found.is_empty(), "{dir} holds no input");
        found.sort();
        for path in found {
            let name = format!(
                "fuzz/{kind}/{target}/{}",
                path.file_name().unwrap().display()
            );
            inputs.push((name, std::fs::read(&path).unwrap()));
        }
    }
    inputs
}

/// Runs every checked-in input of `target` through `check` and fails naming each
/// input on which it panicked, with its message.
fn assert_fuzz_inputs_pass(target: &str, check: fn(&[u8])) {
    let mut failing = Vec::new();
    for (name, bytes) in fuzz_inputs(target) {
        if let Err(panic) = std::panic::catch_unwind(|| check(&bytes)) {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failing.push(format!("{name}: {message}"));
        }
    }
    assert!(failing.is_empty(), "{}", failing.join("\n"));
}

/// The `spec` target's check on every checked-in input, and beyond it, for an input
/// that is a JSON object, this file's properties of an edited spec (`check_spec`: a
/// refusal names a field of the document; a spec that validates solves to finite
/// numbers or is refused with its reason). A document that is no object is refused
/// as a whole (its path is the root's, `.`), which the target's check allows.
#[test]
fn the_spec_fuzz_corpus_is_refused_by_a_field_or_solves_to_finite_numbers() {
    assert_fuzz_inputs_pass("spec", |bytes| {
        fuzz_checks::spec(bytes);
        if let Ok(doc @ Value::Object(_)) = serde_json::from_slice::<Value>(bytes) {
            if let Err(why) = check_spec(&doc) {
                panic!("{why}");
            }
        }
    });
}

/// The `job_request` target's check on every checked-in input: a body is read and
/// checked as `POST /v1/jobs` does, or refused with a 4xx naming its field.
#[test]
fn the_job_request_fuzz_corpus_is_read_or_refused_naming_a_field() {
    assert_fuzz_inputs_pass("job_request", fuzz_checks::job_request);
}

/// The `query` target's check on every checked-in input: each route's query
/// extractor reads it and the route's checks pass on the Brewer tire, or it is
/// refused with a 4xx naming its parameter.
#[test]
fn the_query_fuzz_corpus_is_read_or_refused_naming_a_parameter() {
    assert_fuzz_inputs_pass("query", fuzz_checks::query);
}
