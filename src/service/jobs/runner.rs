//! Job workers: a fixed number of them claim queued jobs from the store and run each
//! on a blocking thread of its own, so long solves never take the request path's
//! solver slots.
//!
//! While a job runs, its worker wakes every [`HEARTBEAT`]: it persists the latest
//! progress the core reported (so at most a few writes a second, however often the
//! core reports) and reads back whether a cancel was requested, which reaches the
//! core as [`Control::Stop`] at its next report. A cancel received by this process
//! takes the short way, a flag set at once.
//!
//! At shutdown workers stop claiming, interrupt their running jobs the same way, and
//! put them back in the queue: they run again at the next start, as do jobs a crash
//! left running (see `store::JobStore::recover`). A job taken from the queue uses a
//! cached factorization when the request path has one; it does not add its own to
//! the cache, whose budget is sized for the request path.

use super::JobRequest;
use crate::core::progress::Control;
use crate::core::solution::Solution;
use crate::core::solve::System;
use crate::core::CoreError;
use crate::report::SolveReport;
use crate::service::cache::{SystemCache, SystemKey};
use crate::service::error::ApiError;
use crate::service::metrics::Metrics;
use crate::service::store::{Claimed, JobProgress, JobStore, Outcome, StageTimings};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{watch, Notify};
use tokio::task::JoinHandle;
use tracing::Instrument;

/// How often a running job's progress is persisted and its cancel flag read.
pub const HEARTBEAT: Duration = Duration::from_millis(500);
/// How often an idle worker looks at the queue without being woken (jobs submitted
/// through another process sharing the store).
const IDLE_POLL: Duration = Duration::from_secs(2);
/// Runs of one job a crash may interrupt before it is failed instead of retried.
pub const MAX_ATTEMPTS: u32 = 3;

/// Flags the core's progress callback reads.
#[derive(Default)]
struct JobControl {
    cancel: AtomicBool,
    shutdown: AtomicBool,
}

impl JobControl {
    fn should_stop(&self) -> bool {
        self.cancel.load(Ordering::Acquire) || self.shutdown.load(Ordering::Acquire)
    }
}

/// How a run on the blocking thread ended.
enum RunEnd {
    Done {
        report_json: String,
        timings: StageTimings,
    },
    Failed {
        error: ApiError,
        timings: Option<StageTimings>,
    },
    Stopped,
}

pub struct Runner {
    store: Arc<dyn JobStore>,
    cache: Arc<SystemCache>,
    metrics: Arc<Metrics>,
    wake: Notify,
    running: Mutex<HashMap<String, Arc<JobControl>>>,
}

impl Runner {
    pub fn new(store: Arc<dyn JobStore>, cache: Arc<SystemCache>, metrics: Arc<Metrics>) -> Self {
        Self {
            store,
            cache,
            metrics,
            wake: Notify::new(),
            running: Mutex::new(HashMap::new()),
        }
    }

    /// Starts `n` workers; they stop when `stop` turns true.
    pub fn start(self: &Arc<Self>, n: usize, stop: watch::Receiver<bool>) -> Vec<JoinHandle<()>> {
        (0..n)
            .map(|k| {
                tokio::spawn(
                    Arc::clone(self)
                        .worker(k, stop.clone())
                        .instrument(tracing::info_span!("worker", worker = k)),
                )
            })
            .collect()
    }

    /// A job was queued.
    pub fn wake(&self) {
        self.wake.notify_one();
    }

    /// Stops a running job of this process at its next progress report.
    pub fn cancel(&self, id: &str) {
        if let Some(c) = self
            .running
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(id)
        {
            c.cancel.store(true, Ordering::Release);
        }
    }

    async fn worker(self: Arc<Self>, k: usize, mut stop: watch::Receiver<bool>) {
        tracing::debug!(worker = k, "worker started");
        while !*stop.borrow() {
            match self.store.claim().await {
                Ok(Some(job)) => self.execute(job, &mut stop).await,
                Ok(None) => {
                    tokio::select! {
                        _ = self.wake.notified() => {}
                        _ = tokio::time::sleep(IDLE_POLL) => {}
                        _ = stop.changed() => {}
                    }
                }
                Err(e) => {
                    tracing::error!(error = %e, "cannot claim a job; retrying");
                    tokio::select! {
                        _ = tokio::time::sleep(IDLE_POLL) => {}
                        _ = stop.changed() => {}
                    }
                }
            }
        }
        tracing::debug!(worker = k, "worker stopped");
    }

    async fn execute(&self, job: Claimed, stop: &mut watch::Receiver<bool>) {
        let id = job.record.id.clone();
        let span = tracing::info_span!("job", job = %id, attempt = job.record.attempts);
        async {
            let wait_s = job.record.started_ms.map(|s| (s - job.record.created_ms).max(0) as f64 / 1e3);
            tracing::info!(wait_s, "job started");
            let control = Arc::new(JobControl::default());
            self.running.lock().unwrap_or_else(|e| e.into_inner()).insert(id.clone(), Arc::clone(&control));
            if job.record.cancel_requested {
                control.cancel.store(true, Ordering::Release);
            }
            let (progress_tx, mut progress_rx) = watch::channel(None::<JobProgress>);
            let (cache, metrics, c) = (Arc::clone(&self.cache), Arc::clone(&self.metrics), Arc::clone(&control));
            let span = tracing::Span::current();
            let started = Instant::now();
            let mut task = tokio::task::spawn_blocking(move || span.in_scope(|| run(&job.input_json, &cache, &metrics, &c, &progress_tx)));
            let mut heartbeat = tokio::time::interval(HEARTBEAT);
            heartbeat.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            let end = loop {
                tokio::select! {
                    end = &mut task => break end,
                    _ = heartbeat.tick() => {
                        let progress = if progress_rx.has_changed().unwrap_or(false) { progress_rx.borrow_and_update().clone() } else { None };
                        match self.store.heartbeat(id.clone(), progress).await {
                            Ok(true) => control.cancel.store(true, Ordering::Release),
                            Ok(false) => {}
                            Err(e) => tracing::warn!(error = %e, "cannot record progress"),
                        }
                    }
                    Ok(()) = stop.changed() => {
                        if *stop.borrow() {
                            control.shutdown.store(true, Ordering::Release);
                        }
                    }
                }
            };
            self.running.lock().unwrap_or_else(|e| e.into_inner()).remove(&id);
            let run_s = started.elapsed().as_secs_f64();
            let end = end.unwrap_or_else(|e| RunEnd::Failed { error: ApiError::internal(format!("job task failed: {e}")), timings: None });
            let (outcome, state) = match end {
                RunEnd::Done { report_json, timings } => (Some(Outcome::Succeeded { report_json, timings }), "succeeded"),
                RunEnd::Failed { error, timings } => {
                    tracing::info!(error = %error.problem().detail, "job failed");
                    (Some(Outcome::Failed { error: error.problem(), timings }), "failed")
                }
                RunEnd::Stopped if control.cancel.load(Ordering::Acquire) => (Some(Outcome::Cancelled), "cancelled"),
                RunEnd::Stopped => (None, "released"),
            };
            let stored = match outcome {
                Some(o) => self.store.finish(id.clone(), o).await,
                None => self.store.release(id.clone()).await,
            };
            match stored {
                Ok(()) if state == "released" => tracing::info!(run_s, "job interrupted by shutdown; back in the queue"),
                Ok(()) => {
                    self.metrics.job_finished(state);
                    tracing::info!(run_s, state, "job finished");
                }
                // The job stays running in the store; the next start requeues it.
                Err(e) => tracing::error!(error = %e, state, "cannot record the job's end"),
            }
        }
        .instrument(span)
        .await
    }
}

/// Runs one job to its end, on a blocking thread.
fn run(
    input_json: &str,
    cache: &SystemCache,
    metrics: &Metrics,
    control: &JobControl,
    progress: &watch::Sender<Option<JobProgress>>,
) -> RunEnd {
    let report = |stage: &str, done: usize, total: usize| {
        progress.send_replace(Some(JobProgress {
            stage: stage.to_owned(),
            done: done as u64,
            total: total as u64,
        }));
    };
    let req: JobRequest = match crate::spec::parse_json(input_json.as_bytes()) {
        Ok(r) => r,
        Err(e) => {
            return RunEnd::Failed {
                error: ApiError::internal(format!("stored job input does not parse: {e}")),
                timings: None,
            }
        }
    };
    // Checked at submission; checked again because the physics' rules may have grown
    // stricter since, and the budget no longer matters once accepted.
    let checked = match req.check(u64::MAX) {
        Ok(c) => c,
        Err(error) => {
            return RunEnd::Failed {
                error,
                timings: None,
            }
        }
    };
    let mut timings = StageTimings::default();
    let start = Instant::now();
    let key = SystemKey {
        tire: req.spec.id().into(),
        grid: checked.grid,
        route: checked.route,
    };
    let system = match cache.peek(&key) {
        Some(s) => {
            timings.cached_factorization = true;
            s
        }
        None => {
            let mut sink = |stage: &str, done: usize, total: usize| {
                report(stage, done, total);
                if control.should_stop() {
                    Control::Stop
                } else {
                    Control::Continue
                }
            };
            match System::build(&checked.tire, checked.grid, checked.route, &mut sink) {
                Ok(s) => Arc::new(s),
                Err(CoreError::Cancelled { .. }) => return RunEnd::Stopped,
                Err(e) => {
                    return RunEnd::Failed {
                        error: e.into(),
                        timings: None,
                    }
                }
            }
        }
    };
    timings.build_seconds = start.elapsed().as_secs_f64();
    metrics.solve_stage("build", "job", timings.build_seconds);
    tracing::info!(
        build_ms = timings.build_seconds * 1e3,
        cached = timings.cached_factorization,
        "factorized"
    );
    if control.should_stop() {
        return RunEnd::Stopped;
    }
    report("solve", 0, 1);
    let loads = req.loads().to_loads(checked.tire.units);
    let start = Instant::now();
    let solution = match Solution::solve(&system, &loads) {
        Ok(s) => s,
        Err(e) => {
            return RunEnd::Failed {
                error: e.into(),
                timings: Some(timings),
            }
        }
    };
    timings.solve_seconds = start.elapsed().as_secs_f64();
    metrics.solve_stage("solve", "job", timings.solve_seconds);
    if control.should_stop() {
        return RunEnd::Stopped;
    }
    report("report", 0, 1);
    let start = Instant::now();
    let report_json = match serde_json::to_string(&SolveReport::new(
        &system,
        checked.tire.units,
        loads.pressure,
        &solution,
        req.detail,
    )) {
        Ok(j) => j,
        Err(e) => {
            return RunEnd::Failed {
                error: ApiError::internal(e),
                timings: Some(timings),
            }
        }
    };
    timings.report_seconds = start.elapsed().as_secs_f64();
    metrics.solve_stage("report", "job", timings.report_seconds);
    tracing::info!(
        solve_ms = timings.solve_seconds * 1e3,
        report_ms = timings.report_seconds * 1e3,
        bytes = report_json.len(),
        "solved"
    );
    RunEnd::Done {
        report_json,
        timings,
    }
}
