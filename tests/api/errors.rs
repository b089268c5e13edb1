//! Bad input of every kind gets problem+json naming the field.

use crate::support::*;
use carcass::service::Settings;
use reqwest::StatusCode;
use serde_json::{json, Value};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_inputs_get_problem_json_naming_the_field() {
    let dir = temp_dir("bad");
    let s = Server::start(Settings {
        body_limit_bytes: 64 << 10,
        ..settings(dir.path())
    })
    .await;
    let id = s.create_brewer().await;
    let send_raw = |body: &'static str, ct: &'static str| {
        s.http
            .post(s.url("/v1/tires"))
            .header("content-type", ct)
            .body(body)
            .send()
    };

    // Not JSON at all.
    problem(
        send_raw("{\"units\": ", "application/json").await.unwrap(),
        StatusCode::BAD_REQUEST,
        "malformed-json",
    )
    .await;
    problem(
        send_raw("", "application/json").await.unwrap(),
        StatusCode::BAD_REQUEST,
        "malformed-json",
    )
    .await;
    let r = send_raw("units: SI", "text/yaml").await.unwrap();
    // Refused unread, as a body over the limit is (below): the connection closes.
    assert_eq!(
        r.headers().get("connection").map(|v| v.as_bytes()),
        Some(&b"close"[..])
    );
    problem(
        r,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported-media-type",
    )
    .await;

    // JSON of the wrong shape, and values the physics rejects: (mutation, type, field).
    type Mutation = fn(&mut Value);
    let cases: [(&str, Mutation, &str, &str); 9] = [
        (
            "unknown field",
            |v| v["colour"] = json!("black"),
            "invalid-body",
            "colour",
        ),
        (
            "unknown nested field",
            |v| v["laminate"][0]["abd_matrix"] = json!(1),
            "invalid-body",
            "laminate[0]",
        ),
        (
            "missing field",
            |v| drop(v.as_object_mut().unwrap().remove("supports")),
            "invalid-body",
            "supports",
        ),
        (
            "wrong type",
            |v| v["units"] = json!(3),
            "invalid-body",
            "units",
        ),
        (
            "a number too large for a double",
            |v| v["laminate"][0]["abd"][0][0] = json!("HUGE"),
            "invalid-body",
            "laminate[0].abd[0][0]",
        ),
        (
            "negative thickness",
            |v| {
                v["laminate"] = json!([{
                    "from": 0,
                    "to": 1,
                    "isotropic": { "youngs_modulus": 1e5, "poisson_ratio": 0.3, "thickness": -0.1 },
                }])
            },
            "invalid-spec",
            "laminate[0].isotropic.thickness",
        ),
        (
            "ABD not positive definite",
            |v| v["laminate"][0]["abd"][3][3] = json!(-11.1),
            "invalid-spec",
            "laminate[0].abd",
        ),
        (
            "a kink in the meridian",
            |v| v["meridian"]["chain"]["segments"][1]["arc"]["center"] = json!([3.0, 0.0]),
            "invalid-spec",
            "meridian",
        ),
        (
            "grid too small",
            |v| v["grid"] = json!({ "n_phi": 2, "n_xi": 180 }),
            "invalid-spec",
            "grid.n_phi",
        ),
    ];
    for (what, mutate, kind, field) in cases {
        let mut spec = brewer();
        mutate(&mut spec);
        let text = serde_json::to_string(&spec)
            .unwrap()
            .replace("\"HUGE\"", "1e999");
        let r = s
            .http
            .post(s.url("/v1/tires"))
            .header("content-type", "application/json")
            .body(text)
            .send()
            .await
            .unwrap();
        let p = problem(
            r,
            if kind == "malformed-json" {
                StatusCode::BAD_REQUEST
            } else {
                StatusCode::UNPROCESSABLE_ENTITY
            },
            kind,
        )
        .await;
        assert!(
            p["field"]
                .as_str()
                .is_some_and(|got| got.starts_with(field)),
            "{what}: expected field {field}, got {p}"
        );
    }

    // The body limit.
    let big = format!("{{\"name\": \"{}\"}}", "x".repeat(100 << 10));
    let r = s
        .http
        .post(s.url("/v1/tires"))
        .header("content-type", "application/json")
        .body(big)
        .send()
        .await
        .unwrap();
    // Refused unread, the connection closes: a client must not reuse it.
    assert_eq!(
        r.headers().get("connection").map(|v| v.as_bytes()),
        Some(&b"close"[..])
    );
    problem(r, StatusCode::PAYLOAD_TOO_LARGE, "body-too-large").await;

    // Inflation: pressures, grids, parameters.
    let inflation = format!("/v1/tires/{id}/inflation");
    for (query, kind, field) in [
        ("pressure=-5", "invalid-query", "pressure"),
        ("pressure=0", "invalid-query", "pressure"),
        ("pressure=NaN", "invalid-query", "pressure"),
        ("pressure=inf", "invalid-query", "pressure"),
        ("pressure=high", "invalid-query", "pressure"),
        ("", "invalid-query", ""),
        ("pressure=95&detail=everything", "invalid-query", "detail"),
        ("pressure=95&route=sideways", "invalid-query", "route"),
        ("pressure=95&n_phi=2", "invalid-query", "n_phi"),
        ("pressure=95&n_xi=-1", "invalid-query", "n_xi"),
        ("pressure=95&colour=red", "invalid-query", ""),
        ("pressure=95&n_phi=2001&n_xi=3600", "grid-too-large", "grid"),
        ("pressure=95&n_phi=3001", "invalid-query", "n_phi"),
    ] {
        let p = problem(
            s.get(&format!("{inflation}?{query}")).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            kind,
        )
        .await;
        if !field.is_empty() {
            assert_eq!(p["field"], field, "{query}: {p}");
        }
    }
    for (body, field) in [
        (json!({ "pressure": "high" }), "pressure"),
        (json!({ "pressure": -1 }), "pressure"),
        (json!({ "pressure": 95, "grid": { "n_phi": 61 } }), "grid"),
        (
            json!({ "pressure": 95, "grid": { "n_phi": 4, "n_xi": 180 } }),
            "grid.n_phi",
        ),
        (json!({ "pressure": 95, "detail": "all" }), "detail"),
        (json!({ "pressure": 95, "load": 3 }), "load"),
    ] {
        let p = problem(
            s.post(&inflation, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            if field == "grid.n_phi" {
                "invalid-spec"
            } else {
                "invalid-body"
            },
        )
        .await;
        assert!(
            p["field"].as_str().is_some_and(|f| f.starts_with(field)),
            "{body}: {p}"
        );
    }
    problem(
        s.get("/v1/tires/0123456789abcdef0123456789abcdef/inflation?pressure=95")
            .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    problem(
        s.post(
            "/v1/tires/0123456789abcdef/inflation",
            &json!({ "pressure": 95 }),
        )
        .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;

    // Jobs: the spec's errors are named under `spec`; budgets and paging are checked.
    let mut spec = brewer();
    spec["laminate"][0]["abd"][3][3] = json!(-11.1);
    let p = problem(
        s.post("/v1/jobs", &json!({ "spec": spec })).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-spec",
    )
    .await;
    assert_eq!(p["field"], "spec.laminate[0].abd");
    let huge =
        json!({ "spec": brewer(), "grid": { "n_phi": 2001, "n_xi": 7200 }, "route": "direct" });
    let r = s.post("/v1/jobs", &huge).await;
    let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY, "grid-too-large").await;
    assert_eq!(p["field"], "grid");
    let beyond = json!({
        "spec": brewer(),
        "loads": { "pressure": 95, "point": [{ "s": 99, "xi_deg": 0, "force": {} }] }
    });
    let r = s.post("/v1/jobs", &beyond).await;
    let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY, "invalid-spec").await;
    assert_eq!(p["field"], "loads.point[0].s");
    let p = problem(
        s.post("/v1/jobs", &json!({ "spec": { "units": "SI" } }))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-body",
    )
    .await;
    assert!(p["field"].as_str().unwrap().starts_with("spec"), "{p}");
    problem(
        s.get("/v1/jobs?state=lost").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-query",
    )
    .await;
    problem(
        s.get("/v1/jobs?limit=0").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-query",
    )
    .await;
    problem(
        s.get("/v1/tires?limit=100000").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-query",
    )
    .await;

    // Routes and methods that do not exist.
    problem(
        s.get("/v1/wheels").await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    problem(
        s.http.put(s.url("/v1/tires")).send().await.unwrap(),
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
    )
    .await;
    problem(
        s.get(&format!("/v1/tires/{id}/plots/heat.svg?pressure=95"))
            .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;

    // None of it was stored.
    assert_eq!(
        s.get("/v1/tires").await.json::<Value>().await.unwrap()["total"],
        1
    );
    assert!(
        s.get("/v1/jobs").await.json::<Value>().await.unwrap()["jobs"]
            .as_array()
            .unwrap()
            .is_empty()
    );
}
