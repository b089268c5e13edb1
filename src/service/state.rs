//! The state every handler shares, and the one way the request path obtains a
//! factorized system.

use super::cache::{Lookup, ReportCache, SystemCache, SystemKey};
use super::compute::Compute;
use super::config::Settings;
use super::error::ApiError;
use super::jobs::runner::Runner;
use super::metrics::Metrics;
use super::store::{JobStore, TireStore};
use super::tires::{TireEntry, Tires};
use crate::core::progress::Silent;
use crate::core::solve::System;
use std::ops::Deref;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

pub struct Shared {
    pub settings: Settings,
    pub metrics: Arc<Metrics>,
    pub compute: Compute,
    pub systems: Arc<SystemCache>,
    pub reports: ReportCache,
    pub tires: Tires,
    pub jobs: Arc<dyn JobStore>,
    pub runner: Arc<Runner>,
    shutting_down: AtomicBool,
}

/// Cheap to clone: one `Arc`.
#[derive(Clone)]
pub struct AppState(Arc<Shared>);

impl Deref for AppState {
    type Target = Shared;
    fn deref(&self) -> &Shared {
        &self.0
    }
}

impl AppState {
    /// Loads the stored tires and wires the parts together.
    pub async fn new(
        settings: Settings,
        tire_store: Arc<dyn TireStore>,
        jobs: Arc<dyn JobStore>,
    ) -> anyhow::Result<Self> {
        let metrics = Arc::new(Metrics::new());
        let systems = Arc::new(SystemCache::new(settings.cache_bytes, Arc::clone(&metrics)));
        let tires = Tires::load(tire_store).await?;
        let runner = Arc::new(Runner::new(
            Arc::clone(&jobs),
            Arc::clone(&systems),
            Arc::clone(&metrics),
        ));
        Ok(Self(Arc::new(Shared {
            compute: Compute::new(
                settings.compute_concurrency,
                settings.compute_backlog,
                Arc::clone(&metrics),
            ),
            reports: ReportCache::new(settings.report_cache_bytes, Arc::clone(&metrics)),
            settings,
            metrics,
            systems,
            tires,
            jobs,
            runner,
            shutting_down: AtomicBool::new(false),
        })))
    }

    /// The factorized system of `tire` on `key`'s grid and route: cached, joined, or
    /// built now on a compute slot.
    pub async fn system(
        &self,
        tire: &Arc<TireEntry>,
        key: SystemKey,
    ) -> Result<(Arc<System>, Lookup), ApiError> {
        let (state, tire, k) = (self.clone(), Arc::clone(tire), key.clone());
        self.systems
            .get_or_build(key, move || async move {
                let metrics = Arc::clone(&state.metrics);
                state
                    .compute
                    .run(move || {
                        let start = Instant::now();
                        let built = System::build(&tire.tire, k.grid, k.route, &mut Silent);
                        let seconds = start.elapsed().as_secs_f64();
                        metrics.solve_stage("build", "request", seconds);
                        match &built {
                            Ok(s) => tracing::info!(build_ms = seconds * 1e3, bytes = s.bytes(), "factorized"),
                            Err(e) => tracing::info!(build_ms = seconds * 1e3, error = %e, "factorization failed"),
                        }
                        built
                    })
                    .await?
                    .map_err(ApiError::from)
            })
            .await
    }

    pub fn begin_shutdown(&self) {
        self.shutting_down.store(true, Ordering::Release);
    }

    pub fn is_shutting_down(&self) -> bool {
        self.shutting_down.load(Ordering::Acquire)
    }
}
