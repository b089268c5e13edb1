//! Equilibrium of the deformed configuration: the net force and moment of nodal
//! forces about the origin, with every moment arm on the deformed shell.
//!
//! A linear answer takes its moment arms on the undeformed shell (the rigid
//! motions of `solve::rigid`); a nonlinear one must balance where the shell is, so
//! its check sums `x_k x F_k` over the deformed positions `x_k` of every node of the
//! grid. A bead rotation's generalised force is a couple about the bead's
//! circumferential direction (its conjugate rotation turns the tangent toward the
//! inner normal, a rotation vector `-beta e_xi`).

use crate::shell::{dof, rot_end, Mesh, ROT_START};
use crate::solution::{Equilibrium, Wrench};
use nalgebra::{Matrix3, Vector3};

/// Global Cartesian frame of station `j`: columns `e_r`, `e_xi`, `e_z`.
pub fn station_frame(mesh: &Mesh, j: usize) -> Matrix3<f64> {
    let p = mesh.circ.phase(j as i64);
    Matrix3::new(p.re, -p.im, 0.0, p.im, p.re, 0.0, 0.0, 0.0, 1.0)
}

/// Deformed global position of node `i` at station `j` of the full-grid field `q`.
pub fn position(mesh: &Mesh, q: &[f64], j: usize, i: usize) -> Vector3<f64> {
    let nd = mesh.n_dof();
    let k = j * nd + dof(i, 0);
    let node = &mesh.nodes[i];
    let u = mesh.frames[i] * Vector3::new(q[k], q[k + 1], q[k + 2]);
    station_frame(mesh, j) * (Vector3::new(node.r, 0.0, node.z) + u)
}

/// Deformed global positions of every node of the full-grid field `q`, station
/// by station: node `i` of station `j` at `j n_phi + i`.
fn positions(mesh: &Mesh, q: &[f64]) -> Vec<Vector3<f64>> {
    let (n_xi, n_phi) = (mesh.grid.n_xi, mesh.grid.n_phi);
    (0..n_xi)
        .flat_map(|j| (0..n_phi).map(move |i| position(mesh, q, j, i)))
        .collect()
}

/// Net force and moment about the origin of the nodal forces `f` (full grid,
/// per-station unknowns) acting on the deformed field `q`, restricted to the
/// per-station unknowns for which `mask` holds.
pub fn wrench(mesh: &Mesh, q: &[f64], f: &[f64], mask: &dyn Fn(usize) -> bool) -> Wrench {
    wrench_at(mesh, &positions(mesh, q), f, mask)
}

/// [`wrench`] with the deformed positions `x` of [`positions`] given.
fn wrench_at(mesh: &Mesh, x: &[Vector3<f64>], f: &[f64], mask: &dyn Fn(usize) -> bool) -> Wrench {
    let (n_xi, nd, n_phi) = (mesh.grid.n_xi, mesh.n_dof(), mesh.grid.n_phi);
    // The nodes with an unknown in the mask, and which of their three.
    let nodes: Vec<(usize, [bool; 3])> = (0..n_phi)
        .map(|i| (i, [0, 1, 2].map(|c| mask(dof(i, c)))))
        .filter(|(_, m)| m.iter().any(|b| *b))
        .collect();
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for j in 0..n_xi {
        let e = station_frame(mesh, j);
        for &(i, m) in &nodes {
            let k = j * nd + dof(i, 0);
            let local = Vector3::from_fn(|c, _| if m[c] { f[k + c] } else { 0.0 });
            if local == Vector3::zeros() {
                continue;
            }
            let fg = e * mesh.frames[i] * local;
            force += fg;
            moment += x[j * n_phi + i].cross(&fg);
        }
        for rot in [ROT_START, rot_end(n_phi)] {
            if mask(rot) && f[j * nd + rot] != 0.0 {
                moment -= e * Vector3::new(0.0, f[j * nd + rot], 0.0);
            }
        }
    }
    Wrench {
        force: [force[0], force[1], force[2]],
        moment: [moment[0], moment[1], moment[2]],
    }
}

/// The equilibrium check of a deformed state: applied nodal forces `applied`
/// against the reactions `reactions` (both full grid), with the same relative
/// measure as a linear solve's (`solution::Equilibrium`).
pub fn equilibrium(mesh: &Mesh, q: &[f64], applied: &[f64], reactions: &[f64]) -> Equilibrium {
    let n_phi = mesh.grid.n_phi;
    let start = |p: usize| p == ROT_START || (dof(0, 0)..=dof(0, 2)).contains(&p);
    let end =
        |p: usize| p == rot_end(n_phi) || (dof(n_phi - 1, 0)..=dof(n_phi - 1, 2)).contains(&p);
    let all = |_: usize| true;
    let x = positions(mesh, q);
    let a = wrench_at(mesh, &x, applied, &all);
    let s = wrench_at(mesh, &x, reactions, &start);
    let e = wrench_at(mesh, &x, reactions, &end);
    let net_f: Vec<f64> = (0..3)
        .map(|k| a.force[k] + s.force[k] + e.force[k])
        .collect();
    let net_m: Vec<f64> = (0..3)
        .map(|k| a.moment[k] + s.moment[k] + e.moment[k])
        .collect();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let arm = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
    // Gross load: every nodal force's magnitude, applied and reacted.
    let nd = mesh.n_dof();
    let translational = |p: usize| p != ROT_START && p != rot_end(n_phi);
    let gross: f64 = applied
        .iter()
        .enumerate()
        .filter(|(g, _)| translational(g % nd))
        .map(|(_, x)| x.abs())
        .sum::<f64>()
        + reactions
            .iter()
            .enumerate()
            .filter(|(g, _)| translational(g % nd))
            .map(|(_, x)| x.abs())
            .sum::<f64>();
    let error = if gross > 0.0 {
        norm(&net_f).max(norm(&net_m) / arm) / gross
    } else {
        0.0
    };
    Equilibrium {
        applied: a,
        start_bead: s,
        end_bead: e,
        prestress: Wrench::default(),
        error,
    }
}
