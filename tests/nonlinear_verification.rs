//! Verification ladder of the nonlinear inflation (docs/references.md names each
//! test's source): closed forms of finite inflation with this energy's constitutive
//! law (the laminate's ABD on the Green-Lagrange strains), the flat plate under
//! pressure from membrane (Hencky) to plate with large deflection (Way), the
//! small-load limit against the linear solve, and grid convergence on the Brewer tire.
//! Each test is named after its reference; each also shows that the linear answer
//! misses the same reference, so that the check can tell the two theories apart.

mod common;

use carcass_core::analytical::{ClosedCylinderInflation, HenckyMembrane, WayPlate};
use carcass_core::grid::{Grid, Route};
use carcass_core::nonlinear::{inflation::inflate, inflation::NonlinearInflation, Newton};
use carcass_core::progress::Silent;
use carcass_core::tire::Tire;
use common::*;

fn inflated(tire: &Tire, n_phi: usize, n_xi: usize, p: f64) -> NonlinearInflation {
    inflated_with(tire, n_phi, n_xi, p, &Newton::DEFAULT)
}

fn inflated_with(
    tire: &Tire,
    n_phi: usize,
    n_xi: usize,
    p: f64,
    newton: &Newton,
) -> NonlinearInflation {
    let inf = inflate(
        tire,
        Grid::new(n_phi, n_xi, "g").unwrap(),
        p,
        newton,
        &mut Silent,
    )
    .expect("the inflation converges");
    let sol = &inf.solution;
    assert!(
        sol.residual < newton.tolerance,
        "Newton residual {:e}",
        sol.residual
    );
    assert!(
        sol.equilibrium.error < 1e-9,
        "equilibrium of the deformed shell {:e}",
        sol.equilibrium.error
    );
    inf
}

/// Exact finite inflation of a long cylinder with closed ends
/// (`analytical::ClosedCylinderInflation`: the membrane stiffness
/// `C = E t / (1 - nu^2)` on the Green-Lagrange strains, equilibrium on the deformed
/// cylinder, `N_hoop = p r`, `N_axial = p r / 2`). The meridian cannot close on the
/// axis, so the caps are replaced by what they do to the wall: their force
/// `p pi r^2` as a dead ring load on the far edge, `p R lambda_h^2 / 2` per undeformed
/// length at the closed-end hoop stretch `lambda_h` (the first Piola-Kirchhoff
/// resultant of the closed-end state, so that state solves the open problem too).
/// Geometry: R = 10, L = 30, E = 1e7, nu = 0.3, t = 0.1 (R/t = 100). Supports: the
/// near edge held axially and circumferentially, free radially and in rotation; the
/// far edge free, carrying the ring load. Hoop stretches 10, 20 and 30% (axial
/// stretches 3 to 10%). Grid 61 x 8. Tolerance: the hoop and axial stretches within
/// 1e-3 of the closed form at every node (bending adds order (t/R)^2 = 1e-4, and the
/// free edges a boundary layer of that order).
#[test]
fn closed_cylinder_inflation_nonlinear_exact_stretches() {
    let (r, len, e, nu, t) = (10.0f64, 30.0f64, 1e7, 0.3, 0.1);
    let c = e * t / (1.0 - nu * nu);
    for hoop in [1.1, 1.2, 1.3] {
        let exact = ClosedCylinderInflation::at_hoop_stretch(hoop, r, c, nu);
        assert!(exact.equilibrium_error(r, c, nu) < 1e-12);
        let tire = tire(&format!(
            r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[{r},0],"segments":[{{"line":{{"to":[{r},{len}]}}}}]}}}},
            "laminate":{lam},
            "supports":{{"start":{{"u":"fixed","v":"fixed","w":"free","rotation":"free"}},"end":"free"}},
            "loads":{{"pressure":{p},"edge":[{{"at":"end","force_per_length":{{"meridional":{n}}}}}]}}}}"#,
            lam = isotropic(e, nu, t),
            p = exact.pressure,
            n = exact.axial_force_per_length(r),
        ));
        let inf = inflated(&tire, 61, 8, exact.pressure);
        let sol = &inf.solution;
        let ur = sol.profile("u_r", 0.0);
        let uz = sol.profile("u_z", 0.0);
        let hoop_err = max_abs(ur.iter().map(|w| (r + w) / (hoop * r) - 1.0));
        let n = uz.len();
        let axial_err = max_abs(
            (1..n).map(|i| 1.0 + (uz[i] - uz[0]) / (len * i as f64 / (n - 1) as f64) - exact.axial),
        ) / exact.axial;
        eprintln!(
            "hoop stretch {hoop}: p = {:.2}, axial stretch {:.5}; errors hoop {hoop_err:.2e}, axial {axial_err:.2e}; {} Newton iterations",
            exact.pressure,
            exact.axial,
            inf.history.len()
        );
        assert!(hoop_err < 1e-3, "hoop stretch error {hoop_err:e}");
        assert!(axial_err < 1e-3, "axial stretch error {axial_err:e}");
    }
}

/// Hencky's pressurised circular membrane ([Hencky] in docs/references.md: Hencky 1915,
/// with the coefficients of Fichter, NASA TP-3658, 1997; `analytical::HenckyMembrane`):
/// centre deflection `w0 = c(nu) a (p a / (E t))^(1/3)`, c(0.3) = 0.6534 from the
/// series. The meridian must not touch the axis, so the membrane is an annular plate
/// with a hole of radius a/100 and a free inner edge (the hole changes the answer by
/// order (b/a)^2 = 1e-4: its missing load, and the Lame perturbation of the stresses,
/// which leaves the slope `p r / 2 N` unchanged to first order), the outer edge held
/// (`u = w = 0`) and free to rotate. Plate a = 10, t = 0.001 (a/t = 1e4), E = 1e7,
/// nu = 0.3, loads p a / (E t) = 1e-6 and 1e-5 (w0/a of 0.0065 and 0.014, 65 and 140
/// thicknesses, mid-plane strains of 0.01 to 0.05%). Grid 161 x 8 (uniform along the
/// radius). The flat start is what the inflation's line search on the potential
/// energy is for (`nonlinear::inflation`, "Globalisation"): the first Newton step is
/// the bending plate's deflection, some 1e5 times the membrane's, and the search cuts
/// it to the membrane's size; the default Newton settings suffice.
///
/// Tolerance: the deflection profile within 0.1% of w0 of Hencky's everywhere and the
/// centre within 0.1%. What separates the model from Hencky's: Föppl's moderate
/// rotations and the dead pressure of Hencky's theory differ from the exact ones by
/// relative order (w0/a)^2 (4e-5, 2e-4); the hole by order (b/a)^2 = 1e-4; the grid
/// by order (dr/a)^2 = 4e-5 for second-order differences; bending by order
/// `D / (N a^2)`, 2e-5 and 4e-6 (`D = E t^3 / 12 (1 - nu^2)` against Hencky's
/// `N ~ 0.43 (E t p^2 a^2)^(1/3)`), since at the hinged edge it only bends a layer of
/// width `sqrt(D / N)` (5e-3 a and 2e-3 a) by a moment that starts at zero: 5e-4
/// together at most. The test measures the bending directly: the same plate with the
/// bending stiffness of t / 10 at the same membrane stiffness (an `abd` spec) must
/// move the centre by less than 1e-3 of w0 (measured 9e-5 and 2e-5: bending is
/// negligible). Measured: centre within 4e-5, profile within 1.3e-4 of w0. The
/// linear plate (bending only) is off by four orders of magnitude, and the test
/// checks that too.
#[test]
fn hencky_membrane_annular_plate_with_a_small_hole() {
    let (a, b, e, nu, t) = (10.0f64, 0.1f64, 1e7, 0.3, 0.001);
    let hencky = HenckyMembrane::new(nu);
    let coeff = hencky.centre_coefficient();
    assert!((hencky.b[0] - 1.7244).abs() < 1e-4, "b0 = {}", hencky.b[0]);
    assert!((coeff - 0.6534).abs() < 1e-4, "c(0.3) = {coeff}");
    let plate = |lam: &str| {
        tire(&format!(
            r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[{b},0],"segments":[{{"line":{{"to":[{a},0]}}}}]}}}},
            "laminate":{lam},"supports":{{"start":"free","end":"hinged"}}}}"#
        ))
    };
    let membrane = plate(&isotropic(e, nu, t));
    // The same membrane stiffness with the bending stiffness of t / 10.
    let c = e * t / (1.0 - nu * nu);
    let d = c * t * t / 12.0 / 100.0;
    let softer = plate(&format!(
        r#"[{{"from":0,"to":1,"abd":[[{c},{nc},0,0,0,0],[{nc},{c},0,0,0,0],[0,0,{g},0,0,0],[0,0,0,{d},{nd},0],[0,0,0,{nd},{d},0],[0,0,0,0,0,{gd}]]}}]"#,
        nc = nu * c,
        g = (1.0 - nu) / 2.0 * c,
        nd = nu * d,
        gd = (1.0 - nu) / 2.0 * d,
    ));
    for load in [1e-6, 1e-5] {
        let p = load * e * t / a;
        let scale = a * load.powf(1.0 / 3.0);
        let w0 = coeff * scale;
        let inf = inflated(&membrane, 161, 8, p);
        let uz = inf.solution.profile("u_z", 0.0);
        let n = uz.len();
        let mut worst: f64 = 0.0;
        for (i, w) in uz.iter().enumerate() {
            let r = b + (a - b) * i as f64 / (n - 1) as f64;
            let reference = hencky.deflection(r / a) * scale;
            worst = worst.max((w.abs() - reference).abs() / w0);
        }
        let centre = uz[0].abs() / w0 - 1.0;
        let soft = inflated(&softer, 161, 8, p).solution.profile("u_z", 0.0)[0].abs();
        let bending = (soft - uz[0].abs()).abs() / w0;
        let (_, lin) = solve(
            &{
                let mut m = membrane.clone();
                m.loads.pressure = p;
                m
            },
            161,
            8,
            Route::Fourier,
        );
        let linear = lin.profile("u_z", 0.0)[0].abs() / w0;
        eprintln!(
            "p a / (E t) = {load:e}: w at the hole {:.5e} against Hencky's w0 {w0:.5e} ({centre:+.2e}), worst {worst:.2e} of w0, {} Newton iterations; D / 100 moves the centre by {bending:.2e} of w0; the linear plate gives {linear:.3e} w0",
            uz[0].abs(),
            inf.history.len()
        );
        assert!(centre.abs() < 1e-3, "centre deflection off by {centre:e}");
        assert!(worst < 1e-3, "deflection profile off by {worst:e} of w0");
        assert!(
            bending < 1e-3,
            "bending moves the centre by {bending:e} of w0"
        );
        assert!(linear > 1e3, "the linear plate gives {linear} w0");
    }
}

/// Large deflection of a clamped circular plate under uniform pressure ([Way] in
/// docs/references.md, whose series solution [T&WK] ch. 13 tabulates): the reference
/// is Way's von Kármán equations solved by `analytical::WayPlate` to 1e-10, itself
/// checked against the linear plate and Hencky's membrane in its unit tests. Plate a = 10, h = 0.01 (a/h = 1000),
/// E = 1e7, nu = 0.3, outer edge clamped; loads `q a^4 / (D h)` = 20, 100 and 400, from
/// nearly linear (w0/h = 0.30, the linear plate 5% deeper) to membrane-dominated
/// (w0/h = 1.94, the linear plate 3.2 times deeper). The meridian cannot reach the
/// axis (the spec refuses r <= 0, and a wall thicker than its distance from the
/// axis), so the plate is an annulus with a hole of radius b = 2 h = a/500 whose edge
/// holds what the axis holds by symmetry: no radial displacement and no slope (`u`
/// and the rotation fixed, `w` free). That guided core changes the centre deflection
/// by relative order `-4 (b/a)^2 ln(a/b)` = -1e-4: holding the slope `theta(b)`
/// of the full plate at zero takes a perturbation `w ~ B ln r` with `B = -theta(b) b`,
/// which at `theta(b) = -q a^2 b / (16 D)` lowers the centre by `B ln(a/b)` against
/// `w0 = q a^4 / (64 D)`; the core's missing load is `4 (b/a)^2` = 2e-5 more. The
/// test measures it: doubling b must move the centre by the estimate's change,
/// 2.5e-4, within a factor of 2 (measured 3e-4; 1e-3 and 3e-4 at b = 8 h, 4 h
/// against 2 h on 401 nodes, the `b^2 ln b` law). Grid 201 x 8; the test measures
/// the discretisation error from 101 to 201 nodes (second order, the 201-node error
/// is a third of the change; on 101, 201, 401 nodes the changes fall by 3.9).
///
/// Newton tolerance 1e-7: a plate in bending is a fourth-order operator, whose
/// residual `K q - f` is computed with a round-off of order `eps (a / dr)^4 / 384`
/// relative to the load (4e-9 measured at 201 nodes: the default 1e-10 cannot be
/// reached). A relative residual of 1e-7 is a load error of 1e-7, far below the
/// tolerance on the deflection.
///
/// Tolerance: the centre deflection within 0.1% of Way's at every load. What
/// separates the shell from Way's plate is the exact (finite-rotation) strains and
/// the follower pressure against von Kármán's moderate rotations and dead load, of
/// relative order (w0/a)^2 and the largest slope squared (the slope reaches about
/// 2 w0/a: 1.5e-5 at w0/h = 1.94), the hole (1e-4) and the grid (2.7e-4 at 201
/// nodes at the smallest load): 4e-4 together. Extrapolated to b = 0 and to an
/// infinitely fine grid, the smallest load's centre is within 1.2e-5 of Way's.
#[test]
fn way_clamped_circular_plate_large_deflection() {
    let (a, e, nu, h) = (10.0f64, 1e7, 0.3, 0.01f64);
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let plate = |b: f64| {
        tire(&format!(
            r#"{{"units":"inch-pound","meridian":{{"chain":{{"start":[{b},0],"segments":[{{"line":{{"to":[{a},0]}}}}]}}}},
            "laminate":{lam},"supports":{{"start":{{"u":"fixed","v":"fixed","w":"free","rotation":"fixed"}},"end":"clamped"}}}}"#,
            lam = isotropic(e, nu, h),
        ))
    };
    let newton = Newton {
        tolerance: 1e-7,
        ..Newton::DEFAULT
    };
    let centre = |t: &Tire, n: usize, p: f64| -> f64 {
        let inf = inflated_with(t, n, 8, p, &newton);
        let uz = inf.solution.profile("u_z", 0.0);
        (uz[0] - uz[n - 1]).abs() / h
    };
    let b = 2.0 * h;
    let (annulus, wider) = (plate(b), plate(2.0 * b));
    for load in [20.0, 100.0, 400.0] {
        let way = WayPlate::new(nu, load, 1).expect("Way's equations solve");
        let p = load * d * h / a.powi(4);
        let w201 = centre(&annulus, 201, p);
        let w101 = centre(&annulus, 101, p);
        let hole = (centre(&wider, 201, p) / w201 - 1.0).abs();
        let ln = |b: f64| 4.0 * (b / a).powi(2) * (a / b).ln();
        let estimate = ln(2.0 * b) - ln(b);
        let grid = ((w201 - w101) / 3.0 / w201).abs();
        let err = w201 / way.centre - 1.0;
        let linear = load / 64.0;
        eprintln!(
            "q a^4 / (D h) = {load}: w0/h carcass {w201:.5} (101 nodes {w101:.5}), Way {:.5} ({err:+.2e}); grid error {grid:.1e}, doubling the hole {hole:.1e} (estimate {estimate:.1e}); linear plate {linear:.4}",
            way.centre
        );
        assert!(err.abs() < 1e-3, "centre deflection off Way's by {err:e}");
        assert!(grid < 5e-4, "discretisation error {grid:e}");
        assert!(
            (0.5..2.0).contains(&(hole / estimate)),
            "doubling the hole moves the centre by {hole:e}, against {estimate:e}"
        );
        assert!(
            linear > 1.04 * way.centre,
            "the linear plate must miss it: {linear} against {}",
            way.centre
        );
    }
}

/// The small-load limit (an identity of docs/references.md: the linear model is the
/// energy's Hessian at the undeformed state, so the nonlinear answer tends to it): the Brewer tire (hinged beads, the reconstructed ABD with its
/// B16, B26 coupling) inflated to 0.4, 0.2 and 0.1 psi on 61 x 180, every
/// displacement of every node against the linear solve of the same pressure. The
/// linear model is the Hessian of the same energy at the undeformed state, so the
/// difference is the second-order term: it must fall by four per halving of the
/// pressure (ratios within 3.9 to 4.1; the third-order term moves them by about
/// 0.04 per doubling of the pressure here). A first-order difference (a load vector or
/// a stiffness that differs from the linear model's) would give ratios near 2. The
/// Brewer wall is strongly nonlinear: the difference is already 0.34% of the answer
/// at 0.1 psi, so the 95 psi answers differ by a factor (crown growth 0.36 in against
/// the linear 1.08 in).
#[test]
fn small_load_limit_is_the_linear_answer() {
    let mut tire = brewer();
    let mut diffs = Vec::new();
    for p in [0.4, 0.2, 0.1] {
        tire.loads.pressure = p;
        let inf = inflated(&tire, 61, 180, p);
        let (_, lin) = solve(&tire, 61, 180, Route::Fourier);
        let (mut d, mut size) = (0.0f64, 0.0f64);
        for name in ["u", "v", "w"] {
            let nl = inf.solution.profile(name, 0.0);
            let li = lin.profile(name, 0.0);
            d = d.max(max_abs(nl.iter().zip(&li).map(|(a, b)| a - b)));
            size = size.max(max_abs(li));
        }
        eprintln!(
            "p = {p}: largest displacement {size:.4e}, nonlinear - linear {d:.4e} ({:.2e})",
            d / size
        );
        diffs.push((d, size));
    }
    for k in 1..diffs.len() {
        let ratio = diffs[k - 1].0 / diffs[k].0;
        assert!(
            (3.9..4.1).contains(&ratio),
            "difference ratio per halving {ratio}"
        );
    }
}

/// A pressure whose load is less than a hundred times the round-off of the
/// undeformed shell's internal forces (1.5e-11 lbf on 31 x 36) is refused by its
/// field before any iteration, naming the linear model, where 3.4e-109 psi was
/// halved twelve times over 21 s to fail with a relative residual of 1e99. A small
/// pressure Newton can resolve still solves to the tolerance: 0.01 psi. (The floor is
/// not a bound on what Newton reaches: Way's plate below converges with a load 2800
/// times its floor.)
#[test]
fn a_load_within_the_round_off_of_the_internal_forces_is_refused_by_its_pressure() {
    let mut tire = brewer();
    let grid = Grid::new(31, 36, "grid").unwrap();
    for p in [3.3931543617329518e-109, 1e-30] {
        tire.loads.pressure = p;
        match inflate(&tire, grid, p, &Newton::DEFAULT, &mut Silent) {
            Err(carcass_core::CoreError::InvalidSpec { field, message }) => {
                assert_eq!(field, "pressure");
                assert!(message.contains("model=linear"), "{message}");
            }
            other => panic!("{p}: {:?}", other.map(|i| i.history.len())),
        }
    }
    tire.loads.pressure = 0.01;
    let inf = inflate(&tire, grid, 0.01, &Newton::DEFAULT, &mut Silent).expect("solves");
    assert!(inf.history.last().unwrap().residual < Newton::DEFAULT.tolerance);
}

/// Grid convergence of the nonlinear inflation (docs/discretisation.md: second order
/// for the scheme's central differences): the Brewer tire at 95 psi on 31, 61,
/// 121, 241 and 481 meridian nodes (the spacing halves each time; n_xi = 180, which an
/// axisymmetric answer does not depend on), crown growth and the axial displacement of
/// the sidewall nodes at 1/6 and 1/3 of the arc. The differences between successive
/// grids must fall by 4 per halving (ratios within 3.5 to 4.5 from the 61-node grid
/// on) and the 61-node crown growth be within 0.5% of the 481-node one.
#[test]
fn brewer_nonlinear_inflation_converges_at_second_order() {
    let tire = brewer();
    let grids = [31usize, 61, 121, 241, 481];
    let mut values: Vec<[f64; 3]> = Vec::new();
    for n in grids {
        let inf = inflated(&tire, n, 180, 95.0);
        let ur = inf.solution.profile("u_r", 0.0);
        let uz = inf.solution.profile("u_z", 0.0);
        let m = n - 1;
        values.push([ur[m / 2], uz[m / 6], uz[m / 3]]);
        eprintln!(
            "{n} nodes: crown growth {:.6}, u_z at 1/6 {:.6}, at 1/3 {:.6}; {} Newton iterations",
            ur[m / 2],
            uz[m / 6],
            uz[m / 3],
            inf.history.len()
        );
    }
    for q in 0..3 {
        let d: Vec<f64> = values.windows(2).map(|w| w[1][q] - w[0][q]).collect();
        let ratios: Vec<f64> = d.windows(2).map(|w| w[0] / w[1]).collect();
        eprintln!("quantity {q}: change ratios per halving {ratios:.2?}");
        for r in &ratios[1..] {
            assert!((3.5..4.5).contains(r), "quantity {q}: ratio {r}");
        }
    }
    let crown = |k: usize| values[k][0];
    let err = (crown(1) / crown(4) - 1.0).abs();
    assert!(
        err < 5e-3,
        "61-node crown growth off the 481-node one by {err:e}"
    );
}

/// The figures of the CalculiX cross-check (`scripts/calculix-inflation.py`, which
/// wrote `scripts/calculix-inflation.expected.json`: CAX8 axisymmetric solids, NLGEOM,
/// pressure on the deformed mid-surface, the Brewer ABD built as a core and two skins).
fn calculix() -> serde_json::Value {
    serde_json::from_str(include_str!("../scripts/calculix-inflation.expected.json"))
        .expect("the CalculiX figures parse")
}

/// Independent FE cross-check, sphere (CalculiX 2.20, CAX8, NLGEOM; the closed sphere
/// R = 10, t = 0.1, E = 1e7, nu = 0.3 at the pressure of a 20% stretch): CalculiX's
/// stretch against the closed form of `analytical::sphere_inflation_stretch`, and
/// carcass's spherical zone (30 to 150 degrees, edges held along the meridian, 81 x 8)
/// against CalculiX's equatorial radial displacement. Tolerance 1e-3 each (both
/// models' bending, (t/R)^2 = 1e-4, and their discretisations).
#[test]
fn calculix_cross_check_sphere_inflation() {
    use carcass_core::analytical::sphere_inflation_stretch;
    let fe = &calculix()["sphere"];
    let f = |k: &str| fe[k].as_f64().unwrap();
    let (r, e, nu, t, p) = (
        f("radius"),
        f("youngs_modulus"),
        f("poisson_ratio"),
        f("thickness"),
        f("pressure"),
    );
    let c = e * t / (1.0 - nu * nu);
    let stretch = sphere_inflation_stretch(p, r, c, nu);
    assert!((stretch - f("exact_stretch")).abs() < 1e-12);
    assert!(
        f("worst_stretch_error") < 1e-3,
        "CalculiX off the closed form"
    );
    let tire = sphere_zone(r, e, nu, t);
    let inf = inflated(&tire, 81, 8, p);
    let ur = inf.solution.profile("u_r", 0.0);
    let equator = ur[40];
    let fe_equator = f("equator_radial_displacement");
    let diff = equator / fe_equator - 1.0;
    eprintln!(
        "sphere at {p:.1}: equator growth carcass {equator:.6}, CalculiX {fe_equator:.6}, exact {:.6} ({diff:+.2e})",
        (stretch - 1.0) * r
    );
    assert!(diff.abs() < 1e-3, "carcass against CalculiX: {diff:e}");
}

/// Independent FE cross-check, the Brewer tire at 95 psi (CalculiX 2.20: the case's
/// meridian and hinged beads, 160 CAX8 elements along the meridian and four through the
/// wall, NLGEOM, pressure on the deformed mid-surface; the spec's A and D built as a
/// core and two skins, `scripts/calculix-inflation.py`). An axisymmetric solid has no
/// twist, so the FE model has no B16, B26; carcass is run on the same ABD without
/// them, on 241 x 180 (its discretisation error there is below 1e-4 of the crown
/// growth, `brewer_nonlinear_inflation_converges_at_second_order`). Tolerance 1% of
/// the crown growth and of the width growth: what separates the models is the solid
/// wall's thickness (0.27 in on a 3.6 in sidewall radius: (t/R)^2 = 0.6%) and
/// transverse shear, and the FE mesh (from 40 to 80 to 160 elements the FE crown
/// growth moves by 0.11% and 0.02%, the width growth, a largest value over nodes, by
/// 0.06% and 0.30%). Measured: +0.44% and +0.85%.
#[test]
fn calculix_cross_check_brewer_inflation() {
    let fe = &calculix()["brewer"];
    let uncoupled = uncoupled_brewer();
    let full = brewer();
    let mut rows = Vec::new();
    for (label, t) in [("without B16, B26", &uncoupled), ("the spec's ABD", &full)] {
        let inf = inflated(t, 241, 180, 95.0);
        let ur = inf.solution.profile("u_r", 0.0);
        let uz = inf.solution.profile("u_z", 0.0);
        let mesh = carcass_core::shell::Mesh::new(t, Grid::new(241, 180, "g").unwrap()).unwrap();
        let crown = (0..241)
            .max_by(|&a, &b| mesh.nodes[a].r.total_cmp(&mesh.nodes[b].r))
            .unwrap();
        let z0: Vec<f64> = mesh.nodes.iter().map(|n| n.z).collect();
        let extent = |z: &[f64]| {
            z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min)
        };
        let z1: Vec<f64> = z0.iter().zip(&uz).map(|(a, b)| a + b).collect();
        rows.push((label, ur[crown], extent(&z1) - extent(&z0)));
    }
    let (fc, fw) = (
        fe["crown_growth"].as_f64().unwrap(),
        fe["section_width_growth"].as_f64().unwrap(),
    );
    for (label, c, w) in &rows {
        eprintln!(
            "Brewer 95 psi, {label}: crown growth {c:.5} (CalculiX {fc:.5}, {:+.2}%), width growth {w:.5} (CalculiX {fw:.5}, {:+.2}%)",
            100.0 * (c / fc - 1.0),
            100.0 * (w / fw - 1.0)
        );
    }
    let (_, c, w) = rows[0];
    assert!((c / fc - 1.0).abs() < 1e-2, "crown growth {c} against {fc}");
    assert!((w / fw - 1.0).abs() < 1e-2, "width growth {w} against {fw}");
}

/// Independent FE cross-check of the loaded tire: the Brewer tire at 95 psi on a rigid
/// flat frictionless road (CalculiX 2.20: a quarter of the tire in 2880 C3D20R bricks,
/// the inflation check's wall, NLGEOM, face-to-face penalty contact on the wall's outer
/// face; `scripts/calculix-contact.py`), at the two deflections the FE run reached.
/// carcass is run on the same ABD without B16, B26 (which the FE wall lacks), its
/// contact surface on the outer face (`tread_offset` the half-thickness), 61 x 180.
/// Bounds, each with the measured value: the load within 3% (-1.7%, -2.1%); the patch
/// area within 8% (+5.2%, +1.5%) and the mean contact pressure within 8% (-6.6%,
/// -3.6%), carcass's area being its contact nodes' tributary cells (0.53 x 0.28 in at
/// the crown); the FE patch's width between carcass's contact nodes' extent and their
/// cells' (it is, at both), and its length within one cell (2 degrees of the free
/// radius) of the nodes' extent (+0.4%, +3.3% of it). What separates the models (the
/// solid wall's thickness and transverse shear, where across the wall the pressure
/// acts, the penalty, carcass's contact offset along the inflated normal) is in the
/// README, with the FE mesh study (S8R shells to 96 x 30, whose last halving of the
/// meridian's elements moved the load by 0.1%; carcass is 1.3% and 1.8% below it).
#[test]
fn calculix_cross_check_brewer_on_the_road() {
    use carcass_core::contact::Drive;
    use carcass_core::nonlinear::contact::{LinearSolver, NonlinearRoad, RoadSetup};
    let fe: serde_json::Value =
        serde_json::from_str(include_str!("../scripts/calculix-contact.expected.json"))
            .expect("the CalculiX figures parse");
    let tire = uncoupled_brewer();
    let answers = fe["answers"].as_array().expect("FE answers");
    let deepest = answers
        .iter()
        .map(|a| a["deflection"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let road = NonlinearRoad::build(
        &tire,
        fe["pressure"].as_f64().unwrap(),
        &RoadSetup {
            grid: Grid::new(61, 180, "grid").unwrap(),
            tread_offset: 0.135,
            max_deflection: 1.2 * deepest,
            newton: Newton::DEFAULT,
            solver: LinearSolver::Reduced,
        },
        &mut Silent,
    )
    .expect("builds");
    let cell = road.free_radius * road.mesh.circ.dxi;
    for a in answers {
        let f = |k: &str| a[k].as_f64().unwrap();
        let d = f("deflection");
        let s = road.solve(Drive::Deflection(d)).expect("settles");
        let patch = road.patch(&s);
        let extent = |v: &dyn Fn(&carcass_core::contact::PatchNode) -> f64| {
            let (lo, hi) = patch
                .nodes
                .iter()
                .map(v)
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            hi - lo
        };
        let (node_length, node_width) = (extent(&|n| n.along), extent(&|n| n.across));
        let rel = |ours: f64, theirs: f64| ours / theirs - 1.0;
        eprintln!(
            "{d:.4} in: load {:.1} lbf (CalculiX {:.1}, {:+.2}%), area {:.2} in^2 ({:.2}, {:+.2}%), \
             mean pressure {:.1} psi ({:.1}, {:+.2}%), length {:.2} / nodes {node_length:.2} in ({:.2}), \
             width {:.2} / nodes {node_width:.2} in ({:.2})",
            s.load,
            f("load"),
            100.0 * rel(s.load, f("load")),
            patch.area,
            f("patch_area"),
            100.0 * rel(patch.area, f("patch_area")),
            patch.mean_pressure,
            f("mean_pressure"),
            100.0 * rel(patch.mean_pressure, f("mean_pressure")),
            patch.length,
            f("patch_length"),
            patch.width,
            f("patch_width"),
        );
        assert!(rel(s.load, f("load")).abs() < 0.03, "load at {d}");
        assert!(rel(patch.area, f("patch_area")).abs() < 0.08, "area at {d}");
        assert!(
            rel(patch.mean_pressure, f("mean_pressure")).abs() < 0.08,
            "mean contact pressure at {d}"
        );
        let width = f("patch_width");
        assert!(
            node_width <= width && width <= patch.width,
            "width {width} against the nodes' {node_width} and the cells' {}",
            patch.width
        );
        assert!(
            (f("patch_length") - node_length).abs() < cell,
            "length {} against the nodes' {node_length}",
            f("patch_length")
        );
    }
}
