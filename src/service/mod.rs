//! The tire-force service: `carcass serve`, an HTTP/JSON API over the numerical core.
//!
//! The service calls the core, never the other way round. Solves run on tokio's
//! blocking pool, never on the async runtime.
//!
//! # Layout
//! - [`config`]: the `serve` flags ([`ServeArgs`], each also a `CARCASS_*` variable)
//!   and the [`Settings`] they become.
//! - [`app`]: routes, middleware, start-up, graceful shutdown ([`Application`], [`run`]).
//! - [`connections`]: the accept loop, the connection limit, the header-read and
//!   keep-alive timeouts.
//! - [`state`]: what handlers share, and how the request path gets a factorization
//!   or a prepared road contact.
//! - [`tires`], [`inflation`], [`axle`], [`jobs`], [`health`]: the handlers, by
//!   resource.
//! - [`access`]: API keys and their scopes, the rate limit of each, the audit line of
//!   every write; `carcass keys`.
//! - [`input`]: checks of the inputs the solves and jobs share; [`answer`]: what
//!   every synchronous answer shares (the report cache or a compute slot, figures).
//! - [`cache`]: factorizations by (tire, grid, route) and prepared road contacts by
//!   (tire, pressure, contact setup), single flight, LRU by bytes; rendered reports.
//! - [`compute`]: the request path's bounded solver slots and load shedding.
//! - [`jobs::runner`]: the job workers.
//! - [`store`]: the persistence traits, and their SQLite (one process) and
//!   PostgreSQL (many replicas) implementations.
//! - [`error`]: problem+json; [`extract`]: extractors that reject with it.
//! - [`metrics`]: Prometheus figures; [`openapi`]: the generated API description.
//! - [`probe`]: `carcass probe`, the container image's health check.
//! - [`clock`]: wall-clock timestamps as stored and shown.
//! - [`heap`]: the allocator's settings for a long-running server.

pub mod access;
pub mod answer;
pub mod app;
pub mod axle;
pub mod cache;
pub mod clock;
pub mod compute;
pub mod config;
pub mod connections;
pub mod error;
pub mod extract;
pub mod health;
pub mod heap;
pub mod inflation;
pub mod input;
pub mod jobs;
pub mod metrics;
pub mod openapi;
pub mod probe;
pub mod state;
pub mod store;
pub mod tires;

pub use app::{migrate, router, run, Application, REPLICA_HEADER};
pub use config::{LogFormat, ServeArgs, Settings, StoreArgs};
pub use openapi::yaml as openapi_yaml;
pub use state::{AppState, BuildHook};
