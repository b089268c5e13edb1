//! The request path's solver slots: CPU work off the async runtime, bounded, with
//! load shedding.
//!
//! A request that needs the solver first takes an [`Admission`]: at most
//! `concurrency + backlog` requests may hold one, and the next gets 503 with
//! Retry-After at once instead of queueing without bound. The work itself runs on
//! tokio's blocking pool under a semaphore of `concurrency` permits, inside the
//! caller's tracing span. A permit is released when the work ends, not when the
//! caller goes away, so the bound counts CPU really in use. Job workers have their own
//! bound (see `jobs`) and never take these slots.

use super::error::ApiError;
use super::metrics::Metrics;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tokio::sync::Semaphore;

/// Seconds a shed request is told to wait.
const RETRY_AFTER_S: u64 = 1;

pub struct Compute {
    permits: Arc<Semaphore>,
    admitted: AtomicUsize,
    limit: usize,
    metrics: Arc<Metrics>,
}

/// A request's claim on the solver path; dropping it lets the next request in.
pub struct Admission<'a> {
    compute: &'a Compute,
}

impl Drop for Admission<'_> {
    fn drop(&mut self) {
        let now = self.compute.admitted.fetch_sub(1, Ordering::AcqRel) - 1;
        self.compute.metrics.compute_inflight.set(now as f64);
    }
}

impl Compute {
    pub fn new(concurrency: usize, backlog: usize, metrics: Arc<Metrics>) -> Self {
        Self {
            permits: Arc::new(Semaphore::new(concurrency)),
            admitted: AtomicUsize::new(0),
            limit: concurrency + backlog,
            metrics,
        }
    }

    /// Admits a request to the solver path, or refuses it with 503 when the slots and
    /// the backlog are full.
    pub fn admit(&self) -> Result<Admission<'_>, ApiError> {
        let now = self.admitted.fetch_add(1, Ordering::AcqRel) + 1;
        if now > self.limit {
            self.admitted.fetch_sub(1, Ordering::AcqRel);
            self.metrics.compute_shed.increment(1);
            return Err(ApiError::overloaded(RETRY_AFTER_S));
        }
        self.metrics.compute_inflight.set(now as f64);
        Ok(Admission { compute: self })
    }

    /// Runs `work` on the blocking pool once a slot is free, in the current span.
    pub async fn run<T: Send + 'static>(
        &self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let permit = self
            .permits
            .clone()
            .acquire_owned()
            .await
            .map_err(ApiError::internal)?;
        let span = tracing::Span::current();
        tokio::task::spawn_blocking(move || {
            let _permit = permit;
            span.in_scope(work)
        })
        .await
        .map_err(|e| ApiError::internal(format!("solver task failed: {e}")))
    }
}
