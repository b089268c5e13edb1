//! The inflated tire on a rigid flat road: unilateral contact and axle forces.
//!
//! # Setting
//! The tire is inflated first (elastic stiffness about the unloaded shape); the road
//! load is then an increment about that inflated state, resisted by the prestressed
//! stiffness `K = K_E + K_G(N0) - P(p)` (see `shell::stiffness::Operator::prestressed`), factorized once
//! per (tire, grid, pressure) and reused by every load.
//!
//! The spin axis is our `z`; the road is the plane `x = R_f - delta` below the
//! wheel centre, touching the tire at `xi = 0`. `R_f` is the largest `x` of the
//! inflated contact surface (the mid-surface moved out along the normal by
//! `tread_offset`), so `delta` is the deflection from the inflated free shape and
//! `R_f - delta` the loaded radius.
//!
//! # Contact
//! Frictionless and unilateral on the nodes of a candidate window: with `lambda_k
//! >= 0` the force the road exerts on node `k` (along `-x`) and `g_k >= 0` its gap,
//!
//! ```text
//!   g = (R_f - delta - x0) + C lambda >= 0,   lambda >= 0,   lambda . g = 0
//! ```
//!
//! where `C` is the compliance of the candidates (x-displacement at k per unit
//! road force at l, sign flipped), built from one solve per candidate meridian node
//! and source direction by rotational symmetry. The patch is found by a primal-dual
//! active-set iteration (Hintermueller, Ito & Kunisch, SIAM J. Optim. 13 (2002) 865),
//! with the total load as an extra equation when the load, not the deflection, is
//! given; both drives come from one factorization of `C_AA` per pass (see
//! `RoadContact::active_set`). The vertical stiffness at the answer is
//! `dF/d delta = 1^T C_AA^-1 1`. Settled patches every 5% of the window, computed
//! when the contact is built, start each load near its answer (two passes, typically).
//!
//! The contact forces are then applied as a load case to the prestressed system, so
//! the answer carries the same residual and equilibrium checks as any solve, and the
//! axle force from the bead reactions balances the contact force to round-off. The
//! net force and moment of the bead reactions live in harmonics 0 and 1 alone (the
//! harmonics decouple, and a rigid motion has no others), so an answer solves just
//! those two for the axle ([`Contact::axle`]); the whole loaded field, every
//! harmonic, is one more back-substitution when asked ([`RoadContact::increment`]).
//! Every answer also carries the residual of its patch solve, and the build the
//! residual of the compliance solves; [`RoadContact::patch`] measures its patch
//! (pressures, area, outline, the road's wrench about the contact point).
//!
//! # Progress
//! The build reports to its [`Progress`] the factorizations, each compliance solve
//! ([`COMPLIANCE_STAGE`]) and each settled patch of the table ([`TABLE_STAGE`]), and
//! stops with [`CoreError::Cancelled`] between two when asked.
//!
//! # Window
//! [`WindowBounds`] holds the one default window (35% of the section height) and
//! its limit (87.5%) that the CLI and the service share.
//!
//! # Outcomes
//! A drive the contact cannot answer is a typed [`CoreError`], never a wrong answer:
//! [`CoreError::WindowExceeded`] (the patch reaches the edge of the window),
//! [`CoreError::ContactLost`] (the iteration left no node on the road),
//! [`CoreError::ActiveSetNotConverged`], and [`CoreError::SingularPatch`] (a trial
//! patch whose compliance is not positive: the prestressed tire does not resist the
//! road).

mod active_set;
mod answer;
mod compliance;
mod patch;
mod sweeps;
mod table;
mod window;

pub use active_set::MAX_ITERATIONS;
pub use answer::Contact;
pub use compliance::COMPLIANCE_STAGE;
pub use patch::{convex_hull, Patch, PatchNode};
pub use sweeps::{load_deflection, stiffness_vs_pressure};
pub use table::TABLE_STAGE;
pub use window::{Candidate, WindowBounds, DEFAULT_WINDOW_SHARE, MAX_WINDOW_SHARE};

use crate::error::{CoreError, Result};
use crate::grid::{Grid, Route};
use crate::progress::Progress;
use crate::shell::stiffness::Prestress;
use crate::shell::{Mesh, Operator};
use crate::solution::Solution;
use crate::solve::band::Band;
use crate::solve::System;
use crate::spectrum::Spectrum;
use crate::tire::{Loads, Tire};
use num_complex::Complex64;

/// Everything besides the tire and the pressure that a prepared contact depends on
/// (with them, the key a cache keeps a [`RoadContact`] under).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSetup {
    pub grid: Grid,
    pub route: Route,
    /// Distance from the mid-surface out to the contact surface along the normal.
    pub tread_offset: f64,
    /// Largest deflection the candidate window must cover.
    pub max_deflection: f64,
}

/// How a loaded solve is driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Total vertical load the road carries.
    Load(f64),
    /// Deflection from the inflated free shape.
    Deflection(f64),
}

impl std::fmt::Display for Drive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Drive::Load(x) => write!(f, "load {x}"),
            Drive::Deflection(x) => write!(f, "deflection {x}"),
        }
    }
}

/// The inflated, prestressed tire ready for road loads.
#[derive(Debug)]
pub struct RoadContact {
    pub pressure: f64,
    pub tread_offset: f64,
    /// Inflated state (elastic solve of the pressure alone).
    pub inflation: Solution,
    /// The prestressed, factorized system for road loads.
    pub system: System,
    pub candidates: Vec<Candidate>,
    /// Compliance, column-major `m x m`: column `l` is the response of every
    /// candidate to a unit road force at `l`.
    compliance: Vec<f64>,
    /// Largest x of the inflated contact surface: the free inflated radius.
    pub free_radius: f64,
    /// Deflection the candidate window covers.
    pub max_deflection: f64,
    /// Relative residual `|K q - f| / |f|` of the solves behind the compliance.
    pub compliance_residual: f64,
    /// Harmonics 0 and 1 of the elastic stiffness `K_E`, for the net force and moment
    /// of the prestress terms `(K - K_E) q` in each answer's equilibrium check.
    elastic_axle: Vec<Band<Complex64>>,
    /// Settled patches every 5% of the window, to start solves near their answer:
    /// (deflection, load, patch).
    table: Vec<(f64, f64, Vec<bool>)>,
}

impl RoadContact {
    /// Inflates `tire` to `pressure` and prepares contact with a flat road for
    /// deflections up to `max_deflection`.
    pub fn build(
        tire: &Tire,
        pressure: f64,
        setup: &ContactSetup,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        Self::build_within(tire, pressure, setup, u64::MAX, progress)
    }

    /// As [`RoadContact::build`], refused with [`CoreError::GridTooLarge`] once the
    /// candidate window is known, before its compliance is computed, when the
    /// contact's memory bound (`Grid::contact_bytes` and
    /// `grid::memory::contact_window_bytes`) exceeds `budget` bytes.
    pub fn build_within(
        tire: &Tire,
        pressure: f64,
        setup: &ContactSetup,
        budget: u64,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let ContactSetup {
            grid,
            route,
            tread_offset,
            max_deflection,
        } = *setup;
        if !(max_deflection.is_finite() && max_deflection > 0.0) {
            return Err(CoreError::spec(
                "max_deflection",
                format!("must be a positive number, got {max_deflection}"),
            ));
        }
        let elastic = System::build_axisymmetric(tire, grid, Route::Fourier, progress)?;
        let inflating = Loads::pressure(pressure);
        let inflation =
            Solution::solve(&elastic, &inflating)?.within_strain_range(&elastic, &inflating)?;
        let elastic_axle = (0..2)
            .map(|n| elastic.operator.harmonic(&elastic.mesh, n))
            .collect();
        let inflated: Vec<f64> = inflation
            .displacements
            .harmonics
            .get(&0)
            .map(|h| h.iter().map(|x| x.re).collect())
            .unwrap_or_else(|| vec![0.0; elastic.mesh.n_dof()]);
        let mesh = Mesh::new(tire, grid)?;
        let op = Operator::prestressed(
            &mesh,
            &Prestress {
                pressure,
                inflation: inflated,
            },
        );
        let system = System::from_operator(mesh, op, &tire.supports, route, progress)?;
        if !system.free_modes.is_empty() {
            return Err(CoreError::spec(
                "supports",
                "a loaded tire needs beads held on the rim: the supports leave it free to move",
            ));
        }
        let (candidates, free_radius) =
            window::candidates(&system.mesh, &inflation, tread_offset, max_deflection)?;
        let mut window_nodes: Vec<usize> = candidates.iter().map(|c| c.i).collect();
        window_nodes.sort_unstable();
        window_nodes.dedup();
        let need = crate::grid::memory::sum(&[
            grid.contact_bytes(route),
            crate::grid::memory::contact_window_bytes(
                &grid,
                candidates.len() as u64,
                window_nodes.len() as u64,
            ),
        ]);
        grid.check_memory(route, need, budget)?;
        let (compliance, compliance_residual) =
            compliance::compliance(&system, &candidates, progress)?;
        let mut contact = Self {
            pressure,
            tread_offset,
            inflation,
            system,
            candidates,
            compliance,
            free_radius,
            max_deflection,
            compliance_residual,
            elastic_axle,
            table: Vec::new(),
        };
        contact.tabulate(progress)?;
        Ok(contact)
    }

    /// Bytes held (for cache budgets): the prestressed system, the compliance and the
    /// inflated state.
    pub fn bytes(&self) -> usize {
        let spectrum = |s: &Spectrum| s.harmonics.values().map(|h| h.len() * 16).sum::<usize>();
        let inflation = spectrum(&self.inflation.displacements)
            + spectrum(&self.inflation.fields)
            + spectrum(&self.inflation.loads)
            + spectrum(&self.inflation.reactions);
        self.system.bytes()
            + self.compliance.len() * 8
            + self
                .elastic_axle
                .iter()
                .map(|b| b.n * (2 * b.kb + 1) * 16)
                .sum::<usize>()
            + self.table.iter().map(|t| t.2.len()).sum::<usize>()
            + inflation
            + self.candidates.len() * std::mem::size_of::<Candidate>()
    }
}
