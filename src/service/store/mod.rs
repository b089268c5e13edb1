//! Persistence: tire specs and the job queue, behind two traits.
//!
//! The rest of the service sees only [`TireStore`] and [`JobStore`] (as
//! `Arc<dyn ...>`); [`sqlite::SqliteStore`] implements both on one embedded database
//! file. Methods are async (boxed futures, so the traits stay object safe) because a
//! networked backend is; the SQLite one runs its blocking calls on tokio's blocking
//! pool.
//!
//! # The job state machine
//!
//! `queued -> running -> succeeded | failed | cancelled`, plus `queued -> cancelled`
//! and `running -> queued` (released at shutdown, or recovered after a crash). Every
//! transition is one conditional update (`... WHERE state = 'running'`), so two
//! parties never both win one: a cancel that races a finish leaves exactly one of them.
//!
//! # A Postgres backend for many replicas
//!
//! A `PgStore` would implement the same two traits with the same tables, with these
//! differences, none of which reaches past this module:
//! - [`JobStore::claim`]: `UPDATE jobs SET state = 'running', owner = $1,
//!   lease_until = now() + interval '30 s' ... WHERE id = (SELECT id FROM jobs WHERE
//!   state = 'queued' ORDER BY created_at FOR UPDATE SKIP LOCKED LIMIT 1) RETURNING ...`,
//!   so replicas claim distinct jobs without blocking each other;
//! - [`JobStore::heartbeat`] extends the lease and returns `cancel_requested`, which is
//!   how a cancel received by one replica reaches the worker on another;
//! - [`JobStore::recover`] requeues only running jobs whose lease has expired (their
//!   replica died), and is called periodically rather than only at start-up; the
//!   SQLite store, which one process holds exclusively, requeues every running job;
//! - [`JobStore::submit`] counts unfinished jobs and inserts in one transaction under
//!   `SERIALIZABLE` (or an advisory lock), so the capacity holds across replicas;
//! - timestamps come from the database clock (`now()`), not each replica's.

pub mod sqlite;

use super::error::Problem;
use crate::report::Detail;
use crate::spec::RouteSpec;
use serde::{Deserialize, Serialize};
use std::future::Future;
use std::pin::Pin;
use utoipa::ToSchema;

pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;
pub type StoreResult<T> = Result<T, StoreError>;

/// A failure of the storage itself (I/O, a locked or corrupt database).
#[derive(Debug, Clone, thiserror::Error)]
#[error("store: {0}")]
pub struct StoreError(pub String);

/// A stored tire spec.
#[derive(Debug, Clone, PartialEq)]
pub struct TireRecord {
    pub id: String,
    /// The spec as canonical JSON.
    pub spec_json: String,
    pub created_ms: i64,
}

/// Tire specs by content id.
pub trait TireStore: Send + Sync {
    /// Stores a spec unless one with the same id is stored; true when it was new.
    fn put_tire(&self, tire: TireRecord) -> BoxFuture<'_, StoreResult<bool>>;
    /// Deletes a spec; true when it existed.
    fn delete_tire(&self, id: String) -> BoxFuture<'_, StoreResult<bool>>;
    /// Every stored spec, oldest first.
    fn tires(&self) -> BoxFuture<'_, StoreResult<Vec<TireRecord>>>;
}

/// Where a job is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobState {
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Succeeded => "succeeded",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [
            JobState::Queued,
            JobState::Running,
            JobState::Succeeded,
            JobState::Failed,
            JobState::Cancelled,
        ]
        .into_iter()
        .find(|x| x.as_str() == s)
    }

    pub fn is_finished(self) -> bool {
        matches!(
            self,
            JobState::Succeeded | JobState::Failed | JobState::Cancelled
        )
    }
}

/// What a job computes: `solve` (the default), a full solve with a `SolveReport` as
/// its result; `load-deflection`, the loaded tire at one pressure over a list of
/// vertical loads (`LoadDeflectionResult`); `stiffness-vs-pressure`, the loaded tire
/// at one vertical load over a list of pressures (`StiffnessVsPressureResult`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum JobKind {
    /// A full solve of a spec's loads; the result is a `SolveReport`.
    #[default]
    Solve,
    /// The loaded tire at one pressure over a list of vertical loads; the result is
    /// a `LoadDeflectionResult`.
    LoadDeflection,
    /// The loaded tire at one vertical load over a list of pressures; the result is
    /// a `StiffnessVsPressureResult`.
    StiffnessVsPressure,
}

impl JobKind {
    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Solve => "solve",
            JobKind::LoadDeflection => "load-deflection",
            JobKind::StiffnessVsPressure => "stiffness-vs-pressure",
        }
    }
}

/// The last progress a running job reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobProgress {
    /// Solver stage, e.g. "factorize harmonics" or "sparse LU"; for a sweep, its
    /// kind, counting points.
    pub stage: String,
    /// Units of the stage done.
    pub done: u64,
    /// Units of the stage in all.
    pub total: u64,
}

/// How long each stage of a finished solve took.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct StageTimings {
    /// Assembly and factorization (zero when the factorization came from the cache);
    /// for a sweep, of every prepared contact.
    pub build_seconds: f64,
    /// Back-substitution and post-processing; for a sweep, every contact solve.
    pub solve_seconds: f64,
    /// Building and serialising the report (the reports, for a sweep).
    pub report_seconds: f64,
    /// The factorization was taken from the request path's cache (for a sweep, every
    /// prepared contact was).
    pub cached_factorization: bool,
}

/// What a job solves, in short (the full input is kept apart).
#[derive(Debug, Clone, PartialEq)]
pub struct JobSummary {
    pub kind: JobKind,
    pub tire_id: String,
    pub tire_name: Option<String>,
    pub n_phi: usize,
    pub n_xi: usize,
    pub route: RouteSpec,
    pub detail: Detail,
}

/// A job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: String,
    pub state: JobState,
    pub summary: JobSummary,
    pub created_ms: i64,
    /// Start of the latest attempt.
    pub started_ms: Option<i64>,
    pub finished_ms: Option<i64>,
    /// Runs started, including ones a crash or a shutdown interrupted.
    pub attempts: u32,
    pub cancel_requested: bool,
    pub progress: Option<JobProgress>,
    pub error: Option<Problem>,
    pub timings: Option<StageTimings>,
}

/// A job to enqueue.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: String,
    /// The request as JSON, re-read by the worker that runs it.
    pub input_json: String,
    pub summary: JobSummary,
}

/// A claimed job: its record and its input.
#[derive(Debug, Clone)]
pub struct Claimed {
    pub record: JobRecord,
    pub input_json: String,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    Succeeded {
        report_json: String,
        timings: StageTimings,
    },
    Failed {
        error: Problem,
        timings: Option<StageTimings>,
    },
    Cancelled,
}

#[derive(Debug, Clone)]
pub enum Submitted {
    Accepted(Box<JobRecord>),
    /// The queue already holds `capacity` unfinished jobs.
    Full,
}

#[derive(Debug, Clone)]
pub enum CancelResult {
    /// It was queued and is now cancelled.
    Cancelled(JobRecord),
    /// It is running; its worker will stop at the next progress report.
    Requested(JobRecord),
    /// It had already finished.
    Finished(JobRecord),
    NotFound,
}

/// What start-up recovery did with jobs left running by a process that died.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Recovered {
    pub requeued: usize,
    /// Interrupted too often; marked failed rather than run again.
    pub failed: usize,
    /// A cancel had been requested; marked cancelled.
    pub cancelled: usize,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QueueCounts {
    pub queued: u64,
    pub running: u64,
}

/// The persistent job queue.
pub trait JobStore: Send + Sync {
    /// Enqueues unless `capacity` jobs are unfinished (queued or running).
    fn submit(&self, job: NewJob, capacity: usize) -> BoxFuture<'_, StoreResult<Submitted>>;
    /// Takes the oldest queued job and marks it running.
    fn claim(&self) -> BoxFuture<'_, StoreResult<Option<Claimed>>>;
    /// Records a running job's progress (when given) and says whether a cancel was requested.
    fn heartbeat(
        &self,
        id: String,
        progress: Option<JobProgress>,
    ) -> BoxFuture<'_, StoreResult<bool>>;
    /// Ends a running job.
    fn finish(&self, id: String, outcome: Outcome) -> BoxFuture<'_, StoreResult<()>>;
    /// Puts a running job back in the queue (an interrupted run at shutdown).
    fn release(&self, id: String) -> BoxFuture<'_, StoreResult<()>>;
    /// Requeues jobs a dead process left running; after `max_attempts` runs a job fails instead.
    fn recover(&self, max_attempts: u32) -> BoxFuture<'_, StoreResult<Recovered>>;
    fn cancel(&self, id: String) -> BoxFuture<'_, StoreResult<CancelResult>>;
    fn job(&self, id: String) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// The report JSON of a succeeded job.
    fn result(&self, id: String) -> BoxFuture<'_, StoreResult<Option<String>>>;
    /// Jobs newest first, optionally in one state.
    fn jobs(
        &self,
        state: Option<JobState>,
        limit: usize,
    ) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>>;
    fn counts(&self) -> BoxFuture<'_, StoreResult<QueueCounts>>;
    /// Deletes jobs, and their results, that finished before `before_ms`.
    fn sweep(&self, before_ms: i64) -> BoxFuture<'_, StoreResult<usize>>;
    /// Checks the store answers (readiness).
    fn ping(&self) -> BoxFuture<'_, StoreResult<()>>;
}
