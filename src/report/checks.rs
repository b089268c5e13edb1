//! The checks and the validity verdict every answer carries: a client should read
//! both before the numbers.

use carcass_core::contact::{Contact, RoadContact};
use carcass_core::nonlinear::contact::{LoadedState, NonlinearRoad};
use carcass_core::solution::Solution;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::WrenchReport;

/// Solve residual above which an answer is not trusted.
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;
/// Relative global equilibrium error above which an answer is not trusted.
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-6;
/// Largest strain the linear small-strain theory is taken to cover.
pub const SMALL_STRAIN_LIMIT: f64 = 0.03;
/// Largest rotation, degrees, the linear theory is taken to cover.
pub const SMALL_ROTATION_LIMIT_DEG: f64 = 5.0;

/// The checks every solution carries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Checks {
    /// `|K q - f| / |f|` over the unsupported unknowns.
    pub residual: f64,
    /// `|applied + reactions| / (|applied| + |reactions|)`.
    pub equilibrium_error: f64,
    pub applied: WrenchReport,
    pub residual_tolerance: f64,
    pub equilibrium_tolerance: f64,
    /// Both within tolerance.
    pub passed: bool,
}

/// Whether the answer stays where its shell theory holds: the linear theory's small
/// strains and small rotations, or the nonlinear theory's small strains (its
/// rotations are finite, so they are no limit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Validity {
    /// Within every limit of the answer's theory (`strain_limit`, and
    /// `rotation_limit_deg` where the theory has one).
    pub small_strain: bool,
    /// Largest |membrane strain| anywhere (the nonlinear model's Green-Lagrange strains).
    pub max_strain: f64,
    /// Largest |meridional rotation| anywhere, degrees.
    pub max_rotation_deg: f64,
    pub strain_limit: f64,
    /// The linear theory's rotation limit; absent for the nonlinear model, whose
    /// kinematics are exact for any rotation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_limit_deg: Option<f64>,
    /// Plain words for a user when the answer leaves the range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warning: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AxleChecks {
    /// `|K q - f| / |f|` of the shell solve of the road load, over the harmonics it
    /// covered (`harmonics_solved`).
    pub residual: f64,
    /// Circumferential harmonics that solve covered: 2 (harmonics 0 and 1, all that
    /// the axle force and moment depend on) without the loaded profile, every one with it.
    pub harmonics_solved: usize,
    /// Residual of the patch solve, relative: the gaps left at the contact nodes over
    /// the gaps it closed.
    pub contact_residual: f64,
    /// Largest relative residual of the shell solves behind the prepared compliance
    /// (the linear model's; the nonlinear model prepares none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance_residual: Option<f64>,
    pub equilibrium_error: f64,
    /// |axle force - contact force| / contact force.
    pub force_balance_error: f64,
    /// Largest contact force found negative (zero when unilateral holds) over the load.
    pub min_contact_force: f64,
    /// Largest penetration of a candidate node into the road (zero or round-off).
    pub max_penetration: f64,
    pub passed: bool,
}

impl AxleChecks {
    pub(super) fn new(
        road: &RoadContact,
        contact: &Contact,
        shell: &Solution,
        force_balance_error: f64,
    ) -> Self {
        let min_contact_force = contact.forces.iter().cloned().fold(0.0, f64::min);
        let max_penetration = contact.gaps.iter().cloned().fold(0.0, f64::min).abs();
        let passed = shell.residual <= RESIDUAL_TOLERANCE
            && contact.contact_residual <= RESIDUAL_TOLERANCE
            && road.compliance_residual <= RESIDUAL_TOLERANCE
            && shell.equilibrium.error <= EQUILIBRIUM_TOLERANCE
            && force_balance_error <= EQUILIBRIUM_TOLERANCE
            && min_contact_force >= 0.0
            && max_penetration <= 1e-9 * road.free_radius;
        Self {
            residual: shell.residual,
            harmonics_solved: shell.displacements.harmonics.len(),
            contact_residual: contact.contact_residual,
            compliance_residual: Some(road.compliance_residual),
            equilibrium_error: shell.equilibrium.error,
            force_balance_error,
            min_contact_force,
            max_penetration,
            passed,
        }
    }
}

impl AxleChecks {
    /// The checks of a nonlinear answer `s` of `road`, with its patch's force balance.
    pub(super) fn nonlinear(
        road: &NonlinearRoad,
        s: &LoadedState,
        force_balance_error: f64,
    ) -> Self {
        let min_contact_force = s.forces.iter().cloned().fold(0.0, f64::min);
        // The road's constraint is linear in the unknowns, so Newton leaves the patch's
        // gaps at round-off: relative to the deflection, they are the contact residual.
        let contact_residual = s
            .forces
            .iter()
            .zip(&s.gaps)
            .filter(|(f, _)| **f > 0.0)
            .map(|(_, g)| g.abs())
            .fold(0.0, f64::max)
            / s.deflection.max(f64::MIN_POSITIVE);
        let max_penetration = s.max_penetration;
        let passed = s.residual <= RESIDUAL_TOLERANCE
            && contact_residual <= RESIDUAL_TOLERANCE
            && s.equilibrium.error <= EQUILIBRIUM_TOLERANCE
            && force_balance_error <= EQUILIBRIUM_TOLERANCE
            && min_contact_force >= 0.0
            && max_penetration <= 1e-9 * road.free_radius;
        Self {
            residual: s.residual,
            harmonics_solved: road.mesh.grid.n_xi / 2 + 1,
            contact_residual,
            compliance_residual: None,
            equilibrium_error: s.equilibrium.error,
            force_balance_error,
            min_contact_force,
            max_penetration,
            passed,
        }
    }
}

/// Where this answer stands against a real tire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LoadedValidity {
    /// Mean contact pressure over inflation pressure; near 1 for a real tire at
    /// moderate deflection.
    pub contact_to_inflation_pressure: f64,
    /// Largest |Green-Lagrange membrane strain| of the loaded shell (the nonlinear
    /// model's), against the small-strain limit its linear elastic laminate assumes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_strain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub small_strain: Option<bool>,
    pub statement: String,
}
