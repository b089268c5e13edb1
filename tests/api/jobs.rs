//! `/v1/jobs`: sweeps, the life of a job, cancellation, failure.

use crate::support::*;
use carcass::report::Detail;
use carcass::service::store::sqlite::SqliteStore;
use carcass::service::store::{JobKind, JobStore, JobSummary, NewJob, StoreOptions, Submitted};
use carcass::spec::{RouteSpec, TireSpec};
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn loaded_tire_sweeps_run_as_jobs() {
    let dir = temp_dir("sweeps");
    let s = Server::start(settings(dir.path())).await;
    let id = s.create_brewer().await;
    // The request path prepares the contact the first sweep will find.
    let r = s
        .get(&format!(
            "/v1/tires/{id}/axle-force?pressure=95&vertical_load=1000&{AXLE_GRID}"
        ))
        .await;
    assert_eq!(r.status(), StatusCode::OK);

    let loads = [500.0, 1000.0, 2000.0, 3000.0];
    let grid = json!({ "n_phi": 31, "n_xi": 90 });
    let r = s
        .post(
            "/v1/jobs",
            &json!({
                "kind": "load-deflection",
                "tire_id": id,
                "pressure": 95,
                "vertical_loads": loads,
                "grid": grid,
            }),
        )
        .await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let job: Value = r.json().await.unwrap();
    assert_eq!(
        (job["kind"].as_str(), job["tire_id"].as_str()),
        (Some("load-deflection"), Some(id.as_str()))
    );
    let job_id = job["id"].as_str().unwrap().to_string();
    let done = s.finished_job(&job_id, Duration::from_secs(60)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    assert_eq!(
        done["timings"]["stages"]["cached_factorization"], true,
        "the sweep used the request path's prepared contact"
    );
    let result = s.result(&job_id).await;
    assert_eq!(result["pressure"], 95.0);
    assert_eq!(result["units"]["force"], "lbf");
    let curve = |name: &str| -> Vec<f64> {
        result["curve"][name]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (carried, deflection, stiffness) = (curve("load"), curve("deflection"), curve("stiffness"));
    assert_eq!(carried.len(), loads.len());
    for (got, want) in carried.iter().zip(loads) {
        assert!(relative(*got, want) <= 1e-9, "{got} against {want}");
    }
    assert!(
        deflection.windows(2).all(|w| w[1] > w[0]),
        "deflection grows with the load: {deflection:?}"
    );
    assert!(stiffness.iter().all(|k| *k > 0.0), "{stiffness:?}");
    let reports = result["reports"].as_array().unwrap();
    assert_eq!(reports.len(), loads.len());
    for (report, load) in reports.iter().zip(loads) {
        assert_axle_answer(report, load);
        assert!(report.get("profile").is_none(), "summary detail");
    }

    // Stiffness against pressure, of a spec given whole.
    let job_id = s
        .submit(&json!({
            "kind": "stiffness-vs-pressure",
            "spec": brewer(),
            "pressures": [50, 95, 150],
            "vertical_load": 2000,
            "max_deflection": 1.5,
            "grid": grid,
        }))
        .await;
    let done = s.finished_job(&job_id, Duration::from_secs(60)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    assert_eq!(done["timings"]["stages"]["cached_factorization"], false);
    let result = s.result(&job_id).await;
    assert_eq!(result["vertical_load"], 2000.0);
    assert_eq!(result["curve"]["pressure"], json!([50.0, 95.0, 150.0]));
    let k = result["curve"]["stiffness"].as_array().unwrap();
    let d = result["curve"]["deflection"].as_array().unwrap();
    assert!(
        k[0].as_f64() < k[1].as_f64() && k[1].as_f64() < k[2].as_f64(),
        "stiffness rises with the pressure: {k:?}"
    );
    assert!(
        d[0].as_f64() > d[1].as_f64() && d[1].as_f64() > d[2].as_f64(),
        "deflection falls with the pressure: {d:?}"
    );

    // A long sweep shows its points as progress and stops at a cancel between them.
    let pressures: Vec<f64> = (0..200).map(|k| 50.0 + 0.5 * k as f64).collect();
    let r = s
        .post(
            "/v1/jobs",
            &json!({
                "kind": "stiffness-vs-pressure",
                "tire_id": id,
                "pressures": pressures,
                "vertical_load": 1000,
                "grid": grid,
            }),
        )
        .await;
    let job_id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let running = s
        .wait_job(&job_id, Duration::from_secs(30), |j| {
            j["state"] == "running" && j.get("progress").is_some()
        })
        .await;
    let progress = &running["progress"];
    assert_eq!(progress["stage"], "stiffness-vs-pressure", "{progress}");
    assert_eq!(progress["total"], 200);
    assert!(progress["done"].as_u64().unwrap() < 200);
    let r = s
        .post(&format!("/v1/jobs/{job_id}/cancel"), &json!({}))
        .await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let end = s
        .wait_job(&job_id, Duration::from_secs(60), |j| {
            j["state"] != "running"
        })
        .await;
    assert_eq!(end["state"], "cancelled", "{end}");

    // A load beyond the window fails its job, naming the point.
    let r = s
        .post(
            "/v1/jobs",
            &json!({
                "kind": "load-deflection",
                "tire_id": id,
                "pressure": 95,
                "vertical_loads": [100, 50000],
                "max_deflection": 0.3,
                "grid": grid,
            }),
        )
        .await;
    let job_id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let failed = s.finished_job(&job_id, Duration::from_secs(60)).await;
    assert_eq!(failed["state"], "failed", "{failed}");
    assert_eq!(failed["error"]["field"], "vertical_loads[1]");
    assert_eq!(
        failed["error"]["type"],
        "urn:carcass:problem:contact-window-exceeded"
    );
    assert!(failed["error"]["detail"]
        .as_str()
        .unwrap()
        .contains("contact window"));

    // Sweep requests are checked at submission, naming the field.
    let sweep = |extra: Value| {
        let mut body = json!({
            "kind": "load-deflection",
            "tire_id": id,
            "pressure": 95,
            "vertical_loads": [1000],
        });
        for (k, v) in extra.as_object().unwrap() {
            body[k] = v.clone();
        }
        body
    };
    for (body, field) in [
        (
            sweep(json!({ "vertical_loads": [1000, -5] })),
            "vertical_loads[1]",
        ),
        (sweep(json!({ "vertical_loads": [] })), "vertical_loads"),
        (sweep(json!({ "pressure": 0 })), "pressure"),
        (sweep(json!({ "loads": { "pressure": 95 } })), "loads"),
        (sweep(json!({ "pressures": [95] })), "pressures"),
        (sweep(json!({ "max_deflection": -1 })), "max_deflection"),
        (sweep(json!({ "tire_id": "0123456789abcdef" })), "tire_id"),
        (sweep(json!({ "spec": brewer() })), "tire_id"),
        (
            json!({ "kind": "load-deflection", "tire_id": id, "vertical_loads": [1000] }),
            "pressure",
        ),
        (
            json!({ "kind": "stiffness-vs-pressure", "tire_id": id, "pressures": [95] }),
            "vertical_load",
        ),
        (
            json!({ "tire_id": id, "vertical_load": 3 }),
            "vertical_load",
        ),
        (json!({ "kind": "sideways", "tire_id": id }), "kind"),
        (json!({ "grid": grid }), "spec"),
    ] {
        let p = problem(
            s.post("/v1/jobs", &body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-body",
        )
        .await;
        assert_eq!(p["field"], field, "{body}: {p}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_runs_to_success_with_progress_timings_and_result() {
    let dir = temp_dir("job");
    let gate = Gate::closed();
    let s = Server::gated(settings(dir.path()), &gate).await;
    let r = s.post("/v1/jobs", &held_job("job life cycle")).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let job: Value = r.json().await.unwrap();
    let id = job["id"].as_str().unwrap().to_string();
    assert_eq!(
        (job["state"].as_str(), job["kind"].as_str()),
        (Some("queued"), Some("solve")),
        "a job without a kind is a full solve"
    );
    assert_eq!(
        (job["grid"]["n_phi"].as_u64(), job["route"].as_str()),
        (Some(HELD_GRID.0), Some("direct"))
    );
    assert_eq!(
        job["links"]["result"],
        format!("/v1/jobs/{id}/result").as_str()
    );

    // Held at the gate, the job stays running until the test has looked at it.
    gate.holds(1).await;
    let running = s
        .wait_job(&id, Duration::from_secs(30), |j| {
            j["state"] == "running" && j.get("progress").is_some()
        })
        .await;
    let progress = &running["progress"];
    assert!(
        progress["stage"].as_str().is_some_and(|st| !st.is_empty()),
        "{progress}"
    );
    assert!(progress["done"].as_u64().unwrap() <= progress["total"].as_u64().unwrap());
    assert_eq!(running["attempts"], 1);
    problem(
        s.get(&format!("/v1/jobs/{id}/result")).await,
        StatusCode::CONFLICT,
        "conflict",
    )
    .await;

    gate.open();
    let done = s.finished_job(&id, Duration::from_secs(300)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    let t = &done["timings"];
    assert!(t["queued_at"].as_str().unwrap().ends_with('Z') && t["finished_at"].is_string());
    let at = |name: &str| humantime::parse_rfc3339(t[name].as_str().unwrap()).expect(name);
    assert!(at("queued_at") <= at("started_at") && at("started_at") <= at("finished_at"));
    assert!(t["run_seconds"].as_f64().unwrap() > 0.0);
    assert!(t["stages"]["build_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(t["stages"]["cached_factorization"], false);

    let report = s.result(&id).await;
    assert_eq!(report["checks"]["passed"], true);
    assert_eq!(
        (report["route"].as_str(), report["pressure"].as_f64()),
        (Some("direct"), Some(95.0))
    );
    assert!(report["summary"]["crown_growth"].as_f64().unwrap() > 0.0);

    let list: Value = s
        .get("/v1/jobs?state=succeeded")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(list["jobs"][0]["id"], id.as_str());
    let list: Value = s.get("/v1/jobs?state=queued").await.json().await.unwrap();
    assert!(list["jobs"].as_array().unwrap().is_empty());
    assert_eq!(
        s.metric("carcass_jobs_finished_total", "state=\"succeeded\"")
            .await,
        1.0
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_are_cancelled_queued_or_running_and_a_failing_solve_fails_its_job() {
    let dir = temp_dir("cancel");
    let gate = Gate::closed();
    let s = Server::gated(settings(dir.path()), &gate).await;
    let running: Value = s
        .post("/v1/jobs", &held_job("cancelled while running"))
        .await
        .json()
        .await
        .unwrap();
    let queued: Value = s
        .post("/v1/jobs", &fast_job("cancelled while queued"))
        .await
        .json()
        .await
        .unwrap();
    let (running, queued) = (
        running["id"].as_str().unwrap().to_string(),
        queued["id"].as_str().unwrap().to_string(),
    );

    // The one worker's job is held in its build, so the second stays queued.
    gate.holds(1).await;
    assert_eq!(s.job(&running).await["state"], "running");
    let r = s
        .post(&format!("/v1/jobs/{queued}/cancel"), &json!({}))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.json::<Value>().await.unwrap()["state"], "cancelled");

    let r = s
        .post(&format!("/v1/jobs/{running}/cancel"), &json!({}))
        .await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    assert_eq!(r.json::<Value>().await.unwrap()["cancel_requested"], true);
    // The build hears the stop at its next progress report, once let go.
    gate.open();
    let end = s
        .wait_job(&running, Duration::from_secs(300), |j| {
            j["state"] != "running"
        })
        .await;
    assert_eq!(end["state"], "cancelled", "{end}");
    problem(
        s.post(&format!("/v1/jobs/{running}/cancel"), &json!({}))
            .await,
        StatusCode::CONFLICT,
        "conflict",
    )
    .await;
    let p = problem(
        s.get(&format!("/v1/jobs/{running}/result")).await,
        StatusCode::CONFLICT,
        "conflict",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("cancelled"));

    // Free beads and a point load: a rigid motion the supports cannot react. Valid
    // input, so accepted; the solve finds it and the job fails saying why.
    let mut spec = brewer();
    spec["supports"] = json!({ "start": "free", "end": "free" });
    spec["loads"] =
        json!({ "point": [{ "s": 8.0, "xi_deg": 0.0, "force": { "normal": -100.0 } }] });
    let id = s
        .submit(&json!({ "spec": spec, "grid": { "n_phi": 21, "n_xi": 12 } }))
        .await;
    let failed = s.finished_job(&id, Duration::from_secs(60)).await;
    assert_eq!(failed["state"], "failed", "{failed}");
    assert_eq!(failed["error"]["type"], "urn:carcass:problem:unrestrained");
    assert_eq!(failed["error"]["field"], "supports");
    let p = problem(
        s.get(&format!("/v1/jobs/{id}/result")).await,
        StatusCode::CONFLICT,
        "conflict",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("free to"), "{p}");

    problem(
        s.get("/v1/jobs/nope").await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    problem(
        s.post("/v1/jobs/nope/cancel", &json!({})).await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
}

/// Job ids are UUIDs of version 7 (time-ordered); a job stored under an id of the
/// form older versions gave (28 hex digits) is still shown, listed and run.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_have_uuid_v7_ids_and_older_ids_still_load() {
    let dir = temp_dir("job-ids");
    let old_id = "0193a1b2c3d4e5f60718293a4b5c";
    let request = fast_job("stored under an older id");
    {
        let store = SqliteStore::open(dir.path(), StoreOptions::new("test")).unwrap();
        let job = NewJob {
            id: old_id.to_string(),
            input_json: request.to_string(),
            summary: JobSummary {
                kind: JobKind::Solve,
                tire_id: TireSpec::from_json(request["spec"].to_string().as_bytes())
                    .unwrap()
                    .id(),
                tire_name: Some("stored under an older id".into()),
                n_phi: 31,
                n_xi: 24,
                route: RouteSpec::Fourier,
                detail: Detail::Profile,
                submitted_by: None,
            },
        };
        let submitted = store.submit(job, 8).await.unwrap();
        assert!(matches!(submitted, Submitted::Accepted(_)));
    }
    let s = Server::start(settings(dir.path())).await;
    let done = s
        .wait_job(old_id, Duration::from_secs(60), |j| {
            j["state"] != "queued" && j["state"] != "running"
        })
        .await;
    assert_eq!(
        (done["id"].as_str(), done["state"].as_str()),
        (Some(old_id), Some("succeeded"))
    );
    let report = s.result(old_id).await;
    assert_eq!(report["checks"]["passed"], true);

    let r = s.post("/v1/jobs", &fast_job("a new id")).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(location, format!("/v1/jobs/{id}"));
    let uuid = uuid::Uuid::parse_str(&id).expect("a UUID");
    assert_eq!(uuid.get_version_num(), 7, "{id}");
    let list: Value = s.get("/v1/jobs").await.json().await.unwrap();
    let ids: Vec<&str> = list["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [id.as_str(), old_id],
        "newest first, old and new ids alike"
    );
}

/// A solve job with `model: nonlinear` is the nonlinear inflation, reported as the
/// inflation route reports it (model, Newton history, checks); what it cannot take
/// (the direct route, point loads) is refused at submission by name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nonlinear_solve_job_is_the_nonlinear_inflation() {
    let dir = temp_dir("job-nonlinear");
    let s = Server::start(settings(dir.path())).await;
    let mut job = fast_job("nonlinear solve");
    job["model"] = json!("nonlinear");
    let id = s.submit(&job).await;
    let done = s.finished_job(&id, Duration::from_secs(120)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    let report = s.result(&id).await;
    assert_eq!(report["model"], "nonlinear", "{}", report["model"]);
    assert_eq!(report["checks"]["passed"], true, "{}", report["checks"]);
    assert!(!report["newton"].as_array().unwrap().is_empty());
    assert!(report["summary"]["crown_growth"].as_f64().unwrap() > 0.0);
    assert!(report.get("profile").is_some(), "the detail asked");
    // The same tire inflated by the route: the same crown growth.
    let id_tire = s.create_brewer().await;
    let route: Value = s
        .get(&format!(
            "/v1/tires/{id_tire}/inflation?pressure=95&n_phi=31&n_xi=24&model=nonlinear"
        ))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(
        route["summary"]["crown_growth"], report["summary"]["crown_growth"],
        "job and route"
    );

    let mut direct = fast_job("nonlinear direct");
    direct["model"] = json!("nonlinear");
    direct["route"] = json!("direct");
    let p = problem(
        s.post("/v1/jobs", &direct).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid-body",
    )
    .await;
    assert_eq!(p["field"], "route", "{p}");
}

/// A sweep is admitted on its bound before its contact window is known (the window
/// is found while the contact is built); once it is known, the linear prepared
/// contact's full bound is held to the job budget. A budget exactly the first bound
/// admits the job, and its run refuses the contact at its window, before computing
/// its compliance: the job fails `grid-too-large` and counts no crash, on a thread of
/// the server and in a worker process alike (where it was confined only by its
/// address space, and a window past it would have crashed the worker at each run).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sweeps_contact_window_is_held_to_the_job_budget() {
    use carcass_core::grid::{Grid, Route};
    let tire = brewer_tire();
    let grid = Grid::new(31, 90, "grid").unwrap();
    let before_window = carcass::service::input::axle_bytes(&tire, &grid, Route::Fourier);
    let program = std::path::PathBuf::from(env!("CARGO_BIN_EXE_carcass"));
    for worker_program in [None, Some(program)] {
        let in_worker = worker_program.is_some();
        let dir = temp_dir("sweep-budget");
        let s = Server::start(carcass::service::Settings {
            job_memory_bytes: before_window,
            worker_program,
            ..settings(dir.path())
        })
        .await;
        let id = s.create_brewer().await;
        let job = json!({
            "kind": "load-deflection",
            "tire_id": id,
            "pressure": 95,
            "vertical_loads": [1000],
            "grid": { "n_phi": grid.n_phi, "n_xi": grid.n_xi },
        });
        let job_id = s.submit(&job).await;
        let done = s.finished_job(&job_id, Duration::from_secs(120)).await;
        assert_eq!(
            (done["state"].as_str(), done["crashes"].as_u64()),
            (Some("failed"), Some(0)),
            "in a worker: {in_worker}: {done}"
        );
        let error = &done["error"];
        assert_eq!(
            error["type"], "urn:carcass:problem:grid-too-large",
            "{error}"
        );
        assert_eq!(error["field"], "grid", "{error}");
        assert!(
            error["detail"]
                .as_str()
                .unwrap()
                .contains("over the budget"),
            "{error}"
        );
    }
}

/// A nonlinear sweep is admitted on the nonlinear road's bound (its tangents on the
/// whole grid and their Cholesky factor, `Grid::nonlinear_road_bytes`), not the
/// linear contact's: with a job budget just below it, the linear sweep is accepted
/// and the nonlinear one refused `grid-too-large`, as is the axle force by
/// `model=nonlinear`, which would queue it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nonlinear_sweep_is_admitted_on_the_nonlinear_roads_bound() {
    use carcass_core::grid::{Grid, Route};
    let tire = brewer_tire();
    let grid = Grid::new(21, 36, "grid").unwrap();
    let linear = carcass::service::input::axle_bytes(&tire, &grid, Route::Fourier);
    let nonlinear = carcass::service::input::nonlinear_axle_bytes(&tire, &grid);
    assert!(linear < nonlinear, "{linear} {nonlinear}");
    let dir = temp_dir("nonlinear-budget");
    let s = Server::start(carcass::service::Settings {
        job_memory_bytes: nonlinear - 1,
        ..settings(dir.path())
    })
    .await;
    let id = s.create_brewer().await;
    let sweep = |model: &str| {
        json!({
            "kind": "load-deflection",
            "tire_id": id,
            "pressure": 95,
            "deflections": [0.5],
            "max_deflection": 0.6,
            "model": model,
            "grid": { "n_phi": grid.n_phi, "n_xi": grid.n_xi },
        })
    };
    let r = s.post("/v1/jobs", &sweep("linear")).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let p = problem(
        s.post("/v1/jobs", &sweep("nonlinear")).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "grid-too-large",
    )
    .await;
    assert_eq!(p["field"], "grid", "{p}");
    // The refusal names the bound it holds, the nonlinear road's (as the road's own
    // build says), not the fourier route's.
    let detail = p["detail"].as_str().unwrap();
    assert!(
        detail.contains(&format!(
            "for the {} route",
            carcass_core::nonlinear::contact::ROUTE
        )) && !detail.contains("fourier"),
        "{detail}"
    );
    problem(
        s.get(&format!(
            "/v1/tires/{id}/axle-force?pressure=95&deflection=0.5&n_phi=21&n_xi=36&max_deflection=0.6&model=nonlinear"
        ))
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "grid-too-large",
    )
    .await;
}
