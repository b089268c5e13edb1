//! The finite-difference grid, what it costs, and how fine it can usefully be.
//!
//! `n_phi` nodes along the meridian (both beads included, uniform in arc length
//! unless the tire grades them: `geometry::spacing`) by `n_xi` nodes around the
//! circumference (periodic, uniform). The paper's grid is 61 x 180 (2-degree steps).
//! A `Grid` comes from [`Grid::new`], which checks both counts, or is
//! [`PAPER_GRID`]; every size computed from it is then far from overflowing.
//!
//! # Accuracy limits
//! Round-off, not the discretisation, limits how fine a grid can usefully be, and
//! differently in the two directions (measured on the MacNeal-Harder pinched
//! hemisphere, R/t = 250 with free edges, the thinnest shell of the tests, and on the
//! Brewer tire and the pinched cylinder, which lose less):
//!
//! - Along the meridian the equations of each harmonic are a fourth-order
//!   difference operator: their condition number grows like `n_phi^4` once the node
//!   spacing is below the wall thickness, and the round-off of the assembled
//!   equations grows with it (refinement cannot remove it). Under the hemisphere's
//!   load it is 1e-6 of the answer on 1281 nodes, 2e-5 on 2561 and 3e-4 on 5121,
//!   sixteen times per doubling, while the discretisation error falls four times:
//!   beyond about 1600 nodes a finer grid is a worse answer, and at [`MAX_N_PHI`]
//!   the round-off is below 1e-5 of it. A graded grid (finer at edges and loads
//!   only) is the way to a finer resolution; its smallest spacing is held to the
//!   same bound.
//! - Around the circumference nothing grows that way: the symbols are closed forms
//!   accurate to a few ulps (`circumferential`), each harmonic is solved on its own
//!   and high harmonics are stiff and well conditioned. The pinched cylinder under
//!   two point loads converges at second order to 100000 stations with its
//!   backward error at 1e-16. [`MAX_N_XI`] is that verified range. The direct route
//!   couples all harmonics into one system whose conditioning grows like `n_xi^4`
//!   too, but its memory cost stops it (`check_memory`) thousands of stations
//!   before that matters.
//!
//! # Memory
//! [`memory`] bounds what a solve on a grid allocates, part by part, from the sizes
//! of what it builds; the service and the command line refuse a grid whose bound
//! exceeds their budget before anything is allocated.

pub mod memory;
pub mod spacing;

use crate::error::{CoreError, Result};

/// The paper's grid (Results section): 61 meridian nodes, 2-degree steps.
pub const PAPER_GRID: Grid = Grid {
    n_phi: 61,
    n_xi: 180,
};

/// Which way the discrete equations are solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Route {
    /// One banded system per circumferential harmonic.
    Fourier,
    /// One sparse system on the full (phi, xi) grid, as the paper solves it.
    Direct,
}

impl Route {
    pub fn name(self) -> &'static str {
        match self {
            Route::Fourier => "fourier",
            Route::Direct => "direct",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Grid {
    pub n_phi: usize,
    pub n_xi: usize,
}

/// Smallest meridian grid: the bending stencil needs three nodes inside.
pub const MIN_N_PHI: usize = 5;
/// Smallest circumferential grid that still resolves harmonic 1 (rigid tilts and shifts).
pub const MIN_N_XI: usize = 3;
/// Finest meridian grid: beyond it the round-off of the meridian equations, which
/// grows like `n_phi^4`, outgrows the discretisation error (module doc).
pub const MAX_N_PHI: usize = 2001;
/// Finest circumferential grid: the range over which the symbols and the
/// convergence of a point-loaded shell are verified (module doc).
pub const MAX_N_XI: usize = 100_000;

impl Grid {
    pub fn new(n_phi: usize, n_xi: usize, field: &str) -> Result<Self> {
        if n_phi < MIN_N_PHI {
            return Err(CoreError::spec(
                format!("{field}.n_phi"),
                format!("needs at least {MIN_N_PHI} meridian nodes, got {n_phi}"),
            ));
        }
        if n_phi > MAX_N_PHI {
            return Err(CoreError::spec(
                format!("{field}.n_phi"),
                format!(
                    "at most {MAX_N_PHI} meridian nodes, got {n_phi}: on finer grids the \
                     round-off of the meridian equations (their condition number grows \
                     like n_phi^4) exceeds 1e-5 of a thin shell's answer and outgrows \
                     the discretisation error; grade the nodes toward edges and loads \
                     instead (grid.spacing)"
                ),
            ));
        }
        if n_xi < MIN_N_XI {
            return Err(CoreError::spec(
                format!("{field}.n_xi"),
                format!("needs at least {MIN_N_XI} circumferential nodes, got {n_xi}"),
            ));
        }
        if n_xi > MAX_N_XI {
            return Err(CoreError::spec(
                format!("{field}.n_xi"),
                format!(
                    "at most {MAX_N_XI} circumferential nodes, got {n_xi}: the range over \
                     which the circumferential differences are verified accurate"
                ),
            ));
        }
        Ok(Self { n_phi, n_xi })
    }

    /// Unknowns at one circumferential station: u, v, w per node and one rotation per bead.
    pub fn dofs_per_station(&self) -> usize {
        3 * self.n_phi + 2
    }

    /// Number of distinct harmonics of a real field: 0 ..= n_xi / 2.
    pub fn harmonics(&self) -> usize {
        self.n_xi / 2 + 1
    }

    /// Bytes a factorized system on this grid holds, by route: the mesh, the
    /// operator, the harmonic matrices and the factorization of every harmonic (an
    /// upper bound, [`memory`]; `u64::MAX` should a product overflow).
    pub fn factorization_bytes(&self, route: Route) -> u64 {
        let h = self.harmonics() as u64;
        memory::sum(&[
            self.mesh_bytes(),
            self.operator_bytes(false),
            self.harmonic_matrix_bytes(h),
            self.factor_bytes(route, h),
        ])
    }

    /// Checks a system and one solve of any loads on this grid fit in `budget`
    /// bytes ([`Grid::memory_bytes`]).
    pub fn check_budget(&self, route: Route, budget: u64) -> Result<()> {
        let need = self.memory_bytes(route, memory::Loading::General);
        self.check_memory(route, need, budget)
    }

    /// Checks that `need` bytes (a bound of what a solve on this grid by `route`
    /// allocates) fit in `budget`.
    pub fn check_memory(&self, route: Route, need: u64, budget: u64) -> Result<()> {
        self.check_bytes(route.name(), need, budget)
    }

    /// As [`Grid::check_memory`], for a solve named `route` (the nonlinear road's).
    pub fn check_bytes(&self, route: &'static str, need: u64, budget: u64) -> Result<()> {
        if need > budget {
            return Err(CoreError::GridTooLarge {
                n_phi: self.n_phi,
                n_xi: self.n_xi,
                route,
                needed_mib: need.div_ceil(1 << 20),
                budget_mib: budget >> 20,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts past the accuracy limits are refused with the field and the limit in
    /// words, huge ones included (no product of them is ever formed).
    #[test]
    fn grids_past_the_accuracy_limits_are_refused_by_name() {
        for (n_phi, n_xi, field, limit) in [
            (
                MAX_N_PHI + 1,
                180,
                "grid.n_phi",
                "at most 2001 meridian nodes",
            ),
            (usize::MAX, 180, "grid.n_phi", "condition number"),
            (
                61,
                MAX_N_XI + 1,
                "grid.n_xi",
                "at most 100000 circumferential nodes",
            ),
            (61, usize::MAX, "grid.n_xi", "verified accurate"),
        ] {
            match Grid::new(n_phi, n_xi, "grid") {
                Err(CoreError::InvalidSpec { field: f, message }) => {
                    assert_eq!(f, field);
                    assert!(message.contains(limit), "{message}");
                }
                other => panic!("{n_phi} x {n_xi}: {other:?}"),
            }
        }
        assert!(Grid::new(MAX_N_PHI, MAX_N_XI, "grid").is_ok());
    }

    /// The memory estimates of the largest grid are exact arithmetic on both routes,
    /// and a product that would overflow saturates instead of wrapping.
    #[test]
    fn memory_estimates_do_not_wrap() {
        let g = Grid::new(MAX_N_PHI, MAX_N_XI, "grid").unwrap();
        let fourier = g.factorization_bytes(Route::Fourier);
        // The harmonic matrices alone: 50001 harmonics of 6005 unknowns, 17 complex
        // entries a row.
        assert!(fourier > 50_001 * 6005 * 17 * 16, "{fourier}");
        assert!(fourier < u64::MAX / 1024, "{fourier}");
        assert!(g.factorization_bytes(Route::Direct) > fourier);
        for loading in [memory::Loading::Axisymmetric, memory::Loading::General] {
            assert!(g.memory_bytes(Route::Direct, loading) < u64::MAX / 1024);
        }
        let absurd = Grid {
            n_phi: usize::MAX,
            n_xi: usize::MAX / 4,
        };
        assert_eq!(absurd.factorization_bytes(Route::Fourier), u64::MAX);
        assert_eq!(absurd.factorization_bytes(Route::Direct), u64::MAX);
        assert_eq!(
            absurd.memory_bytes(Route::Fourier, memory::Loading::General),
            u64::MAX
        );
        assert!(absurd.check_budget(Route::Fourier, 1 << 30).is_err());
    }
}
