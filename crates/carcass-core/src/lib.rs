//! The numerical core: a laminated shell of revolution solved by finite differences.
//!
//! Pure and synchronous: no I/O, no async, no HTTP. The service and the CLI call it.
//!
//! # Layout
//! - [`geometry`]: the meridian curve (lines, arcs, splines) and its curvatures.
//! - [`laminate`]: ABD matrices from plies, micromechanics or given directly.
//! - [`tire`]: the validated tire: geometry, laminate, supports, loads, units.
//! - [`grid`]: the (phi, xi) grid, the solution routes and their memory cost.
//! - [`circumferential`]: differences around the circumference and their Fourier symbols.
//! - [`shell`]: mesh, discrete strains, the one energy and its derivatives, follower
//!   pressure, and the stiffness operator.
//! - [`loads`]: the load vector of a load case.
//! - [`spectrum`]: fields around the circumference as harmonics, and the FFT plans.
//! - [`nonlinear`]: Newton on the nonlinear shell: inflation and the tire on the road.
//! - [`solve`]: banded and sparse factorizations, rigid motions, the two routes.
//! - [`solution`]: strains, resultants, ply stresses, bead reactions and the checks.
//! - [`contact`]: the inflated tire on a flat road: window, compliance, active set,
//!   table, the answer and its patch, sweeps.
//! - [`analytical`]: closed-form reference solutions used by the verification tests.
//! - [`progress`]: how long solves report progress and hear "stop".
//! - [`error`]: the core's error type.

// Index loops over nodes, stations and matrix entries mirror the equations they
// implement; iterator chains would hide which index is which.
#![allow(clippy::needless_range_loop)]

pub mod analytical;
pub mod circumferential;
pub mod contact;
pub mod error;
pub mod geometry;
pub mod grid;
pub mod laminate;
pub mod loads;
pub mod nonlinear;
pub mod progress;
pub mod shell;
pub mod solution;
pub mod solve;
pub mod spectrum;
pub mod tire;

pub use error::{CoreError, Result};
/// The complex scalar of every harmonic amplitude.
pub use num_complex::Complex64;
