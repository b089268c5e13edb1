//! Follower pressure on the deformed surface: lumped area vectors of the grid cells.
//!
//! Each cell of the grid is split into two triangles along either diagonal, and the
//! pressure force of a triangle, `p A_T` with `A_T = 1/2 (x_b - x_a) x (x_c - x_a)` its
//! outward area vector on the deformed surface, is shared equally by its three
//! vertices; the two splits are averaged so the load has the grid's symmetries:
//!
//! ```text
//!   f_k = p / 6  sum over the four triangles T of the cell that contain k  of  A_T
//! ```
//!
//! At a node whose whole fan of triangles is in the shell, this is exactly
//! `p dV/dx_k`, the derivative of the volume `V` between the surface and a point on the
//! axis (the sum over a closed fan of the origin-dependent part telescopes). So where
//! the beads are held, the pressure has a potential `-p V`, its tangent `-p d2V/dx2` is
//! symmetric, and the net pressure force and moment of any displacement that keeps the
//! beads in place are exactly zero: the total area vector and area moment of an open
//! polyhedral surface depend on its boundary only. At a free edge the same formula is
//! the pressure acting on the surface alone, a follower load without a potential.
//!
//! The stiffness of the load is `-df/dx`, from `dA_T = 1/2 (dx_b - dx_a) x e_ca + 1/2
//! e_ba x (dx_c - dx_a)`.
//!
//! # The volume of one station
//! An axisymmetric state's cells are planar trapezoids, and the wedge they enclose
//! with the axis over one step has the volume `sin(h) / 2 int r^2 dz` over the
//! meridian polygon: a factor `sin(h) / h` below the meridian polygon revolved
//! through the same angle, while the energy's corners weight each station by the
//! arc `h` (`energy`). The forces are therefore scaled by `h / sin(h)` (1.0001 on
//! 2-degree steps): the potential is `-p h/sin(h) V`, still a volume's gradient, and
//! an axisymmetric pressure is then balanced exactly as on the meridian polygon
//! revolved, whatever the circumferential step.

use super::mesh::Mesh;
use super::strain::{local_frame, reference_position};
use crate::circumferential::Stencil;
use crate::solve::band::Band;
use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;

/// Vertices of cell `m` of a station: (meridian node, circumferential offset).
fn vertices(m: usize) -> [(usize, usize); 4] {
    [(m, 0), (m + 1, 0), (m + 1, 1), (m, 1)]
}

/// The four triangles of a cell (vertex indices), both diagonals, each oriented so
/// that its area vector points out of the tire (along `e_xi x t`).
const TRIANGLES: [[usize; 3]; 4] = [[0, 3, 2], [0, 2, 1], [0, 3, 1], [1, 3, 2]];

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// `h / sin(h)`: the pressure's volume scaling (module doc).
pub fn volume_scale(mesh: &Mesh) -> f64 {
    mesh.circ.dxi / crate::circumferential::sin_pi(2, mesh.grid.n_xi as i64)
}

/// Vertex forces of one cell with vertex positions `x` (any common frame), per unit
/// pressure, before the volume scaling.
pub fn cell_forces(x: &[Vector3<f64>; 4]) -> [Vector3<f64>; 4] {
    let mut f = [Vector3::zeros(); 4];
    for t in TRIANGLES {
        let (a, b, c) = (t[0], t[1], t[2]);
        let area = 0.5 * (x[b] - x[a]).cross(&(x[c] - x[a]));
        for v in t {
            f[v] += area / 6.0;
        }
    }
    f
}

/// `df_k / dx_l` of one cell per unit pressure, before the volume scaling: `jac[k][l]`.
pub fn cell_jacobian(x: &[Vector3<f64>; 4]) -> [[Matrix3<f64>; 4]; 4] {
    let mut j = [[Matrix3::zeros(); 4]; 4];
    for t in TRIANGLES {
        let (a, b, c) = (t[0], t[1], t[2]);
        let e_ba = x[b] - x[a];
        let e_ca = x[c] - x[a];
        let db = -0.5 * skew(&e_ca);
        let dc = 0.5 * skew(&e_ba);
        let da = -(db + dc);
        for v in t {
            j[v][a] += da / 6.0;
            j[v][b] += db / 6.0;
            j[v][c] += dc / 6.0;
        }
    }
    j
}

/// Cylindrical positions of the nodes at an axisymmetric state with node
/// displacements `u` (cylindrical components).
fn positions(mesh: &Mesh, u: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    (0..mesh.grid.n_phi)
        .map(|i| reference_position(mesh, i) + u[i])
        .collect()
}

/// A vertex position of cell `m` in the frame of its station (harmonic 0).
fn vertex_position(
    mesh: &Mesh,
    pos: &[Vector3<f64>],
    (node, offset): (usize, usize),
) -> Vector3<f64> {
    let stencil = if offset == 0 {
        Stencil::Identity
    } else {
        Stencil::Next
    };
    mesh.circ.axisymmetric(stencil) * pos[node]
}

/// Per-station nodal pressure forces (per unit pressure) at an axisymmetric state
/// with node displacements `u`: the harmonic-0 amplitude of the load.
pub fn axisymmetric_forces(mesh: &Mesh, u: &[Vector3<f64>], n_dof: usize) -> Vec<f64> {
    let pos = positions(mesh, u);
    let scale = volume_scale(mesh);
    let mut out = vec![0.0; n_dof];
    for m in 0..mesh.grid.n_phi - 1 {
        let verts = vertices(m);
        let x = verts.map(|v| vertex_position(mesh, &pos, v));
        let f = cell_forces(&x).map(|f| f * scale);
        for (k, &(node, offset)) in verts.iter().enumerate() {
            // Back to the vertex's own station frame, then to its unknowns.
            let stencil = if offset == 0 {
                Stencil::Identity
            } else {
                Stencil::Next
            };
            let p = mesh.circ.axisymmetric(stencil);
            let g = local_frame(mesh, node).transpose() * p.transpose() * f[k];
            for c in 0..3 {
                out[super::dof(node, c)] += g[c];
            }
        }
    }
    out
}

/// Adds `-p df/dq` (the load stiffness of pressure `p`) of harmonic `n` at an
/// axisymmetric state with node displacements `u`.
pub fn add_harmonic_stiffness(
    mesh: &Mesh,
    u: &[Vector3<f64>],
    p: f64,
    n: usize,
    out: &mut Band<Complex64>,
) {
    let pos = positions(mesh, u);
    let symbols = mesh.circ.symbols(n as i64);
    let p = p * volume_scale(mesh);
    let frames: Vec<Matrix3<Complex64>> = mesh
        .frames
        .iter()
        .map(|b| b.map(|x| Complex64::new(x, 0.0)))
        .collect();
    for m in 0..mesh.grid.n_phi - 1 {
        let verts = vertices(m);
        let x = verts.map(|v| vertex_position(mesh, &pos, v));
        let jac = cell_jacobian(&x);
        // Symbol of each vertex position per unknown: L_k = P(stencil, n) B_node.
        let sym: [Matrix3<Complex64>; 4] = verts.map(|(node, offset)| {
            let stencil = if offset == 0 {
                Stencil::Identity
            } else {
                Stencil::Next
            };
            symbols.of(stencil) * frames[node]
        });
        for (k, &(nk, _)) in verts.iter().enumerate() {
            let lk = sym[k].adjoint();
            for (l, &(nl, _)) in verts.iter().enumerate() {
                let jkl = jac[k][l].map(|x| Complex64::new(-p * x, 0.0));
                let block = lk * jkl * sym[l];
                for a in 0..3 {
                    for b in 0..3 {
                        out.add(super::dof(nk, a), super::dof(nl, b), block[(a, b)]);
                    }
                }
            }
        }
    }
}

/// `-p df/dq` in space at an axisymmetric state: circulant blocks as in
/// `energy::circulant_blocks` (`blocks[d + 2]` couples station `j` to `j + d`).
pub fn add_circulant_stiffness(mesh: &Mesh, u: &[Vector3<f64>], p: f64, blocks: &mut [Band<f64>]) {
    let pos = positions(mesh, u);
    let h = mesh.circ.dxi;
    let p = p * volume_scale(mesh);
    for m in 0..mesh.grid.n_phi - 1 {
        let verts = vertices(m);
        let x = verts.map(|v| vertex_position(mesh, &pos, v));
        let jac = cell_jacobian(&x);
        let maps: Vec<Matrix3<f64>> = verts
            .iter()
            .map(|&(node, offset)| {
                let (s, c) = (offset as f64 * h).sin_cos();
                Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0) * local_frame(mesh, node)
            })
            .collect();
        for (k, &(nk, ok)) in verts.iter().enumerate() {
            for (l, &(nl, ol)) in verts.iter().enumerate() {
                let block = maps[k].transpose() * (jac[k][l] * -p) * maps[l];
                let d = ol as i64 - ok as i64;
                for a in 0..3 {
                    for b in 0..3 {
                        blocks[(d + 2) as usize].add(
                            super::dof(nk, a),
                            super::dof(nl, b),
                            block[(a, b)],
                        );
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vertex forces' Jacobian against central differences.
    #[test]
    fn cell_jacobian_matches_central_differences() {
        let x = [
            Vector3::new(1.0, 0.1, 0.0),
            Vector3::new(1.2, 0.0, 0.9),
            Vector3::new(1.1, 0.8, 1.0),
            Vector3::new(0.9, 0.7, -0.1),
        ];
        let j = cell_jacobian(&x);
        let h = 1e-6;
        for l in 0..4 {
            for c in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[l][c] += h;
                xm[l][c] -= h;
                let (fp, fm) = (cell_forces(&xp), cell_forces(&xm));
                for k in 0..4 {
                    let d = (fp[k] - fm[k]) / (2.0 * h);
                    for r in 0..3 {
                        assert!((d[r] - j[k][l][(r, c)]).abs() < 1e-9);
                    }
                }
            }
        }
    }

    /// The four vertex forces add up to p times the mean of the two diagonal splits'
    /// area vectors, which for a planar quadrilateral is its area vector.
    #[test]
    fn cell_forces_add_up_to_the_area_vector() {
        let x = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 2.0),
            Vector3::new(0.0, 3.0, 2.0),
            Vector3::new(0.0, 3.0, 0.0),
        ];
        let total: Vector3<f64> = cell_forces(&x).iter().sum();
        // s along z, xi along y: e_xi x t = y x z = +x.
        assert!(
            (total - Vector3::new(6.0, 0.0, 0.0)).norm() < 1e-14,
            "{total}"
        );
    }
}
