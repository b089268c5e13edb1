//! What a solve returns: displacements, strains, resultants, ply stresses, bead
//! reactions, and the checks every solution carries.
//!
//! # Checks
//! - The backward error of the solve: the smallest relative change of the
//!   stiffness and of the load that the answer solves exactly,
//!   `|K q - f| / (|K| |q| + |f|)` over the unknowns that are solved for. The
//!   Fourier route solves each harmonic on its own, so there it is the largest such
//!   ratio of one harmonic (`K_n`, `q_n`, `f_n`); the direct route solves the whole
//!   grid, so there the norms are the grid's (Parseval-weighted 2-norms over the
//!   harmonics, and `|K|` the largest `|K_n|`). A backward-stable solve gives a few
//!   units of round-off on every grid, however ill-conditioned; the relative
//!   residual `|K q - f| / |f|` is kept too, but it grows with the condition number
//!   (tenfold per doubling of a fine meridian grid) and judges the grid, not the
//!   solve.
//! - The correction of one step of iterative refinement (when the answer was
//!   refined, [`Solution::solve`]): an estimate of the solve's forward error.
//! - Global equilibrium of the applied load against the bead reactions.
//!
//! Fields are kept as circumferential harmonics (`Spectrum`), so an axisymmetric
//! answer is one meridian profile, and synthesised on the grid only when asked.
//!
//! Nodal values: membrane strains are the mean of the two adjacent half stations
//! (linear extrapolation at the beads); curvature changes are nodal already;
//! `N = A eps + B K` and `M = B eps + D K` with the node's laminate; the transverse
//! shears come from moment equilibrium (paper eq. 7, lines 4-5, with `A = 1`,
//! `B = r`):
//!
//! ```text
//!   Q_phi = [ (r M_phi)' + M_phixi,xi - cos(theta) M_xi ] / r
//!   Q_xi  = [ (r M_phixi)' + M_xi,xi + cos(theta) M_phixi ] / r
//! ```
//!
//! with second-order differences along the meridian.

use crate::error::{CoreError, Result};
use crate::grid::Route;
use crate::laminate::PlyStress;
use crate::loads::load_vector;
use crate::shell::energy::{bending_measure, location_rows, E11, E22, GAMMA, K11, K12, K22};
use crate::shell::strain::Kind;
use crate::shell::{dof, rot_end, Mesh, ROT_START};
use crate::solve::{rigid, System};
use crate::spectrum::Spectrum;
use crate::tire::Loads;
use num_complex::Complex64;

/// Quantities kept at every node, in this order.
pub const QUANTITIES: [&str; 20] = [
    "u",
    "v",
    "w",
    "eps_phi",
    "eps_xi",
    "gamma_phixi",
    "k_phi",
    "k_xi",
    "k_phixi",
    "n_phi",
    "n_xi",
    "n_phixi",
    "m_phi",
    "m_xi",
    "m_phixi",
    "q_phi",
    "q_xi",
    "u_r",
    "u_z",
    "rotation",
];

/// The largest membrane strain a linear answer is given for.
///
/// The linear theory's displacements are a qualitative indication beyond a few
/// percent of strain (the reports' small-strain verdict says so from 3%); at a strain
/// of 1 a fibre has doubled its length in the linearised measure, the displacements
/// are of the size of the section, and the answer says nothing about the tire. Loads
/// that strain the laminate more than this are refused ([`Solution::within_strain_range`]),
/// and so are loads whose answer is not a finite number at all (a pressure of
/// 1e308 psi): the model is linear, so the refusal can say how far the loads would
/// have to come down. The nonlinear inflation is refused past the same strain
/// (`NonlinearInflation::within_strain_range`): its kinematics are exact, but its
/// laminate is linear elastic on the Green-Lagrange strains, which says nothing of
/// a fibre stretched to twice its length.
pub const STRAIN_RANGE: f64 = 1.0;

/// Index of a quantity in [`QUANTITIES`].
pub fn quantity(name: &str) -> usize {
    QUANTITIES
        .iter()
        .position(|q| *q == name)
        .unwrap_or_else(|| panic!("unknown quantity {name}"))
}

/// Force and moment about the origin in Cartesian axes: x, y across the axis (x at
/// xi = 0), z along it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Wrench {
    pub force: [f64; 3],
    pub moment: [f64; 3],
}

impl Wrench {
    fn add(&self, o: &Wrench) -> Wrench {
        Wrench {
            force: [0, 1, 2].map(|k| self.force[k] + o.force[k]),
            moment: [0, 1, 2].map(|k| self.moment[k] + o.moment[k]),
        }
    }
    fn scaled(&self, s: f64) -> Wrench {
        Wrench {
            force: self.force.map(|x| s * x),
            moment: self.moment.map(|x| s * x),
        }
    }
    fn norms(&self) -> (f64, f64) {
        let n = |v: &[f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        (n(&self.force), n(&self.moment))
    }
}

/// Global equilibrium: applied load against bead reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Equilibrium {
    pub applied: Wrench,
    /// Reactions the supports exert on the shell, per bead.
    pub start_bead: Wrench,
    pub end_bead: Wrench,
    /// Net force and moment of `(K - K_E) q`, the nodal forces of the stiffness's
    /// non-elastic part (initial stress, follower pressure) for these displacements:
    /// zero for an elastic system. The elastic part does no work on a rigid motion,
    /// so applied load plus reactions balance exactly this. In a prestressed
    /// increment it is what the inflation pressure and resultants, turned with the
    /// displaced shell, carry instead of the beads: no net force, and a moment of a
    /// few 1e-6 of load x radius on the loaded Brewer tire.
    pub prestress: Wrench,
    /// `max(|F|, |M| / a) / G`: the net force and moment (about the origin, over the
    /// largest arm `a` of the mid-surface) left by applied load plus reactions,
    /// relative to the gross load `G`, the sum of the magnitudes of every nodal force
    /// applied and reacted. A relative figure that stays meaningful when the net load
    /// is zero, as under inflation.
    pub error: f64,
}

/// A solved load case.
#[derive(Debug, Clone)]
pub struct Solution {
    pub loads: Spectrum,
    pub displacements: Spectrum,
    /// `K q - f` on the supported unknowns (zero elsewhere): what the rim exerts.
    pub reactions: Spectrum,
    /// `|K q - f| / |f|` over the unsupported unknowns (Parseval-weighted harmonics).
    pub residual: f64,
    /// The backward error of the solve (module doc).
    pub backward_error: f64,
    /// `|dq| / |q|` of the refinement step the answer took, if it took one.
    pub correction: Option<f64>,
    pub equilibrium: Equilibrium,
    /// Node fields as harmonics: quantity `k` of node `i` at index `k * n_phi + i`.
    pub fields: Spectrum,
}

/// Cartesian wrench of a per-station force vector given as harmonics, restricted to `mask`.
fn wrench(mesh: &Mesh, f: &Spectrum, mask: &dyn Fn(usize) -> bool) -> Wrench {
    let n = f.n_xi as f64;
    let dotm = |rho: &[Complex64], x: &[Complex64], conj: bool| -> Complex64 {
        rho.iter()
            .zip(x)
            .enumerate()
            .filter(|(p, _)| mask(*p))
            .map(|(_, (r, v))| r * if conj { v.conj() } else { *v })
            .sum()
    };
    let mut w = Wrench::default();
    if let Some(f0) = f.harmonics.get(&0) {
        let b = rigid::basis(mesh, 0);
        w.force[2] = n * dotm(&b[0].0, f0, false).re;
        w.moment[2] = n * dotm(&b[1].0, f0, false).re;
    }
    if let Some(f1) = f.harmonics.get(&1) {
        if f.n_xi >= 3 {
            let b = rigid::basis(mesh, 1);
            let (s, t) = (dotm(&b[0].0, f1, true), dotm(&b[1].0, f1, true));
            let mi = Complex64::new(0.0, -1.0);
            w.force[0] = n * s.re;
            w.force[1] = n * (mi * s).re;
            w.moment[0] = n * t.re;
            w.moment[1] = n * (mi * t).re;
        }
    }
    w
}

/// Sum of |nodal force| over the grid's translational unknowns (an upper estimate
/// through the harmonics), either on the supported unknowns or on all.
fn gross_force(f: &Spectrum, fixed: &[bool], supported_only: bool) -> f64 {
    let rotation = |p: usize| p == ROT_START || p + 1 == f.n_dof;
    f.harmonics
        .iter()
        .map(|(&n, h)| {
            let sum: f64 = h
                .iter()
                .enumerate()
                .filter(|(p, _)| !rotation(*p) && (!supported_only || fixed[*p]))
                .map(|(_, x)| x.norm())
                .sum();
            f.weight(n) * f.n_xi as f64 * sum
        })
        .sum()
}

impl Solution {
    /// Solves `loads` with a built system, with one step of iterative refinement
    /// ([`System::solve_refined`]), and post-processes the answer.
    pub fn solve(system: &System, loads: &Loads) -> Result<Self> {
        let mut f = load_vector(&system.mesh, loads);
        system.balance(&mut f)?;
        let (q, correction) = system.solve_refined(&f)?;
        let mut sol = Self::from_displacements(system, f, q);
        sol.correction = Some(correction);
        Ok(sol)
    }

    /// Post-processes displacements `q` under loads `f`: checks and every node field.
    pub fn from_displacements(system: &System, f: Spectrum, q: Spectrum) -> Self {
        let mut sol = Self::checked(system, f, q);
        sol.fields = node_fields(system, &sol.displacements);
        sol
    }

    /// Reactions, residual and equilibrium of displacements `q` under loads `f`,
    /// without the node fields (computed later by [`Solution::with_fields`]).
    pub fn checked(system: &System, f: Spectrum, q: Spectrum) -> Self {
        Self::checked_with(system, f, q, None)
    }

    /// As [`Solution::checked`], on a system whose stiffness has a non-elastic part:
    /// `prestress` holds its nodal forces `(K - K_E) q` (harmonics 0 and 1 suffice,
    /// the only ones with a net force or moment), balanced in the equilibrium check
    /// with the applied load and the reactions.
    pub fn checked_with(
        system: &System,
        f: Spectrum,
        q: Spectrum,
        prestress: Option<&Spectrum>,
    ) -> Self {
        let mesh = &system.mesh;
        let nd = mesh.n_dof();
        let mut fixed_mask = vec![false; nd];
        for &d in &system.fixed {
            fixed_mask[d] = true;
        }
        let mut reactions = Spectrum::zero(f.n_xi, nd);
        // Squared norms over the solved unknowns: whole-grid sums and each harmonic's.
        let (mut res2, mut f2, mut q2) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst_harmonic: f64 = 0.0;
        let zero = vec![Complex64::default(); nd];
        let harmonics: std::collections::BTreeSet<usize> = f
            .harmonics
            .keys()
            .chain(q.harmonics.keys())
            .copied()
            .collect();
        for &n in &harmonics {
            let qn = q.harmonics.get(&n).unwrap_or(&zero);
            let fn_ = f.harmonics.get(&n).unwrap_or(&zero);
            let kq = system.harmonics[n].mul_vec(qn);
            let mut rn = vec![Complex64::default(); nd];
            let (mut r2n, mut f2n, mut q2n) = (0.0f64, 0.0f64, 0.0f64);
            for p in 0..nd {
                let r = kq[p] - fn_[p];
                if fixed_mask[p] {
                    rn[p] = r;
                } else {
                    r2n += r.norm_sqr();
                    f2n += fn_[p].norm_sqr();
                    q2n += qn[p].norm_sqr();
                }
            }
            let scale = system.norms[n] * q2n.sqrt() + f2n.sqrt();
            if scale > 0.0 {
                worst_harmonic = worst_harmonic.max(r2n.sqrt() / scale);
            }
            let w = q.weight(n);
            res2 += w * r2n;
            f2 += w * f2n;
            q2 += w * q2n;
            if rn.iter().any(|x| *x != Complex64::default()) {
                reactions.harmonics.insert(n, rn);
            }
        }
        let residual = if f2 > 0.0 {
            (res2 / f2).sqrt()
        } else {
            res2.sqrt()
        };
        let backward_error = match system.route {
            Route::Fourier => worst_harmonic,
            Route::Direct => {
                let norm_k = system.norms.iter().copied().fold(0.0, f64::max);
                let scale = norm_k * q2.sqrt() + f2.sqrt();
                if scale > 0.0 {
                    res2.sqrt() / scale
                } else {
                    0.0
                }
            }
        };
        let n_phi = mesh.grid.n_phi;
        let start_mask = |p: usize| p == ROT_START || (dof(0, 0)..=dof(0, 2)).contains(&p);
        let end_mask =
            |p: usize| p == rot_end(n_phi) || (dof(n_phi - 1, 0)..=dof(n_phi - 1, 2)).contains(&p);
        let applied = wrench(mesh, &f, &|_| true);
        let start_bead = wrench(mesh, &reactions, &start_mask);
        let end_bead = wrench(mesh, &reactions, &end_mask);
        let prestress = prestress
            .map(|s| wrench(mesh, s, &|_| true))
            .unwrap_or_default();
        let total = applied
            .add(&start_bead)
            .add(&end_bead)
            .add(&prestress.scaled(-1.0));
        let (tf, tm) = total.norms();
        let arm = mesh
            .nodes
            .iter()
            .map(|n| n.r.hypot(n.z))
            .fold(0.0, f64::max);
        let gross =
            gross_force(&f, &fixed_mask, false) + gross_force(&reactions, &fixed_mask, true);
        let error = if gross > 0.0 {
            tf.max(tm / arm) / gross
        } else {
            0.0
        };
        let fields = Spectrum::zero(q.n_xi, QUANTITIES.len() * n_phi);
        Self {
            loads: f,
            displacements: q,
            reactions,
            residual,
            backward_error,
            correction: None,
            equilibrium: Equilibrium {
                applied,
                start_bead,
                end_bead,
                prestress,
                error,
            },
            fields,
        }
    }

    /// Adds the node fields to a solution made by [`Solution::checked`].
    pub fn with_fields(mut self, system: &System) -> Self {
        self.fields = node_fields(system, &self.displacements);
        self
    }

    pub fn n_phi(&self) -> usize {
        self.fields.n_dof / QUANTITIES.len()
    }

    /// The largest magnitude of a membrane strain (`eps_phi`, `eps_xi`,
    /// `gamma_phixi`) at any node and station; NaN when one is not finite.
    ///
    /// The harmonics' magnitudes bound each station's value (`|f(xi)| <= sum_n w_n
    /// |F_n|`); an axisymmetric answer, one harmonic, is exact that way, and only an
    /// answer whose bound passes [`STRAIN_RANGE`] is synthesised station by station.
    pub fn largest_strain(&self) -> f64 {
        let n = self.n_phi();
        let strains = quantity("eps_phi") * n..(quantity("gamma_phixi") + 1) * n;
        let mut bound = 0.0f64;
        for p in strains.clone() {
            let b: f64 = self
                .fields
                .harmonics
                .iter()
                .map(|(&k, h)| self.fields.weight(k) * h[p].norm())
                .sum();
            if !b.is_finite() {
                return f64::NAN;
            }
            bound = bound.max(b);
        }
        if bound <= STRAIN_RANGE || self.fields.harmonics.keys().all(|&k| k == 0) {
            return bound;
        }
        let mut sub = Spectrum::zero(self.fields.n_xi, strains.len());
        for (&k, h) in &self.fields.harmonics {
            sub.harmonics.insert(k, h[strains.clone()].to_vec());
        }
        sub.to_grid().into_iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// This answer of `loads`, if its strains are within [`STRAIN_RANGE`]; else an
    /// error that says by how much the loads would have to come down, and for an
    /// inflation, the largest pressure `system` carries within the range.
    pub fn within_strain_range(self, system: &System, loads: &Loads) -> Result<Self> {
        let strain = self.largest_strain();
        if strain <= STRAIN_RANGE {
            return Ok(self);
        }
        // Linear: the strain of pressure `p` is `p` times that of a unit pressure, which
        // also judges a pressure whose own answer overflowed.
        let only_pressure = loads.is_axisymmetric()
            && loads.edges.is_empty()
            && loads.spin.is_none()
            && loads.pressure > 0.0;
        let max_pressure = if only_pressure {
            let unit = Solution::solve(system, &Loads::pressure(1.0))?.largest_strain();
            (unit > 0.0 && unit.is_finite()).then(|| STRAIN_RANGE / unit)
        } else {
            None
        };
        Err(CoreError::StrainRange {
            strain,
            limit: STRAIN_RANGE,
            pressure: only_pressure.then_some(loads.pressure),
            max_pressure,
        })
    }

    /// Quantity `name` along the meridian at angle `xi`.
    pub fn profile(&self, name: &str, xi: f64) -> Vec<f64> {
        let (k, n) = (quantity(name), self.n_phi());
        self.fields.values_at(k * n..(k + 1) * n, xi)
    }

    /// Every quantity on the whole grid: `grid[j][k * n_phi + i]`.
    pub fn grid_fields(&self) -> Vec<f64> {
        self.fields.to_grid()
    }

    /// Bead reaction per unit circumferential length at angle `xi`: (meridional,
    /// circumferential, normal) force and the meridional moment, at each bead.
    pub fn bead_reactions(&self, mesh: &Mesh, xi: f64) -> [[f64; 4]; 2] {
        let n_phi = mesh.grid.n_phi;
        let dxi = mesh.circ.dxi;
        let mut out = [[0.0; 4]; 2];
        for (b, (node, rot)) in [(0, ROT_START), (n_phi - 1, rot_end(n_phi))]
            .into_iter()
            .enumerate()
        {
            let per_length = 1.0 / (mesh.nodes[node].r * dxi);
            for c in 0..3 {
                out[b][c] = self.reactions.value_at(dof(node, c), xi) * per_length;
            }
            out[b][3] = self.reactions.value_at(rot, xi) * per_length;
        }
        out
    }

    /// Stresses at the bottom, middle and top of every ply at node `i`, angle `xi`.
    pub fn ply_stresses(&self, mesh: &Mesh, i: usize, xi: f64) -> Vec<[PlyStress; 3]> {
        let n = self.n_phi();
        let at = |name: &str| self.fields.value_at(quantity(name) * n + i, xi);
        let eps = [at("eps_phi"), at("eps_xi"), at("gamma_phixi")];
        let kap = [at("k_phi"), at("k_xi"), at("k_phixi")];
        mesh.laminates[mesh.nodes[i].laminate]
            .plies_list()
            .iter()
            .map(|p| {
                [p.z_bottom, 0.5 * (p.z_bottom + p.z_top), p.z_top].map(|z| p.stress(&eps, &kap, z))
            })
            .collect()
    }
}

/// Nodal fields of displacements `q`, harmonic by harmonic.
///
/// Each strain is taken where it lives (see `shell::strain`) and brought to the
/// nodes: meridional edges and cell centres by the mean of the two on either side
/// (extrapolated at the beads), hoop edges and cell centres by the mean of the two
/// half stations around the node. At a bead free to rotate, `K_11` is the value
/// that makes `M_11` vanish, the bead's natural condition.
fn node_fields(system: &System, q: &Spectrum) -> Spectrum {
    let mesh = &system.mesh;
    let scheme = &mesh.scheme;
    let state = &system.operator.state;
    let n_phi = mesh.grid.n_phi;
    let mut out = Spectrum::zero(q.n_xi, QUANTITIES.len() * n_phi);
    for (&n, qn) in &q.harmonics {
        let symbols = mesh.circ.symbols(n as i64);
        // Every location's strains (and the node tangents' rotation) at this harmonic.
        let mut strains = vec![[Complex64::default(); 2]; scheme.locations.len()];
        let mut tangent_rot = vec![Complex64::default(); n_phi];
        for (l, (loc, sv)) in scheme.locations.iter().zip(&state.strains).enumerate() {
            let (sym, rows) = location_rows(mesh, loc, sv, &symbols);
            for s in 0..sv.count {
                strains[l][s] = rows[s].eval(qn);
            }
            if matches!(loc.kind, Kind::Node | Kind::FreeBead) {
                // phi_1 = -N . d tau.
                let nn_ = mesh.nodes[loc.index].normal();
                tangent_rot[loc.index] =
                    -(sym[0][0].eval(qn) * nn_[0] + sym[0][2].eval(qn) * nn_[1]);
            }
        }
        out.harmonics
            .insert(n, harmonic_node_fields(mesh, &strains, &tangent_rot, qn, n));
    }
    out
}

/// Nodal fields of harmonic `n` from the strains of every location, the rotation of
/// every node's tangent and the displacements `qn`: of a linear solve, or of a
/// nonlinear state (harmonic 0, with its finite strains).
pub(crate) fn harmonic_node_fields(
    mesh: &Mesh,
    strains: &[[Complex64; 2]],
    tangent_rot: &[Complex64],
    qn: &[Complex64],
    n: usize,
) -> Vec<Complex64> {
    let scheme = &mesh.scheme;
    let n_phi = mesh.grid.n_phi;
    let nq = QUANTITIES.len();
    let nn = n as i64;
    let mut v = vec![Complex64::default(); nq * n_phi];
    let mut put = |k: usize, i: usize, x: Complex64| v[k * n_phi + i] = x;
    // Mean of a hoop edge or cell centre over the half stations j - 1/2, j + 1/2.
    let around = (Complex64::new(1.0, 0.0) + mesh.circ.phase(-nn)) * 0.5;
    // Linear in arc length between the half stations on either side of a node
    // (extrapolated from the two nearest at a bead).
    let ell = |m: usize| mesh.halves[m].ell;
    let along = |first: usize, s: usize, i: usize| -> Complex64 {
        let at = |m: usize| strains[first + m][s];
        let nh = n_phi - 1;
        // `near` is the half station next to the node, `far` the one beyond it.
        let extrapolate = |near: usize, far: usize| {
            let t = ell(near) / (ell(near) + ell(far));
            at(near) * (1.0 + t) - at(far) * t
        };
        if i == 0 {
            extrapolate(0, 1.min(nh - 1))
        } else if i == n_phi - 1 {
            extrapolate(nh - 1, nh.saturating_sub(2))
        } else {
            let (l0, l1) = (ell(i - 1), ell(i));
            (at(i - 1) * l1 + at(i) * l0) / (l0 + l1)
        }
    };
    let mut res = vec![[Complex64::default(); 6]; n_phi];
    for i in 0..n_phi {
        let node = &mesh.nodes[i];
        let node_loc = scheme.first_node + i;
        let free_bead = scheme.locations[node_loc].kind == Kind::FreeBead;
        let mut e6 = [Complex64::default(); 6];
        e6[E11] = along(scheme.first_meridional, 0, i);
        e6[E22] = strains[scheme.first_hoop + i][0] * around;
        e6[GAMMA] = along(scheme.first_cell, 0, i) * around;
        e6[K12] = along(scheme.first_cell, 1, i) * around;
        let abd = mesh.laminates[node.laminate].abd();
        if free_bead {
            e6[K22] = strains[node_loc][0];
        } else {
            e6[K11] = strains[node_loc][0];
            e6[K22] = strains[node_loc][1];
        }
        // The modified bending measure (see `shell::energy`).
        let t = bending_measure(scheme.curvatures[i]);
        let raw = e6;
        for r in 0..6 {
            e6[r] = (0..6).map(|c| raw[c] * t[r][c]).sum();
        }
        if free_bead {
            let m: Complex64 = (0..6)
                .filter(|&c| c != K11)
                .map(|c| e6[c] * abd[K11][c])
                .sum();
            e6[K11] = -m / abd[K11][K11];
        }
        for r in 0..6 {
            res[i][r] = (0..6).map(|c| e6[c] * abd[r][c]).sum();
        }
        let (t, nn_) = (node.tangent(), node.normal());
        let (u, vv, w) = (qn[dof(i, 0)], qn[dof(i, 1)], qn[dof(i, 2)]);
        for (k, x) in [u, vv, w].into_iter().enumerate() {
            put(k, i, x);
        }
        for c in 0..6 {
            put(3 + c, i, e6[c]);
        }
        for c in 0..6 {
            put(9 + c, i, res[i][c]);
        }
        put(17, i, u * t[0] + w * nn_[0]);
        put(18, i, u * t[1] + w * nn_[1]);
        put(19, i, tangent_rot[i]);
    }
    // Transverse shears from moment equilibrium.
    let d_xi = Complex64::new(0.0, (mesh.circ.dxi * nn as f64).sin() / mesh.circ.dxi);
    // Second order on any spacing: the derivative at node `i` of the parabola
    // through three nodes (the two neighbours inside, the node and the next two at
    // a bead).
    let deriv = |f: &dyn Fn(usize) -> Complex64, i: usize| -> Complex64 {
        let at = |k: usize| mesh.nodes[k].s;
        let first = i.saturating_sub(1).min(n_phi - 3);
        let x: [f64; 3] = [0, 1, 2].map(|k| at(first + k));
        let xi = at(i);
        // The Lagrange weights' derivatives at xi.
        (0..3)
            .map(|a| {
                let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                let w = ((xi - x[b]) + (xi - x[c])) / ((x[a] - x[b]) * (x[a] - x[c]));
                f(first + a) * w
            })
            .sum()
    };
    for i in 0..n_phi {
        let node = &mesh.nodes[i];
        let c = node.theta.cos();
        let r_m_phi = |k: usize| res[k][3] * mesh.nodes[k].r;
        let r_m_tw = |k: usize| res[k][5] * mesh.nodes[k].r;
        let q_phi = (deriv(&r_m_phi, i) + d_xi * res[i][5] - res[i][4] * c) / node.r;
        let q_xi = (deriv(&r_m_tw, i) + d_xi * res[i][4] + res[i][5] * c) / node.r;
        v[15 * n_phi + i] = q_phi;
        v[16 * n_phi + i] = q_xi;
    }
    v
}
