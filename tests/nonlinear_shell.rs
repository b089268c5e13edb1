#![allow(clippy::needless_range_loop)]
//! The nonlinear shell (docs/discretisation.md): the discrete energy on
//! the whole grid, its residual and tangent, checked against their definitions, against
//! the harmonic route, and against the invariance every shell theory must have.

mod common;

use carcass_core::grid::Grid;
use carcass_core::shell::energy::AxisymmetricState;
use carcass_core::shell::field::{self, StationMatrix};
use carcass_core::shell::stiffness::Operator;
use carcass_core::shell::{dof, Mesh};
use carcass_core::tire::Tire;
use common::*;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// A torus-like section with the Brewer laminate (B16, B26 coupling) and the given
/// bead supports.
fn section(start: &str, end: &str) -> Tire {
    tire(&format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[9,-3.5],"segments":[{{"line":{{"to":[11,-3.5]}}}},
        {{"arc":{{"to":[11,3.5],"center":[11.0,0.0],"direction":"ccw"}}}}]}}}},
        "laminate":[{{"from":0,"to":1,"abd":{BREWER_ABD}}}],"supports":{{"start":{start},"end":{end}}}}}"#
    ))
}

/// A smooth, non-axisymmetric displacement field of size `amp` (per-station unknowns).
fn wavy(mesh: &Mesh, amp: f64) -> Vec<f64> {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let mut q = vec![0.0; n_xi * nd];
    for j in 0..n_xi {
        let xi = mesh.circ.xi(j);
        for i in 0..mesh.grid.n_phi {
            let s = mesh.nodes[i].s / mesh.length;
            for c in 0..3 {
                q[j * nd + dof(i, c)] = amp
                    * ((1.3 + c as f64) * xi + 2.1 * s + c as f64).sin()
                    * (1.0 + 0.5 * (3.0 * s).cos());
            }
        }
    }
    q
}

fn dense(t: &StationMatrix) -> Vec<Vec<f64>> {
    let n = t.n_xi * t.n_dof;
    let mut k = vec![vec![0.0; n]; n];
    for (r, c, v) in t.triplets() {
        k[r][c] += v;
    }
    k
}

/// The residual is the gradient of the energy, and the tangent the Jacobian of the
/// residual: both against central differences (step 1e-6 of a 0.05 in state, the
/// finite strains of a deformed shell with the Brewer coupling terms), on a 7 x 6
/// grid, with free beads and with a clamped and a hinged bead (whose nodes take
/// their `K_11` from the rim's director, and whose free-rotation corners use the
/// condensed `ABD`). Tolerance 1e-6 relative to the largest entry.
#[test]
fn residual_and_tangent_are_the_energys_derivatives() {
    for (start, end) in [("\"free\"", "\"free\""), ("\"clamped\"", "\"hinged\"")] {
        let tire = section(start, end);
        let mesh = Mesh::new(&tire, Grid::new(7, 6, "g").unwrap()).unwrap();
        let q = wavy(&mesh, 0.05);
        let ev = field::evaluate(&mesh, &q, true);
        let k = dense(ev.tangent.as_ref().unwrap());
        let h = 1e-6;
        let scale_f = max_abs(ev.internal.iter().copied());
        let scale_k = max_abs(k.iter().flatten().copied());
        let free: Vec<usize> = (0..q.len())
            .filter(|g| {
                let p = g % mesh.n_dof();
                p != 0 && p != mesh.n_dof() - 1
            })
            .collect();
        for &g in free.iter().step_by(3) {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[g] += h;
            qm[g] -= h;
            let (ep, em) = (
                field::evaluate(&mesh, &qp, false),
                field::evaluate(&mesh, &qm, false),
            );
            let de = (ep.energy - em.energy) / (2.0 * h);
            assert!(
                (de - ev.internal[g]).abs() < 1e-6 * scale_f,
                "beads {start}, {end}: dW/dq[{g}] = {de}, internal {}",
                ev.internal[g]
            );
            for &r in &free {
                let dk = (ep.internal[r] - em.internal[r]) / (2.0 * h);
                assert!(
                    (dk - k[r][g]).abs() < 1e-6 * scale_k,
                    "beads {start}, {end}: K[{r}][{g}] = {}, central difference {dk}",
                    k[r][g]
                );
            }
        }
    }
}

/// Objectivity (docs/discretisation.md, rigid motions): every discrete strain of a
/// deformed state (`E_11`, `E_22`, `gamma`, `K_11`, `K_22`, `K_12` at every location of
/// every station), and so the strain energy, is unchanged by finite rigid rotations
/// of 30 and 90 degrees about three axes (and a translation), to round-off: each is a
/// function of differences of positions through dot and cross products. Tolerance
/// 1e-10 of the largest strain of the same kind (round-off of positions of order 10
/// over spacings of order 1 is 1e-15, against strains of 1e-2), and 1e-10 of the
/// energy. Free beads (a rim would rotate with the body); the state strains the shell
/// by about 1%.
#[test]
fn finite_rigid_rotations_strain_nothing() {
    let tire = section("\"free\"", "\"free\"");
    let mesh = Mesh::new(&tire, Grid::new(9, 8, "g").unwrap()).unwrap();
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let q = wavy(&mesh, 0.05);
    let w0 = field::evaluate(&mesh, &q, false).energy;
    assert!(w0 > 1.0, "the state is strained: energy {w0}");
    let e0 = field::strains(&mesh, &q);
    let n_loc = mesh.scheme.locations.len();
    // The largest value of each (location kind, strain) over the grid.
    let kind = |idx: usize, s: usize| (mesh.scheme.locations[idx % n_loc].kind, s);
    let mut largest: Vec<((carcass_core::shell::strain::Kind, usize), f64)> = Vec::new();
    for (idx, sv) in e0.iter().enumerate() {
        for s in 0..sv.count {
            let key = kind(idx, s);
            match largest.iter_mut().find(|(k, _)| *k == key) {
                Some((_, m)) => *m = m.max(sv.values[s].abs()),
                None => largest.push((key, sv.values[s].abs())),
            }
        }
    }
    // E_11, E_22, gamma and K_12, K_11 and K_22 at the nodes, K_22 at the free beads.
    assert_eq!(largest.len(), 7, "every strain kind present: {largest:?}");
    assert!(
        largest.iter().all(|(_, m)| *m > 1e-4),
        "the state strains every kind: {largest:?}"
    );
    // Global Cartesian position of every node, and back to unknowns.
    let position = |q: &[f64], j: usize, i: usize| -> Vector3<f64> {
        let b = &mesh.frames[i];
        let k = j * nd + dof(i, 0);
        let u = b * Vector3::new(q[k], q[k + 1], q[k + 2]);
        let node = &mesh.nodes[i];
        let xi = mesh.circ.xi(j);
        let e = Matrix3::new(
            xi.cos(),
            -xi.sin(),
            0.0,
            xi.sin(),
            xi.cos(),
            0.0,
            0.0,
            0.0,
            1.0,
        );
        e * (Vector3::new(node.r, 0.0, node.z) + u)
    };
    for axis in [Vector3::z(), Vector3::x(), Vector3::new(1.0, -2.0, 0.5)] {
        for deg in [30.0f64, 90.0] {
            let rot = Rotation3::from_axis_angle(&Unit::new_normalize(axis), deg.to_radians());
            let shift = Vector3::new(0.3, -1.2, 2.0);
            let mut qr = vec![0.0; q.len()];
            for j in 0..n_xi {
                let xi = mesh.circ.xi(j);
                let e = Matrix3::new(
                    xi.cos(),
                    -xi.sin(),
                    0.0,
                    xi.sin(),
                    xi.cos(),
                    0.0,
                    0.0,
                    0.0,
                    1.0,
                );
                for i in 0..mesh.grid.n_phi {
                    let x = rot * position(&q, j, i) + shift;
                    let node = &mesh.nodes[i];
                    let u_cyl = e.transpose() * x - Vector3::new(node.r, 0.0, node.z);
                    let local = mesh.frames[i].transpose() * u_cyl;
                    let k = j * nd + dof(i, 0);
                    qr[k..k + 3].copy_from_slice(local.as_slice());
                }
            }
            let w = field::evaluate(&mesh, &qr, false).energy;
            assert!(
                (w - w0).abs() < 1e-10 * w0,
                "{deg} degrees about {axis:?}: energy {w} against {w0}"
            );
            for (idx, (a, b)) in e0.iter().zip(field::strains(&mesh, &qr)).enumerate() {
                for s in 0..a.count {
                    let key = kind(idx, s);
                    let m = largest.iter().find(|(k, _)| *k == key).unwrap().1;
                    assert!(
                        (a.values[s] - b.values[s]).abs() < 1e-10 * m,
                        "{deg} degrees about {axis:?}: strain {s} of {key:?} at {idx}: {} against {}",
                        b.values[s],
                        a.values[s]
                    );
                }
            }
        }
    }
}

/// One energy, two routes: at an axisymmetric state (a finite inflation-like
/// displacement), the full-grid tangent is the harmonic route's `K_n` (its circulant
/// blocks summed with the phases) and the full-grid internal force is the harmonic-0
/// gradient at every station. 9 x 10 grid, clamped and hinged beads; tolerance 1e-9.
#[test]
fn the_full_grid_tangent_is_the_harmonic_tangent_at_an_axisymmetric_state() {
    let tire = section("\"clamped\"", "\"hinged\"");
    let mesh = Mesh::new(&tire, Grid::new(9, 10, "g").unwrap()).unwrap();
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let mut q0 = vec![0.0; nd];
    for i in 1..mesh.grid.n_phi - 1 {
        let s = mesh.nodes[i].s / mesh.length;
        q0[dof(i, 0)] = 0.05 * (3.0 * s).sin();
        q0[dof(i, 1)] = 0.02 * s;
        q0[dof(i, 2)] = 0.3 * (std::f64::consts::PI * s).sin();
    }
    let q: Vec<f64> = (0..n_xi).flat_map(|_| q0.clone()).collect();
    let ev = field::evaluate(&mesh, &q, true);
    let state = AxisymmetricState::new(&mesh, &q0);
    let g0 = state.gradient(&mesh, nd);
    let scale = max_abs(g0.iter().copied());
    for j in 0..n_xi {
        for p in 0..nd {
            assert!(
                (ev.internal[j * nd + p] - g0[p]).abs() < 1e-9 * scale,
                "station {j}, unknown {p}: {} against {}",
                ev.internal[j * nd + p],
                g0[p]
            );
        }
    }
    let op = Operator::tangent(&mesh, &q0, 0.0);
    let t = ev.tangent.unwrap();
    for n in 0..=n_xi / 2 {
        let kn = op.harmonic(&mesh, n);
        let scale = kn.max_abs();
        for p in 0..nd {
            let (lo, hi) = kn.row_range(p);
            for c in lo..=hi {
                let mut sum = carcass_core::Complex64::default();
                for (k, block) in t.blocks[0].iter().enumerate() {
                    let d = k as i64 - 2;
                    sum += mesh.circ.phase(n as i64 * d) * block.get(p, c);
                }
                assert!(
                    (sum - kn.get(p, c)).norm() < 1e-9 * scale,
                    "harmonic {n} ({p}, {c}): space {sum}, harmonic {}",
                    kn.get(p, c)
                );
            }
        }
    }
}

/// The pressure's tangent is the Jacobian of its forces (central differences), and
/// where both beads are held it is symmetric on the unknowns that are solved for
/// (the volume's Hessian).
#[test]
fn the_pressure_tangent_is_symmetric_where_the_beads_are_held() {
    let tire = section("\"hinged\"", "\"hinged\"");
    let mesh = Mesh::new(&tire, Grid::new(7, 6, "g").unwrap()).unwrap();
    let nd = mesh.n_dof();
    let q = wavy(&mesh, 0.05);
    let (f, t) = field::pressure(&mesh, &q, true);
    let k = dense(&t.unwrap());
    let held = |g: usize| {
        let p = g % nd;
        p <= dof(0, 2) || p >= dof(mesh.grid.n_phi - 1, 0)
    };
    let h = 1e-6;
    let scale = max_abs(k.iter().flatten().copied());
    for g in (0..q.len()).step_by(5) {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[g] += h;
        qm[g] -= h;
        let (fp, _) = field::pressure(&mesh, &qp, false);
        let (fm, _) = field::pressure(&mesh, &qm, false);
        for r in 0..q.len() {
            let d = -(fp[r] - fm[r]) / (2.0 * h);
            assert!((d - k[r][g]).abs() < 1e-7 * scale, "K[{r}][{g}]");
        }
    }
    let mut asym: f64 = 0.0;
    for r in (0..q.len()).filter(|g| !held(*g)) {
        for c in (0..q.len()).filter(|g| !held(*g)) {
            asym = asym.max((k[r][c] - k[c][r]).abs());
        }
    }
    assert!(asym < 1e-12 * scale, "asymmetry {asym:e} of {scale:e}");
    assert!(max_abs(f) > 0.0);
}

/// The pressure's load stiffness added in place into a tangent
/// (`field::pressure_into`, what a Newton step of the road takes) is the unit
/// pressure's times the pressure: added into the shell's own tangent at a wavy
/// state it leaves that tangent plus `p` times the unit one, to round-off, and its
/// forces are the unit pressure's.
#[test]
fn the_pressure_stiffness_added_in_place_is_the_unit_ones_scaled() {
    let tire = section("\"hinged\"", "\"clamped\"");
    let mesh = Mesh::new(&tire, Grid::new(7, 6, "g").unwrap()).unwrap();
    let q = wavy(&mesh, 0.05);
    let p = 95.0;
    let (unit_f, unit_k) = field::pressure(&mesh, &q, true);
    let unit = dense(&unit_k.unwrap());
    let mut t = field::evaluate(&mesh, &q, true).tangent.unwrap();
    let shell = dense(&t);
    let f = field::pressure_into(&mesh, &q, p, Some(&mut t));
    assert_eq!(f, unit_f);
    let sum = dense(&t);
    let scale = max_abs(shell.iter().chain(&unit).flatten().copied());
    // The load stiffness stands well above the tolerance below, so a dropped or
    // unscaled one shows.
    let load = p * max_abs(unit.iter().flatten().copied());
    assert!(load > 1e-6 * scale, "load stiffness {load:e} of {scale:e}");
    for (r, row) in sum.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let want = shell[r][c] + p * unit[r][c];
            assert!(
                (v - want).abs() < 1e-12 * scale,
                "K[{r}][{c}]: {v} against {want}"
            );
        }
    }
}

/// Exact nonlinear inflation of a sphere (docs/references.md: uniform
/// stretch with the membrane stiffness on the Green-Lagrange strain,
/// `C (1 + nu) (lambda^2 - 1) = p R lambda`): a spherical zone R = 10 from 30 to 150
/// degrees, E = 1e7, nu = 0.3, t = 0.1, edges held along the meridian and free to
/// move along the normal (so they carry exactly the membrane force), inflated to
/// stretches of 10, 20 and 30%. Grid 81 x 8. The radial displacement within 0.5% of
/// `(lambda - 1) R` at every node; Newton converges (relative residual 1e-10) and the
/// deformed configuration is in equilibrium to 1e-9.
#[test]
fn sphere_inflation_nonlinear_exact_stretch() {
    use carcass_core::analytical::{sphere_inflation_pressure, sphere_inflation_stretch};
    use carcass_core::nonlinear::{inflation::inflate, Newton};
    use carcass_core::progress::Silent;
    let (r, e, nu, t) = (10.0f64, 1e7, 0.3, 0.1);
    let tire = sphere_zone(r, e, nu, t);
    let c = e * t / (1.0 - nu * nu);
    for lambda in [1.1, 1.2, 1.3] {
        let p = sphere_inflation_pressure(lambda, r, c, nu);
        assert!((sphere_inflation_stretch(p, r, c, nu) - lambda).abs() < 1e-12);
        let inf = inflate(
            &tire,
            Grid::new(81, 8, "g").unwrap(),
            p,
            &Newton::DEFAULT,
            &mut Silent,
        )
        .unwrap();
        let sol = &inf.solution;
        assert!(sol.residual < 1e-10, "residual {:e}", sol.residual);
        assert!(
            sol.equilibrium.error < 1e-9,
            "equilibrium {:e}",
            sol.equilibrium.error
        );
        let exact = (lambda - 1.0) * r;
        let err = max_abs(sol.profile("w", 0.0).iter().map(|w| w / exact - 1.0));
        assert!(
            err < 5e-3,
            "stretch {lambda}: radial displacement error {err:e}"
        );
        eprintln!(
            "stretch {lambda}: error {err:e}, {} iterations",
            inf.history.len()
        );
    }
}

/// The energy, residual and tangent of a state by their definitions
/// (docs/discretisation.md), dense over the whole grid: every location's kinematic
/// vectors as rows over all unknowns, `L`, straight from its stencil terms, the
/// strains' rows `dE_s/dq = grad_s^T L`, and then
/// `W = sum_corners w/2 e^T ABD e`, `f = sum_corners w (ABD e)^T dE/dq` and
/// `K = sum_corners w dE/dq^T ABD dE/dq + sum_locations L^T (sum_s sigma_s H_s) L`.
fn dense_reference(mesh: &Mesh, q: &[f64]) -> (f64, Vec<f64>, Vec<Vec<f64>>) {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n = n_xi * nd;
    let scheme = &mesh.scheme;
    let n_loc = scheme.locations.len();
    let station = |j: usize, o: i64| (j as i64 + o).rem_euclid(n_xi as i64) as usize;
    let strains = field::strains(mesh, q);
    // L of location l at station j: 3 nk rows over all n unknowns.
    let kinematic_rows = |j: usize, l: usize| -> Vec<Vec<f64>> {
        let loc = &scheme.locations[l];
        let mut rows = vec![vec![0.0; n]; 3 * loc.kinematics.len()];
        for (k, kin) in loc.kinematics.iter().enumerate() {
            for t in &kin.terms {
                for (o, c) in mesh.circ.stencil_coefficients(t.stencil) {
                    let (s, co) = (o as f64 * mesh.circ.dxi).sin_cos();
                    let turn = Matrix3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0);
                    let m = turn * mesh.frames[t.node] * (t.coeff * c);
                    for r in 0..3 {
                        for d in 0..3 {
                            rows[3 * k + r][station(j, o) * nd + dof(t.node, d)] += m[(r, d)];
                        }
                    }
                }
            }
            if let Some(d) = &kin.director {
                for r in 0..3 {
                    rows[3 * k + r][j * nd + d.dof] -= d.coeff * d.normal[r];
                }
            }
        }
        rows
    };
    let mut l_rows = Vec::with_capacity(n_xi * n_loc);
    let mut e_rows = Vec::with_capacity(n_xi * n_loc);
    for j in 0..n_xi {
        for l in 0..n_loc {
            let lr = kinematic_rows(j, l);
            let sv = &strains[j * n_loc + l];
            let er: Vec<Vec<f64>> = (0..sv.count)
                .map(|s| {
                    (0..n)
                        .map(|g| (0..lr.len()).map(|r| sv.grad[s][r] * lr[r][g]).sum())
                        .collect()
                })
                .collect();
            l_rows.push(lr);
            e_rows.push(er);
        }
    }
    let mut energy = 0.0;
    let mut f = vec![0.0; n];
    let mut k = vec![vec![0.0; n]; n];
    let mut sigma = vec![[0.0; 2]; n_xi * n_loc];
    for j in 0..n_xi {
        for corner in &scheme.corners {
            let m = corner.strains.len();
            let at: Vec<(usize, usize)> = corner
                .strains
                .iter()
                .map(|s| (station(j, s.shift) * n_loc + s.location, s.strain))
                .collect();
            let e: Vec<f64> = at.iter().map(|&(i, s)| strains[i].values[s]).collect();
            for a in 0..m {
                let ce: f64 = (0..m).map(|b| corner.abd[a * m + b] * e[b]).sum();
                energy += 0.5 * corner.weight * e[a] * ce;
                sigma[at[a].0][at[a].1] += corner.weight * ce;
                for b in 0..m {
                    let c = corner.weight * corner.abd[a * m + b];
                    let (ra, rb) = (&e_rows[at[a].0][at[a].1], &e_rows[at[b].0][at[b].1]);
                    for (p, &x) in ra.iter().enumerate().filter(|(_, x)| **x != 0.0) {
                        for (kk, &y) in k[p].iter_mut().zip(rb) {
                            *kk += c * x * y;
                        }
                    }
                }
            }
        }
    }
    for (idx, sig) in sigma.iter().enumerate() {
        let sv = &strains[idx];
        let lr = &l_rows[idx];
        for s in 0..sv.count {
            for (fg, x) in f.iter_mut().zip(&e_rows[idx][s]) {
                *fg += sig[s] * x;
            }
            for a in 0..lr.len() {
                for b in 0..lr.len() {
                    let h = sig[s] * sv.hess[s][a * 12 + b];
                    if h == 0.0 {
                        continue;
                    }
                    for (p, &x) in lr[a].iter().enumerate().filter(|(_, x)| **x != 0.0) {
                        for (kk, &y) in k[p].iter_mut().zip(&lr[b]) {
                            *kk += h * x * y;
                        }
                    }
                }
            }
        }
    }
    (energy, f, k)
}

/// The evaluation as the grid runs it (each node's corners over the unknowns they
/// touch, stations split between threads) is the energy, residual and tangent by
/// their definitions (`dense_reference`): to 1e-12 of the largest entry (round-off of
/// sums in another order), for the stations in one, two and three parts, on a
/// non-axisymmetric state (a smooth field of 0.05 in and a deterministic
/// pseudo-random one of 0.01 in on every unknown of every station) of a 7 x 6
/// grid, with free beads and with a clamped and a hinged bead.
#[test]
fn the_evaluation_is_the_dense_definition() {
    for (start, end) in [("\"free\"", "\"free\""), ("\"clamped\"", "\"hinged\"")] {
        let tire = section(start, end);
        let mesh = Mesh::new(&tire, Grid::new(7, 6, "g").unwrap()).unwrap();
        let mut q = wavy(&mesh, 0.05);
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        for x in q.iter_mut() {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            *x += 0.01 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
        let (w, f, k) = dense_reference(&mesh, &q);
        let (scale_f, scale_k) = (
            max_abs(f.iter().copied()),
            max_abs(k.iter().flatten().copied()),
        );
        assert!(w > 1.0 && scale_f > 0.0 && scale_k > 0.0);
        for parts in 1..=3 {
            let ev = field::evaluate_split(&mesh, &q, true, parts);
            assert!(
                (ev.energy - w).abs() < 1e-12 * w,
                "beads {start}, {end}, {parts} parts: energy {} against {w}",
                ev.energy
            );
            for (g, (a, b)) in ev.internal.iter().zip(&f).enumerate() {
                assert!(
                    (a - b).abs() < 1e-12 * scale_f,
                    "beads {start}, {end}, {parts} parts: f[{g}] = {a} against {b}"
                );
            }
            let kd = dense(ev.tangent.as_ref().unwrap());
            for (r, (ka, kb)) in kd.iter().zip(&k).enumerate() {
                for (c, (a, b)) in ka.iter().zip(kb).enumerate() {
                    assert!(
                        (a - b).abs() < 1e-12 * scale_k,
                        "beads {start}, {end}, {parts} parts: K[{r}][{c}] = {a} against {b}"
                    );
                }
            }
            let residual_only = field::evaluate_split(&mesh, &q, false, parts);
            assert!(residual_only.tangent.is_none());
            assert_eq!(residual_only.internal, ev.internal);
        }
    }
}

/// The shell's tangent is a Hessian (of the strain energy), so symmetric (Schwarz):
/// a row of it is the column of the same unknown. The road's steps take their
/// prescribed part's product and their reactions from a node's rows alone
/// (`StationMatrix::add_row`, `StationMatrix::row_dot`); both are the full product
/// `StationMatrix::mul_vec` to round-off, on a wavy state of a 9 x 10 grid.
#[test]
fn a_row_of_the_tangent_is_its_column_and_its_product() {
    let tire = section("\"clamped\"", "\"hinged\"");
    let mesh = Mesh::new(&tire, Grid::new(9, 10, "g").unwrap()).unwrap();
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let q = wavy(&mesh, 0.05);
    let k = field::evaluate(&mesh, &q, true).tangent.unwrap();
    let x = wavy(&mesh, 1.0);
    let kx = k.mul_vec(&x);
    let scale = max_abs(kx.iter().copied());
    for j in 0..n_xi {
        for p in 0..nd {
            let row = k.row_dot(j, p, &x);
            assert!(
                (row - kx[j * nd + p]).abs() < 1e-12 * scale,
                "station {j}, unknown {p}: row {row} against product {}",
                kx[j * nd + p]
            );
        }
    }
    // Some unknowns (a held bead's) have no stiffness at all: their row and
    // column are both empty.
    let mut coupled = 0;
    for g in (0..n_xi * nd).step_by(7) {
        let mut e = vec![0.0; n_xi * nd];
        e[g] = 2.5;
        let column = k.mul_vec(&e);
        let mut from_row = vec![0.0; n_xi * nd];
        k.add_row(g / nd, g % nd, 2.5, &mut from_row);
        let scale = max_abs(column.iter().copied());
        coupled += usize::from(scale > 0.0);
        for (r, (a, b)) in column.iter().zip(&from_row).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "unknown {g}, row {r}: column {a} against row {b}"
            );
        }
    }
    assert!(
        coupled > 30,
        "{coupled} of the unknowns tried have a column"
    );
}
