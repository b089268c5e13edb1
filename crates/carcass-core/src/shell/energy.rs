//! The discrete strain energy: corner quadrature, its gradient and Hessian, on
//! harmonics and on the full grid.
//!
//! # Quadrature
//! The energy density `psi = 1/2 e^T ABD e` needs all six strains at one point, but
//! each strain lives at its own location (see `strain`). The quadrature points are
//! the corners of the grid cells: the corner of cell `(m, c)` at node `(i, j)` takes
//!
//! ```text
//!   E_11     from the meridional edge of the cell at station j
//!   E_22     from the hoop edge of the cell at node i
//!   gamma    from the cell centre
//!   K_11, K_22 from the node itself
//!   K_12     from the cell centre
//! ```
//!
//! with the weight `r_i (l_m / 2) (h / 2)`, a quarter of the cell's area at that
//! corner. Every node has four corners (two at a bead), which together pair each of
//! its strains with each neighbour's: the 2-D trapezoidal rule over the cells, so
//! the energy is second-order accurate, and since every weight and every `ABD` is
//! positive the energy is positive for every non-rigid motion. At a bead free to
//! rotate there is no `K_11`; its corners use the `ABD` condensed on `M_11 = 0`.
//!
//! # The bending measure
//! The change of the second fundamental form alone, `K = N . X,ab - n . x,ab`,
//! bends a sphere that only stretches uniformly (`K = eps / R`), and at a free edge
//! that spurious moment has to vanish through a boundary layer (0.4% of the membrane
//! displacement on the R/t = 100 sphere zone of the verification tests). The corners
//! use the modified measure of Koiter's and Sanders' first-approximation theory
//! (Budiansky, "Notes on nonlinear shell theory", J. Appl. Mech. 35 (1968) 393,
//! eq. 12): `rho_ab = K_ab - (B_a^c E_cb + B_b^c E_ca) / 2`, which in the principal
//! directions of a shell of revolution is
//!
//! ```text
//!   rho_11 = K_11 - kappa_1 E_11,   rho_22 = K_22 - kappa_2 E_22,
//!   rho_12 = K_12 - (kappa_1 + kappa_2) gamma / 2          (engineering twist)
//! ```
//!
//! with `kappa_1 = -N . X_ss`, `kappa_2 = -N . X_xixi / r^2` the undeformed
//! curvatures. The correction is a constant linear map of the corner's strains, so
//! the energy stays exactly invariant under rigid motions, and a uniform stretch of a
//! sphere bends nothing to first order. Its linearisation is Sanders' theory.
//!
//! # Three uses of one energy
//! - The linear stiffness is the Hessian at the undeformed state.
//! - The stiffness of the inflated tire against road loads is the Hessian about the
//!   inflated state: either the classical linearised one (undeformed geometry, the
//!   stresses of the linear inflation: Brush & Almroth, "Buckling of Bars, Plates and
//!   Shells", 1975, ch. 5) or the consistent one at a nonlinear state.
//! - The nonlinear residual and tangent at any state of the full grid.
//!
//! On harmonics the Hessian at an axisymmetric state is `K_n = sum_corners w g^H C g +
//! sum_locations sigma L^H H L`, with `g` the strains' rows and `L` the kinematic
//! vectors' symbols at harmonic `n` in closed form (`circumferential`); on the full
//! grid the same sums are taken in space, station by station.

use super::mesh::Mesh;
use super::strain::{self, local_frame, Kind, Kinematic, Location, StrainFirst};
use crate::circumferential::Symbols;
use crate::solve::band::Band;
use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;

/// Strains of a corner in `ABD` order.
pub const E11: usize = 0;
pub const E22: usize = 1;
pub const GAMMA: usize = 2;
pub const K11: usize = 3;
pub const K22: usize = 4;
pub const K12: usize = 5;

/// One strain of a corner: which location, which of its strains, and the location's
/// circumferential shift from the corner's station (0 or -1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerStrain {
    pub component: usize,
    pub location: usize,
    pub strain: usize,
    pub shift: i64,
}

/// The modified bending measure at a node (module doc): `rho = T e` for the strains
/// `e` in `ABD` order.
pub fn bending_measure(kappa: [f64; 2]) -> [[f64; 6]; 6] {
    let mut t = [[0.0; 6]; 6];
    for (k, row) in t.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    t[K11][E11] = -kappa[0];
    t[K22][E22] = -kappa[1];
    t[K12][GAMMA] = -0.5 * (kappa[0] + kappa[1]);
    t
}

/// `T^T C T`.
fn transformed(abd: &[[f64; 6]; 6], t: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut v = 0.0;
            for a in 0..6 {
                for b in 0..6 {
                    v += t[a][i] * abd[a][b] * t[b][j];
                }
            }
            out[i][j] = v;
        }
    }
    out
}

/// A quadrature point.
#[derive(Debug, Clone)]
pub struct Corner {
    pub node: usize,
    pub weight: f64,
    pub strains: Vec<CornerStrain>,
    /// The laminate's `ABD` restricted (condensed) to `strains`, row-major.
    pub abd: Vec<f64>,
}

/// The discrete shell of one station: strain locations and corners.
#[derive(Debug, Clone)]
pub struct Scheme {
    pub locations: Vec<Location>,
    pub corners: Vec<Corner>,
    /// Location index of each kind's first entry.
    pub first_meridional: usize,
    pub first_hoop: usize,
    pub first_cell: usize,
    pub first_node: usize,
    /// Whether each bead holds its rotation.
    pub clamped: [bool; 2],
    /// Undeformed curvatures (kappa_1, kappa_2) at each node, for the bending measure.
    pub curvatures: Vec<[f64; 2]>,
    /// Per-term real-space stencils of every kinematic vector, `[location][kinematic]`.
    pub(crate) real: Vec<Vec<RealKinematic>>,
}

/// A kinematic vector in space: `sum M q_(node, station j + offset)` (+ director).
#[derive(Debug, Clone)]
pub struct RealKinematic {
    pub blocks: Vec<(usize, i64, Matrix3<f64>)>,
    pub director: Option<(usize, Vector3<f64>)>,
}

/// `ABD` condensed on the strains not in `keep` having zero stress conjugate
/// (for a free bead: `M_11 = 0`), restricted to `keep`.
fn condensed(abd: &[[f64; 6]; 6], keep: &[usize]) -> Vec<f64> {
    let dropped: Vec<usize> = (0..6).filter(|k| !keep.contains(k)).collect();
    let n = keep.len();
    let mut out = vec![0.0; n * n];
    for (a, &i) in keep.iter().enumerate() {
        for (b, &j) in keep.iter().enumerate() {
            let mut v = abd[i][j];
            // One dropped strain at most (K_11 at a free bead).
            for &d in &dropped {
                v -= abd[i][d] * abd[d][j] / abd[d][d];
            }
            out[a * n + b] = v;
        }
    }
    out
}

impl Scheme {
    /// The corners of each node, in turn: a node's corners are consecutive.
    pub fn node_corners(&self) -> impl Iterator<Item = &[Corner]> {
        self.corners.chunk_by(|a, b| a.node == b.node)
    }

    /// A placeholder while the mesh it belongs to is being built.
    pub(crate) fn empty() -> Self {
        Self {
            locations: Vec::new(),
            corners: Vec::new(),
            first_meridional: 0,
            first_hoop: 0,
            first_cell: 0,
            first_node: 0,
            clamped: [false; 2],
            curvatures: Vec::new(),
            real: Vec::new(),
        }
    }

    pub fn new(mesh: &Mesh, clamped: [bool; 2]) -> Self {
        let n = mesh.grid.n_phi;
        let locations = strain::locations(mesh, clamped);
        let first_meridional = 0;
        let first_hoop = n - 1;
        let first_cell = 2 * n - 1;
        let first_node = 3 * n - 2;
        let h = mesh.circ.dxi;
        let curvatures: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let loc = &locations[first_node + i];
                let (tau, c) = (loc.reference[0], loc.reference[1]);
                let normal = c.cross(&tau).normalize();
                let xixi = loc.reference[loc.kinematics.len() - 1];
                let kappa1 = if loc.kind == Kind::Node {
                    -normal.dot(&loc.reference[2])
                } else {
                    mesh.nodes[i].kappa1
                };
                [kappa1, -normal.dot(&xixi) / loc.scale]
            })
            .collect();
        let mut corners = Vec::with_capacity(4 * n);
        for i in 0..n {
            let node_loc = first_node + i;
            let free_bead = locations[node_loc].kind == Kind::FreeBead;
            let abd = &transformed(
                mesh.laminates[mesh.nodes[i].laminate].abd(),
                &bending_measure(curvatures[i]),
            );
            let cells: Vec<usize> = [i.checked_sub(1), (i + 1 < n).then_some(i)]
                .into_iter()
                .flatten()
                .collect();
            for &m in &cells {
                for shift in [0i64, -1] {
                    let mut strains = vec![
                        CornerStrain {
                            component: E11,
                            location: first_meridional + m,
                            strain: 0,
                            shift: 0,
                        },
                        CornerStrain {
                            component: E22,
                            location: first_hoop + i,
                            strain: 0,
                            shift,
                        },
                        CornerStrain {
                            component: GAMMA,
                            location: first_cell + m,
                            strain: 0,
                            shift,
                        },
                    ];
                    if !free_bead {
                        strains.push(CornerStrain {
                            component: K11,
                            location: node_loc,
                            strain: 0,
                            shift: 0,
                        });
                    }
                    strains.push(CornerStrain {
                        component: K22,
                        location: node_loc,
                        strain: if free_bead { 0 } else { 1 },
                        shift: 0,
                    });
                    strains.push(CornerStrain {
                        component: K12,
                        location: first_cell + m,
                        strain: 1,
                        shift,
                    });
                    let keep: Vec<usize> = strains.iter().map(|s| s.component).collect();
                    corners.push(Corner {
                        node: i,
                        weight: mesh.nodes[i].r * 0.5 * mesh.halves[m].ell * 0.5 * h,
                        abd: condensed(abd, &keep),
                        strains,
                    });
                }
            }
        }
        let real = locations
            .iter()
            .map(|loc| {
                loc.kinematics
                    .iter()
                    .map(|k| real_kinematic(mesh, k))
                    .collect()
            })
            .collect();
        Self {
            locations,
            corners,
            first_meridional,
            first_hoop,
            first_cell,
            first_node,
            clamped,
            curvatures,
            real,
        }
    }
}

fn rotation(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn real_kinematic(mesh: &Mesh, k: &Kinematic) -> RealKinematic {
    let mut blocks: Vec<(usize, i64, Matrix3<f64>)> = Vec::new();
    for t in &k.terms {
        let b = local_frame(mesh, t.node);
        for (offset, c) in mesh.circ.stencil_coefficients(t.stencil) {
            let m = rotation(offset as f64 * mesh.circ.dxi) * b * (t.coeff * c);
            match blocks
                .iter_mut()
                .find(|(n, o, _)| *n == t.node && *o == offset)
            {
                Some((_, _, acc)) => *acc += m,
                None => blocks.push((t.node, offset, m)),
            }
        }
    }
    RealKinematic {
        blocks,
        director: k.director.map(|d| (d.dof, -d.coeff * d.normal)),
    }
}

/// Strains of every location at an axisymmetric state, and the stresses the corners
/// put on them.
#[derive(Debug, Clone)]
pub struct AxisymmetricState {
    /// The strains and their first derivatives; their second derivatives enter
    /// only through `geometric`, which weights them with the stresses.
    pub strains: Vec<StrainFirst>,
    /// `sigma[location][strain] = sum over corners of w (ABD e)` for that strain.
    pub stress: Vec<[f64; 2]>,
    /// `sum_s sigma_s H_s` of each location, where any stress acts: the geometric
    /// stiffness in the location's kinematic vectors.
    pub geometric: Vec<Option<Box<[f64; 144]>>>,
}

/// `sum_s sigma_s H_s` for every location where a stress acts, the Hessians taken
/// at the axisymmetric state `q`: summed as they are made, not kept one by one.
fn geometric(mesh: &Mesh, q: &[f64], stress: &[[f64; 2]]) -> Vec<Option<Box<[f64; 144]>>> {
    let mut sigma = stress.iter();
    at_locations(mesh, q, |loc, delta| {
        let sigma = *sigma.next().expect("a stress for every location");
        if sigma == [0.0; 2] {
            return None;
        }
        let mut h = Box::new([0.0; 144]);
        loc.add_weighted_hessian(delta, sigma, &mut h);
        Some(h)
    })
}

/// Per-station unknowns `q` (a real harmonic-0 amplitude) as cylindrical node
/// displacements.
pub fn node_displacements(mesh: &Mesh, q: &[f64]) -> Vec<Vector3<f64>> {
    (0..mesh.grid.n_phi)
        .map(|i| {
            local_frame(mesh, i)
                * Vector3::new(
                    q[super::dof(i, 0)],
                    q[super::dof(i, 1)],
                    q[super::dof(i, 2)],
                )
        })
        .collect()
}

/// The change of a kinematic vector at an axisymmetric state (harmonic 0), with the
/// bead rotations of `q` at their exact (finite) value.
fn axisymmetric_delta(mesh: &Mesh, k: &Kinematic, u: &[Vector3<f64>], q: &[f64]) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    for t in &k.terms {
        let p = mesh.circ.axisymmetric(t.stencil);
        v += p * u[t.node] * t.coeff;
    }
    if let Some(d) = &k.director {
        let beta = q[d.dof];
        v += d.coeff * ((beta.cos() - 1.0) * d.tangent - beta.sin() * d.normal);
    }
    v
}

/// Corner strains from location strains (with their signs of shift irrelevant on
/// an axisymmetric state).
fn corner_vector(corner: &Corner, strains: &[StrainFirst]) -> Vec<f64> {
    corner
        .strains
        .iter()
        .map(|s| strains[s.location].values[s.strain])
        .collect()
}

/// `eval(location, kinematic vectors' changes)` at every location of the
/// axisymmetric state `q`.
fn at_locations<T>(
    mesh: &Mesh,
    q: &[f64],
    mut eval: impl FnMut(&Location, &[Vector3<f64>]) -> T,
) -> Vec<T> {
    let u = node_displacements(mesh, q);
    let mut delta = Vec::new();
    mesh.scheme
        .locations
        .iter()
        .map(|loc| {
            delta.clear();
            delta.extend(
                loc.kinematics
                    .iter()
                    .map(|k| axisymmetric_delta(mesh, k, &u, q)),
            );
            eval(loc, &delta)
        })
        .collect()
}

/// The energy's gradient with respect to one station's unknowns at the
/// axisymmetric state `q` (the internal force of harmonic 0 per station): what
/// [`AxisymmetricState::gradient`] gives, without the strains' Hessians that only
/// the tangent needs.
pub fn internal_forces(mesh: &Mesh, q: &[f64]) -> Vec<f64> {
    let strains = axisymmetric_strains(mesh, q);
    let stress = stresses(mesh, &strains);
    gradient(mesh, &strains, &stress, q.len())
}

/// The strains of every location at the axisymmetric state `q`, with their first
/// derivatives.
pub fn axisymmetric_strains(mesh: &Mesh, q: &[f64]) -> Vec<StrainFirst> {
    at_locations(mesh, q, |loc, delta| loc.first(delta))
}

/// `sum_locations sigma_s dE_s/dq` at harmonic 0.
fn gradient(mesh: &Mesh, strains: &[StrainFirst], stress: &[[f64; 2]], n_dof: usize) -> Vec<f64> {
    let mut g = vec![0.0; n_dof];
    let zero = mesh.circ.symbols(0);
    let mut cols = Vec::new();
    for (loc, (sv, sigma)) in mesh.scheme.locations.iter().zip(strains.iter().zip(stress)) {
        for (k, kin) in loc.kinematics.iter().enumerate() {
            strain::symbol(mesh, kin, &zero, &mut cols);
            for &(d, col) in &cols {
                for s in 0..sv.count {
                    let mut x = 0.0;
                    for c in 0..3 {
                        x += sv.grad[s][3 * k + c] * col[c].re;
                    }
                    g[d] += sigma[s] * x;
                }
            }
        }
    }
    g
}

impl AxisymmetricState {
    /// The state of displacements `q` (per-station unknowns, the same at every station).
    pub fn new(mesh: &Mesh, q: &[f64]) -> Self {
        let strains = axisymmetric_strains(mesh, q);
        let stress = stresses(mesh, &strains);
        let geometric = geometric(mesh, q, &stress);
        Self {
            strains,
            stress,
            geometric,
        }
    }

    /// The undeformed geometry carrying the stresses of the strains `linear` would
    /// have (the classical linearised prestress: derivatives at the undeformed state,
    /// stresses of a linear solve).
    pub fn linearised(mesh: &Mesh, q: &[f64]) -> Self {
        let zero = vec![0.0; q.len()];
        let reference = axisymmetric_strains(mesh, &zero);
        let u = node_displacements(mesh, q);
        let linear: Vec<StrainFirst> = mesh
            .scheme
            .locations
            .iter()
            .zip(&reference)
            .map(|(loc, at_x)| {
                let mut sv = *at_x;
                for s in 0..sv.count {
                    let mut e = 0.0;
                    for (k, kin) in loc.kinematics.iter().enumerate() {
                        let d = axisymmetric_delta(mesh, kin, &u, q);
                        for c in 0..3 {
                            e += at_x.grad[s][3 * k + c] * d[c];
                        }
                    }
                    sv.values[s] = e;
                }
                sv
            })
            .collect();
        let stress = stresses(mesh, &linear);
        let geometric = geometric(mesh, &zero, &stress);
        Self {
            strains: reference,
            stress,
            geometric,
        }
    }

    /// The strain energy of one station.
    pub fn energy(&self, mesh: &Mesh) -> f64 {
        mesh.scheme
            .corners
            .iter()
            .map(|c| {
                let e = corner_vector(c, &self.strains);
                let n = e.len();
                let mut acc = 0.0;
                for a in 0..n {
                    for b in 0..n {
                        acc += e[a] * c.abd[a * n + b] * e[b];
                    }
                }
                0.5 * c.weight * acc
            })
            .sum()
    }

    /// The energy's gradient with respect to one station's unknowns (the internal
    /// force of harmonic 0 per station).
    pub fn gradient(&self, mesh: &Mesh, n_dof: usize) -> Vec<f64> {
        gradient(mesh, &self.strains, &self.stress, n_dof)
    }
}

/// `sigma[location][strain] = sum_corners w (ABD e)_component`, with `e` from
/// `values`.
fn stresses(mesh: &Mesh, values: &[StrainFirst]) -> Vec<[f64; 2]> {
    let mut sigma = vec![[0.0; 2]; values.len()];
    for c in &mesh.scheme.corners {
        let e = corner_vector(c, values);
        let n = e.len();
        for (a, s) in c.strains.iter().enumerate() {
            let mut x = 0.0;
            for b in 0..n {
                x += c.abd[a * n + b] * e[b];
            }
            sigma[s.location][s.strain] += c.weight * x;
        }
    }
    sigma
}

/// Dense window of consecutive unknowns touched by one location or corner.
const WINDOW: usize = 12;

/// A linear form of one station's unknowns over a window of consecutive ones.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub base: usize,
    pub vals: [Complex64; WINDOW],
}

impl Row {
    fn zero(base: usize) -> Self {
        Self {
            base,
            vals: [Complex64::default(); WINDOW],
        }
    }

    /// The form's value at the harmonic amplitudes `q`.
    pub fn eval(&self, q: &[Complex64]) -> Complex64 {
        self.vals
            .iter()
            .enumerate()
            .filter(|(w, _)| self.base + w < q.len())
            .map(|(w, v)| v * q[self.base + w])
            .sum()
    }
}

/// Lowest unknown a location's kinematic vectors touch.
fn location_base(loc: &Location) -> usize {
    loc.kinematics
        .iter()
        .flat_map(|k| {
            k.terms
                .iter()
                .map(|t| super::dof(t.node, 0))
                .chain(k.director.map(|d| d.dof))
        })
        .min()
        .unwrap_or(0)
}

/// Symbols of one location's kinematic vectors at harmonic `n`: `[k][c]` rows over a
/// window starting at `base`.
fn location_symbols(mesh: &Mesh, loc: &Location, symbols: &Symbols, base: usize) -> Vec<[Row; 3]> {
    let mut cols = Vec::new();
    loc.kinematics
        .iter()
        .map(|kin| {
            strain::symbol(mesh, kin, symbols, &mut cols);
            let mut rows = [Row::zero(base); 3];
            for &(d, col) in &cols {
                for c in 0..3 {
                    rows[c].vals[d - base] += col[c];
                }
            }
            rows
        })
        .collect()
}

/// The symbols of a location's kinematic vectors and the rows of its strains
/// (linearised at the state `sv`), harmonic `n`.
pub fn location_rows(
    mesh: &Mesh,
    loc: &Location,
    sv: &StrainFirst,
    symbols: &Symbols,
) -> (Vec<[Row; 3]>, [Row; 2]) {
    let base = location_base(loc);
    let sym = location_symbols(mesh, loc, symbols, base);
    let mut r = [Row::zero(base); 2];
    for s in 0..sv.count {
        for (k, krows) in sym.iter().enumerate() {
            for c in 0..3 {
                let g = sv.grad[s][3 * k + c];
                if g != 0.0 {
                    for w in 0..WINDOW {
                        r[s].vals[w] += krows[c].vals[w] * g;
                    }
                }
            }
        }
    }
    (sym, r)
}

/// `K_n`: the Hessian of the energy at an axisymmetric state (elastic part from the
/// strains' derivatives, geometric part from `state.stress`), harmonic `n`.
pub fn harmonic_stiffness(
    mesh: &Mesh,
    state: &AxisymmetricState,
    n: usize,
    out: &mut Band<Complex64>,
) {
    let scheme = &mesh.scheme;
    let nn = n as i64;
    let symbols = mesh.circ.symbols(nn);
    // At harmonic 0 every symbol and phase is real (`circumferential`), and so is
    // every block below: their imaginary halves, products of exact zeros, are not
    // computed.
    let real = nn == 0;
    // Strain rows of every location, and keep the symbols for the geometric part.
    let mut rows: Vec<[Row; 2]> = Vec::with_capacity(scheme.locations.len());
    for (loc, sv) in scheme.locations.iter().zip(&state.strains) {
        let (sym, r) = location_rows(mesh, loc, sv, &symbols);
        let base = r[0].base;
        // Geometric stiffness: L^H (sum_s sigma_s H_s) L, into a local block.
        if let Some(h) = &state.geometric[rows.len()] {
            let nk = sym.len();
            let mut acc = [[Complex64::default(); WINDOW]; WINDOW];
            let mut width = 0;
            for krows in &sym {
                for row in krows {
                    if let Some(last) = row.vals.iter().rposition(|v| *v != Complex64::default()) {
                        width = width.max(last + 1);
                    }
                }
            }
            for a in 0..3 * nk {
                // t = (H L)_a over the window.
                let mut t = [Complex64::default(); WINDOW];
                let mut any = false;
                for b in 0..3 * nk {
                    let hab = h[a * 12 + b];
                    if hab != 0.0 {
                        any = true;
                        let lb = &sym[b / 3][b % 3].vals;
                        for w in 0..width {
                            if real {
                                t[w].re += lb[w].re * hab;
                            } else {
                                t[w] += lb[w] * hab;
                            }
                        }
                    }
                }
                if !any {
                    continue;
                }
                let la = &sym[a / 3][a % 3].vals;
                for p in 0..width {
                    if la[p] == Complex64::default() {
                        continue;
                    }
                    let lp = la[p].conj();
                    for q in 0..width {
                        if real {
                            acc[p][q].re += lp.re * t[q].re;
                        } else {
                            acc[p][q] += lp * t[q];
                        }
                    }
                }
            }
            for p in 0..width {
                for q in 0..width {
                    if acc[p][q] != Complex64::default() {
                        out.add(base + p, base + q, acc[p][q]);
                    }
                }
            }
        }
        rows.push(r);
    }
    // Elastic part: the corners of each node into one local Hermitian block (the
    // upper triangle, split into real and imaginary parts), then into the band.
    for group in scheme.node_corners() {
        let base = group
            .iter()
            .flat_map(|c| c.strains.iter().map(|s| rows[s.location][s.strain].base))
            .min()
            .unwrap_or(0);
        let mut acc_re = [[0.0f64; WINDOW]; WINDOW];
        let mut acc_im = [[0.0f64; WINDOW]; WINDOW];
        let mut width = 0;
        for corner in group {
            let m = corner.strains.len();
            let mut g_re = [[0.0f64; WINDOW]; 6];
            let mut g_im = [[0.0f64; WINDOW]; 6];
            for (k, s) in corner.strains.iter().enumerate() {
                let r = &rows[s.location][s.strain];
                let ph = if s.shift == 0 {
                    Complex64::new(1.0, 0.0)
                } else {
                    mesh.circ.phase(nn * s.shift)
                };
                let off = r.base - base;
                for w in 0..WINDOW - off {
                    let v = r.vals[w] * ph;
                    g_re[k][off + w] = v.re;
                    g_im[k][off + w] = v.im;
                    if v != Complex64::default() {
                        width = width.max(off + w + 1);
                    }
                }
            }
            for a in 0..m {
                // y = w sum_b C_ab g_b, then acc += conj(g_a) y^T on the upper triangle.
                let mut y_re = [0.0f64; WINDOW];
                let mut y_im = [0.0f64; WINDOW];
                for b in 0..m {
                    let c = corner.abd[a * m + b] * corner.weight;
                    if c != 0.0 {
                        for w in 0..width {
                            y_re[w] += g_re[b][w] * c;
                        }
                        if !real {
                            for w in 0..width {
                                y_im[w] += g_im[b][w] * c;
                            }
                        }
                    }
                }
                for p in 0..width {
                    let (xr, xi) = (g_re[a][p], -g_im[a][p]);
                    if xr == 0.0 && xi == 0.0 {
                        continue;
                    }
                    if real {
                        for q in p..width {
                            acc_re[p][q] += xr * y_re[q];
                        }
                        continue;
                    }
                    for q in p..width {
                        acc_re[p][q] += xr * y_re[q] - xi * y_im[q];
                        acc_im[p][q] += xr * y_im[q] + xi * y_re[q];
                    }
                }
            }
        }
        for p in 0..width {
            for q in p..width {
                let v = Complex64::new(acc_re[p][q], acc_im[p][q]);
                if v == Complex64::default() {
                    continue;
                }
                out.add(base + p, base + q, v);
                if q != p {
                    out.add(base + q, base + p, v.conj());
                }
            }
        }
    }
}

/// Circulant blocks of the Hessian at an axisymmetric state: `K[(j, p), (j + d, q)] =
/// blocks[d + 2][p][q]` for `d = -2..=2`, in space (the direct route's matrix).
pub fn circulant_blocks(mesh: &Mesh, state: &AxisymmetricState, n_dof: usize) -> Vec<Band<f64>> {
    let scheme = &mesh.scheme;
    let kb = super::HALF_BANDWIDTH;
    let mut blocks: Vec<Band<f64>> = (0..5).map(|_| Band::zeros(n_dof, kb)).collect();
    // Real strain rows of every location: entries (station offset, unknown, value).
    let rows: Vec<Vec<Vec<(i64, usize, f64)>>> = scheme
        .locations
        .iter()
        .zip(&state.strains)
        .zip(&scheme.real)
        .map(|((_, sv), real)| {
            (0..sv.count)
                .map(|s| {
                    let mut row: Vec<(i64, usize, f64)> = Vec::new();
                    for (k, rk) in real.iter().enumerate() {
                        let g = Vector3::new(
                            sv.grad[s][3 * k],
                            sv.grad[s][3 * k + 1],
                            sv.grad[s][3 * k + 2],
                        );
                        for (node, offset, m) in &rk.blocks {
                            let v = m.transpose() * g;
                            for c in 0..3 {
                                push_entry(&mut row, *offset, super::dof(*node, c), v[c]);
                            }
                        }
                        if let Some((d, vec)) = rk.director {
                            push_entry(&mut row, 0, d, g.dot(&vec));
                        }
                    }
                    row
                })
                .collect()
        })
        .collect();
    let mut add = |o1: i64, p: usize, o2: i64, q: usize, v: f64| {
        let d = o2 - o1;
        debug_assert!(d.abs() <= 2);
        blocks[(d + 2) as usize].add(p, q, v);
    };
    for corner in &scheme.corners {
        let m = corner.strains.len();
        let g: Vec<Vec<(i64, usize, f64)>> = corner
            .strains
            .iter()
            .map(|s| {
                rows[s.location][s.strain]
                    .iter()
                    .map(|&(o, d, v)| (o + s.shift, d, v))
                    .collect()
            })
            .collect();
        for a in 0..m {
            for b in 0..m {
                let c = corner.abd[a * m + b] * corner.weight;
                if c == 0.0 {
                    continue;
                }
                for &(o1, p, x) in &g[a] {
                    for &(o2, q, y) in &g[b] {
                        add(o1, p, o2, q, c * x * y);
                    }
                }
            }
        }
    }
    // Geometric part.
    for ((loc, h), real) in scheme
        .locations
        .iter()
        .zip(&state.geometric)
        .zip(&scheme.real)
    {
        let Some(h) = h else { continue };
        let nk = loc.kinematics.len();
        // Columns of each kinematic component: (offset, unknown, value).
        let mut cols: Vec<Vec<(i64, usize, f64)>> = vec![Vec::new(); 3 * nk];
        for (k, rk) in real.iter().enumerate() {
            for (node, offset, m) in &rk.blocks {
                for r in 0..3 {
                    for c in 0..3 {
                        if m[(r, c)] != 0.0 {
                            cols[3 * k + r].push((*offset, super::dof(*node, c), m[(r, c)]));
                        }
                    }
                }
            }
            if let Some((d, vec)) = rk.director {
                for r in 0..3 {
                    if vec[r] != 0.0 {
                        cols[3 * k + r].push((0, d, vec[r]));
                    }
                }
            }
        }
        for a in 0..3 * nk {
            for b in 0..3 * nk {
                let h = h[a * 12 + b];
                if h == 0.0 {
                    continue;
                }
                for &(o1, p, x) in &cols[a] {
                    for &(o2, q, y) in &cols[b] {
                        add(o1, p, o2, q, h * x * y);
                    }
                }
            }
        }
    }
    blocks
}

fn push_entry(row: &mut Vec<(i64, usize, f64)>, o: i64, d: usize, v: f64) {
    if v == 0.0 {
        return;
    }
    match row.iter_mut().find(|(a, b, _)| *a == o && *b == d) {
        Some((_, _, x)) => *x += v,
        None => row.push((o, d, v)),
    }
}
