//! `/v1/tires/{id}/axle-force`: the loaded tire on the request path.

use crate::support::*;
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn axle_forces_come_from_a_cached_prepared_contact() {
    let dir = temp_dir("axle");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let axle = format!("/v1/tires/{id}/axle-force");

    let r = s
        .get(&format!(
            "{axle}?pressure=95&vertical_load=2000&{AXLE_GRID}"
        ))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(
        (
            &r.headers()["x-carcass-cache"],
            &r.headers()["x-carcass-report-cache"]
        ),
        (&"miss".parse().unwrap(), &"miss".parse().unwrap())
    );
    let first: Value = r.json().await.unwrap();
    assert_axle_answer(&first, 2000.0);
    assert_eq!(first["grid"], json!({ "n_phi": 31, "n_xi": 90 }));
    assert_eq!(
        (first["pressure"].as_f64(), first["route"].as_str()),
        (Some(95.0), Some("fourier"))
    );
    assert!(first.get("profile").is_none());
    // A summary solves the axle's harmonics (0 and 1); a profile every one (90 / 2 + 1).
    assert_eq!(first["checks"]["harmonics_solved"], 2);

    // Another load at the same pressure and setup builds nothing.
    let r = s
        .post(
            &axle,
            &json!({
                "pressure": 95,
                "vertical_load": 4000,
                "grid": { "n_phi": 31, "n_xi": 90 },
                "detail": "profile",
            }),
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(
        (
            &r.headers()["x-carcass-cache"],
            &r.headers()["x-carcass-report-cache"]
        ),
        (&"hit".parse().unwrap(), &"miss".parse().unwrap())
    );
    let heavier: Value = r.json().await.unwrap();
    assert_axle_answer(&heavier, 4000.0);
    assert!(heavier["deflection"].as_f64() > first["deflection"].as_f64());
    assert!(heavier["patch"]["area"].as_f64() > first["patch"]["area"].as_f64());
    assert_eq!(heavier["profile"]["s"].as_array().unwrap().len(), 31);
    assert_eq!(heavier["checks"]["harmonics_solved"], 46);
    assert_eq!(
        s.metric("carcass_contact_cache_misses_total", "").await,
        1.0
    );
    assert_eq!(s.metric("carcass_contact_cache_hits_total", "").await, 1.0);
    assert_eq!(
        s.metric(
            "carcass_solve_duration_seconds_count",
            "stage=\"contact_build\""
        )
        .await,
        1.0,
        "one prepared contact for both loads"
    );
    assert_eq!(
        s.metric(
            "carcass_solve_duration_seconds_count",
            "stage=\"contact_solve\""
        )
        .await,
        2.0
    );

    // The same request again: answered from the rendered reports.
    let r = s
        .get(&format!(
            "{axle}?vertical_load=2000&pressure=95&{AXLE_GRID}"
        ))
        .await;
    assert_eq!(r.headers()["x-carcass-report-cache"], "hit");
    assert_eq!(r.json::<Value>().await.unwrap(), first);

    // Driven by the deflection the load gave: the same state.
    let d = first["deflection"].as_f64().unwrap();
    let r = s
        .get(&format!("{axle}?pressure=95&deflection={d}&{AXLE_GRID}"))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["x-carcass-cache"], "hit");
    let by_deflection: Value = r.json().await.unwrap();
    assert_eq!(by_deflection["checks"]["passed"], true);
    assert_eq!(by_deflection["deflection"].as_f64(), Some(d));
    assert!(relative(by_deflection["load"].as_f64().unwrap(), 2000.0) <= 1e-6);
    assert_eq!(by_deflection["patch"]["nodes"], first["patch"]["nodes"]);

    // The figures, from the same prepared contact and the answer's own query.
    for (name, title) in [
        ("contact-patch", "Contact pressure"),
        ("loaded-cross-section", "Loaded cross-section"),
    ] {
        let r = s
            .get(&format!(
                "{axle}/plots/{name}.svg?pressure=95&vertical_load=2500&{AXLE_GRID}&detail=profile"
            ))
            .await;
        assert_eq!(r.status(), StatusCode::OK, "{name}");
        assert_eq!(r.headers()["content-type"], "image/svg+xml");
        assert_eq!(r.headers()["x-carcass-cache"], "hit");
        let svg = r.text().await.unwrap();
        assert!(svg_text(&svg).contains(title), "{name}: {svg}");
    }
    problem(
        s.get(&format!(
            "{axle}/plots/cross-section.svg?pressure=95&vertical_load=2500"
        ))
        .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;

    // Another pressure is another prestress: a new prepared contact.
    let r = s
        .get(&format!(
            "{axle}?pressure=60&vertical_load=2000&{AXLE_GRID}"
        ))
        .await;
    assert_eq!(r.headers()["x-carcass-cache"], "miss");
    let softer: Value = r.json().await.unwrap();
    assert_axle_answer(&softer, 2000.0);
    assert!(
        softer["vertical_stiffness"].as_f64() < first["vertical_stiffness"].as_f64(),
        "the stiffness rises with the pressure"
    );
    assert_eq!(s.metric("carcass_contact_cache_entries", "").await, 2.0);
    assert!(s.metric("carcass_contact_cache_bytes", "").await > 1e5);
    assert_eq!(
        s.metric("carcass_cache_entries", "").await,
        0.0,
        "the loaded tire keeps no elastic factorization of its own"
    );

    // Deleting the tire drops its prepared contacts.
    s.delete(&format!("/v1/tires/{id}")).await;
    assert_eq!(s.metric("carcass_contact_cache_entries", "").await, 0.0);
    assert_eq!(s.metric("carcass_contact_cache_bytes", "").await, 0.0);
    problem(
        s.get(&format!("{axle}?pressure=95&vertical_load=2000"))
            .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn axle_force_inputs_are_checked_and_the_field_named() {
    let dir = temp_dir("axle-bad");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let axle = format!("/v1/tires/{id}/axle-force");

    for (body, field) in [
        (
            json!({ "pressure": 95, "vertical_load": 1000, "deflection": 0.5 }),
            "deflection",
        ),
        (json!({ "pressure": 95 }), "vertical_load"),
        (
            json!({ "pressure": 95, "vertical_load": -1 }),
            "vertical_load",
        ),
        (
            json!({ "pressure": 95, "vertical_load": 0 }),
            "vertical_load",
        ),
        (json!({ "pressure": 95, "deflection": -0.1 }), "deflection"),
        (
            json!({ "pressure": -95, "vertical_load": 1000 }),
            "pressure",
        ),
        (
            json!({ "pressure": 95, "vertical_load": 1000, "max_deflection": 0 }),
            "max_deflection",
        ),
        (
            json!({ "pressure": 95, "vertical_load": 1000, "max_deflection": 100 }),
            "max_deflection",
        ),
        (
            json!({ "pressure": 95, "vertical_load": 1000, "tread_offset": -0.2 }),
            "tread_offset",
        ),
        (
            json!({ "pressure": 95, "vertical_load": 1000, "detail": "full" }),
            "detail",
        ),
        (json!({ "pressure": 95, "load": 1000 }), "load"),
    ] {
        let p = problem(
            s.post(&axle, &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-body",
        )
        .await;
        assert_eq!(p["field"], field, "{body}: {p}");
    }
    // A number too large for a double, where a NaN would otherwise slip in.
    let r = s
        .http
        .post(s.url(&axle))
        .header("content-type", "application/json")
        .body(r#"{"pressure": 95, "vertical_load": 1e999}"#)
        .send()
        .await
        .unwrap();
    let p = problem(r, StatusCode::UNPROCESSABLE_ENTITY, "invalid-body").await;
    assert_eq!(p["field"], "vertical_load");
    for (query, field) in [
        ("pressure=95&vertical_load=NaN", "vertical_load"),
        ("pressure=95&vertical_load=inf", "vertical_load"),
        ("pressure=95&deflection=NaN", "deflection"),
        ("pressure=95&vertical_load=1000&deflection=1", "deflection"),
        ("pressure=95", "vertical_load"),
        ("pressure=95&vertical_load=1000&n_phi=2", "n_phi"),
        (
            "pressure=95&vertical_load=1000&max_deflection=NaN",
            "max_deflection",
        ),
        ("pressure=95&vertical_load=1000&detail=full", "detail"),
    ] {
        let p = problem(
            s.get(&format!("{axle}?{query}")).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-query",
        )
        .await;
        assert_eq!(p["field"], field, "{query}: {p}");
    }
    // A load or a deflection beyond the contact window is refused, naming it.
    for (drive, field) in [
        ("vertical_load=50000", "vertical_load"),
        ("deflection=2", "deflection"),
    ] {
        let p = problem(
            s.get(&format!(
                "{axle}?pressure=95&{drive}&max_deflection=0.3&{AXLE_GRID}"
            ))
            .await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "contact-window-exceeded",
        )
        .await;
        assert_eq!(p["field"], field, "{p}");
        assert!(
            p["detail"].as_str().unwrap().contains("contact window"),
            "{p}"
        );
    }
    let p = problem(
        s.post(
            &axle,
            &json!({
                "pressure": 95,
                "vertical_load": 50000,
                "max_deflection": 0.3,
                "grid": { "n_phi": 31, "n_xi": 90 },
            }),
        )
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "contact-window-exceeded",
    )
    .await;
    assert_eq!(p["field"], "vertical_load");
    // Free beads cannot carry a road load (nor hold the inflation, whose net axial
    // force is round-off).
    let mut free = brewer();
    free["supports"] = json!({ "start": "free", "end": "free" });
    let free_id = s
        .post("/v1/tires", &free)
        .await
        .json::<Value>()
        .await
        .unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let p = problem(
        s.get(&format!(
            "/v1/tires/{free_id}/axle-force?pressure=95&vertical_load=1000&{AXLE_GRID}"
        ))
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unrestrained",
    )
    .await;
    assert_eq!(p["field"], "supports");
    problem(
        s.get(
            "/v1/tires/0123456789abcdef0123456789abcdef/axle-force?pressure=95&vertical_load=1000",
        )
        .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    problem(
        s.post(
            "/v1/tires/0123456789abcdef0123456789abcdef/axle-force",
            &json!({ "pressure": 95, "vertical_load": 1000 }),
        )
        .await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    problem(
        s.get(&format!("{axle}/plots/contact-patch.svg?pressure=95"))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-query",
    )
    .await;
    assert_eq!(
        s.metric("carcass_contact_cache_entries", "").await,
        1.0,
        "only the window of the loads refused was prepared"
    );
}

/// A pressure far beyond the tire's (the Brewer tire at 61446 psi, the tire's own
/// 61 x 180 grid) once left the prestressed tire without stiffness against the road
/// and answered 500 ("a trial patch of 1 nodes is singular"). It strains the laminate
/// by 47 times the range the linear model answers for, so it is refused before any
/// contact is prepared: a 422 naming the pressure and the largest one the tire
/// carries, not a 500 and not the patch. (A singular patch within the range is
/// mapped to `singular-patch`, naming the drive: `service::error`'s tests.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pressure_that_leaves_no_patch_stiffness_is_refused_by_name() {
    let dir = temp_dir("axle-singular-patch");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let p = problem(
        s.get(&format!(
            "/v1/tires/{id}/axle-force?pressure=61446.23&deflection=0.2339"
        ))
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "beyond-strain-range",
    )
    .await;
    assert_eq!(p["field"], "pressure", "{p}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("this tire carries at most 1.299840e3"),
        "{p}"
    );
    assert_eq!(
        s.metric("carcass_contact_cache_entries", "").await,
        0.0,
        "no contact was prepared"
    );
}

/// `model=nonlinear`: the first request at a pressure and setup not prepared goes to
/// the job queue (202, `Location` the job), the job prepares the nonlinear road and
/// answers the point; the same request then answers 200 from the kept road, with
/// the job's answer, its checks passed, its Newton history and the load the wheel
/// carries equal to the road's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nonlinear_axle_forces_are_prepared_by_a_job_then_served() {
    let dir = temp_dir("axle-nonlinear");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    let query = format!(
        "/v1/tires/{id}/axle-force?pressure=95&deflection=0.5&n_phi=21&n_xi=36&max_deflection=0.6&model=nonlinear"
    );
    let r = s.get(&query).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let location = r.headers()["location"].to_str().unwrap().to_owned();
    let job: Value = r.json().await.unwrap();
    assert_eq!(job["kind"], "load-deflection", "{job}");
    assert_eq!(
        location,
        format!("/v1/jobs/{}", job["id"].as_str().unwrap())
    );
    let job_id = job["id"].as_str().unwrap().to_owned();
    let done = s.finished_job(&job_id, Duration::from_secs(600)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    let result = s.result(&job_id).await;
    let from_job = &result["reports"][0];
    assert_eq!(from_job["model"], "nonlinear", "{from_job}");

    let r = s.get(&query).await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["x-carcass-cache"], "hit");
    let a: Value = r.json().await.unwrap();
    assert_eq!(a["model"], "nonlinear");
    let load = a["load"].as_f64().unwrap();
    assert_axle_answer(&a, load);
    assert!((a["deflection"].as_f64().unwrap() - 0.5).abs() < 1e-9);
    assert!(relative(from_job["load"].as_f64().unwrap(), load) < 1e-8);
    assert!(!a["newton"].as_array().unwrap().is_empty());
    assert!(a["validity"]["max_strain"].as_f64().unwrap() > 0.0);
    assert!(a["checks"].get("compliance_residual").is_none());

    // Its figure comes from the same road.
    let r = s
        .get(&query.replace("/axle-force?", "/axle-force/plots/contact-patch.svg?"))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert!(svg_text(&r.text().await.unwrap()).contains("Contact pressure (nonlinear)"));

    // The loaded fields through the contact centre, from the same road: the same
    // answer with its profile, whose contact-centre node sits on the road (within the
    // solver's gap tolerance) and none of whose nodes is beyond it.
    let r = s.get(&format!("{query}&detail=profile")).await;
    assert_eq!(r.status(), StatusCode::OK);
    let f: Value = r.json().await.unwrap();
    assert_eq!(f["load"], a["load"]);
    let profile = &f["profile"];
    assert_eq!(profile["xi_deg"], 0.0);
    let column = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (r0, ur) = (column(&profile["r"]), column(&profile["fields"]["u_r"]));
    let radius: Vec<f64> = r0.iter().zip(&ur).map(|(a, b)| a + b).collect();
    let road = f["loaded_radius"].as_f64().unwrap();
    let tol = 1e-9 * f["free_radius"].as_f64().unwrap();
    let top = radius.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        (top - road).abs() <= tol,
        "contact centre {top} against the road {road}"
    );
    for name in ["eps_phi", "eps_xi", "n_phi", "n_xi", "m_phi", "rotation"] {
        let v = column(&profile["fields"][name]);
        assert_eq!(v.len(), radius.len(), "{name}");
        assert!(v.iter().any(|x| *x != 0.0), "{name} is all zero");
    }
}

/// A nonlinear answer from a kept road is admitted on the nonlinear answer's own
/// bound (`Grid::nonlinear_road_bytes` and its report's share), not the linear
/// contact's: with the request budget between the two, the road is built by its job
/// (held to the job budget), and the same request on the kept road, and its figure,
/// are then refused `grid-too-large` naming the nonlinear route; the linear answer
/// on that grid is within the budget and answered.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nonlinear_answer_on_a_kept_road_is_admitted_on_the_nonlinear_bound() {
    use carcass_core::grid::{Grid, Route};
    let tire = brewer_tire();
    let grid = Grid::new(21, 36, "grid").unwrap();
    let linear = carcass::service::input::axle_bytes(&tire, &grid, Route::Fourier);
    let nonlinear = carcass::service::input::nonlinear_axle_bytes(&tire, &grid);
    assert!(linear < nonlinear - 1, "{linear} {nonlinear}");
    let dir = temp_dir("axle-nonlinear-budget");
    let s = Server::start(carcass::service::Settings {
        contact_cache_bytes: nonlinear - 1,
        ..settings(dir.path())
    })
    .await;
    let id = s.create_brewer().await;
    let query = format!(
        "/v1/tires/{id}/axle-force?pressure=95&deflection=0.5&n_phi=21&n_xi=36&max_deflection=0.6&model=nonlinear"
    );
    let r = s.get(&query).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let job: Value = r.json().await.unwrap();
    let done = s
        .finished_job(job["id"].as_str().unwrap(), Duration::from_secs(600))
        .await;
    assert_eq!(done["state"], "succeeded", "{done}");
    for path in [
        query.clone(),
        query.replace("/axle-force?", "/axle-force/plots/contact-patch.svg?"),
    ] {
        let p = problem(
            s.get(&path).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "grid-too-large",
        )
        .await;
        assert_eq!(p["field"], "grid", "{path}: {p}");
        let detail = p["detail"].as_str().unwrap();
        assert!(
            detail.contains(&format!(
                "for the {} route",
                carcass_core::nonlinear::contact::ROUTE
            )),
            "{path}: {detail}"
        );
    }
    let r = s.get(&query.replace("&model=nonlinear", "")).await;
    assert_eq!(r.status(), StatusCode::OK);
}
