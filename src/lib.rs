//! carcass: a laminated thin-shell tire model solved by finite differences, and the
//! service that answers with it.
//!
//! # Layout
//! The pure numerical core (geometry, laminate, shell equations, finite differences,
//! the two solution routes, contact; no I/O, no async, no HTTP) is its own crate,
//! `carcass_core` under `crates/carcass-core`; everything here calls it.
//!
//! - [`spec`]: the JSON wire format of a tire spec and its validation into core types.
//! - [`report`]: the JSON schema of answers (inflation and axle force), with checks
//!   and validity verdicts.
//! - [`figures`]: the solver's SVG figures; [`plot`]: the SVG charts they are drawn with.
//! - `objects`: request types read from JSON objects alone, not their fields' sequence.
//! - [`finite`]: answers as JSON, refused when a number in them is not finite.
//! - [`loaded`]: the loaded tire of either shell theory and its answers, for the CLI
//!   and the job runner.
//! - [`cli`]: the `carcass solve` and `carcass load` commands.
//! - [`service`]: `carcass serve`, the HTTP/JSON API, cache, job queue and store.

pub mod cli;
pub mod figures;
pub mod finite;
pub mod loaded;
mod objects;
pub mod plot;
pub mod report;
pub mod service;
pub mod spec;
