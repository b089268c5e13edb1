//! Nonlinear inflation: the axisymmetric state of the tire under its pressure (and
//! any spin or ring loads along the beads), by Newton's method on harmonic 0.
//!
//! An axisymmetric load on an axisymmetric shell has an axisymmetric answer, the
//! same at every station: a 1-D problem along the meridian with the three
//! displacements of each node (the circumferential one is the twist that a laminate
//! with `B16`, `B26` coupling takes under pressure). The residual is the energy's
//! gradient less the pressure on the deformed surface, the centrifugal force on the
//! deformed radius and the ring loads,
//!
//! ```text
//!   R(q) = dW/dq - p f_p(q) - f_spin(q) - f_edge
//! ```
//!
//! and the tangent its consistent Jacobian, the harmonic-0 stiffness of
//! `Operator::tangent` at `q`. Each Newton step is one banded solve.
//!
//! # Globalisation
//! The full pressure is tried first. A full Newton step that lowers the residual
//! `|R|` is taken as it is (near the answer every step is, and Newton converges
//! quadratically). Any other step is cut back by a line search on the total
//! potential energy `Pi = W - p V - f_edge . q` (less the spin's potential, the
//! areal `rho omega^2 r^2 / 2` on the deformed radius) along the step `d`, through
//! its directional derivative
//!
//! ```text
//!   s(alpha) = dPi/dalpha = d . R(q + alpha d),      s(0) = -d . K d < 0,
//! ```
//!
//! whose root (the minimum of `Pi` on the line) is bracketed and found to
//! `|s| <= |s(0)| / 2` (Matthies & Strang 1979, docs/references.md). The residual
//! alone is the wrong measure far from the answer: from a flat plate or membrane the
//! tangent has only the bending stiffness against the pressure, the Newton step is
//! the linear plate's deflection (orders of magnitude too large), and the membrane
//! forces it raises make `|R|` grow at every step length a backtracking can afford,
//! while `Pi` along the same step has a clear minimum (bending grows with
//! `alpha^2`, stretching with `alpha^4`) at the membrane's own size, from where Newton
//! converges. Where the beads are held the pressure has the potential `-p V` of
//! `shell::pressure` and the root is exactly the minimum of `Pi`; where an edge is
//! free the pressure there has no potential, and the root is the Galerkin condition
//! that the residual be orthogonal to the step, which is what Matthies and Strang use
//! for any residual. A step along which the energy does not fall (`s(0) >= 0`, a
//! tangent that is not positive on it) falls back to backtracking on `|R|`. A level
//! that does not converge within [`Newton::max_iterations`] is split into two halves
//! from the last converged state (pressure stepping), up to
//! [`Newton::max_halvings`] times. Every iteration is kept in the history.

use super::statics;
use super::{Newton, NewtonStep, StepSolve};
use crate::error::{CoreError, Result};
use crate::grid::Grid;
use crate::loads::load_vector;
use crate::progress::{check, Progress};
use crate::shell::energy::{axisymmetric_strains, internal_forces, node_displacements};
use crate::shell::pressure::axisymmetric_forces;
use crate::shell::stiffness::Operator;
use crate::shell::{dof, Mesh};
use crate::solution::{harmonic_node_fields, Solution, QUANTITIES, STRAIN_RANGE};
use crate::solve::band::{Band, BandCholesky, BandLu};
use crate::solve::{fixed_dofs, rigid};
use crate::spectrum::Spectrum;
use crate::tire::{Loads, Tire};
use num_complex::Complex64;

/// A converged nonlinear inflation.
#[derive(Debug, Clone)]
pub struct NonlinearInflation {
    pub pressure: f64,
    /// The axisymmetric state: per-station unknowns, the same at every station.
    pub state: Vec<f64>,
    /// Every Newton iteration, in order.
    pub history: Vec<NewtonStep>,
    /// The answer in the form of a linear solve's: displacements, applied forces on
    /// the deformed shell, bead reactions, the final residual, the equilibrium of
    /// the deformed configuration, and node fields from the finite strains.
    pub solution: Solution,
}

impl NonlinearInflation {
    /// This answer of `loads`, if its largest Green-Lagrange membrane strain is
    /// within [`STRAIN_RANGE`]; else the error the linear model gives past it
    /// (without a largest pressure: the strain is not linear in it).
    pub fn within_strain_range(self, loads: &Loads) -> Result<Self> {
        let strain = self.solution.largest_strain();
        if strain <= STRAIN_RANGE {
            return Ok(self);
        }
        let only_pressure =
            loads.is_axisymmetric() && loads.edges.is_empty() && loads.spin.is_none();
        Err(CoreError::StrainRange {
            strain,
            limit: STRAIN_RANGE,
            pressure: only_pressure.then_some(self.pressure),
            max_pressure: None,
        })
    }
}

/// The axisymmetric external forces at state `q`: pressure on the deformed surface,
/// spin on the deformed radius, and the dead ring loads `edges` (harmonic 0 of the
/// dead load vector).
fn external(mesh: &Mesh, q: &[f64], loads: &Loads, edges: &[f64]) -> Vec<f64> {
    let nd = mesh.n_dof();
    let u = node_displacements(mesh, q);
    let mut f = edges.to_vec();
    if loads.pressure != 0.0 {
        for (x, p) in f.iter_mut().zip(axisymmetric_forces(mesh, &u, nd)) {
            *x += loads.pressure * p;
        }
    }
    if let Some(s) = &loads.spin {
        let density = s.areal_mass * s.omega * s.omega;
        for (i, node) in mesh.nodes.iter().enumerate() {
            let area = node.r * node.ell * mesh.circ.dxi;
            let b = &mesh.frames[i];
            let (t, n) = (b.column(0), b.column(2));
            // Radial force on the deformed radius r + U_r, in (u, w) components.
            let f_r = density * area * (node.r + u[i][0]);
            let f_xi = density * area * u[i][1];
            f[dof(i, 0)] += f_r * t[0];
            f[dof(i, 1)] += f_xi;
            f[dof(i, 2)] += f_r * n[0];
        }
    }
    f
}

/// Adds the spin's load stiffness `-df/dq` at harmonic 0.
fn add_spin_stiffness(mesh: &Mesh, loads: &Loads, k: &mut Band<Complex64>) {
    let Some(s) = &loads.spin else { return };
    let density = s.areal_mass * s.omega * s.omega;
    for (i, node) in mesh.nodes.iter().enumerate() {
        let area = node.r * node.ell * mesh.circ.dxi;
        let b = &mesh.frames[i];
        for r in 0..3 {
            for c in 0..3 {
                // B^T diag(1, 1, 0) B.
                let v = b[(0, r)] * b[(0, c)] + b[(1, r)] * b[(1, c)];
                if v != 0.0 {
                    k.add(
                        dof(i, r),
                        dof(i, c),
                        Complex64::new(-density * area * v, 0.0),
                    );
                }
            }
        }
    }
}

fn norm(v: &[f64], free: &[bool]) -> f64 {
    v.iter()
        .zip(free)
        .filter(|(_, f)| **f)
        .map(|(x, _)| x * x)
        .sum::<f64>()
        .sqrt()
}

/// A state with what its residual evaluation gave: the load on it and the
/// residual, so that no state is evaluated twice (the line search's accepted state
/// is the next iteration's, and the last one is the answer's).
struct Evaluated {
    q: Vec<f64>,
    load: Vec<f64>,
    r: Vec<f64>,
    /// The norm of `load` over the unknowns solved for.
    scale: f64,
}

impl Evaluated {
    /// The residual relative to the load, over the unknowns solved for.
    fn relative(&self, free: &[bool]) -> f64 {
        norm(&self.r, free) / self.scale.max(f64::MIN_POSITIVE)
    }
}

/// The nonlinear problem at one pressure.
struct Problem<'a> {
    mesh: &'a Mesh,
    loads: Loads,
    edges: Vec<f64>,
    free: Vec<bool>,
    pinned: Vec<bool>,
}

impl Problem<'_> {
    /// The residual at `q` and pressure scale `level`.
    fn evaluate(&self, q: Vec<f64>, level: f64) -> Evaluated {
        let load = self.load(&q, level);
        let g = internal_forces(self.mesh, &q);
        let r: Vec<f64> = g.iter().zip(&load).map(|(a, b)| a - b).collect();
        let scale = norm(&load, &self.free);
        Evaluated { q, load, r, scale }
    }

    /// The load vector at state `q` and level `level` of the full pressure.
    fn load(&self, q: &[f64], level: f64) -> Vec<f64> {
        let loads = self.scaled(level);
        let edges: Vec<f64> = self.edges.iter().map(|x| x * level / self.full()).collect();
        external(self.mesh, q, &loads, &edges)
    }

    fn full(&self) -> f64 {
        if self.loads.pressure != 0.0 {
            self.loads.pressure
        } else {
            1.0
        }
    }

    /// The loads at level `level` of the full pressure (every load scaled alike).
    fn scaled(&self, level: f64) -> Loads {
        let s = level / self.full();
        let mut l = self.loads.clone();
        l.pressure *= s;
        if let Some(spin) = l.spin.as_mut() {
            spin.areal_mass *= s;
        }
        l
    }

    /// The state `q + alpha d`.
    fn along(q: &[f64], d: &[f64], alpha: f64) -> Vec<f64> {
        q.iter().zip(d).map(|(x, y)| x + alpha * y).collect()
    }

    /// `d . r` over the unknowns solved for: the potential's slope along `d` where
    /// the residual is `r`.
    fn slope(&self, d: &[f64], r: &[f64]) -> f64 {
        d.iter()
            .zip(r)
            .zip(&self.free)
            .filter(|(_, f)| **f)
            .map(|((a, b), _)| a * b)
            .sum()
    }

    /// The state `from + alpha d` evaluated, its relative residual and the
    /// potential's slope `d . R` there.
    fn probe(&self, from: &Evaluated, d: &[f64], alpha: f64, level: f64) -> (Evaluated, f64, f64) {
        let e = self.evaluate(Self::along(&from.q, d, alpha), level);
        let (rel, slope) = (e.relative(&self.free), self.slope(d, &e.r));
        (e, rel, slope)
    }

    /// The step length along the Newton step `d` from `from` (relative residual
    /// `rel`) and the state it reaches, or `None` when no length is acceptable
    /// (module doc, "Globalisation").
    fn line_search(
        &self,
        from: &Evaluated,
        d: &[f64],
        rel: f64,
        level: f64,
    ) -> (f64, Option<Evaluated>) {
        let (full, rel1, s1) = self.probe(from, d, 1.0, level);
        if rel1.is_finite() && rel1 < (1.0 - 1e-4) * rel {
            return (1.0, Some(full));
        }
        let s0 = self.slope(d, &from.r);
        if s0 < 0.0 && s1.is_finite() {
            if s1 <= 0.0 {
                // The energy falls along the whole step.
                return (1.0, Some(full));
            }
            // s(lo) < 0 < s(hi): regula falsi (Illinois), bisecting the logarithm of
            // the step length while the bracket spans more than a factor of 4, since
            // the root may lie decades below 1.
            let (mut lo, mut s_lo, mut hi, mut s_hi) = (0.0f64, s0, 1.0f64, s1);
            let mut side = 0i8;
            for _ in 0..60 {
                let alpha = if lo > 0.0 && hi > 4.0 * lo {
                    (lo * hi).sqrt()
                } else {
                    let a = (lo * s_hi - hi * s_lo) / (s_hi - s_lo);
                    a.clamp(lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
                };
                let (cand, relc, s) = self.probe(from, d, alpha, level);
                if !(relc.is_finite() && s.is_finite()) {
                    // Past a state the energy cannot be evaluated at: a bound.
                    (hi, s_hi, side) = (alpha, f64::MAX, 0);
                    continue;
                }
                if s.abs() <= 0.5 * s0.abs() {
                    return (alpha, Some(cand));
                }
                if s < 0.0 {
                    (lo, s_lo) = (alpha, s);
                    if side == -1 {
                        s_hi *= 0.5;
                    }
                    side = -1;
                } else {
                    (hi, s_hi) = (alpha, s);
                    if side == 1 {
                        s_lo *= 0.5;
                    }
                    side = 1;
                }
            }
            return (0.0, None);
        }
        // Not a descent direction of the potential: backtracking on the residual.
        let mut alpha = 0.5;
        for _ in 0..11 {
            let (cand, relc, _) = self.probe(from, d, alpha, level);
            if relc.is_finite() && relc < (1.0 - 1e-4 * alpha) * rel {
                return (alpha, Some(cand));
            }
            alpha *= 0.5;
        }
        (alpha, None)
    }

    /// Solves `K dq = -r` with the tangent at `q`.
    fn step(&self, q: &[f64], r: &[f64], level: f64) -> Result<Vec<f64>> {
        let loads = self.scaled(level);
        let op = Operator::tangent(self.mesh, q, loads.pressure);
        let mut k = op.harmonic(self.mesh, 0);
        add_spin_stiffness(self.mesh, &loads, &mut k);
        let mut rhs: Vec<Complex64> = r
            .iter()
            .zip(&self.pinned)
            .map(|(x, p)| Complex64::new(if *p { 0.0 } else { -x }, 0.0))
            .collect();
        let singular = |e: crate::solve::band::SmallPivot| CoreError::Singular {
            harmonic: 0,
            pivot: e.index,
            size: e.relative,
        };
        match op.hermitian.then(|| BandCholesky::factor(&k, &self.pinned)) {
            Some(Ok(c)) => c.solve_in_place(&mut rhs),
            _ => {
                for (d, _) in self.pinned.iter().enumerate().filter(|(_, p)| **p) {
                    k.pin(d);
                }
                BandLu::factor(&k)
                    .map_err(singular)?
                    .solve_in_place(&mut rhs);
            }
        }
        Ok(rhs.iter().map(|x| x.re).collect())
    }
}

/// The least load, as a multiple of the round-off of the undeformed shell's
/// internal forces, that a nonlinear inflation takes.
const RESOLVED_LOAD: f64 = 100.0;

/// Inflates `tire` to `pressure` (its other axisymmetric loads, spin and ring
/// loads, scaled with the pressure) by Newton's method.
pub fn inflate(
    tire: &Tire,
    grid: Grid,
    pressure: f64,
    newton: &Newton,
    progress: &mut dyn Progress,
) -> Result<NonlinearInflation> {
    let mesh = Mesh::new(tire, grid)?;
    let nd = mesh.n_dof();
    let mut loads = tire.loads.clone();
    loads.pressure = pressure;
    if !loads.is_axisymmetric() {
        return Err(CoreError::NotAxisymmetric { harmonic: 1 });
    }
    let dead = Loads {
        pressure: 0.0,
        spin: None,
        ..loads.clone()
    };
    let edges: Vec<f64> = load_vector(&mesh, &dead)
        .harmonics
        .get(&0)
        .map(|h| h.iter().map(|x| x.re).collect())
        .unwrap_or_else(|| vec![0.0; nd]);
    let fixed = fixed_dofs(&tire.supports, grid.n_phi);
    let modes = rigid::free_modes(&mesh, 0, &fixed);
    let mut pinned = vec![false; nd];
    for &d in fixed.iter().chain(&rigid::pins(&modes)) {
        pinned[d] = true;
    }
    let free: Vec<bool> = pinned.iter().map(|p| !p).collect();
    let problem = Problem {
        mesh: &mesh,
        loads: loads.clone(),
        edges,
        free,
        pinned,
    };
    let full = problem.full();
    let mut q = vec![0.0; nd];
    // The undeformed shell's internal forces vanish in exact arithmetic; what the
    // discrete energy gives there is its round-off. A load less than a hundred
    // times it is lost in that round-off for Newton's relative test, and was
    // halved to nothing (3.4e-109 psi took 21 s to fail): it is refused by its
    // field, and the linear model, exact at so small a load, is named.
    let floor = norm(&internal_forces(&mesh, &q), &problem.free);
    // The load alone: the residual would evaluate those internal forces again.
    let load = norm(&problem.load(&q, full), &problem.free);
    // False too where either is not a number.
    let resolved = RESOLVED_LOAD * floor <= load;
    if !resolved {
        return Err(CoreError::spec(
            "pressure",
            format!(
                "{pressure} is too small for the nonlinear model: its load on the shell \
                 ({load:.3e}) is less than {:e} times the round-off of the undeformed \
                 shell's internal forces ({floor:.3e}); the linear model (model=linear) is exact \
                 at so small a load",
                RESOLVED_LOAD
            ),
        ));
    }
    let mut history = Vec::new();
    let (mut done, mut step) = (0.0f64, full);
    let mut halvings = 0;
    let mut iterations = 0;
    // The last converged state, evaluated at its level.
    let mut settled = None;
    while done < full {
        let target = (done + step).min(full);
        let mut trial = problem.evaluate(q.clone(), target);
        let mut converged = false;
        for it in 1..=newton.max_iterations {
            let rel = trial.relative(&problem.free);
            if !rel.is_finite() {
                break;
            }
            if rel < newton.tolerance {
                history.push(NewtonStep {
                    level: target,
                    iteration: it,
                    residual: rel,
                    step: 0.0,
                    solve: StepSolve::None,
                });
                converged = true;
                break;
            }
            let dq = match problem.step(&trial.q, &trial.r, target) {
                Ok(dq) => dq,
                Err(_) => break,
            };
            let (alpha, accepted) = problem.line_search(&trial, &dq, rel, target);
            history.push(NewtonStep {
                level: target,
                iteration: it,
                residual: rel,
                step: if accepted.is_some() { alpha } else { 0.0 },
                solve: StepSolve::Factorized,
            });
            iterations += 1;
            check(progress, "nonlinear inflation", iterations, iterations + 1)?;
            match accepted {
                Some(c) => trial = c,
                None => break,
            }
        }
        if converged {
            q.clone_from(&trial.q);
            settled = Some(trial);
            done = target;
            // Grow the step again after a success.
            step = (2.0 * step).min(full);
        } else {
            halvings += 1;
            if halvings > newton.max_halvings {
                return Err(CoreError::NotConverged {
                    stage: "nonlinear inflation".into(),
                    level: target,
                    reached: done,
                    residual: history.last().map(|s| s.residual).unwrap_or(f64::NAN),
                });
            }
            step *= 0.5;
        }
    }
    let settled = match settled {
        Some(s) if done == full => s,
        _ => problem.evaluate(q.clone(), full),
    };
    let solution = answer(&mesh, &problem, &settled);
    Ok(NonlinearInflation {
        pressure,
        state: q,
        history,
        solution,
    })
}

/// The converged state as a [`Solution`]: fields from the finite strains, and the
/// checks of the deformed configuration.
fn answer(mesh: &Mesh, problem: &Problem, settled: &Evaluated) -> Solution {
    let (n_xi, nd, n_phi) = (mesh.grid.n_xi, mesh.n_dof(), mesh.grid.n_phi);
    let Evaluated {
        q,
        load: f,
        r,
        scale,
    } = settled;
    let scale = *scale;
    let reactions: Vec<f64> = r
        .iter()
        .zip(&problem.pinned)
        .map(|(x, p)| if *p { *x } else { 0.0 })
        .collect();
    let residual = norm(r, &problem.free) / scale.max(f64::MIN_POSITIVE);
    // The smallest relative change of the internal forces `g = f + r` and of the
    // load that the state satisfies exactly.
    let internal: Vec<f64> = r.iter().zip(f.iter()).map(|(a, b)| a + b).collect();
    let backward = norm(&internal, &problem.free) + scale;
    let backward_error = norm(r, &problem.free) / backward.max(f64::MIN_POSITIVE);
    let grid = |v: &[f64]| -> Vec<f64> { (0..n_xi).flat_map(|_| v.iter().copied()).collect() };
    let qg = grid(q);
    let equilibrium = statics::equilibrium(mesh, &qg, &grid(f), &grid(&reactions));
    let spectrum = |v: &[f64]| {
        let mut s = Spectrum::zero(n_xi, nd);
        s.add_axisymmetric(v);
        s
    };
    // Node fields from the finite strains of the state.
    let strains: Vec<[Complex64; 2]> = axisymmetric_strains(mesh, q)
        .iter()
        .map(|sv| sv.values.map(|x| Complex64::new(x, 0.0)))
        .collect();
    let scheme = &mesh.scheme;
    let u = node_displacements(mesh, q);
    let tangent_rot: Vec<Complex64> = (0..n_phi)
        .map(|i| {
            // The finite rotation of the node's tangent in the meridian plane.
            let loc = &scheme.locations[scheme.first_node + i];
            let tau = loc.reference[0]
                + loc.kinematics[0]
                    .terms
                    .iter()
                    .map(|t| mesh.circ.axisymmetric(t.stencil) * u[t.node] * t.coeff)
                    .sum::<nalgebra::Vector3<f64>>();
            let node = &mesh.nodes[i];
            let (t0, n0) = (node.tangent(), node.normal());
            let along = tau[0] * t0[0] + tau[2] * t0[1];
            let across = tau[0] * n0[0] + tau[2] * n0[1];
            Complex64::new((-across).atan2(along), 0.0)
        })
        .collect();
    let qc: Vec<Complex64> = q.iter().map(|x| Complex64::new(*x, 0.0)).collect();
    let mut fields = Spectrum::zero(n_xi, QUANTITIES.len() * n_phi);
    fields.harmonics.insert(
        0,
        harmonic_node_fields(mesh, &strains, &tangent_rot, &qc, 0),
    );
    Solution {
        loads: spectrum(f),
        displacements: spectrum(q),
        reactions: spectrum(&reactions),
        residual,
        backward_error,
        correction: None,
        equilibrium,
        fields,
    }
}
