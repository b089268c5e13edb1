//! Verification ladder (docs/references.md): every physical claim against a
//! closed-form solution or a published reference, named in each test.

mod common;

use carcass_core::analytical::{sphere_membrane_n, sphere_membrane_w, ClampedCylinder};
use carcass_core::geometry::meridian::{Meridian, SegmentInput, Turn};
use carcass_core::grid::{Grid, Route};
use carcass_core::loads::load_vector;
use carcass_core::progress::Silent;
use carcass_core::shell::{Mesh, Operator};
use carcass_core::solution::Solution;
use carcass_core::solve::{rigid, System, ROUND_OFF};
use carcass_core::spectrum::Spectrum;
use carcass_core::tire::{EdgeLoad, End, PatchLoad, PointLoad, Spin};
use carcass_core::{Complex64, CoreError};
use common::*;

/// Gauss-Codazzi (paper eqs. 2-3, with A = 1, B = r; docs/model.md, "The shell"):
/// `d(r kappa2)/ds = kappa1 dr/ds` and `d^2 r/ds^2 = -r kappa1 kappa2`, checked by
/// central differences of the evaluated geometry on a line-arc-arc-line chain and on
/// a spline. Tolerance 1e-6 (difference step 1e-4, O(h^2) truncation).
#[test]
fn gauss_codazzi_on_every_meridian_kind() {
    // A cone, two arcs of different radii and a plate, joined tangentially.
    let chain = Meridian::chain(
        [7.0, -4.0],
        &[
            SegmentInput::Line {
                to: [9.0, -3.0 - 0.0],
            },
            SegmentInput::Arc {
                to: [12.0, 0.0],
                center: [9.0, 0.0],
                turn: Some(Turn::CounterClockwise),
            },
            SegmentInput::Arc {
                to: [10.0, 2.0],
                center: [10.0, 0.0],
                turn: None,
            },
            SegmentInput::Line { to: [8.0, 2.0] },
        ],
        "m",
    );
    // The cone meets the first arc at an angle, which must be refused as a kink...
    assert!(
        matches!(chain, Err(CoreError::InvalidSpec { ref field, .. }) if field == "m.segments[1]")
    );
    // ...and the same chain with a tangent first segment is accepted.
    let chain = Meridian::chain(
        [7.0, -3.0],
        &[
            SegmentInput::Line { to: [9.0, -3.0] },
            SegmentInput::Arc {
                to: [12.0, 0.0],
                center: [9.0, 0.0],
                turn: Some(Turn::CounterClockwise),
            },
            SegmentInput::Arc {
                to: [10.0, 2.0],
                center: [10.0, 0.0],
                turn: None,
            },
            SegmentInput::Line { to: [8.0, 2.0] },
        ],
        "m",
    )
    .unwrap();
    let cone = Meridian::chain([6.0, -2.0], &[SegmentInput::Line { to: [9.0, 2.0] }], "m").unwrap();
    let pts: Vec<[f64; 2]> = (0..=12)
        .map(|k| {
            let a = -1.9 + 3.8 * k as f64 / 12.0;
            [11.0 + 3.0 * a.cos(), 3.5 * a.sin()]
        })
        .collect();
    let spline = Meridian::spline(&pts, "m").unwrap();
    for m in [&chain, &spline, &cone] {
        let h = 1e-4;
        let n = 200;
        for k in 1..n {
            let s = m.length() * k as f64 / n as f64;
            let (p, a, b) = (m.at(s), m.at(s - h), m.at(s + h));
            // Skip points within h of a segment joint, where kappa1 jumps.
            if (b.kappa1 - a.kappa1).abs() > 1e-9 {
                continue;
            }
            let codazzi = (b.r * b.kappa2() - a.r * a.kappa2()) / (2.0 * h)
                - p.kappa1 * (b.r - a.r) / (2.0 * h);
            let gauss = (b.r - 2.0 * p.r + a.r) / (h * h) + p.r * p.kappa1 * p.kappa2();
            assert!(
                codazzi.abs() < 1e-6,
                "Codazzi residual {codazzi:e} at s = {s}"
            );
            assert!(gauss.abs() < 1e-4, "Gauss residual {gauss:e} at s = {s}");
            // The tangent is the derivative of the position.
            let dr = (b.r - a.r) / (2.0 * h);
            assert!((dr - p.theta.cos()).abs() < 1e-6);
        }
    }
}

/// The six rigid motions (harmonics 0 and 1) are exactly strain-free on the grid:
/// `|K_n rho| <= 1e-12 |K_n| |rho|` for the axial shift, the spin about the axis, the
/// lateral shift and the tilt, on the anisotropic Brewer laminate and a spline
/// meridian. This is what makes bead reactions balance the load to round-off.
#[test]
fn rigid_motions_are_strain_free_on_the_grid() {
    let tire_json = format!(
        r#"{{"units":"inch-pound","meridian":{{"spline":{{"points":[[9,-3.5],[11,-4.2],[13.5,-3.2],[14.8,0],[13.5,3.2],[11,4.2],[9,3.5]]}}}},
        "laminate":[{{"from":0,"to":1,"abd":{BREWER_ABD}}}],"supports":{{"start":"free","end":"free"}}}}"#
    );
    let tire = tire(&tire_json);
    let mesh = Mesh::new(&tire, Grid::new(31, 12, "g").unwrap()).unwrap();
    let op = Operator::new(&mesh);
    for n in 0..2 {
        let k = op.harmonic(&mesh, n);
        for (v, name, _) in rigid::basis(&mesh, n) {
            let kv = max_abs(k.mul_vec(&v).iter().map(|x| x.norm()));
            let bound = 1e-12 * k.max_abs() * max_abs(v.iter().map(|x| x.norm()));
            assert!(
                kv <= bound,
                "harmonic {n}, {name}: |K rho| = {kv:e} > {bound:e}"
            );
        }
    }
}

/// Thin isotropic sphere under internal pressure, membrane state
/// (Timoshenko & Woinowsky-Krieger, "Theory of Plates and Shells", sec. 105):
/// `w = p R^2 (1 - nu) / (2 E t)`, `N = p R / 2`. Geometry: spherical zone R = 10 from
/// 30 to 150 degrees colatitude, E = 1e7, nu = 0.3, t = 0.1, p = 100; supports u, v
/// fixed and w, rotation free at both edges (they carry exactly the membrane force).
/// Grid 161 x 8. Tolerance: w within 0.5% at every node (the free-w edge node is the
/// worst, second order), N_phi within 1e-4 at the equator.
#[test]
fn sphere_under_internal_pressure_timoshenko_sec_105() {
    let (r, e, nu, t, p) = (10.0f64, 1e7, 0.3, 0.1, 100.0);
    let a = 30f64.to_radians();
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[{r0},{z0}],"segments":[{{"arc":{{"center":[0,0],"to":[{r0},{z1}],"direction":"ccw"}}}}]}}}},
        "laminate":{lam},"supports":{{"start":{{"u":"fixed","v":"fixed","w":"free","rotation":"free"}},"end":{{"u":"fixed","v":"fixed","w":"free","rotation":"free"}}}},
        "loads":{{"pressure":{p}}}}}"#,
        r0 = r * a.sin(),
        z0 = -r * a.cos(),
        z1 = r * a.cos(),
        lam = isotropic(e, nu, t)
    );
    let tire = tire(&json);
    let exact_w = sphere_membrane_w(p, r, e, nu, t);
    let mut errors = Vec::new();
    for n in [81, 161] {
        let (_, sol) = solve(&tire, n, 8, Route::Fourier);
        let err = max_abs(sol.profile("w", 0.0).iter().map(|w| w - exact_w)) / exact_w;
        errors.push(err);
        if n == 161 {
            assert!(err < 5e-3, "w error {err:e}");
            let n_phi = sol.profile("n_phi", 0.0)[n / 2];
            let n_xi = sol.profile("n_xi", 0.0)[n / 2];
            let exact_n = sphere_membrane_n(p, r);
            assert!(
                (n_phi / exact_n - 1.0).abs() < 1e-4 && (n_xi / exact_n - 1.0).abs() < 1e-4,
                "N = {n_phi}, {n_xi} vs {exact_n}"
            );
        }
    }
    assert!(
        errors[0] / errors[1] > 3.5,
        "second-order convergence: errors {errors:?}"
    );
}

fn cylinder() -> (ClampedCylinder, carcass_core::tire::Tire) {
    cylinder_with_grid("")
}

/// The clamped cylinder with `grid` (JSON of the spec's `grid` member, or nothing).
fn cylinder_with_grid(grid: &str) -> (ClampedCylinder, carcass_core::tire::Tire) {
    let c = ClampedCylinder {
        p: 100.0,
        radius: 10.0,
        e: 1e7,
        nu: 0.3,
        t: 0.1,
        length: 12.5,
    };
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[10,0],"segments":[{{"line":{{"to":[10,{l}]}}}}]}}}},
        "laminate":{lam},"supports":{{"start":"clamped","end":{{"u":"free","v":"fixed","w":"fixed","rotation":"fixed"}}}},
        "loads":{{"pressure":100}}{grid}}}"#,
        l = c.length,
        lam = isotropic(c.e, c.nu, c.t)
    );
    (c, tire(&json))
}

/// Long cylinder with clamped edges under internal pressure (Timoshenko &
/// Woinowsky-Krieger, sec. 114): `beta^4 = 3 (1 - nu^2)/(R^2 t^2)`,
/// `w = w_p [1 - e^{-beta x}(cos beta x + sin beta x)]`, `M_0 = p / (2 beta^2)`,
/// `Q_0 = p / beta`. R = 10, t = 0.1 (R/t = 100), E = 1e7, nu = 0.3, p = 100,
/// L = 12.5 (beta L = 16); first edge clamped, second clamped but free to slide
/// axially (no axial force, as in the reference). Grid 401 x 8. Tolerance 1%: w(x)
/// against w_p at every node, the edge moment (from the bead reaction) and the edge
/// shear.
#[test]
fn clamped_cylinder_edge_bending_timoshenko_sec_114() {
    let (c, tire) = cylinder();
    let (system, sol) = solve(&tire, 401, 8, Route::Fourier);
    let w = sol.profile("w", 0.0);
    let err = max_abs(system.mesh.nodes.iter().zip(&w).map(|(n, w)| w - c.w(n.z))) / c.w_far();
    assert!(err < 0.01, "w error {err:e} of w_p");
    let bead = sol.bead_reactions(&system.mesh, 0.0)[0];
    let m0 = bead[3];
    assert!(
        (m0 / c.edge_moment() - 1.0).abs() < 0.01,
        "edge moment {m0} vs {}",
        c.edge_moment()
    );
    let q0 = bead[2].abs();
    assert!(
        (q0 / c.edge_shear() - 1.0).abs() < 0.01,
        "edge shear {q0} vs {}",
        c.edge_shear()
    );
    // The nodal moment resultant at the edge agrees with the reaction (sign: the
    // support's moment on the shell balances the shell's own).
    let m_node = sol.profile("m_phi", 0.0)[0];
    assert!(
        (m_node + m0).abs() < 1e-6 * m0.abs(),
        "nodal {m_node} vs reaction {m0}"
    );
}

/// Grid convergence at the scheme's order (docs/references.md): on the
/// clamped cylinder above, the max error of w and the error of the edge moment fall
/// by 4 (+-15%) each time the meridian spacing halves (101, 201, 401 nodes).
#[test]
fn grid_convergence_is_second_order() {
    let (c, tire) = cylinder();
    let mut w_err = Vec::new();
    let mut m_err = Vec::new();
    for n in [101, 201, 401] {
        let (system, sol) = solve(&tire, n, 8, Route::Fourier);
        let w = sol.profile("w", 0.0);
        w_err.push(max_abs(
            system
                .mesh
                .nodes
                .iter()
                .zip(&w)
                .map(|(nd, w)| w - c.w(nd.z)),
        ));
        m_err.push((sol.bead_reactions(&system.mesh, 0.0)[0][3] - c.edge_moment()).abs());
    }
    for e in [&w_err, &m_err] {
        for k in 0..2 {
            let ratio = e[k] / e[k + 1];
            assert!((3.4..4.6).contains(&ratio), "error ratio {ratio} in {e:?}");
        }
    }
}

/// Graded meridian grids resolve a boundary layer with far fewer nodes, at second
/// order: the clamped cylinder of Timoshenko & Woinowsky-Krieger sec. 114 above,
/// its nodes ten times denser at both beads over `sqrt(R t) = 1` (`grid.spacing`),
/// meets the 1% tolerances of `clamped_cylinder_edge_bending_timoshenko_sec_114` on
/// 51 nodes, where the uniform grid needs about 120 (it misses the edge moment by
/// 5% on 51, and that test uses 401); and refining it (26, 51, 101, 201 nodes) the
/// errors of w and of the edge moment fall by 4 +- 5% per halving (3.97 to 4.00
/// measured).
#[test]
fn clamped_cylinder_boundary_layer_on_a_graded_grid() {
    let (c, tire) = cylinder_with_grid(
        r#","grid":{"n_phi":51,"n_xi":8,"spacing":{"beads":{"ratio":10,"width":1}}}"#,
    );
    let errors = |n: usize| {
        let (system, sol) = solve(&tire, n, 8, Route::Fourier);
        let w = sol.profile("w", 0.0);
        let nodes = &system.mesh.nodes;
        let w_err = max_abs(nodes.iter().zip(&w).map(|(nd, w)| w - c.w(nd.z))) / c.w_far();
        let bead = sol.bead_reactions(&system.mesh, 0.0)[0];
        let m_err = (bead[3] / c.edge_moment() - 1.0).abs();
        let q_err = (bead[2].abs() / c.edge_shear() - 1.0).abs();
        (w_err, m_err, q_err)
    };
    let e: Vec<(f64, f64, f64)> = [26, 51, 101, 201].into_iter().map(errors).collect();
    let (w51, m51, q51) = e[1];
    assert!(
        w51 < 0.01 && m51 < 0.01 && q51 < 0.01,
        "51 graded nodes: w {w51:e}, M0 {m51:e}, Q0 {q51:e}"
    );
    // The same number of uniform nodes misses the edge moment.
    let (uniform_c, uniform) = cylinder();
    let (system, sol) = solve(&uniform, 51, 8, Route::Fourier);
    let m0 = sol.bead_reactions(&system.mesh, 0.0)[0][3];
    assert!((m0 / uniform_c.edge_moment() - 1.0).abs() > 0.04);
    for k in 0..3 {
        let (w, m) = (e[k].0 / e[k + 1].0, e[k].1 / e[k + 1].1);
        assert!(
            (3.8..4.2).contains(&w) && (3.8..4.2).contains(&m),
            "error ratios {w}, {m} in {e:?}"
        );
    }
}

/// `|b - a| / |a|` of two fields over the whole grid, infinite when `a` is zero.
fn relative_difference(a: &Spectrum, b: &Spectrum) -> f64 {
    let (ga, gb) = (a.to_grid(), b.to_grid());
    let diff = ga
        .iter()
        .zip(&gb)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = ga.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        diff / norm
    } else {
        f64::INFINITY
    }
}

fn loaded_torus(start: &str, end: &str) -> carcass_core::tire::Tire {
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[9,-3.5],"segments":[{{"line":{{"to":[11,-3.5]}}}},
        {{"arc":{{"to":[11,3.5],"center":[11.0,0.0],"direction":"ccw"}}}}]}}}},
        "laminate":[{{"from":0,"to":0.4,"abd":{BREWER_ABD}}},{{"from":0.4,"to":1,"plies":[
          {{"angle_from_meridian_deg":60,"thickness":0.06,"cord_rubber":{{"cord_modulus":4e5,"cord_poisson":0.35,"rubber_modulus":800,"rubber_poisson":0.49,"cord_volume_fraction":0.3}}}},
          {{"angle_from_meridian_deg":-60,"thickness":0.06,"cord_rubber":{{"cord_modulus":4e5,"cord_poisson":0.35,"rubber_modulus":800,"rubber_poisson":0.49,"cord_volume_fraction":0.3}}}},
          {{"angle_from_meridian_deg":10,"thickness":0.1,"lamina":{{"e1":5e4,"e2":2e3,"g12":500,"nu12":0.4}}}}]}}],
        "supports":{{"start":{start},"end":{end}}},"loads":{{"pressure":30}}}}"#
    );
    tire(&json)
}

/// The two routes solve the same discrete equations: on a shell with an
/// antisymmetric angle-ply region and a general ply stack, under pressure, spin,
/// point loads, a patch load and edge loads, the Fourier and direct displacements
/// agree to 1e-8 relative (2-norm over the grid). Grid 25 x 16.
#[test]
fn both_routes_agree() {
    let mut tire = loaded_torus("\"clamped\"", "\"hinged\"");
    tire.loads.points.push(PointLoad {
        s: 4.0,
        xi: 0.4,
        force: [15.0, -20.0, -120.0],
    });
    tire.loads.points.push(PointLoad {
        s: 9.5,
        xi: 3.0,
        force: [0.0, 35.0, 60.0],
    });
    tire.loads.patches.push(PatchLoad {
        s: [2.0, 6.0],
        xi: [5.5, 6.9],
        traction: [3.0, 1.0, -40.0],
    });
    tire.loads.edges.push(EdgeLoad {
        end: End::End,
        force: [5.0, 2.0, 1.0],
        moment: 3.0,
    });
    tire.loads.spin = Some(Spin {
        omega: 50.0,
        areal_mass: 1e-4,
    });
    let (_, a) = solve(&tire, 25, 16, Route::Fourier);
    let (_, b) = solve(&tire, 25, 16, Route::Direct);
    let d = relative_difference(&a.displacements, &b.displacements);
    assert!(d <= 1e-8, "routes differ by {d:e} relative");
    // The applied load has every resultant component: the check is not vacuous.
    let f = a.equilibrium.applied.force;
    assert!(f.iter().all(|x| x.abs() > 1.0), "applied force {f:?}");
}

/// Supports that leave the shell free to move (both beads free): a self-equilibrated
/// load (outward normal forces at xi = 0 and 180 degrees, inward ones at 90 and 270,
/// so every resultant cancels) has a unique minimal-norm answer, the same on both
/// routes; a load with a net force is refused with an error naming the motion.
#[test]
fn free_shell_solves_balanced_loads_and_refuses_unbalanced() {
    let mut tire = loaded_torus("\"free\"", "\"free\"");
    tire.loads.pressure = 0.0;
    let s = 7.0;
    let pi = std::f64::consts::PI;
    for (xi, f) in [
        (0.5 * pi, -50.0),
        (1.5 * pi, -50.0),
        (0.0, 50.0),
        (pi, 50.0),
    ] {
        tire.loads.points.push(PointLoad {
            s,
            xi,
            force: [0.0, 0.0, f],
        });
    }
    let (sa, a) = solve(&tire, 21, 12, Route::Fourier);
    assert_eq!(
        sa.free_modes.len(),
        4,
        "both beads free leave all four rigid motions of harmonics 0 and 1"
    );
    let (_, b) = solve(&tire, 21, 12, Route::Direct);
    let d = relative_difference(&a.displacements, &b.displacements);
    assert!(d <= 1e-8, "routes differ by {d:e}");

    // Without the last force the load pushes the shell across its axis.
    tire.loads.points.pop();
    let system = System::build(
        &tire,
        Grid::new(21, 12, "g").unwrap(),
        Route::Fourier,
        &mut Silent,
    )
    .unwrap();
    match Solution::solve(&system, &tire.loads) {
        Err(e @ CoreError::Unrestrained { .. }) => {
            let CoreError::Unrestrained { motions } = &e else {
                unreachable!()
            };
            // The missing 50-unit normal force has a radial and an axial part.
            let amount = |name: &str| {
                motions
                    .iter()
                    .find(|m| m.motion.contains(name))
                    .map(|m| m.amount)
                    .expect("motion is named")
            };
            let net = amount("across its axis").hypot(amount("along its axis"));
            assert!((net - 50.0).abs() < 1e-6 * 50.0, "net force {net}");
            assert!(e.to_string().contains("across its axis"), "{e}");
        }
        other => panic!("expected an unrestrained error, got {other:?}"),
    }
}

/// docs/model.md erratum 5: on the Brewer case the sidewall moments
/// are smooth (no odd-even oscillation: along the meridian the first difference of
/// M_phi changes sign at most 8 times, where an odd-even mode would change it at
/// every node) and converge under refinement (61, 121, 241 nodes; the change at the
/// 61-node stations falls by at least 3 per halving).
#[test]
fn brewer_sidewall_moments_are_smooth_and_converge() {
    let tire = brewer();
    let mut coarse: Vec<Vec<f64>> = Vec::new();
    for (k, n) in [61usize, 121, 241].into_iter().enumerate() {
        let (_, sol) = solve(&tire, n, 8, Route::Fourier);
        let m = sol.profile("m_phi", 0.0);
        let d: Vec<f64> = m.windows(2).map(|w| w[1] - w[0]).collect();
        let sign_changes = d.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
        assert!(
            sign_changes <= 8,
            "{sign_changes} sign changes of dM on {n} nodes"
        );
        let stride = 1 << k;
        coarse.push((0..61).map(|i| m[i * stride]).collect());
    }
    let change = |a: &[f64], b: &[f64]| max_abs(a.iter().zip(b).map(|(x, y)| x - y));
    let (c1, c2) = (
        change(&coarse[0], &coarse[1]),
        change(&coarse[1], &coarse[2]),
    );
    assert!(c1 / c2 > 3.0, "moment changes {c1:e} then {c2:e}");
}

/// Global equilibrium within 1e-6 holds in every solution above (asserted by
/// `common::solve`); here it is checked on the paper's full grid, both routes.
#[test]
fn brewer_on_the_paper_grid_both_routes() {
    let tire = brewer();
    let (_, f) = solve(&tire, 61, 180, Route::Fourier);
    let (_, d) = solve(&tire, 61, 180, Route::Direct);
    let (wf, wd) = (f.profile("w", 0.0), d.profile("w", 0.0));
    let diff = max_abs(wf.iter().zip(&wd).map(|(a, b)| a - b));
    assert!(
        diff <= 1e-8 * max_abs(wf.iter().copied()),
        "routes differ by {diff:e}"
    );
    // The beads carry the axial pull of the inflated carcass, opposite and equal up
    // to the small net axial load of the (rounded, not exactly symmetric) section.
    let (s, e) = (
        f.equilibrium.start_bead.force[2],
        f.equilibrium.end_bead.force[2],
    );
    let net = f.equilibrium.applied.force[2];
    assert!(
        s > 1e4 && (s + e + net).abs() < 1e-9 * s,
        "bead axial forces {s}, {e}, net load {net}"
    );
}

/// Units: the spin load converts an areal mass density in lbm/in^2 by standard
/// gravity (386.089 in/s^2). A spinning cylinder carries the radial load
/// `q = rho_A omega^2 R` exactly like a pressure, so the clamped-cylinder solution of
/// Timoshenko & Woinowsky-Krieger sec. 114 applies with `p = q`: checked at mid-length
/// within 1%. The same cylinder in SI (m, Pa, kg/m^2) gives the same strain.
#[test]
fn spin_load_and_si_units() {
    let (c, _) = cylinder();
    let (rho_lbm, omega) = (0.02, 300.0);
    let q = rho_lbm / 386.088_582_677 * omega * omega * c.radius;
    let spec = |units: &str, scale_l: f64, scale_p: f64, rho: f64| {
        format!(
            r#"{{"units":"{units}","meridian":{{"chain":{{"start":[{r},0],"segments":[{{"line":{{"to":[{r},{l}]}}}}]}}}},
            "laminate":{lam},"supports":{{"start":"clamped","end":{{"u":"free","v":"fixed","w":"fixed","rotation":"fixed"}}}},
            "loads":{{"spin":{{"speed_rad_s":{omega},"areal_density":{rho}}}}}}}"#,
            r = c.radius * scale_l,
            l = c.length * scale_l,
            lam = isotropic(c.e * scale_p, c.nu, c.t * scale_l)
        )
    };
    let (system, sol) = solve(
        &tire(&spec("inch-pound", 1.0, 1.0, rho_lbm)),
        201,
        8,
        Route::Fourier,
    );
    let mid = system.mesh.grid.n_phi / 2;
    let reference = ClampedCylinder { p: q, ..c };
    let w = sol.profile("w", 0.0)[mid];
    assert!(
        (w / reference.w(system.mesh.nodes[mid].z) - 1.0).abs() < 0.01,
        "w = {w}, reference {}",
        reference.w(system.mesh.nodes[mid].z)
    );
    // SI: 1 in = 0.0254 m, 1 psi = 6894.757 Pa, 1 lbm/in^2 = 703.0696 kg/m^2.
    let (_, si) = solve(
        &tire(&spec(
            "SI",
            0.0254,
            6_894.757_293_168,
            rho_lbm * 703.069_579_639,
        )),
        201,
        8,
        Route::Fourier,
    );
    let (e_in, e_si) = (
        sol.profile("eps_xi", 0.0)[mid],
        si.profile("eps_xi", 0.0)[mid],
    );
    assert!(
        (e_si / e_in - 1.0).abs() < 1e-6,
        "hoop strain {e_in} (inch-pound) vs {e_si} (SI)"
    );
}

/// Inextensional deformation (Calladine, "Theory of Shell Structures", 1983, ch. 5:
/// bending without stretching, `w = -v,xi` on a ring): every harmonic of a thin
/// cylinder has a discrete mode whose hoop chords keep their length, and that mode
/// strains the mid-surface nowhere, to round-off, so the membrane stiffness cannot
/// lock it. The mode comes from the hoop strain's own row (`v` and `w` at one node,
/// the same at every node, `u = 0`); every membrane strain (meridional edges, hoop
/// edges, cells) is then below 1e-13 of the hoop row's size, while its bending
/// strain is of order one: the mode is a real deformation, resisted by bending only.
/// Cylinder R = 10, L = 10, t = 0.05; grid 11 x 48, harmonics 2, 3, 7, 23 and the
/// sawtooth 24.
#[test]
fn inextensional_modes_of_a_cylinder_strain_nothing() {
    use carcass_core::shell::energy::location_rows;
    use carcass_core::shell::strain::Kind;
    use carcass_core::Complex64;
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[10,0],"segments":[{{"line":{{"to":[10,10]}}}}]}}}},
        "laminate":{lam},"supports":{{"start":"hinged","end":"hinged"}}}}"#,
        lam = isotropic(1e7, 0.3, 0.05)
    );
    let tire = tire(&json);
    let mesh = Mesh::new(&tire, Grid::new(11, 48, "g").unwrap()).unwrap();
    let op = Operator::new(&mesh);
    let scheme = &mesh.scheme;
    let nd = mesh.n_dof();
    for n in [2i64, 3, 7, 23, 24] {
        let symbols = mesh.circ.symbols(n);
        // The hoop row at node 5: its coefficients on v and w.
        let i = 5;
        let loc = scheme.first_hoop + i;
        let (_, rows) = location_rows(
            &mesh,
            &scheme.locations[loc],
            &op.state.strains[loc],
            &symbols,
        );
        let mut probe = vec![Complex64::default(); nd];
        probe[carcass_core::shell::dof(i, 1)] = Complex64::new(1.0, 0.0);
        let cv = rows[0].eval(&probe);
        probe[carcass_core::shell::dof(i, 1)] = Complex64::default();
        probe[carcass_core::shell::dof(i, 2)] = Complex64::new(1.0, 0.0);
        let cw = rows[0].eval(&probe);
        let size = cv.norm().max(cw.norm());
        // (v, w) in the row's null space, at every node.
        let (v, w) = if cw.norm() > 1e-12 * size {
            (Complex64::new(1.0, 0.0), -cv / cw)
        } else {
            (Complex64::default(), Complex64::new(1.0, 0.0))
        };
        let mut q = vec![Complex64::default(); nd];
        for k in 0..11 {
            q[carcass_core::shell::dof(k, 1)] = v;
            q[carcass_core::shell::dof(k, 2)] = w;
        }
        let mut largest_bending: f64 = 0.0;
        for (l, loc) in scheme.locations.iter().enumerate() {
            let (_, rows) = location_rows(&mesh, loc, &op.state.strains[l], &symbols);
            match loc.kind {
                Kind::Meridional | Kind::Hoop => {
                    let e = rows[0].eval(&q).norm();
                    assert!(
                        e < 1e-13 * size,
                        "n = {n}, {:?} {}: membrane strain {e:e}",
                        loc.kind,
                        loc.index
                    );
                }
                Kind::Cell => {
                    let e = rows[0].eval(&q).norm();
                    assert!(e < 1e-13 * size, "n = {n}, cell {}: shear {e:e}", loc.index);
                }
                Kind::Node | Kind::FreeBead => {
                    let k22 = rows[if loc.kind == Kind::Node { 1 } else { 0 }]
                        .eval(&q)
                        .norm();
                    largest_bending = largest_bending.max(k22);
                }
            }
        }
        // Bending of order (n^2 - 1) |w| / r^2 (the sawtooth: 4 / h^2 / r^2).
        assert!(
            largest_bending > 1e-3,
            "n = {n}: bending {largest_bending:e}"
        );
    }
}

/// The pinched cylinder of MacNeal & Harder (below) with `grid` (JSON of the spec's
/// `grid` member, or nothing).
fn pinched_cylinder(grid: &str) -> carcass_core::tire::Tire {
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[300,0],"segments":[{{"line":{{"to":[300,600]}}}}]}}}},
        "laminate":{lam},
        "supports":{{"start":{{"u":"free","v":"fixed","w":"fixed","rotation":"free"}},"end":{{"u":"free","v":"fixed","w":"fixed","rotation":"free"}}}},
        "loads":{{"point":[{{"s":300,"xi_deg":0,"force":{{"normal":-1}}}},{{"s":300,"xi_deg":180,"force":{{"normal":-1}}}}]}}{grid}}}"#,
        lam = isotropic(3e6, 0.3, 3.0)
    );
    tire(&json)
}

/// The pinched cylinder with rigid diaphragms (MacNeal & Harder, "A proposed standard
/// set of problems to test finite element accuracy", Finite Elem. Anal. Des. 1 (1985)
/// 3; reference displacement under the load 1.8248e-5 from the series solution of
/// Lindberg, Olson & Cowper, 1969): R = 300, L = 600, t = 3 (R/t = 100), E = 3e6,
/// nu = 0.3, two opposite unit radial point loads at mid-length, ends held in v and
/// w. A membrane-locking scheme is far too stiff on practical grids (the scheme this
/// one replaced gave 85% of the reference on the paper's 61 x 180 grid and 61% on
/// 121 x 48). Checked: the displacement under the load within 4% of the reference
/// on 61 x 180; and convergence in n_xi at second order on 31 meridian nodes: the
/// change per doubling of n_xi (180, 360, 720, 1440) falls by 3.2 to 4.6, the last
/// by 3.6 to 4.4 (the point load's logarithmic singularity and the shell's own
/// length sqrt(R t) keep the first ratio below 4).
#[test]
fn pinched_cylinder_macneal_harder_without_locking() {
    let tire = pinched_cylinder("");
    let reference = 1.8248e-5;
    let under_load = |n_phi: usize, n_xi: usize| {
        let (_, sol) = solve(&tire, n_phi, n_xi, Route::Fourier);
        -sol.profile("w", 0.0)[n_phi / 2]
    };
    let paper = under_load(61, 180);
    assert!(
        (paper / reference - 1.0).abs() < 0.04,
        "61 x 180: {paper:e} against {reference:e}"
    );
    let w: Vec<f64> = [180, 360, 720, 1440]
        .iter()
        .map(|&n| under_load(31, n))
        .collect();
    let ratio = |k: usize| (w[k] - w[k + 1]) / (w[k + 1] - w[k + 2]);
    assert!(
        (3.2..4.6).contains(&ratio(0)),
        "first ratio {} in {w:?}",
        ratio(0)
    );
    assert!(
        (3.6..4.4).contains(&ratio(1)),
        "last ratio {} in {w:?}",
        ratio(1)
    );
}

/// MacNeal and Harder's pinched hemisphere (the test below): an 18-degree hole, both
/// edges free, radial forces of 2 on the equator, out at 0 and 180 degrees and in at
/// 90 and 270.
fn pinched_hemisphere() -> carcass_core::tire::Tire {
    let a = 18f64.to_radians();
    let load = |xi: u32, f: f64| format!(r#"{{"s":0,"xi_deg":{xi},"force":{{"normal":{f}}}}}"#);
    let json = format!(
        r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[10,0],"segments":[{{"arc":{{"center":[0,0],"to":[{r1},{z1}],"direction":"ccw"}}}}]}}}},
        "laminate":{lam},"supports":{{"start":"free","end":"free"}},
        "loads":{{"point":[{},{},{},{}]}}}}"#,
        load(0, 2.0),
        load(90, -2.0),
        load(180, 2.0),
        load(270, -2.0),
        r1 = 10.0 * a.sin(),
        z1 = 10.0 * a.cos(),
        lam = isotropic(6.825e7, 0.3, 0.04)
    );
    tire(&json)
}

/// A free edge under a non-axisymmetric load converges at second order along the
/// meridian: the pinched hemisphere of MacNeal & Harder ("A proposed standard set of
/// problems to test finite element accuracy", Finite Elem. Anal. Des. 1 (1985) 3;
/// reference displacement under the load 0.094). R = 10, t = 0.04 (R/t = 250),
/// E = 6.825e7, nu = 0.3; the hemisphere from its equator to an 18-degree hole at
/// the pole, both edges free; four radial point loads of 2 on the equator, outward
/// at 0 and 180 degrees, inward at 90 and 270 (the loads sit on the free edge, the
/// worst place for the edge's order). Grid n_phi x 72: 0.094 within 0.5% on
/// 161 x 72 (the membrane-locking scheme this one replaced gave 0.00091); and
/// refining the meridian (41, 81, 161, 321, 641 nodes) the change of the
/// displacement per halving falls by ratios that approach 4 (3.0, 3.7, 3.9: each
/// nearer 4 than the last, the last within 4 +- 0.2), where a first-order edge
/// would give 2.
#[test]
fn pinched_hemisphere_macneal_harder_free_edges_second_order() {
    let tire = pinched_hemisphere();
    let w: Vec<f64> = [41, 81, 161, 321, 641]
        .iter()
        .map(|&n| solve(&tire, n, 72, Route::Fourier).1.profile("w", 0.0)[0])
        .collect();
    let reference = 0.094;
    assert!(
        (w[2] / reference - 1.0).abs() < 0.005,
        "161 x 72: {} against {reference}",
        w[2]
    );
    let ratios: Vec<f64> = (0..3)
        .map(|k| (w[k + 1] - w[k]) / (w[k + 2] - w[k + 1]))
        .collect();
    let approach = ratios
        .windows(2)
        .all(|r| (4.0 - r[1]).abs() < (4.0 - r[0]).abs());
    assert!(
        approach && (ratios[2] - 4.0).abs() < 0.2,
        "change ratios {ratios:?} in {w:?}"
    );
}

/// Round-off along a free rigid motion is not a net force. The pinched hemisphere's
/// load ([MacNeal & Harder]) is balanced: harmonics 2, 6, 10, ... alone. Given a
/// component along each rigid motion its free edges leave free of 8 units of
/// round-off of the load's 2-norm, what a discrete Fourier transform may leave in
/// harmonics 0 and 1 (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd
/// ed., SIAM 2002, Theorem 24.2: a few units times `log2 n_xi`), it is answered as
/// the balanced load is, to 1e-12, and passes the checks of every solve once
/// balanced; unbalanced, that same answer fails them (the backward error of harmonic
/// 1 is 1). A component of 8 times [`ROUND_OFF`] is a net force and still refused by
/// name.
#[test]
fn round_off_along_free_rigid_motions_is_removed_and_a_net_force_refused() {
    let tire = pinched_hemisphere();
    let grid = Grid::new(21, 24, "grid").unwrap();
    let system = System::build(&tire, grid, Route::Fourier, &mut Silent).unwrap();
    assert_eq!(
        system.free_modes.len(),
        4,
        "free edges leave every rigid motion"
    );
    let f = load_vector(&system.mesh, &tire.loads);
    let size = f
        .harmonics
        .iter()
        .map(|(&n, h)| f.weight(n) * h.iter().map(|x| x.norm_sqr()).sum::<f64>())
        .sum::<f64>()
        .sqrt();
    let along_modes = |amount: f64| {
        let mut g = f.clone();
        for m in &system.free_modes {
            let h = g
                .harmonics
                .entry(m.harmonic)
                .or_insert_with(|| vec![Complex64::default(); f.n_dof]);
            for (x, v) in h.iter_mut().zip(&m.vector) {
                *x += *v * (amount * size);
            }
        }
        g
    };
    let balanced = system.solve(&f).expect("a balanced load solves");
    let mut g = along_modes(ROUND_OFF / 8.0);
    let q = system.solve(&g).expect("round-off is no net force");
    let d = relative_difference(&balanced, &q);
    assert!(d <= 1e-12, "answers differ by {d:e}");
    let unbalanced = Solution::checked(&system, g.clone(), q.clone());
    assert!(
        unbalanced.backward_error > 0.5,
        "the round-off fails the checks unless removed: {:e}",
        unbalanced.backward_error
    );
    system.balance(&mut g).unwrap();
    let sol = Solution::checked(&system, g, q);
    assert!(
        sol.backward_error < 1e-12,
        "backward error {:e}",
        sol.backward_error
    );
    assert!(
        sol.equilibrium.error < 1e-6,
        "equilibrium {:e}",
        sol.equilibrium.error
    );
    match system.solve(&along_modes(8.0 * ROUND_OFF)) {
        Err(e @ CoreError::Unrestrained { .. }) => {
            assert!(e.to_string().contains("across its axis"), "{e}")
        }
        other => panic!("expected an unrestrained error, got {other:?}"),
    }
}

/// A point load needs a fine grid only around its load line: the pinched cylinder
/// above on 31 meridian nodes eight times denser around the loads' line over 30
/// (`grid.spacing.refine`, a node on the line itself) comes within 0.15% of the
/// meridian-converged answer at 360 stations (uniform 481 nodes), as close as the
/// uniform 241-node grid (0.11%), where uniform 31 nodes are 2.5% away.
#[test]
fn pinched_cylinder_load_line_on_a_graded_grid() {
    let under_load = |tire: &carcass_core::tire::Tire, n_phi: usize| {
        let (system, sol) = solve(tire, n_phi, 360, Route::Fourier);
        let i = system
            .mesh
            .nodes
            .iter()
            .position(|nd| nd.s == 300.0)
            .expect("a node on the load line");
        -sol.profile("w", 0.0)[i]
    };
    let uniform = pinched_cylinder("");
    let converged = under_load(&uniform, 481);
    let graded = pinched_cylinder(
        r#","grid":{"n_phi":31,"n_xi":360,"spacing":{"refine":[{"s":300,"ratio":8,"width":30}]}}"#,
    );
    let g = (under_load(&graded, 31) / converged - 1.0).abs();
    let u = (under_load(&uniform, 31) / converged - 1.0).abs();
    assert!(
        g < 1.5e-3 && u > 0.02,
        "graded {g:e}, uniform {u:e} from {converged:e}"
    );
}
