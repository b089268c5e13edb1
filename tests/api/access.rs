//! Access control: API keys made and revoked by `carcass keys`, their scopes, each
//! key's own jobs, its rate limit, the audit line of every write, and the refusal to
//! serve a non-loopback address open by accident.

use crate::support::*;
use carcass::service::{Application, Settings};
use reqwest::StatusCode;
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Runs `carcass keys <args>` on the data directory; returns its standard output.
fn keys_command(dir: &Path, args: &[&str]) -> (String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_carcass"))
        .arg("keys")
        .args(args)
        .arg("--data-dir")
        .arg(dir)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    );
    assert!(out.status.success(), "keys {args:?}: {stderr}");
    (stdout, stderr)
}

/// A key made by the command: (id, token).
fn make_key(dir: &Path, scopes: &str) -> (String, String) {
    let (stdout, stderr) = keys_command(dir, &["create", "--scope", scopes]);
    let token = stdout.trim().to_string();
    let id = stderr
        .split_whitespace()
        .nth(1)
        .unwrap_or_else(|| panic!("no id in: {stderr}"))
        .to_string();
    (id, token)
}

fn with_key(
    s: &Server,
    method: reqwest::Method,
    path: &str,
    token: &str,
) -> reqwest::RequestBuilder {
    s.http.request(method, s.url(path)).bearer_auth(token)
}

async fn get_as(s: &Server, path: &str, token: &str) -> reqwest::Response {
    with_key(s, reqwest::Method::GET, path, token)
        .send()
        .await
        .unwrap()
}

async fn post_as(s: &Server, path: &str, body: &Value, token: &str) -> reqwest::Response {
    with_key(s, reqwest::Method::POST, path, token)
        .json(body)
        .send()
        .await
        .unwrap()
}

fn ids(list: &Value) -> Vec<String> {
    list["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap().to_string())
        .collect()
}

/// Keys are made by the command (a token shown once, 256 random bits, stored as
/// its SHA-256 only), and with `--api-keys` every request but the probes needs one
/// in force, with the scope of what it does; a key sees only its own jobs, an admin
/// key every job; a revoked key is refused within the one-second re-read.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keys_scopes_and_each_keys_own_jobs() {
    let dir = temp_dir("keys");
    let (_, reader) = make_key(dir.path(), "read");
    let (alice_id, alice) = make_key(dir.path(), "read,submit");
    let (bob_id, bob) = make_key(dir.path(), "submit,read");
    let (_, admin) = make_key(dir.path(), "admin");
    for token in [&reader, &alice, &bob, &admin] {
        assert!(
            token.starts_with("carcass_") && token.len() == 8 + 64,
            "{token}"
        );
    }
    assert!(alice != bob);
    let (list, _) = keys_command(dir.path(), &["list"]);
    assert!(
        list.contains(&alice_id) && list.contains("read,submit"),
        "{list}"
    );
    assert!(!list.contains(&alice), "the list shows no token");
    // The store holds the hash, never the token (the file and its write-ahead log).
    let mut stored = Vec::new();
    for file in ["keys.sqlite3", "keys.sqlite3-wal"] {
        stored.extend(std::fs::read(dir.path().join(file)).unwrap_or_default());
    }
    let stored = String::from_utf8_lossy(&stored);
    let hash: String = Sha256::digest(alice.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert!(stored.contains(&hash), "the SHA-256 of the token is stored");
    assert!(!stored.contains(&alice), "the token is not");
    // A scope the service does not have is refused by name.
    let refused = Command::new(env!("CARGO_BIN_EXE_carcass"))
        .args(["keys", "create", "--scope", "read,write", "--data-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let said = String::from_utf8_lossy(&refused.stderr);
    assert!(said.contains("unknown scope 'write'"), "{said}");

    let s = Server::start(Settings {
        api_keys: true,
        ..settings(dir.path())
    })
    .await;
    // No key, or one not in force: 401 with a Bearer challenge. The probes and the
    // document need none.
    let r = s.get("/v1/tires").await;
    assert_eq!(
        r.headers()["www-authenticate"].to_str().unwrap(),
        "Bearer realm=\"carcass\""
    );
    // Without a body the connection is fit for the next request ...
    assert_eq!(r.headers().get("connection"), None);
    problem(r, StatusCode::UNAUTHORIZED, "unauthorized").await;
    // ... with one, refused unread, it is not: the server says it closes it.
    let r = s.post("/v1/tires", &json!({"name": "unread"})).await;
    assert_eq!(
        r.headers().get("connection").map(|v| v.as_bytes()),
        Some(&b"close"[..])
    );
    problem(r, StatusCode::UNAUTHORIZED, "unauthorized").await;
    problem(
        get_as(&s, "/v1/tires", "carcass_0123").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    )
    .await;
    for probe in ["/healthz", "/readyz", "/openapi.yaml"] {
        assert_eq!(s.get(probe).await.status(), StatusCode::OK, "{probe}");
    }

    // Scopes: read reads, submit writes, admin deletes and sees the metrics.
    assert_eq!(
        get_as(&s, "/v1/tires", &reader).await.status(),
        StatusCode::OK
    );
    let p = problem(
        post_as(&s, "/v1/tires", &brewer(), &reader).await,
        StatusCode::FORBIDDEN,
        "forbidden",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("submit"), "{p}");
    let r = post_as(&s, "/v1/tires", &brewer(), &alice).await;
    assert_eq!(r.status(), StatusCode::CREATED);
    let id = brewer_id();
    let inflation = format!("/v1/tires/{id}/inflation");
    assert_eq!(
        post_as(
            &s,
            &inflation,
            &json!({ "pressure": 95, "grid": { "n_phi": 31, "n_xi": 24 } }),
            &reader
        )
        .await
        .status(),
        StatusCode::OK,
        "a solve by POST reads"
    );
    for token in [&reader, &alice] {
        problem(
            get_as(&s, "/metrics", token).await,
            StatusCode::FORBIDDEN,
            "forbidden",
        )
        .await;
        let r = with_key(
            &s,
            reqwest::Method::DELETE,
            &format!("/v1/tires/{id}"),
            token,
        )
        .send()
        .await
        .unwrap();
        problem(r, StatusCode::FORBIDDEN, "forbidden").await;
    }
    assert_eq!(
        get_as(&s, "/metrics", &admin).await.status(),
        StatusCode::OK
    );
    problem(
        post_as(&s, "/v1/jobs", &fast_job("reader"), &reader).await,
        StatusCode::FORBIDDEN,
        "forbidden",
    )
    .await;

    // Each key's own jobs.
    let submit = |token: String, name: &'static str| {
        let s = &s;
        async move {
            let r = post_as(s, "/v1/jobs", &fast_job(name), &token).await;
            assert_eq!(r.status(), StatusCode::ACCEPTED);
            r.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string()
        }
    };
    let alices = submit(alice.clone(), "alice").await;
    let bobs = submit(bob.clone(), "bob").await;
    let list = |token: String| {
        let s = &s;
        async move {
            get_as(s, "/v1/jobs", &token)
                .await
                .json::<Value>()
                .await
                .unwrap()
        }
    };
    assert_eq!(ids(&list(alice.clone()).await), [alices.as_str()]);
    assert_eq!(ids(&list(bob.clone()).await), [bobs.as_str()]);
    let mut all = ids(&list(admin.clone()).await);
    all.sort();
    let mut both = vec![alices.clone(), bobs.clone()];
    both.sort();
    assert_eq!(all, both, "an admin key sees every job");
    for path in [
        format!("/v1/jobs/{alices}"),
        format!("/v1/jobs/{alices}/result"),
    ] {
        problem(
            get_as(&s, &path, &bob).await,
            StatusCode::NOT_FOUND,
            "not-found",
        )
        .await;
    }
    problem(
        post_as(&s, &format!("/v1/jobs/{alices}/cancel"), &json!({}), &bob).await,
        StatusCode::NOT_FOUND,
        "not-found",
    )
    .await;
    // A job names the key that submitted it by its id, never by its token.
    let r = get_as(&s, &format!("/v1/jobs/{alices}"), &alice).await;
    assert_eq!(r.status(), StatusCode::OK);
    let job: Value = r.json().await.unwrap();
    assert_eq!(job["submitted_by"], alice_id.as_str(), "{job}");
    assert!(!job.to_string().contains(&alice), "{job}");
    let listed = list(admin.clone()).await;
    let by: Vec<&str> = listed["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["submitted_by"].as_str().unwrap())
        .collect();
    assert!(
        by.contains(&alice_id.as_str()) && by.contains(&bob_id.as_str()),
        "{listed}"
    );
    assert_eq!(
        get_as(&s, &format!("/v1/jobs/{bobs}"), &admin)
            .await
            .status(),
        StatusCode::OK
    );
    let r = with_key(
        &s,
        reqwest::Method::DELETE,
        &format!("/v1/tires/{id}"),
        &admin,
    )
    .send()
    .await
    .unwrap();
    assert!(r.status().is_success(), "{}", r.status());

    // A revoked key is refused once the server re-reads the keys (every second).
    keys_command(dir.path(), &["revoke", &bob_id]);
    let (list, _) = keys_command(dir.path(), &["list"]);
    let bob_line = list.lines().find(|l| l.starts_with(&bob_id)).unwrap();
    assert!(!bob_line.contains(" - "), "revoked at a time: {bob_line}");
    let start = Instant::now();
    loop {
        let status = get_as(&s, "/v1/tires", &bob).await.status();
        if status == StatusCode::UNAUTHORIZED {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(3),
            "a revoked key still answered {status} after {:?}",
            start.elapsed()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(
        get_as(&s, "/v1/tires", &alice).await.status(),
        StatusCode::OK
    );
}

/// Each key has a token bucket (here 1 request a second, 3 at once): the fourth
/// request at once is a 429 with Retry-After, another key is not held by it, and
/// after the second the bucket holds a request again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_key_has_its_own_rate_limit() {
    let dir = temp_dir("rate");
    let (_, a) = make_key(dir.path(), "read");
    let (_, b) = make_key(dir.path(), "read");
    let s = Server::start(Settings {
        api_keys: true,
        rate_limit: 1.0,
        rate_burst: 3,
        ..settings(dir.path())
    })
    .await;
    for _ in 0..3 {
        assert_eq!(get_as(&s, "/v1/tires", &a).await.status(), StatusCode::OK);
    }
    let r = get_as(&s, "/v1/tires", &a).await;
    assert_eq!(r.headers()["retry-after"], "1");
    problem(r, StatusCode::TOO_MANY_REQUESTS, "rate-limited").await;
    assert_eq!(get_as(&s, "/v1/tires", &b).await.status(), StatusCode::OK);
    tokio::time::sleep(Duration::from_millis(1100)).await;
    assert_eq!(get_as(&s, "/v1/tires", &a).await.status(), StatusCode::OK);
}

/// Failed authentications are limited per client address (here 1 a second, 3 at
/// once): past them every request of the address is a 429 with Retry-After, one with
/// a key in force too (or the answers would still tell a right token from a wrong
/// one), until the bucket refills; a key's own requests do not spend it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn failed_authentications_are_rate_limited_per_address() {
    let dir = temp_dir("auth-failures");
    let (_, good) = make_key(dir.path(), "read");
    let s = Server::start(Settings {
        api_keys: true,
        auth_failure_rate: 1.0,
        auth_failure_burst: 3,
        ..settings(dir.path())
    })
    .await;
    for _ in 0..10 {
        assert_eq!(
            get_as(&s, "/v1/tires", &good).await.status(),
            StatusCode::OK
        );
    }
    problem(
        s.get("/v1/tires").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    )
    .await;
    for guess in ["carcass_00", "carcass_01"] {
        problem(
            get_as(&s, "/v1/tires", guess).await,
            StatusCode::UNAUTHORIZED,
            "unauthorized",
        )
        .await;
    }
    // A write refused here is refused before its body is read: the connection closes.
    let r = post_as(&s, "/v1/tires", &json!({"name": "unread"}), "carcass_03").await;
    assert_eq!(
        r.headers().get("connection").map(|v| v.as_bytes()),
        Some(&b"close"[..])
    );
    problem(r, StatusCode::TOO_MANY_REQUESTS, "rate-limited").await;
    for token in ["carcass_02", good.as_str()] {
        let r = get_as(&s, "/v1/tires", token).await;
        assert_eq!(r.headers()["retry-after"], "1");
        let p = problem(r, StatusCode::TOO_MANY_REQUESTS, "rate-limited").await;
        assert!(
            p["detail"]
                .as_str()
                .unwrap()
                .contains("without a valid API key"),
            "{p}"
        );
    }
    // The probes need no key and are not held.
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
    tokio::time::sleep(Duration::from_millis(1100)).await;
    assert_eq!(
        get_as(&s, "/v1/tires", &good).await.status(),
        StatusCode::OK
    );
}

/// Binding an address that is not loopback with keys off is refused at start-up,
/// naming both ways out; `--insecure-no-auth` or `--api-keys` starts it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_non_loopback_bind_needs_keys_or_an_explicit_flag() {
    let dir = temp_dir("bind");
    let open = Settings {
        bind: "0.0.0.0:0".parse().unwrap(),
        ..settings(dir.path())
    };
    let refused = Application::build(open.clone()).await;
    let message = format!("{:#}", refused.err().expect("refused"));
    assert!(
        message.contains("--api-keys") && message.contains("--insecure-no-auth"),
        "{message}"
    );
    for settings in [
        Settings {
            insecure_no_auth: true,
            ..open.clone()
        },
        Settings {
            api_keys: true,
            ..open
        },
    ] {
        let app = Application::build(settings).await.expect("starts");
        drop(app);
    }
}

/// Every write (registering, deleting, submitting, cancelling), allowed or refused,
/// has an audit line naming the key, the method, the route and the status; reads
/// have none. Read from the log of the `carcass serve` binary.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_write_has_an_audit_line() {
    let dir = temp_dir("audit");
    let (id, token) = make_key(dir.path(), "read,submit");
    let p = Process::start_with(dir.path(), &["--api-keys"]);
    let s = p.client();
    assert_eq!(
        post_as(&s, "/v1/tires", &brewer(), &token).await.status(),
        StatusCode::CREATED
    );
    assert_eq!(
        s.post("/v1/tires", &brewer()).await.status(),
        StatusCode::UNAUTHORIZED
    );
    let r = with_key(
        &s,
        reqwest::Method::DELETE,
        &format!("/v1/tires/{}", brewer_id()),
        &token,
    )
    .send()
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::FORBIDDEN);
    assert_eq!(
        get_as(&s, "/v1/tires", &token).await.status(),
        StatusCode::OK
    );
    let want = [
        (id.as_str(), "POST", "/v1/tires", 201),
        ("-", "POST", "/v1/tires", 401),
        (id.as_str(), "DELETE", "/v1/tires/{id}", 403),
    ];
    let start = Instant::now();
    let audit = loop {
        let audit: Vec<Value> = p
            .logs()
            .into_iter()
            .filter(|l| l["message"] == "audit")
            .collect();
        if audit.len() >= want.len() || start.elapsed() > Duration::from_secs(5) {
            break audit;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let got: Vec<_> = audit
        .iter()
        .map(|l| {
            (
                l["key"].as_str().unwrap_or(""),
                l["method"].as_str().unwrap_or(""),
                l["route"].as_str().unwrap_or(""),
                l["status"].as_u64().unwrap_or(0),
            )
        })
        .collect();
    assert_eq!(got, want, "{audit:?}");
    assert!(
        audit.iter().all(|l| l["span"]["request_id"].is_string()),
        "each line carries its request id: {audit:?}"
    );
}

/// The OpenAPI document declares the bearer scheme and, on each operation, the scope
/// the server checks for it, beside running without a key (keys are optional), and
/// the refusals; the probes need none.
#[test]
fn the_document_declares_the_scheme_and_each_operations_scope() {
    let doc = serde_json::to_value(carcass::service::openapi::document()).unwrap();
    let scheme = &doc["components"]["securitySchemes"]["bearer"];
    assert_eq!(
        (&scheme["type"], &scheme["scheme"]),
        (&json!("http"), &json!("bearer"))
    );
    for (path, method, scope) in [
        ("/v1/tires", "get", "read"),
        ("/v1/tires", "post", "submit"),
        ("/v1/tires/{id}", "delete", "admin"),
        ("/v1/tires/{id}/inflation", "post", "read"),
        ("/v1/jobs", "post", "submit"),
        ("/v1/jobs/{id}/cancel", "post", "submit"),
        ("/v1/jobs/{id}/result", "get", "read"),
        ("/metrics", "get", "admin"),
    ] {
        let op = &doc["paths"][path][method];
        assert_eq!(
            op["security"],
            json!([{}, { "bearer": [scope] }]),
            "{method} {path}"
        );
        for status in ["401", "403", "429"] {
            assert!(
                op["responses"][status].is_object(),
                "{method} {path} {status}"
            );
        }
    }
    for probe in ["/healthz", "/readyz", "/openapi.yaml"] {
        assert!(
            doc["paths"][probe]["get"].get("security").is_none(),
            "{probe}"
        );
    }
}
