//! Input a hostile but fair client sends: sizes that would overflow, pressures no
//! laminate carries. Each is refused with the field and the limit in words, and the
//! server stays up to answer the next request.

use crate::support::*;
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::time::Duration;

/// Grid counts whose products overflow (the memory estimate once wrapped, and a GET
/// aborted the process on an allocation of petabytes) are refused on every route that
/// takes a grid, at submission for a job and at registration for a tire, each naming
/// the count and its limit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grid_counts_that_would_overflow_a_size_are_refused_with_the_limit() {
    let dir = temp_dir("overflow");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let counts = [
        ("n_xi=249280325320398", "n_xi", "at most 100000"),
        ("n_phi=6148914691236517205", "n_phi", "at most 2001"),
        ("n_xi=9223372036854775808", "n_xi", "at most 100000"),
        ("n_phi=18446744073709551615", "n_phi", "at most 2001"),
    ];
    for route in [
        "inflation?pressure=95",
        "plots/cross-section.svg?pressure=95",
        "axle-force?pressure=95&vertical_load=3000",
        "axle-force/plots/contact-patch.svg?pressure=95&vertical_load=3000",
    ] {
        for (count, field, limit) in counts {
            let path = format!("/v1/tires/{id}/{route}&{count}");
            let p = problem(
                s.get(&path).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-query",
            )
            .await;
            assert_eq!(p["field"], field, "{path}: {p}");
            assert!(p["detail"].as_str().unwrap().contains(limit), "{path}: {p}");
        }
    }
    for grid in [
        json!({ "n_phi": 61, "n_xi": 9223372036854775808u64 }),
        json!({ "n_phi": 61, "n_xi": 249280325320398u64 }),
        json!({ "n_phi": 6148914691236517205u64, "n_xi": 180 }),
    ] {
        let field = if grid["n_phi"] == 61 {
            "grid.n_xi"
        } else {
            "grid.n_phi"
        };
        for route in ["fourier", "direct"] {
            let job = json!({ "spec": brewer(), "grid": grid, "route": route });
            let p = problem(
                s.post("/v1/jobs", &job).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-spec",
            )
            .await;
            assert_eq!(p["field"], field, "{job}: {p}");
            let mut spec = brewer();
            spec["grid"] = grid.clone();
            let p = problem(
                s.post("/v1/tires", &spec).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-spec",
            )
            .await;
            assert_eq!(p["field"], field, "{grid}: {p}");
        }
    }
    // Nothing was queued or stored, and the server answers.
    let jobs: Value = s.get("/v1/jobs").await.json().await.unwrap();
    assert!(jobs["jobs"].as_array().unwrap().is_empty(), "{jobs}");
    let tires: Value = s.get("/v1/tires").await.json().await.unwrap();
    assert_eq!(tires["total"], 1);
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
}

/// The pressure a request names as the largest this tire carries within the model's
/// strain range, read from a refusal's words.
fn stated_max_pressure(detail: &str) -> f64 {
    let tail = detail
        .split("carries at most ")
        .nth(1)
        .unwrap_or_else(|| panic!("no largest pressure in: {detail}"));
    tail.split_whitespace().next().unwrap().parse().unwrap()
}

/// A pressure no laminate carries within the linear model's strain range (1e308 psi
/// once answered 200 with eleven nulls where numbers belong, and a job with it ended
/// "succeeded") is a 422 naming `pressure`, with the largest pressure the tire does
/// carry. That figure is checked against the linear theory itself: strain is
/// proportional to pressure, so the strain the 95 psi answer reports, scaled to the
/// stated pressure, is the range's 100%; just below it is answered, just above it not.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pressure_beyond_the_strain_range_is_refused_with_the_largest_it_carries() {
    let dir = temp_dir("strain-range");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let inflation = format!("/v1/tires/{id}/inflation");
    let grid = "n_phi=31&n_xi=24";
    let mut stated = Vec::new();
    for pressure in ["1e308", "1.7e308", "1e200", "5e4"] {
        let p = problem(
            s.get(&format!("{inflation}?pressure={pressure}&{grid}"))
                .await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "beyond-strain-range",
        )
        .await;
        assert_eq!(p["field"], "pressure", "{pressure}: {p}");
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.contains("100%"), "{detail}");
        stated.push(stated_max_pressure(detail));
    }
    assert!(stated.iter().all(|&m| m == stated[0]), "{stated:?}");
    let max = stated[0];
    let at_95: Value = s
        .get(&format!("{inflation}?pressure=95&{grid}"))
        .await
        .json()
        .await
        .unwrap();
    let strain_95 = at_95["validity"]["max_strain"].as_f64().unwrap();
    assert!(
        relative(strain_95 * max / 95.0, 1.0) < 1e-5,
        "95 psi strains {strain_95}; the stated largest pressure {max} would strain {}",
        strain_95 * max / 95.0
    );
    let below: Value = s
        .get(&format!("{inflation}?pressure={}&{grid}", 0.999 * max))
        .await
        .json()
        .await
        .unwrap();
    assert!(
        below["validity"]["max_strain"].as_f64().unwrap() <= 1.0,
        "{below}"
    );
    problem(
        s.get(&format!("{inflation}?pressure={}&{grid}", 1.001 * max))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "beyond-strain-range",
    )
    .await;
    let p = problem(
        s.post(&inflation, &json!({ "pressure": 1e308 })).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "beyond-strain-range",
    )
    .await;
    assert_eq!(p["field"], "pressure");
    problem(
        s.get(&format!(
            "/v1/tires/{id}/plots/cross-section.svg?pressure=1e308&{grid}"
        ))
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "beyond-strain-range",
    )
    .await;

    // The loaded tire is inflated first, and refused there by the same words, not
    // blamed on its supports.
    for route in ["axle-force", "axle-force/plots/contact-patch.svg"] {
        let p = problem(
            s.get(&format!(
                "/v1/tires/{id}/{route}?pressure=1e308&vertical_load=3000&{grid}"
            ))
            .await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "beyond-strain-range",
        )
        .await;
        assert_eq!(p["field"], "pressure", "{route}: {p}");
        let loaded_max = stated_max_pressure(p["detail"].as_str().unwrap());
        assert!(
            relative(loaded_max, max) < 1e-6,
            "{loaded_max} against {max}"
        );
    }

    // A job with that pressure fails with the same problem instead of succeeding.
    let mut spec = brewer();
    spec["loads"]["pressure"] = json!(1e308);
    let job = json!({ "spec": spec, "grid": { "n_phi": 31, "n_xi": 24 } });
    let job_id = s.submit(&job).await;
    let done = s.finished_job(&job_id, Duration::from_secs(120)).await;
    assert_eq!(done["state"], "failed", "{done}");
    assert_eq!(
        done["error"]["type"], "urn:carcass:problem:beyond-strain-range",
        "{done}"
    );
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
}

/// A web page can make a browser send a form, text, or bytes without a type to any
/// address without asking (no CORS preflight); such bodies were parsed as JSON, so
/// any page could register tires and submit jobs to a service on localhost. Only
/// `application/json` is read now, and a request naming a host the service is not
/// configured for (DNS rebinding) is refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cross_site_requests_are_not_acted_on() {
    let dir = temp_dir("cross-site");
    let s = Server::start(carcass::service::Settings {
        allowed_hosts: vec!["carcass.example".into(), "127.0.0.1".into()],
        ..settings(dir.path())
    })
    .await;
    let spec = serde_json::to_string(&brewer()).unwrap();
    for ct in [
        Some("application/x-www-form-urlencoded"),
        Some("text/plain;charset=UTF-8"),
        Some("multipart/form-data; boundary=x"),
        None,
    ] {
        let mut r = s.http.post(s.url("/v1/tires")).body(spec.clone());
        if let Some(ct) = ct {
            r = r.header("content-type", ct);
        }
        problem(
            r.send().await.unwrap(),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
        )
        .await;
    }
    let jobs: Value = s.get("/v1/jobs").await.json().await.unwrap();
    assert!(jobs["jobs"].as_array().unwrap().is_empty());
    let tires: Value = s.get("/v1/tires").await.json().await.unwrap();
    assert_eq!(tires["total"], 0, "nothing was registered");
    let r = s
        .http
        .post(s.url("/v1/tires"))
        .header("content-type", "application/json; charset=utf-8")
        .body(spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);

    // The Host allow-list: a name it holds, with or without a port, in any case.
    for (host, status) in [
        ("carcass.example", StatusCode::OK),
        ("Carcass.Example:8080", StatusCode::OK),
        ("rebound.example", StatusCode::MISDIRECTED_REQUEST),
        (
            "carcass.example.rebound.example",
            StatusCode::MISDIRECTED_REQUEST,
        ),
    ] {
        let r = s
            .http
            .get(s.url("/v1/tires"))
            .header("host", host)
            .send()
            .await
            .unwrap();
        if status == StatusCode::OK {
            assert_eq!(r.status(), status, "{host}");
        } else {
            problem(r, status, "host-not-allowed").await;
        }
    }
    // Health probes come by address, and pass.
    let r = s
        .http
        .get(s.url("/healthz"))
        .header("host", "10.1.2.3:8080")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
}

/// CORS is off unless origins are configured: no answer carries an
/// Access-Control-Allow-Origin, so no other site's page reads one; with an origin
/// configured, its preflight passes and other origins' do not.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_is_off_unless_configured() {
    let preflight = |s: &Server, origin: &str| {
        s.http
            .request(reqwest::Method::OPTIONS, s.url("/v1/tires"))
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .header("access-control-request-headers", "content-type")
            .send()
    };
    let allow = |r: &reqwest::Response| {
        r.headers()
            .get("access-control-allow-origin")
            .map(|v| v.to_str().unwrap().to_string())
    };
    let dir = temp_dir("cors-off");
    let s = Server::start(settings(dir.path())).await;
    let r = preflight(&s, "https://app.example").await.unwrap();
    assert_eq!(allow(&r), None, "{:?}", r.headers());
    let r = s
        .http
        .get(s.url("/v1/tires"))
        .header("origin", "https://app.example")
        .send()
        .await
        .unwrap();
    assert_eq!(allow(&r), None);
    s.stop().await;

    let dir = temp_dir("cors-on");
    let s = Server::start(carcass::service::Settings {
        cors_origins: vec!["https://app.example".into()],
        ..settings(dir.path())
    })
    .await;
    let r = preflight(&s, "https://app.example").await.unwrap();
    assert_eq!(allow(&r).as_deref(), Some("https://app.example"));
    let r = preflight(&s, "https://evil.example").await.unwrap();
    assert_eq!(allow(&r), None);
}

/// A missing parameter or field, and one given twice, are named in `field`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn missing_and_repeated_inputs_are_named() {
    let dir = temp_dir("named");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    for query in ["", "n_phi=31", "pressure=95&pressure=96"] {
        let p = problem(
            s.get(&format!("/v1/tires/{id}/inflation?{query}")).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-query",
        )
        .await;
        assert_eq!(p["field"], "pressure", "{query}: {p}");
    }
    let p = problem(
        s.get(&format!("/v1/tires/{id}/axle-force?vertical_load=3000"))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-query",
    )
    .await;
    assert_eq!(p["field"], "pressure", "{p}");
    for (body, field) in [
        (r#"{"detail": "summary"}"#, "pressure"),
        (r#"{"pressure": 95, "pressure": 96}"#, "pressure"),
        (r#"{"pressure": 95, "grid": {"n_phi": 31}}"#, "grid.n_xi"),
    ] {
        let r = s
            .http
            .post(s.url(&format!("/v1/tires/{id}/inflation")))
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .unwrap();
        let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY, "invalid-body").await;
        assert_eq!(p["field"], field, "{body}: {p}");
    }
}

/// `detail=full` of a fine grid was a 194 MB answer. A synchronous answer over the
/// response limit is refused with the job route to take instead, and that route
/// gives the same answer in full.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_answer_over_the_response_limit_points_to_the_job_route() {
    let dir = temp_dir("response-limit");
    let s = Server::start(carcass::service::Settings {
        response_limit_bytes: 64 << 10,
        ..settings(dir.path())
    })
    .await;
    let id = s.create_brewer().await;
    let path = format!("/v1/tires/{id}/inflation?pressure=95&n_phi=31&n_xi=24");
    let summary = s.get(&path).await;
    assert_eq!(summary.status(), StatusCode::OK);
    assert!(summary.bytes().await.unwrap().len() <= 64 << 10);
    let p = problem(
        s.get(&format!("{path}&detail=full")).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "response-too-large",
    )
    .await;
    let detail = p["detail"].as_str().unwrap();
    assert!(
        detail.contains("POST /v1/jobs") && detail.contains("/result"),
        "{detail}"
    );
    let job = json!({ "tire_id": id, "grid": { "n_phi": 31, "n_xi": 24 }, "detail": "full" });
    let job_id = s.submit(&job).await;
    let done = s.finished_job(&job_id, Duration::from_secs(120)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    let result = s.get(&format!("/v1/jobs/{job_id}/result")).await;
    assert_eq!(result.status(), StatusCode::OK);
    assert!(result.bytes().await.unwrap().len() > 64 << 10);
}

/// A load request's pressure that is not a positive number (zero, negative, NaN) is
/// refused by name on every route that takes one: the inflation and the axle force
/// (query and body), their figures, and the sweeps of the job route.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pressure_that_is_not_positive_is_refused_by_name_everywhere() {
    let dir = temp_dir("pressure-sign");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    for pressure in ["0", "-95", "-0", "NaN"] {
        for route in [
            "inflation?",
            "plots/cross-section.svg?",
            "axle-force?vertical_load=3000&",
            "axle-force/plots/contact-patch.svg?vertical_load=3000&",
        ] {
            let path = format!("/v1/tires/{id}/{route}pressure={pressure}&n_phi=31&n_xi=24");
            let p = problem(
                s.get(&path).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-query",
            )
            .await;
            assert_eq!(p["field"], "pressure", "{path}: {p}");
            assert!(p["detail"].as_str().unwrap().contains("positive"), "{p}");
        }
    }
    for pressure in [json!(0), json!(-95.0)] {
        for (route, extra) in [
            ("inflation", json!({})),
            ("axle-force", json!({ "vertical_load": 3000 })),
        ] {
            let mut body = extra.clone();
            body["pressure"] = pressure.clone();
            let p = problem(
                s.post(&format!("/v1/tires/{id}/{route}"), &body).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-body",
            )
            .await;
            assert_eq!(p["field"], "pressure", "{route} {body}: {p}");
        }
        let jobs = [
            (
                json!({ "kind": "load-deflection", "tire_id": id, "pressure": pressure, "vertical_loads": [1000] }),
                "pressure",
            ),
            (
                json!({ "kind": "stiffness-vs-pressure", "tire_id": id, "pressures": [95, pressure], "vertical_load": 1000 }),
                "pressures[1]",
            ),
        ];
        for (job, field) in jobs {
            let p = problem(
                s.post("/v1/jobs", &job).await,
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-body",
            )
            .await;
            assert_eq!(p["field"], field, "{job}: {p}");
        }
    }
    let jobs: Value = s.get("/v1/jobs").await.json().await.unwrap();
    assert!(jobs["jobs"].as_array().unwrap().is_empty(), "{jobs}");
}

/// A point of a stiffness-vs-pressure sweep beyond the strain range fails its job
/// naming that point, `pressures[1]`, not the `pressure` of a single solve.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweep_pressure_beyond_the_strain_range_is_named_by_its_index() {
    let dir = temp_dir("sweep-pressure");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let job = json!({
        "kind": "stiffness-vs-pressure",
        "tire_id": id,
        "pressures": [95, 1e308],
        "vertical_load": 1000,
        "grid": { "n_phi": 31, "n_xi": 90 },
    });
    let job_id = s.submit(&job).await;
    let done = s.finished_job(&job_id, Duration::from_secs(120)).await;
    assert_eq!(done["state"], "failed", "{done}");
    assert_eq!(
        done["error"]["type"], "urn:carcass:problem:beyond-strain-range",
        "{done}"
    );
    assert_eq!(done["error"]["field"], "pressures[1]", "{done}");
}

/// A request body or an object in it written as an array of its fields in order
/// (which serde's derived struct reader would take) is refused 422 naming the
/// field (the whole body by its detail), on every route that reads a body: the spec, a job, an inflation and an
/// axle force.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_array_where_the_schema_says_object_is_refused_by_name() {
    let dir = temp_dir("arrays");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let b = brewer();
    // Its values in key order: refused at the document, not deeper in.
    let spec_array = Value::Array(b.as_object().unwrap().values().cloned().collect());
    let mut grid_array = b.clone();
    grid_array["grid"] = json!([61, 180]);
    let job = |spec: &Value| json!({"kind": "solve", "spec": spec});
    for (path, body, field) in [
        ("/v1/tires".to_string(), spec_array.clone(), "."),
        ("/v1/tires".to_string(), grid_array.clone(), "grid"),
        ("/v1/jobs".to_string(), json!(["solve", b]), "."),
        ("/v1/jobs".to_string(), job(&spec_array), "spec"),
        ("/v1/jobs".to_string(), job(&grid_array), "spec.grid"),
        (
            "/v1/jobs".to_string(),
            json!({"kind": "solve", "tire_id": id, "grid": [21, 36]}),
            "grid",
        ),
        (format!("/v1/tires/{id}/inflation"), json!([95.0]), "."),
        (
            format!("/v1/tires/{id}/inflation"),
            json!({"pressure": 95.0, "grid": [21, 36]}),
            "grid",
        ),
        (
            format!("/v1/tires/{id}/axle-force"),
            json!([95.0, 3000.0]),
            ".",
        ),
    ] {
        let p = problem(
            s.post(&path, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-body",
        )
        .await;
        // The whole body has no field (the problem's `field` is left out) and its
        // detail says ".".
        let named = if field == "." {
            Value::Null
        } else {
            json!(field)
        };
        assert_eq!(p["field"], named, "{path} {body}: {p}");
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.starts_with(&format!("{field}: ")), "{path}: {p}");
        assert!(detail.contains("expected an object"), "{path}: {p}");
    }
}
