//! The geometrically nonlinear shell: Newton's method on the discrete energy of
//! `shell` (finite rotations, small strains), for the inflated tire and for the tire
//! on the road.
//!
//! # Layout
//! - [`inflation`]: axisymmetric Newton with pressure stepping and a line search.
//! - [`contact`]: the inflated tire on a rigid flat road, semi-smooth Newton on
//!   the full grid with a table of settled states.
//! - [`fields`]: the node fields of a state on the full grid from its finite
//!   strains (a loaded answer's profile).
//!
//! Every answer carries its Newton history (one [`NewtonStep`] per iteration) and
//! its equilibrium in the deformed configuration (see [`statics`]).

pub mod contact;
pub mod fields;
pub mod inflation;
pub mod statics;

/// One Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct NewtonStep {
    /// The load level the iteration solves for (a pressure, a deflection or a load).
    pub level: f64,
    /// Iteration within the level, from 1.
    pub iteration: usize,
    /// Relative residual before the step: `|R| / |F|` over the unknowns solved for
    /// (of an inflation, `|F|` no less than ten times the round-off of the
    /// undeformed shell's internal forces over the tolerance).
    pub residual: f64,
    /// Line-search factor taken (1 for a full Newton step, 0 for the converged check).
    pub step: f64,
    /// How the step's linear system was solved.
    pub solve: StepSolve,
}

/// How a Newton iteration's linear system was solved: what the iteration cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum StepSolve {
    /// A tangent evaluated at the iterate and factorized (on the road, with the
    /// trial steps on that factorization that find the step's active set).
    Factorized,
    /// The last factorization reused with the new residual (a chord step: one
    /// evaluation of the residual and one back-substitution; on the road, with a
    /// back-substitution for each normal whose contact status differs from the
    /// factorized one's and was not bordered before).
    Chord,
    /// No step: the iterate was found converged.
    None,
}

/// Convergence settings of a Newton solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newton {
    /// Converged when the relative residual falls below this.
    pub tolerance: f64,
    /// Most iterations at one load level before the level is halved.
    pub max_iterations: usize,
    /// Most halvings of a load level.
    pub max_halvings: usize,
}

impl Newton {
    /// Defaults: a relative residual of 1e-10, 20 iterations per level, 12 halvings.
    pub const DEFAULT: Newton = Newton {
        tolerance: 1e-10,
        max_iterations: 20,
        max_halvings: 12,
    };
}

impl Default for Newton {
    fn default() -> Self {
        Self::DEFAULT
    }
}
