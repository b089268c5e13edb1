//! Worker processes: each job of `carcass serve` runs in a `carcass worker` process
//! of its own, found here through /proc as `ps` would show it. Its crash is its
//! job's alone, a cancel kills it, it dies with its server, the loss of its job's
//! lease kills it, and it cannot map more than its job's memory bound and the stated
//! overhead.

use crate::support::*;
use carcass::service::jobs::worker::{Event, Limits, Worker, WorkerEnd};
use carcass::service::jobs::JobRequest;
use carcass::service::store::Outcome;
use reqwest::StatusCode;
use serde_json::{json, Value};
use std::path::Path;
use std::time::{Duration, Instant};

/// The pid of the worker process of job `job`, a child of `server`, if one runs.
fn worker_of(server: u32, job: &str) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.find_map(|entry| {
        let pid: u32 = entry.ok()?.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        // pid (comm) state ppid ...: the fields after the last ')'.
        let mut after = stat.rsplit_once(')')?.1.split_whitespace();
        let (state, ppid) = (after.next()?, after.next()?.parse::<u32>().ok()?);
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
        let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
        let runs_it = args.windows(2).any(|w| w == [b"--job", job.as_bytes()]);
        (ppid == server && state != "Z" && runs_it).then_some(pid)
    })
}

/// Whether process `pid` is alive (a zombie is not).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| Some(s.rsplit_once(')')?.1.split_whitespace().next()? != "Z"))
        .unwrap_or(false)
}

/// Waits for the worker of `job` other than `not`, failing after a minute.
async fn wait_worker(server: u32, job: &str, not: Option<u32>) -> u32 {
    let start = Instant::now();
    loop {
        if let Some(pid) = worker_of(server, job).filter(|p| Some(*p) != not) {
            return pid;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no worker process of job {job} appeared"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

fn kill(pid: u32) {
    signal(pid, libc::SIGKILL);
}

fn signal(pid: u32, sig: libc::c_int) {
    // SAFETY: a signal to a process of this test's own server.
    assert_eq!(unsafe { libc::kill(pid as i32, sig) }, 0);
}

/// Waits until `pid` is gone, failing after `limit`.
async fn gone(pid: u32, limit: Duration) -> Duration {
    let start = Instant::now();
    while alive(pid) {
        assert!(
            start.elapsed() < limit,
            "process {pid} still alive after {limit:?}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    start.elapsed()
}

/// How `worker` ends, past its progress.
async fn end_of(mut worker: Worker) -> WorkerEnd {
    loop {
        if let Event::End(end) = worker.next().await {
            return end;
        }
    }
}

/// Waits for job `id` to end, and asserts it succeeded at its second run, no crash
/// counted, its report's checks passed.
async fn succeeded_at_its_second_run(c: &Server, id: &str) {
    let done = c.finished_job(id, Duration::from_secs(300)).await;
    assert_eq!(
        (
            done["state"].as_str(),
            done["attempts"].as_u64(),
            done["crashes"].as_u64()
        ),
        (Some("succeeded"), Some(2), Some(0)),
        "{done}"
    );
    assert_eq!(c.result(id).await["checks"]["passed"], true);
}

async fn healthy(c: &Server) {
    assert_eq!(c.get("/healthz").await.status(), StatusCode::OK);
}

/// A job whose worker is SIGKILLed at each of its runs (as the kernel's OOM killer
/// would) fails at the third crash with the reason, while the server goes on
/// answering and running other jobs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_worker_is_killed_at_each_run_fails_after_three_crashes() {
    let dir = temp_dir("poison");
    let p = Process::start(dir.path());
    let c = p.client();
    let poison = c.submit(&slow_job("poison")).await;
    let mut last = None;
    for crash in 1..=3u64 {
        let pid = wait_worker(p.pid(), &poison, last).await;
        kill(pid);
        last = Some(pid);
        let job = c
            .wait_job(&poison, Duration::from_secs(30), |j| j["crashes"] == crash)
            .await;
        // Requeued at the crash, and perhaps claimed again already.
        let attempts = job["attempts"].as_u64().unwrap();
        assert!(attempts == crash || attempts == crash + 1, "{job}");
        healthy(&c).await;
    }
    let failed = c.finished_job(&poison, Duration::from_secs(30)).await;
    assert_eq!(failed["state"], "failed", "{failed}");
    assert_eq!(
        (failed["attempts"].as_u64(), failed["crashes"].as_u64()),
        (Some(3), Some(3))
    );
    let error = &failed["error"];
    assert_eq!(
        error["type"], "urn:carcass:problem:worker-crashed",
        "{error}"
    );
    let detail = error["detail"].as_str().unwrap();
    assert!(
        detail.starts_with("its worker was killed by signal 9 (SIGKILL)")
            && detail.contains("each of 3 runs"),
        "{detail}"
    );
    assert!(worker_of(p.pid(), &poison).is_none());

    let next = c.submit(&fast_job("after the poison")).await;
    let done = c.finished_job(&next, Duration::from_secs(120)).await;
    assert_eq!(
        (done["state"].as_str(), done["crashes"].as_u64()),
        (Some("succeeded"), Some(0)),
        "{done}"
    );
    healthy(&c).await;
}

/// A cancel kills the running job's worker at once: the process is gone by the time
/// the job shows cancelled, long before its solve would have ended.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_kills_the_jobs_worker_process() {
    let dir = temp_dir("cancel-worker");
    let p = Process::start(dir.path());
    let c = p.client();
    let id = c.submit(&slow_job("cancelled in its worker")).await;
    let pid = wait_worker(p.pid(), &id, None).await;
    let asked = Instant::now();
    let r = c.post(&format!("/v1/jobs/{id}/cancel"), &json!({})).await;
    assert!(r.status().is_success(), "{}", r.status());
    let done = c.finished_job(&id, Duration::from_secs(30)).await;
    let took = asked.elapsed();
    assert_eq!(done["state"], "cancelled", "{done}");
    assert_eq!(done["crashes"], 0, "a kill of the runner's own is no crash");
    assert!(!alive(pid), "the worker is gone once its job is cancelled");
    // Not a timing window: a cancel heard by this process kills at once, where the
    // solve takes several seconds; a bound far above the one and below the other.
    assert!(took < Duration::from_secs(2), "the cancel took {took:?}");
}

/// The server killed outright takes its job's worker with it (no orphan goes on
/// computing), and the next start reruns the job without counting a crash.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_server_leaves_no_worker_and_its_job_is_rerun_without_a_crash() {
    let dir = temp_dir("orphan");
    let p = Process::start(dir.path());
    let c = p.client();
    let id = c.submit(&slow_job("outlives no server")).await;
    let pid = wait_worker(p.pid(), &id, None).await;
    p.signal("-KILL");
    let _ = p.wait(Duration::from_secs(10));
    let after = gone(pid, Duration::from_secs(5)).await;
    eprintln!("the worker died {after:?} after its server");

    let p = Process::start(dir.path());
    let c = p.client();
    let done = c.finished_job(&id, Duration::from_secs(300)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    assert_eq!(
        (done["attempts"].as_u64(), done["crashes"].as_u64()),
        (Some(2), Some(0)),
        "{done}"
    );
    p.signal("-TERM");
    assert!(p.wait(Duration::from_secs(30)).success());
}

/// A worker confined below what its job needs fails its own allocation and says so;
/// `need / 8` plus the overhead of the binary's own mappings is far below the peak of
/// a direct solve.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_out_of_address_space_ends_saying_it_ran_out_of_memory() {
    let job: Value = slow_job("out of memory");
    let input = serde_json::to_string(&job).unwrap();
    let need = JobRequest::stored(&input)
        .unwrap()
        .check(u64::MAX)
        .map_err(|e| e.problem())
        .unwrap()
        .need_bytes;
    let limit = need / 8 + (64 << 20);
    let program = Path::new(env!("CARGO_BIN_EXE_carcass"));
    let limits = |address_space| Limits {
        address_space,
        budget: u64::MAX,
    };
    let worker = Worker::spawn(program, "oom", input.clone(), limits(limit)).unwrap();
    match end_of(worker).await {
        WorkerEnd::Crashed(reason) => assert!(
            reason.starts_with(&format!(
                "its worker ran out of memory under the {} MiB limit: memory allocation of",
                limit >> 20
            )),
            "{reason}"
        ),
        other => panic!("{other:?}"),
    }

    // The same job under its bound and the overhead ends as a run.
    let worker = Worker::spawn(program, "fits", input, limits(need + (64 << 20))).unwrap();
    match end_of(worker).await {
        WorkerEnd::Ended(Outcome::Succeeded { report_json, .. }) => {
            let report: Value = serde_json::from_str(&report_json).unwrap();
            assert_eq!(report["checks"]["passed"], true);
        }
        other => panic!("{other:?}"),
    }
}

/// A nonlinear road prepared by the job the axle-force route queues is kept for the
/// route: the binary runs that job on a thread of its own, where its cache is (a
/// road does not cross a worker's pipe), so the same request then answers 200.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binarys_nonlinear_roads_prepared_by_jobs_serve_the_axle_route() {
    let dir = temp_dir("road-of-binary");
    let p = Process::start(dir.path());
    let c = p.client();
    let id = c.create_brewer().await;
    let query = format!(
        "/v1/tires/{id}/axle-force?pressure=95&deflection=0.5&n_phi=21&n_xi=36&max_deflection=0.6&model=nonlinear"
    );
    let r = c.get(&query).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let job: Value = r.json().await.unwrap();
    let job = job["id"].as_str().unwrap().to_owned();
    let done = c.finished_job(&job, Duration::from_secs(600)).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    let r = c.get(&query).await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["x-carcass-cache"], "hit");
}

/// A PostgreSQL schema of one test on the store suite's database
/// (`CARCASS_TEST_DATABASE_URL`), for replicas that share it; dropped with it.
struct SharedStore {
    schema: String,
}

impl SharedStore {
    fn database_url() -> String {
        std::env::var("CARCASS_TEST_DATABASE_URL")
            .unwrap_or_else(|_| "postgres://postgres@127.0.0.1:5432/test".into())
    }

    async fn execute(sql: &str) {
        let (client, conn) = tokio_postgres::connect(&Self::database_url(), tokio_postgres::NoTls)
            .await
            .unwrap_or_else(|e| {
                panic!(
                    "replicas need PostgreSQL at {} (CARCASS_TEST_DATABASE_URL): {e}",
                    Self::database_url()
                )
            });
        tokio::spawn(conn);
        client.batch_execute(sql).await.unwrap();
    }

    async fn create(test: &str) -> Self {
        let schema = format!("w_{test}_{}", std::process::id());
        Self::execute(&format!("CREATE SCHEMA {schema}")).await;
        Self { schema }
    }

    /// The `--database-url` of a replica on this schema.
    fn url(&self) -> String {
        let url = Self::database_url();
        let sep = if url.contains('?') { '&' } else { '?' };
        format!("{url}{sep}options=-c%20search_path%3D{}", self.schema)
    }

    async fn drop_schema(self) {
        Self::execute(&format!("DROP SCHEMA {} CASCADE", self.schema)).await;
    }
}

/// A replica paused past its job's lease (a frozen container: the server and its
/// worker stopped) loses the job to another replica, which runs it again. Resumed,
/// the paused server hears at its next heartbeat that the lease is lost and kills
/// its worker before that can compute on, and records nothing: the job ends once,
/// succeeded by the run that holds the lease, and no crash is counted.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_whose_job_lease_is_lost_is_killed_and_the_job_ends_once() {
    let store = SharedStore::create("lease").await;
    let url = store.url();
    let flags = |name| {
        [
            "--database-url",
            url.as_str(),
            "--job-lease",
            "2s",
            "--replica",
            name,
        ]
    };
    let (dir_a, dir_b) = (temp_dir("lease-a"), temp_dir("lease-b"));
    let a = Process::start_with(dir_a.path(), &flags("a"));
    let id = a.client().submit(&slow_job("lease lost")).await;
    let paused = wait_worker(a.pid(), &id, None).await;
    signal(a.pid(), libc::SIGSTOP);
    signal(paused, libc::SIGSTOP);

    // The other replica requeues the job once its lease has run out, and runs it.
    let b = Process::start_with(dir_b.path(), &flags("b"));
    let c = b.client();
    let taken = c
        .wait_job(&id, Duration::from_secs(60), |j| {
            j["state"] == "running" && j["attempts"] == 2
        })
        .await;
    assert_eq!(taken["crashes"], 0, "{taken}");
    let running = wait_worker(b.pid(), &id, None).await;

    signal(a.pid(), libc::SIGCONT);
    // Killed while still stopped: the paused worker never ran on.
    let after = gone(paused, Duration::from_secs(10)).await;
    eprintln!("the paused replica killed its worker {after:?} after it resumed");
    assert!(alive(running), "the running replica's worker is its own");
    healthy(&a.client()).await;

    succeeded_at_its_second_run(&c, &id).await;
    // The paused replica recorded nothing, and said why.
    let finished = "carcass_jobs_finished_total";
    assert_eq!(a.client().metric(finished, "").await, 0.0);
    assert_eq!(c.metric(finished, "state=\"succeeded\"").await, 1.0);
    let said = |p: &Process, message: &str| p.logs().iter().any(|l| l["message"] == message);
    assert!(said(&a, "worker process killed"));
    assert!(said(
        &a,
        "job's lease lost; its result is another run's to record"
    ));
    drop((a, b));
    store.drop_schema().await;
}

/// How long shutdown gives the run that outlives it in
/// [`at_shutdown_a_run_past_its_grace_is_killed_then_and_rerun_once`].
const GRACE: Duration = Duration::from_millis(1500);

/// How long shutdown gives the run that ends within it in the same test: the
/// 0.3 s solve, with room for a machine busy enough to make it take seconds.
const QUICK_GRACE: Duration = Duration::from_secs(20);

/// Sends SIGTERM to `p` and waits until it has exited, at most a minute: how long
/// it took, its log lines (once its last, "stopped", has been read), and its status.
async fn shut_down(p: Process) -> (Duration, Vec<Value>, std::process::ExitStatus) {
    let asked = Instant::now();
    p.signal("-TERM");
    gone(p.pid(), Duration::from_secs(60)).await;
    let took = asked.elapsed();
    let start = Instant::now();
    while !p.logs().iter().any(|l| l["message"] == "stopped") {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no 'stopped' line"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let logs = p.logs();
    (took, logs, p.wait(Duration::from_secs(10)))
}

/// The log lines of job `job` saying `message`.
fn said_of<'a>(logs: &'a [Value], job: &str, message: &str) -> Vec<&'a Value> {
    logs.iter()
        .filter(|l| l["message"] == message && l["span"]["job"] == job)
        .collect()
}

/// At shutdown with a grace above zero, a run that ends within the grace ends as
/// itself (succeeded, its worker not killed, the server gone as soon as it ended);
/// a run that outlives the grace has its worker killed at the grace's end, not
/// before (the worker lives at least the grace) and the server exits soon after
/// (not at the grace plus the further wait for stragglers): the worker is gone,
/// killed by the runner (not only by its server's death), and the job, back in the
/// queue, runs once more at the next start and succeeds once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn at_shutdown_a_run_past_its_grace_is_killed_then_and_rerun_once() {
    let dir = temp_dir("grace");
    let grace = |g: Duration| format!("{}ms", g.as_millis());
    let (quick_grace, grace) = (grace(QUICK_GRACE), grace(GRACE));
    let flags = ["--job-stop-grace", grace.as_str()];

    // A run that ends within the grace: a direct solve of about 0.3 s, long enough
    // to be seen running.
    let p = Process::start_with(dir.path(), &["--job-stop-grace", quick_grace.as_str()]);
    let mut job = slow_job("ends within the grace");
    job["grid"] = json!({ "n_phi": 61, "n_xi": 90 });
    let quick = p.client().submit(&job).await;
    let quick_worker = wait_worker(p.pid(), &quick, None).await;
    let (took, logs, status) = shut_down(p).await;
    assert!(status.success(), "a graceful shutdown exits 0");
    let began = logs.iter().position(|l| {
        l["message"]
            .as_str()
            .is_some_and(|m| m.starts_with("shutting down"))
    });
    let finished = logs
        .iter()
        .position(|l| l["message"] == "job finished" && l["span"]["job"] == quick.as_str());
    assert!(
        began.is_some() && finished.is_some() && began < finished,
        "the run ended after shutdown began: {began:?}, {finished:?}"
    );
    assert_eq!(
        said_of(&logs, &quick, "job finished")[0]["state"],
        "succeeded"
    );
    assert!(said_of(&logs, &quick, "worker process killed").is_empty());
    assert!(!alive(quick_worker));
    assert!(
        took < QUICK_GRACE,
        "shutdown waited {took:?} for a run that ended within its grace"
    );

    // A run that outlives the grace: the direct solve of a few seconds.
    let p = Process::start_with(dir.path(), &flags);
    let slow = p.client().submit(&slow_job("outlives the grace")).await;
    let worker = wait_worker(p.pid(), &slow, None).await;
    let asked = Instant::now();
    let (worker_gone, server_gone) = tokio::join!(
        async { gone(worker, Duration::from_secs(60)).await },
        shut_down(p)
    );
    let (took, logs, status) = server_gone;
    eprintln!(
        "grace {GRACE:?}: the worker was gone {worker_gone:?} and the server {took:?} after SIGTERM"
    );
    assert!(status.success(), "a graceful shutdown exits 0");
    assert!(!alive(worker), "no worker outlives its server's shutdown");
    assert!(
        worker_gone >= GRACE && worker_gone <= asked.elapsed(),
        "the worker was killed {worker_gone:?} after SIGTERM, within the grace {GRACE:?}"
    );
    // Past the grace by what the kill, the store's release and the exit take; the
    // server would wait 10 s more for a run it did not stop.
    assert!(
        took >= GRACE && took < GRACE + Duration::from_secs(3),
        "shutdown took {took:?} with a grace of {GRACE:?}"
    );
    let killed = said_of(&logs, &slow, "worker process killed");
    assert_eq!(killed.len(), 1, "{logs:?}");
    assert_eq!(killed[0]["pid"], worker);
    assert_eq!(
        said_of(
            &logs,
            &slow,
            "job interrupted by shutdown; back in the queue"
        )
        .len(),
        1
    );
    assert!(said_of(&logs, &slow, "job finished").is_empty());

    // The next start runs it once more, to its end, once.
    let p = Process::start(dir.path());
    let c = p.client();
    succeeded_at_its_second_run(&c, &slow).await;
    let finished = "carcass_jobs_finished_total";
    assert_eq!(c.metric(finished, "state=\"succeeded\"").await, 1.0);
    let quick = c.job(&quick).await;
    assert_eq!(
        (quick["state"].as_str(), quick["attempts"].as_u64()),
        (Some("succeeded"), Some(1)),
        "{quick}"
    );
    let (_, logs, status) = shut_down(p).await;
    assert!(status.success());
    assert_eq!(said_of(&logs, &slow, "job finished").len(), 1);
}
