//! Where the discrete strains live, what they are made of, and their derivatives.
//!
//! The shell is a nonlinear Kirchhoff-Love (Koiter) shell in total Lagrangian form
//! (docs/discretisation.md): with `X` the undeformed and `x = X + U` the deformed
//! mid-surface, the strains are the changes of the two fundamental forms,
//!
//! ```text
//!   E_ab = (x,a . x,b - X,a . X,b) / 2          (Green-Lagrange membrane strain)
//!   K_ab = N . X,ab - n . x,ab                  (change of curvature)
//! ```
//!
//! in physical components of the undeformed (s, xi) frame. On the grid every
//! derivative is a compact difference of node positions, and each strain sits where
//! its difference is compact and centred:
//!
//! ```text
//!          j              j+1
//!   i+1    o------b-------o            o  node (i, j): K_11, K_22, the normal n
//!          |              |            a  meridional edge (i+1/2, j): E_11
//!          a      c       a            b  hoop edge (i, j+1/2): E_22
//!          |              |            c  cell centre (i+1/2, j+1/2): gamma, K_12
//!   i      o------b-------o
//! ```
//!
//! Each strain's differences are taken along the direction it measures and are never
//! averaged in that direction, so no sawtooth or checkerboard pattern escapes the
//! energy; and the hoop strain at a hoop edge is built from one chord of two nodes,
//! so a discrete inextensional deformation (hoop chord lengths unchanged) strains
//! nothing: there is no membrane locking (the mean of `w` and the difference of `v`
//! meet at the same half station). Because every strain is a function of differences
//! of positions through dot products, any rigid motion of any state leaves every
//! strain unchanged to round-off.
//!
//! Vectors are in the Cartesian frame of the location's station `j`, components
//! (r, xi, z); neighbours around the circumference come in through the stencils of
//! [`crate::circumferential`].
//!
//! # Beads
//! At a bead the meridional tangent and second difference need care. A bead whose
//! rotation is held (clamped) carries a director, the undeformed tangent turned by
//! the bead rotation `beta` (an unknown that the supports fix, kept so that its
//! reaction is the bead moment); its tangent is the director and `K_11` the change of
//! slope over the half cell to the first chord. A bead free to rotate (hinged or
//! free) has no `K_11` of its own: its moment is zero there, and its corners use the
//! laminate condensed on `M_11 = 0`; its tangent is extrapolated from two chords at
//! second order.

use crate::circumferential::{Circumferential, Stencil, Symbols};
use crate::shell::mesh::Mesh;
use crate::shell::{dof, rot_end, ROT_START};
use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;

/// Most kinematic vectors of one location (a node's `tau, c, x_ss, x_xixi`).
pub const MAX_KINEMATICS: usize = 4;

/// One term of a kinematic vector: `coeff` times `stencil` applied to the position
/// of meridian node `node`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    pub node: usize,
    pub stencil: Stencil,
    pub coeff: f64,
}

/// A clamped bead's director in a kinematic vector: `coeff` times
/// `cos(beta) T - sin(beta) N`, with `T`, `N` the bead's undeformed tangent and normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Director {
    /// Index of the bead rotation in the per-station unknowns.
    pub dof: usize,
    pub coeff: f64,
    pub tangent: Vector3<f64>,
    pub normal: Vector3<f64>,
}

/// A kinematic vector: a linear combination of node positions (and at a clamped bead
/// its director).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematic {
    pub terms: Vec<Term>,
    pub director: Option<Director>,
}

/// What a location holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Meridional edge `m + 1/2`: kinematic `[a]`, strain `E_11`.
    Meridional,
    /// Hoop edge at node `i`, `j + 1/2`: `[b]`, strain `E_22`.
    Hoop,
    /// Cell centre: `[a_c, b_c, x_sxi]`, strains `gamma`, `K_12`.
    Cell,
    /// Node with its own `K_11`: `[tau, c, x_ss, x_xixi]`, strains `K_11`, `K_22`.
    Node,
    /// Node at a bead free to rotate: `[tau, c, x_xixi]`, strain `K_22` only.
    FreeBead,
}

/// A strain location of one station, with its undeformed kinematics.
#[derive(Debug, Clone)]
pub struct Location {
    pub kind: Kind,
    /// Meridian index: the edge or cell index `m`, or the node `i`.
    pub index: usize,
    pub kinematics: Vec<Kinematic>,
    /// Undeformed value of each kinematic vector (station frame).
    pub reference: Vec<Vector3<f64>>,
    /// Normalisation of the strains: `r^2` of a hoop edge or node, `|A_c| |B_c|` of a
    /// cell, 1 on a meridional edge.
    pub scale: f64,
}

/// Up to two strains of one location with first and second derivatives with respect
/// to the location's kinematic vectors (flattened, three components each).
#[derive(Debug, Clone)]
pub struct StrainValues {
    pub count: usize,
    pub values: [f64; 2],
    /// `grad[s][3 k + c]`.
    pub grad: [[f64; 12]; 2],
    /// `hess[s][(3 k + c) * 12 + (3 l + d)]`.
    pub hess: [[f64; 144]; 2],
}

/// The strains of one location with their first derivatives only: what the
/// internal forces and the elastic tangent need (the Hessians only enter the
/// geometric tangent, where they are computed one location at a time).
#[derive(Debug, Clone, Copy)]
pub struct StrainFirst {
    pub count: usize,
    pub values: [f64; 2],
    /// `grad[s][3 k + c]`.
    pub grad: [[f64; 12]; 2],
}

/// Position of meridian node `i` in cylindrical components (station frame).
pub fn reference_position(mesh: &Mesh, i: usize) -> Vector3<f64> {
    let n = &mesh.nodes[i];
    Vector3::new(n.r, 0.0, n.z)
}

/// Maps the node's unknowns (u, v, w) to cylindrical components: columns t, e_xi, n.
pub fn local_frame(mesh: &Mesh, i: usize) -> Matrix3<f64> {
    mesh.frames[i]
}

impl Kinematic {
    fn node(node: usize, stencil: Stencil, coeff: f64) -> Self {
        Self {
            terms: vec![Term {
                node,
                stencil,
                coeff,
            }],
            director: None,
        }
    }
    fn plus(mut self, node: usize, stencil: Stencil, coeff: f64) -> Self {
        self.terms.push(Term {
            node,
            stencil,
            coeff,
        });
        self
    }
    fn with_director(mut self, d: Director) -> Self {
        self.director = Some(d);
        self
    }

    /// Value at an axisymmetric state given by each node's cylindrical position.
    pub fn axisymmetric_value(
        &self,
        circ: &Circumferential,
        positions: &[Vector3<f64>],
    ) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        for t in &self.terms {
            v += circ.axisymmetric(t.stencil) * positions[t.node] * t.coeff;
        }
        if let Some(d) = &self.director {
            v += d.coeff * d.tangent;
        }
        v
    }
}

/// The bead director of a clamped bead at meridian node `i`.
fn director(mesh: &Mesh, i: usize, coeff: f64) -> Director {
    let node = &mesh.nodes[i];
    let (t, n) = (node.tangent(), node.normal());
    let n_phi = mesh.grid.n_phi;
    Director {
        dof: if i == 0 { ROT_START } else { rot_end(n_phi) },
        coeff,
        tangent: Vector3::new(t[0], 0.0, t[1]),
        normal: Vector3::new(n[0], 0.0, n[1]),
    }
}

/// Every strain location of one station, in a fixed order: meridional edges, hoop
/// edges, cells, nodes. `clamped` says which beads hold their rotation.
pub fn locations(mesh: &Mesh, clamped: [bool; 2]) -> Vec<Location> {
    let n = mesh.grid.n_phi;
    let ell: Vec<f64> = mesh.halves.iter().map(|h| h.ell).collect();
    let mut out = Vec::with_capacity(4 * n);
    let chord = |m: usize, stencil: Stencil| {
        Kinematic::node(m + 1, stencil, 1.0 / ell[m]).plus(m, stencil, -1.0 / ell[m])
    };
    for m in 0..n - 1 {
        out.push(Location::new(
            mesh,
            Kind::Meridional,
            m,
            vec![chord(m, Stencil::Identity)],
            1.0,
        ));
    }
    for i in 0..n {
        let r = mesh.nodes[i].r;
        out.push(Location::new(
            mesh,
            Kind::Hoop,
            i,
            vec![Kinematic::node(i, Stencil::Forward, 1.0)],
            r * r,
        ));
    }
    for m in 0..n - 1 {
        let kin = vec![
            chord(m, Stencil::Mean),
            Kinematic::node(m, Stencil::Forward, 0.5).plus(m + 1, Stencil::Forward, 0.5),
            chord(m, Stencil::Forward),
        ];
        let mut loc = Location::new(mesh, Kind::Cell, m, kin, 1.0);
        loc.scale = loc.reference[0].norm() * loc.reference[1].norm();
        out.push(loc);
    }
    for i in 0..n {
        let r = mesh.nodes[i].r;
        let c = Kinematic::node(i, Stencil::Central, 1.0);
        let xixi = Kinematic::node(i, Stencil::Second, 1.0);
        let bead = if i == 0 {
            Some(0)
        } else if i == n - 1 {
            Some(1)
        } else {
            None
        };
        let loc = match bead {
            None => {
                let (l0, l1) = (ell[i - 1], ell[i]);
                let tau = Kinematic::node(i - 1, Stencil::Identity, -l1 / (l0 * (l0 + l1)))
                    .plus(i, Stencil::Identity, (l1 / l0 - l0 / l1) / (l0 + l1))
                    .plus(i + 1, Stencil::Identity, l0 / (l1 * (l0 + l1)));
                let lam = 0.5 * (l0 + l1);
                let ss = chord(i, Stencil::Identity);
                let ss = Kinematic {
                    terms: ss
                        .terms
                        .iter()
                        .map(|t| Term {
                            coeff: t.coeff / lam,
                            ..*t
                        })
                        .chain(chord(i - 1, Stencil::Identity).terms.iter().map(|t| Term {
                            coeff: -t.coeff / lam,
                            ..*t
                        }))
                        .collect(),
                    director: None,
                };
                Location::new(mesh, Kind::Node, i, vec![tau, c, ss, xixi], r * r)
            }
            Some(b) if clamped[b] => {
                // Tangent: the director. x_ss: from the director to the first chord
                // over the half cell.
                let (m, sign) = if b == 0 { (0, 1.0) } else { (n - 2, -1.0) };
                let lam = 0.5 * ell[m];
                let tau = Kinematic::default().with_director(director(mesh, i, 1.0));
                let first = chord(m, Stencil::Identity);
                let ss = Kinematic {
                    terms: first
                        .terms
                        .iter()
                        .map(|t| Term {
                            coeff: sign * t.coeff / lam,
                            ..*t
                        })
                        .collect(),
                    director: Some(director(mesh, i, -sign / lam)),
                };
                Location::new(mesh, Kind::Node, i, vec![tau, c, ss, xixi], r * r)
            }
            Some(b) => {
                // Tangent extrapolated from the two nearest chords (second order).
                let (m0, m1) = if b == 0 { (0, 1) } else { (n - 2, n - 3) };
                let w = ell[m0] / (ell[m0] + ell[m1]);
                let a0 = chord(m0, Stencil::Identity);
                let a1 = chord(m1, Stencil::Identity);
                let tau = Kinematic {
                    terms: a0
                        .terms
                        .iter()
                        .map(|t| Term {
                            coeff: t.coeff * (1.0 + w),
                            ..*t
                        })
                        .chain(a1.terms.iter().map(|t| Term {
                            coeff: -t.coeff * w,
                            ..*t
                        }))
                        .collect(),
                    director: None,
                };
                Location::new(mesh, Kind::FreeBead, i, vec![tau, c, xixi], r * r)
            }
        };
        out.push(loc);
    }
    out
}

impl Location {
    fn new(mesh: &Mesh, kind: Kind, index: usize, kinematics: Vec<Kinematic>, scale: f64) -> Self {
        let positions: Vec<Vector3<f64>> = (0..mesh.grid.n_phi)
            .map(|i| reference_position(mesh, i))
            .collect();
        let reference = kinematics
            .iter()
            .map(|k| k.axisymmetric_value(&mesh.circ, &positions))
            .collect();
        Self {
            kind,
            index,
            kinematics,
            reference,
            scale,
        }
    }

    /// Number of strains this location holds.
    pub fn strain_count(&self) -> usize {
        match self.kind {
            Kind::Meridional | Kind::Hoop | Kind::FreeBead => 1,
            Kind::Cell | Kind::Node => 2,
        }
    }

    /// Strains and their derivatives at kinematic vectors `kin = reference + delta`.
    pub fn strains(&self, delta: &[Vector3<f64>]) -> StrainValues {
        let mut hess = [[0.0; 144]; 2];
        let first = self.eval(delta, Hessians::Each(&mut hess));
        StrainValues {
            count: first.count,
            values: first.values,
            grad: first.grad,
            hess,
        }
    }

    /// Strains and their gradients, without the Hessians.
    pub fn first(&self, delta: &[Vector3<f64>]) -> StrainFirst {
        self.eval(delta, Hessians::None)
    }

    /// Adds `sum_s sigma_s d2E_s/dkin2` (flattened as [`StrainValues::hess`]) into
    /// `out`: what the geometric tangent needs, without a Hessian of each strain.
    pub fn add_weighted_hessian(
        &self,
        delta: &[Vector3<f64>],
        sigma: [f64; 2],
        out: &mut [f64; 144],
    ) {
        self.eval(delta, Hessians::Weighted(out, sigma));
    }

    /// Strains and gradients, and the Hessians into `hess` as it asks.
    fn eval(&self, delta: &[Vector3<f64>], mut hess: Hessians) -> StrainFirst {
        let want = !matches!(hess, Hessians::None);
        let mut out = StrainFirst {
            count: self.strain_count(),
            values: [0.0; 2],
            grad: [[0.0; 12]; 2],
        };
        let refs = &self.reference;
        // At most four kinematic vectors (a node's), kept off the heap: this runs at
        // every location of every station of every Newton step.
        let mut kin = [Vector3::zeros(); MAX_KINEMATICS];
        for ((k, r), d) in kin.iter_mut().zip(refs).zip(delta) {
            *k = r + d;
        }
        match self.kind {
            Kind::Meridional | Kind::Hoop => {
                // E = (A . d + d . d / 2) / scale, without cancellation.
                let (a, d) = (&refs[0], &delta[0]);
                out.values[0] = (a.dot(d) + 0.5 * d.dot(d)) / self.scale;
                set3(&mut out.grad[0], 0, &(kin[0] / self.scale));
                if let Some((h, w)) = hess.of(0) {
                    for c in 0..3 {
                        h[c * 12 + c] += w / self.scale;
                    }
                }
            }
            Kind::Cell => {
                let (ac, bc) = (&kin[0], &kin[1]);
                let (da, db) = (&delta[0], &delta[1]);
                let (a0, b0) = (&refs[0], &refs[1]);
                let s = self.scale;
                out.values[0] = (a0.dot(db) + da.dot(b0) + da.dot(db) + a0.dot(b0)) / s;
                set3(&mut out.grad[0], 0, &(bc / s));
                set3(&mut out.grad[0], 1, &(ac / s));
                if let Some((h, w)) = hess.of(0) {
                    for c in 0..3 {
                        h[c * 12 + (3 + c)] += w / s;
                        h[(3 + c) * 12 + c] += w / s;
                    }
                }
                // K_12 (doubled, engineering twist) = 2 (N . X_sxi - n . x_sxi) / s,
                // n = normalise(b_c x a_c).
                let nd = NormalDot::new(bc, ac, &kin[2], want);
                let nd0 = NormalDot::value_of(b0, a0, &refs[2]);
                let f = -2.0 / s;
                out.values[1] = f * (nd.value - nd0);
                // Kinematic order here: (a_c, b_c, x_sxi) = (tau-slot, c-slot, v).
                nd.add_into(&mut out.grad[1], hess.of(1), f, [1, 0, 2]);
            }
            Kind::Node | Kind::FreeBead => {
                // K_22 = (N . X_xixi - n . x_xixi) / r^2 and, at a Node, K_11 = N . X_ss - n . x_ss,
                // n = normalise(c x tau).
                let (ik22, s22) = if self.kind == Kind::Node {
                    (3, 1)
                } else {
                    (2, 0)
                };
                let nd = NormalDot::new(&kin[1], &kin[0], &kin[ik22], want);
                let nd0 = NormalDot::value_of(&refs[1], &refs[0], &refs[ik22]);
                let f = -1.0 / self.scale;
                out.values[s22] = f * (nd.value - nd0);
                nd.add_into(&mut out.grad[s22], hess.of(s22), f, [1, 0, ik22]);
                if self.kind == Kind::Node {
                    let nd = NormalDot::new(&kin[1], &kin[0], &kin[2], want);
                    let nd0 = NormalDot::value_of(&refs[1], &refs[0], &refs[2]);
                    out.values[0] = -(nd.value - nd0);
                    nd.add_into(&mut out.grad[0], hess.of(0), -1.0, [1, 0, 2]);
                }
            }
        }
        out
    }
}

/// Where [`Location::eval`] puts the strains' Hessians.
enum Hessians<'a> {
    None,
    /// Each strain's into its own.
    Each(&'a mut [[f64; 144]; 2]),
    /// Their sum weighted by `sigma` into one.
    Weighted(&'a mut [f64; 144], [f64; 2]),
}

impl Hessians<'_> {
    /// Where strain `s`'s Hessian goes, with the weight it is added with.
    fn of(&mut self, s: usize) -> Option<(&mut [f64; 144], f64)> {
        match self {
            Hessians::None => None,
            Hessians::Each(h) => Some((&mut h[s], 1.0)),
            Hessians::Weighted(h, sigma) => Some((&mut **h, sigma[s])),
        }
    }
}

fn set3(g: &mut [f64; 12], k: usize, v: &Vector3<f64>) {
    for c in 0..3 {
        g[3 * k + c] = v[c];
    }
}

/// `f = normalise(c x tau) . v` with its gradient and Hessian in `(c, tau, v)`.
struct NormalDot {
    value: f64,
    grad: [Vector3<f64>; 3],
    /// Blocks `hess[a][b]`, a, b in (c, tau, v).
    hess: [[Matrix3<f64>; 3]; 3],
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

impl NormalDot {
    /// `f` alone.
    fn value_of(c: &Vector3<f64>, tau: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
        // As `new` computes it, so that a state equal to the reference gives zero.
        let k = c.cross(tau);
        (k / k.norm()).dot(v)
    }

    /// `f` with its gradient and, when `want_hessian`, its Hessian (zero blocks
    /// otherwise).
    fn new(c: &Vector3<f64>, tau: &Vector3<f64>, v: &Vector3<f64>, want_hessian: bool) -> Self {
        // k = c x tau, n = k / |k|, P = I - n n^T, g = P v / |k|.
        let k = c.cross(tau);
        let kappa = k.norm();
        let n = k / kappa;
        let p = Matrix3::identity() - n * n.transpose();
        let pv = p * v;
        let g = pv / kappa;
        let nv = n.dot(v);
        if !want_hessian {
            return Self {
                value: nv,
                grad: [tau.cross(&g), g.cross(c), n],
                hess: [[Matrix3::zeros(); 3]; 3],
            };
        }
        // d2f/dk2 = -(1/kappa^2) [(n.v) P + n (Pv)^T + (Pv) n^T].
        let hkk = -(p * nv + n * pv.transpose() + pv * n.transpose()) / (kappa * kappa);
        // dk = Jc dc + Jt dtau, Jc = -[tau]x, Jt = [c]x.
        let jc = -skew(tau);
        let jt = skew(c);
        let hcc = jc.transpose() * hkk * jc;
        let htt = jt.transpose() * hkk * jt;
        // The bilinear part of k: g . (dc x dtau) = dc^T (-[g]x) dtau.
        let hct = jc.transpose() * hkk * jt - skew(&g);
        let hvc = p * jc / kappa;
        let hvt = p * jt / kappa;
        Self {
            value: nv,
            grad: [tau.cross(&g), g.cross(c), n],
            hess: [
                [hcc, hct, hvc.transpose()],
                [hct.transpose(), htt, hvt.transpose()],
                [hvc, hvt, Matrix3::zeros()],
            ],
        }
    }

    /// Adds `f` times this function's gradient into a strain's flattened gradient and,
    /// when `hess` is given with a weight `w`, `w f` times its Hessian into it, with
    /// (c, tau, v) at kinematic slots `slots`.
    fn add_into(
        &self,
        grad: &mut [f64; 12],
        hess: Option<(&mut [f64; 144], f64)>,
        f: f64,
        slots: [usize; 3],
    ) {
        for (a, &sa) in slots.iter().enumerate() {
            for r in 0..3 {
                grad[3 * sa + r] += f * self.grad[a][r];
            }
        }
        let Some((hess, w)) = hess else {
            return;
        };
        let f = f * w;
        for (a, &sa) in slots.iter().enumerate() {
            for (b, &sb) in slots.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        hess[(3 * sa + r) * 12 + 3 * sb + c] += f * self.hess[a][b][(r, c)];
                    }
                }
            }
        }
    }
}

/// The symbol of a kinematic vector at harmonic `n`: for each per-station unknown it
/// touches, the 3-vector it adds per unit amplitude (station frame).
pub fn symbol(
    mesh: &Mesh,
    kin: &Kinematic,
    symbols: &Symbols,
    out: &mut Vec<(usize, Vector3<Complex64>)>,
) {
    out.clear();
    for t in &kin.terms {
        let p = symbols.of(t.stencil);
        let b = &mesh.frames[t.node];
        for c in 0..3 {
            let mut col = Vector3::zeros();
            for r in 0..3 {
                for k in 0..3 {
                    col[r] += p[(r, k)] * (b[(k, c)] * t.coeff);
                }
            }
            push_column(out, dof(t.node, c), col);
        }
    }
    if let Some(d) = &kin.director {
        // d/dbeta (cos beta T - sin beta N) at beta = 0.
        let col = (-d.coeff * d.normal).map(|x| Complex64::new(x, 0.0));
        push_column(out, d.dof, col);
    }
}

fn push_column(out: &mut Vec<(usize, Vector3<Complex64>)>, d: usize, col: Vector3<Complex64>) {
    match out.iter_mut().find(|(k, _)| *k == d) {
        Some((_, v)) => *v += col,
        None => out.push((d, col)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-derived gradient and Hessian of `normalise(c x tau) . v` against
    /// central differences.
    #[test]
    fn normal_dot_derivatives_match_central_differences() {
        let c = Vector3::new(0.3, 2.1, -0.4);
        let tau = Vector3::new(0.9, 0.2, 0.5);
        let v = Vector3::new(-0.7, 0.4, 1.3);
        let f = NormalDot::new(&c, &tau, &v, true);
        let args = [c, tau, v];
        let h = 1e-5;
        for a in 0..3 {
            for r in 0..3 {
                let mut p = args;
                let mut m = args;
                p[a][r] += h;
                m[a][r] -= h;
                let fp = NormalDot::new(&p[0], &p[1], &p[2], true);
                let fm = NormalDot::new(&m[0], &m[1], &m[2], true);
                let g = (fp.value - fm.value) / (2.0 * h);
                assert!((g - f.grad[a][r]).abs() < 1e-8, "grad[{a}][{r}]");
                for b in 0..3 {
                    for s in 0..3 {
                        let hd = (fp.grad[b][s] - fm.grad[b][s]) / (2.0 * h);
                        assert!(
                            (hd - f.hess[a][b][(r, s)]).abs() < 1e-7,
                            "hess[{a}][{b}][{r}{s}]: {hd} vs {}",
                            f.hess[a][b][(r, s)]
                        );
                    }
                }
            }
        }
    }
}
