//! Job queue benchmarks: submitting and claiming on the SQLite file and on
//! PostgreSQL, both in the same run.
//!
//! `cargo bench --bench jobs` needs PostgreSQL as the store tests do
//! (`CARCASS_TEST_DATABASE_URL`, by default `postgres://postgres@127.0.0.1:5432/test`);
//! the run works in a schema of its own, dropped after. Each store starts with a
//! standing queue of [`BACKLOG`] jobs and is held at that depth:
//! - `jobs-latency/submit/<store>`: one submission (the capacity count under the
//!   queue lock, the insert, the wake-up); the oldest job is then claimed and
//!   finished outside the timing;
//! - `jobs-latency/claim/<store>`: one claim of the oldest queued job; it is then
//!   finished and another submitted outside the timing;
//! - `jobs-throughput/submit+claim/<store>`: [`BATCH`] jobs submitted, then claimed,
//!   by [`CLIENTS`] concurrent callers on one store (the workers of a replica and
//!   its request handlers share one); throughput counts jobs, each one submission
//!   and one claim. The claimed jobs are finished outside the timing.

use carcass::report::Detail;
use carcass::service::store::pg::PgStore;
use carcass::service::store::sqlite::SqliteStore;
use carcass::service::store::{
    JobKind, JobStore, JobSummary, NewJob, Outcome, StageTimings, StoreOptions, Submitted,
};
use carcass::spec::RouteSpec;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::runtime::Runtime;

/// Jobs queued while each latency is measured.
const BACKLOG: usize = 100;
/// Jobs of one throughput iteration.
const BATCH: usize = 240;
/// Concurrent callers of the throughput benchmark.
const CLIENTS: usize = 8;
/// Far above anything queued here: the capacity count runs, and never refuses.
const CAPACITY: usize = 1_000_000;

fn database_url() -> String {
    std::env::var("CARCASS_TEST_DATABASE_URL")
        .unwrap_or_else(|_| "postgres://postgres@127.0.0.1:5432/test".into())
}

static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// A load-deflection job of the size a real one is submitted with.
fn job() -> NewJob {
    let id = format!("bench-{}", NEXT_ID.fetch_add(1, Ordering::Relaxed));
    NewJob {
        input_json: format!(
            "{{\"kind\":\"load-deflection\",\"tire_id\":\"t\",\"pressure\":95,\
             \"vertical_loads\":[1000,2000,4000],\"id\":\"{id}\"}}"
        ),
        id,
        summary: JobSummary {
            kind: JobKind::LoadDeflection,
            tire_id: "t".into(),
            tire_name: Some("Brewer".into()),
            n_phi: 61,
            n_xi: 180,
            route: RouteSpec::Fourier,
            detail: Detail::Summary,
            submitted_by: None,
        },
    }
}

fn done() -> Outcome {
    Outcome::Succeeded {
        report_json: "{\"axle\":{\"fz\":3000}}".into(),
        timings: StageTimings::default(),
    }
}

async fn submit(store: &dyn JobStore) {
    let s = store.submit(job(), CAPACITY).await.unwrap();
    assert!(matches!(s, Submitted::Accepted(_)));
}

/// Claims the oldest queued job; its id and attempt.
async fn claim(store: &dyn JobStore) -> (String, u32) {
    let c = store.claim().await.unwrap().expect("a queued job");
    (c.record.id, c.record.attempts)
}

async fn finish(store: &dyn JobStore, (id, attempt): (String, u32)) {
    store.finish(id, attempt, done()).await.unwrap().unwrap();
}

/// A PostgreSQL schema of this run, dropped with it.
struct Schema {
    name: String,
    rt: Arc<Runtime>,
}

impl Schema {
    fn create(rt: &Arc<Runtime>) -> Self {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let name = format!(
            "bench_jobs_{}_{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        rt.block_on(admin(&format!("CREATE SCHEMA {name}")));
        Self {
            name,
            rt: Arc::clone(rt),
        }
    }

    fn store(&self) -> PgStore {
        let mut config: tokio_postgres::Config = database_url().parse().unwrap();
        config.options(format!("-c search_path={}", self.name));
        self.rt
            .block_on(PgStore::connect_with(config, StoreOptions::new("bench")))
            .unwrap_or_else(|e| panic!("PostgreSQL at {}: {e}", database_url()))
    }
}

impl Drop for Schema {
    fn drop(&mut self) {
        let sql = format!("DROP SCHEMA IF EXISTS {} CASCADE", self.name);
        self.rt.block_on(admin(&sql));
    }
}

async fn admin(sql: &str) {
    let (client, conn) = tokio_postgres::connect(&database_url(), tokio_postgres::NoTls)
        .await
        .unwrap_or_else(|e| panic!("PostgreSQL at {}: {e}", database_url()));
    tokio::spawn(conn);
    client.batch_execute(sql).await.unwrap();
}

/// Both stores, named, each holding its standing queue.
struct Stores {
    all: Vec<(&'static str, Arc<dyn JobStore>)>,
    _dir: tempfile::TempDir,
    _schema: Schema,
}

fn stores(rt: &Arc<Runtime>) -> Stores {
    let dir = tempfile::tempdir().unwrap();
    let sqlite = Arc::new(SqliteStore::open(dir.path(), StoreOptions::new("bench")).unwrap());
    let schema = Schema::create(rt);
    let postgres = Arc::new(schema.store());
    let all: Vec<(&'static str, Arc<dyn JobStore>)> =
        vec![("sqlite", sqlite), ("postgres", postgres)];
    for (_, store) in &all {
        rt.block_on(async {
            for _ in 0..BACKLOG {
                submit(store.as_ref()).await;
            }
        });
    }
    Stores {
        all,
        _dir: dir,
        _schema: schema,
    }
}

fn runtime() -> Arc<Runtime> {
    Arc::new(
        tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap(),
    )
}

fn latency(c: &mut Criterion) {
    let rt = runtime();
    let stores = stores(&rt);
    let mut g = c.benchmark_group("jobs-latency");
    g.sample_size(30).measurement_time(Duration::from_secs(6));
    for (name, store) in &stores.all {
        let store = store.as_ref();
        g.bench_function(BenchmarkId::new("submit", name), |b| {
            b.iter_custom(|iters| {
                rt.block_on(async {
                    let mut spent = Duration::ZERO;
                    for _ in 0..iters {
                        let t = Instant::now();
                        submit(store).await;
                        spent += t.elapsed();
                        finish(store, claim(store).await).await;
                    }
                    spent
                })
            })
        });
        g.bench_function(BenchmarkId::new("claim", name), |b| {
            b.iter_custom(|iters| {
                rt.block_on(async {
                    let mut spent = Duration::ZERO;
                    for _ in 0..iters {
                        let t = Instant::now();
                        let claimed = claim(store).await;
                        spent += t.elapsed();
                        finish(store, claimed).await;
                        submit(store).await;
                    }
                    spent
                })
            })
        });
    }
    g.finish();
}

fn throughput(c: &mut Criterion) {
    let rt = runtime();
    let stores = stores(&rt);
    let mut g = c.benchmark_group("jobs-throughput");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, store) in &stores.all {
        g.bench_function(BenchmarkId::new("submit+claim", name), |b| {
            b.iter_custom(|iters| {
                rt.block_on(async {
                    let mut spent = Duration::ZERO;
                    for _ in 0..iters {
                        let t = Instant::now();
                        on_clients(store, |s| async move { submit(s.as_ref()).await }).await;
                        let claimed =
                            on_clients(store, |s| async move { claim(s.as_ref()).await }).await;
                        spent += t.elapsed();
                        for c in claimed {
                            finish(store.as_ref(), c).await;
                        }
                    }
                    spent
                })
            })
        });
    }
    g.finish();
}

/// Runs `op` [`BATCH`] times on `store`, from [`CLIENTS`] concurrent tasks.
async fn on_clients<T, F, Fut>(store: &Arc<dyn JobStore>, op: F) -> Vec<T>
where
    T: Send + 'static,
    F: Fn(Arc<dyn JobStore>) -> Fut + Send + Sync + Copy + 'static,
    Fut: std::future::Future<Output = T> + Send,
{
    let tasks: Vec<_> = (0..CLIENTS)
        .map(|_| {
            let store = Arc::clone(store);
            tokio::spawn(async move {
                let mut out = Vec::with_capacity(BATCH / CLIENTS);
                for _ in 0..BATCH / CLIENTS {
                    out.push(op(Arc::clone(&store)).await);
                }
                out
            })
        })
        .collect();
    let mut all = Vec::with_capacity(BATCH);
    for t in tasks {
        all.extend(t.await.unwrap());
    }
    all
}

criterion_group!(benches, latency, throughput);
criterion_main!(benches);
