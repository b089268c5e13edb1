//! Caches of the request path: factorized systems, and rendered reports.
//!
//! [`SystemCache`] holds factorized [`System`]s by [`SystemKey`] = (tire id, grid,
//! route): with today's linear physics the stiffness depends on nothing else. (A
//! prestressed, pressure-dependent stiffness will add the pressure to the key.) It is
//! bounded by a byte budget measured with [`System::bytes`], least recently used out
//! first. Concurrent requests for a system being built wait for that one build
//! (single flight); the build runs in a task of its own, so it completes and lands in
//! the cache even when every caller has gone away.
//!
//! [`ReportCache`] holds the rendered JSON of inflation answers by [`ReportKey`]. A
//! back-substitution plus report of the Brewer tire at 61 x 180 takes about 170 us of
//! CPU, more than the whole budget of a request at the target rate on this machine;
//! the solve is deterministic, so the same (system, pressure, detail) gives the same
//! bytes and a repeated request is answered from here without touching the solver.

use super::error::ApiError;
use super::metrics::Metrics;
use crate::core::grid::{Grid, Route};
use crate::core::solve::System;
use crate::report::Detail;
use bytes::Bytes;
use hashlink::LinkedHashMap;
use std::collections::HashMap;
use std::future::Future;
use std::hash::Hash;
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::watch;
use tracing::Instrument;

/// A map bounded by the bytes of its values, least recently used out first.
struct ByteLru<K, V> {
    map: LinkedHashMap<K, (V, usize)>,
    bytes: usize,
    budget: usize,
}

impl<K: Hash + Eq, V: Clone> ByteLru<K, V> {
    fn new(budget: usize) -> Self {
        Self {
            map: LinkedHashMap::new(),
            bytes: 0,
            budget,
        }
    }

    fn get(&mut self, key: &K) -> Option<V> {
        self.map.to_back(key).map(|(v, _)| v.clone())
    }

    /// Inserts, evicting from the front until it fits; returns the number evicted, or
    /// `None` when the value alone is over the budget (it is then not kept).
    fn insert(&mut self, key: K, value: V, size: usize) -> Option<usize> {
        if size > self.budget {
            return None;
        }
        if let Some((_, old)) = self.map.remove(&key) {
            self.bytes -= old;
        }
        let mut evicted = 0;
        while self.bytes + size > self.budget {
            let Some((_, (_, s))) = self.map.pop_front() else {
                break;
            };
            self.bytes -= s;
            evicted += 1;
        }
        self.map.insert(key, (value, size));
        self.bytes += size;
        Some(evicted)
    }

    fn retain(&mut self, keep: impl Fn(&K) -> bool) {
        let mut freed = 0;
        self.map.retain(|k, (_, s)| {
            let kept = keep(k);
            if !kept {
                freed += *s;
            }
            kept
        });
        self.bytes -= freed;
    }
}

/// What the stiffness, and so the factorization, depends on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SystemKey {
    pub tire: Arc<str>,
    pub grid: Grid,
    pub route: Route,
}

/// How a system was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lookup {
    /// It was in the cache.
    Hit,
    /// This request started its build.
    Miss,
    /// Another request had started its build; this one waited for it.
    Joined,
}

impl Lookup {
    pub fn as_str(self) -> &'static str {
        match self {
            Lookup::Hit => "hit",
            Lookup::Miss => "miss",
            Lookup::Joined => "joined",
        }
    }
}

type Built = Option<Result<Arc<System>, ApiError>>;

struct Systems {
    ready: ByteLru<SystemKey, Arc<System>>,
    building: HashMap<SystemKey, watch::Receiver<Built>>,
}

pub struct SystemCache {
    inner: Mutex<Systems>,
    metrics: Arc<Metrics>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // The guarded maps stay consistent at every await-free step, so a panic elsewhere
    // while holding the lock leaves nothing half-done.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl SystemCache {
    pub fn new(budget: u64, metrics: Arc<Metrics>) -> Self {
        let budget = usize::try_from(budget).unwrap_or(usize::MAX);
        Self {
            inner: Mutex::new(Systems {
                ready: ByteLru::new(budget),
                building: HashMap::new(),
            }),
            metrics,
        }
    }

    /// The cached system for `key`, if any, without building one.
    pub fn peek(&self, key: &SystemKey) -> Option<Arc<System>> {
        lock(&self.inner).ready.get(key)
    }

    /// The system for `key`: from the cache, from a build already under way, or from
    /// a new build by `build`, run in a task of its own.
    pub async fn get_or_build<F, Fut>(
        self: &Arc<Self>,
        key: SystemKey,
        build: F,
    ) -> Result<(Arc<System>, Lookup), ApiError>
    where
        F: FnOnce() -> Fut,
        Fut: Future<Output = Result<System, ApiError>> + Send + 'static,
    {
        let (rx, lookup) = {
            let mut inner = lock(&self.inner);
            if let Some(system) = inner.ready.get(&key) {
                self.metrics.cache_hits.increment(1);
                return Ok((system, Lookup::Hit));
            }
            match inner.building.get(&key) {
                Some(rx) => {
                    self.metrics.cache_joins.increment(1);
                    (rx.clone(), Lookup::Joined)
                }
                None => {
                    self.metrics.cache_misses.increment(1);
                    let (tx, rx) = watch::channel(None);
                    inner.building.insert(key.clone(), rx.clone());
                    let this = Arc::clone(self);
                    let work = build();
                    let span = tracing::info_span!("build", tire = %key.tire, n_phi = key.grid.n_phi, n_xi = key.grid.n_xi, route = key.route.name());
                    tokio::spawn(
                        async move {
                            let result = work.await.map(Arc::new);
                            this.finish(key, &result);
                            tx.send_replace(Some(result));
                        }
                        .instrument(span),
                    );
                    (rx, Lookup::Miss)
                }
            }
        };
        let mut rx = rx;
        let outcome = rx.wait_for(Option::is_some).await.map(|v| v.clone());
        match outcome {
            Ok(Some(result)) => result.map(|s| (s, lookup)),
            _ => Err(ApiError::internal(
                "a factorization task ended without an answer",
            )),
        }
    }

    fn finish(&self, key: SystemKey, result: &Result<Arc<System>, ApiError>) {
        let mut inner = lock(&self.inner);
        inner.building.remove(&key);
        if let Ok(system) = result {
            let bytes = system.bytes();
            match inner.ready.insert(key, Arc::clone(system), bytes) {
                Some(evicted) => self.metrics.cache_evictions.increment(evicted as u64),
                None => tracing::warn!(
                    bytes,
                    budget = inner.ready.budget,
                    "factorization is over the cache budget by itself; not cached"
                ),
            }
            self.metrics.cache_bytes.set(inner.ready.bytes as f64);
            self.metrics.cache_entries.set(inner.ready.map.len() as f64);
        }
    }

    /// Drops every system of a tire.
    pub fn remove_tire(&self, tire: &str) {
        let mut inner = lock(&self.inner);
        inner.ready.retain(|k| &*k.tire != tire);
        self.metrics.cache_bytes.set(inner.ready.bytes as f64);
        self.metrics.cache_entries.set(inner.ready.map.len() as f64);
    }
}

/// What a rendered inflation answer depends on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ReportKey {
    pub system: SystemKey,
    /// The pressure's bits (-0 folded into +0).
    pressure_bits: u64,
    /// The detail level (`Detail` itself is not `Hash`).
    detail: u8,
}

impl ReportKey {
    pub fn new(system: SystemKey, pressure: f64, detail: Detail) -> Self {
        let detail = match detail {
            Detail::Summary => 0,
            Detail::Profile => 1,
            Detail::Full => 2,
        };
        Self {
            system,
            pressure_bits: (pressure + 0.0).to_bits(),
            detail,
        }
    }
}

pub struct ReportCache {
    inner: Mutex<ByteLru<ReportKey, Bytes>>,
    metrics: Arc<Metrics>,
}

impl ReportCache {
    pub fn new(budget: u64, metrics: Arc<Metrics>) -> Self {
        Self {
            inner: Mutex::new(ByteLru::new(usize::try_from(budget).unwrap_or(usize::MAX))),
            metrics,
        }
    }

    pub fn get(&self, key: &ReportKey) -> Option<Bytes> {
        let found = lock(&self.inner).get(key);
        match found {
            Some(_) => self.metrics.report_hits.increment(1),
            None => self.metrics.report_misses.increment(1),
        }
        found
    }

    /// Keeps a rendered report, unless it would take over a quarter of the budget (a
    /// full-grid answer of a large grid), which would flush many small ones.
    pub fn insert(&self, key: ReportKey, body: Bytes) {
        let mut inner = lock(&self.inner);
        if body.len() <= inner.budget / 4 {
            inner.insert(key, body.clone(), body.len());
            self.metrics.report_bytes.set(inner.bytes as f64);
        }
    }

    pub fn remove_tire(&self, tire: &str) {
        let mut inner = lock(&self.inner);
        inner.retain(|k| &*k.system.tire != tire);
        self.metrics.report_bytes.set(inner.bytes as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::ByteLru;

    #[test]
    fn the_least_recently_used_goes_first_and_the_budget_holds() {
        let mut lru = ByteLru::new(10);
        assert_eq!(lru.insert("a", 1, 4), Some(0));
        assert_eq!(lru.insert("b", 2, 4), Some(0));
        assert_eq!(lru.get(&"a"), Some(1));
        assert_eq!(
            lru.insert("c", 3, 4),
            Some(1),
            "b, the least recently used, goes"
        );
        assert_eq!(
            (lru.get(&"b"), lru.get(&"a"), lru.get(&"c")),
            (None, Some(1), Some(3))
        );
        assert_eq!(lru.insert("big", 4, 11), None, "over the budget by itself");
        assert_eq!(
            lru.insert("a", 5, 6),
            Some(0),
            "replacing frees the old size first"
        );
        assert_eq!(lru.bytes, 10);
        lru.retain(|k| *k != "a");
        assert_eq!((lru.bytes, lru.get(&"a")), (4, None));
    }
}
