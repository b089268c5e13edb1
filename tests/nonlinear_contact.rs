//! The geometrically nonlinear tire on a flat road: every answer's own checks, the
//! two drives against each other, and the behaviour measured tires show: a mean
//! contact pressure near the inflation pressure with a patch that grows with the load
//! ([Clark] in docs/references.md; here between 0.5 and 1.5 times the inflation
//! pressure at 1 and 2 in), and a vertical stiffness that grows nearly in proportion
//! to the pressure ([Rhyne]; here the stiffness at 150 psi at least 1.5 times the one
//! at 50 psi at the same load, where the pressure ratio is 3).

mod common;

use carcass_core::contact::Drive;
use carcass_core::grid::Grid;
use carcass_core::nonlinear::contact::{LinearSolver, LoadedState, NonlinearRoad, RoadSetup};
use carcass_core::nonlinear::{Newton, StepSolve};
use carcass_core::progress::Silent;
use common::*;

fn road(pressure: f64, max_deflection: f64) -> NonlinearRoad {
    road_on(Grid::new(31, 90, "grid").unwrap(), pressure, max_deflection)
}

fn road_on(grid: Grid, pressure: f64, max_deflection: f64) -> NonlinearRoad {
    NonlinearRoad::build(
        &brewer(),
        pressure,
        &RoadSetup {
            grid,
            tread_offset: 0.0,
            max_deflection,
            newton: Newton::DEFAULT,
            solver: LinearSolver::Reduced,
        },
        &mut Silent,
    )
    .expect("nonlinear contact builds")
}

/// The checks every loaded answer must pass: Newton's residual, the deformed
/// configuration's equilibrium (bead reactions + road + pressure), no node of the grid
/// in the road, no tensile contact force.
fn checked(road: &NonlinearRoad, drive: Drive) -> LoadedState {
    let s = road.solve(drive).expect("settles");
    assert!(s.residual < 1e-9, "Newton residual {}", s.residual);
    assert!(
        s.equilibrium.error < 1e-8,
        "equilibrium {}",
        s.equilibrium.error
    );
    assert!(
        s.max_penetration <= 1e-9 * road.free_radius,
        "penetration {}",
        s.max_penetration
    );
    assert!(
        s.forces.iter().all(|f| *f >= 0.0),
        "a tensile contact force"
    );
    // The wheel carries what the road carries: bead reactions and the pressure on
    // the rim against the road's force, within 1e-8 of the load.
    let patch = road.patch(&s);
    assert!(
        patch.force_balance_error < 1e-8,
        "axle against road: {}",
        patch.force_balance_error
    );
    assert!((patch.contact_force - s.load).abs() <= 1e-12 * s.load);
    // The history says what each iteration cost: a request holds no factorization
    // when it starts, so its first step factorizes, unless it asked for a settled
    // state of the table, which is its own answer at once; only its last record is
    // the converged check, below the Newton tolerance.
    let (first, last) = (s.history.first().unwrap(), s.history.last().unwrap());
    if s.history.len() == 1 {
        assert!(road.table_deflections().contains(&s.deflection));
    } else {
        assert_eq!(first.solve, StepSolve::Factorized, "{:?}", s.history);
    }
    assert_eq!(last.solve, StepSolve::None, "{:?}", s.history);
    assert!(last.residual < Newton::DEFAULT.tolerance, "{:?}", s.history);
    let steps = &s.history[..s.history.len() - 1];
    assert!(steps
        .iter()
        .all(|h| h.solve != StepSolve::None && h.step == 1.0));
    s
}

/// Mean contact pressure: load over the patch's tributary area.
fn mean_pressure(road: &NonlinearRoad, s: &LoadedState) -> (f64, usize) {
    let (mut area, mut nodes) = (0.0, 0);
    for (c, f) in road.candidates.iter().zip(&s.forces) {
        if *f > 0.0 {
            area += c.area;
            nodes += 1;
        }
    }
    (s.load / area, nodes)
}

#[test]
fn brewer_carries_its_load_at_a_contact_pressure_near_its_inflation_pressure() {
    let p = 95.0;
    let road = road(p, 2.0);
    let mut last_nodes = 0;
    for d in [0.5, 1.0, 2.0] {
        let s = checked(&road, Drive::Deflection(d));
        let (mean, nodes) = mean_pressure(&road, &s);
        eprintln!(
            "delta {d}: load {:.1} lbf, stiffness {:.1} lbf/in, {nodes} nodes, mean contact pressure {:.1} psi ({:.2} p), {} iterations",
            s.load,
            s.stiffness,
            mean,
            mean / p,
            s.history.len()
        );
        if d >= 1.0 {
            assert!(
                (0.5..=1.5).contains(&(mean / p)),
                "mean contact pressure {mean} at {d} in"
            );
        }
        assert!(nodes > last_nodes, "the patch widens with load");
        last_nodes = nodes;
        if d == 1.0 {
            // The load drive lands on the deflection that carries that load.
            let by_load = checked(&road, Drive::Load(s.load));
            assert!(
                (by_load.deflection - d).abs() < 1e-8 * d,
                "load {} gives deflection {}",
                s.load,
                by_load.deflection
            );
            assert!((by_load.stiffness - s.stiffness).abs() < 1e-6 * s.stiffness);
        }
    }
}

#[test]
fn brewer_vertical_stiffness_rises_with_pressure() {
    let load = 2000.0;
    let stiffness = |p: f64, window: f64| {
        let s = checked(&road(p, window), Drive::Load(load));
        eprintln!(
            "{p} psi: deflection {:.3} in at {load} lbf, stiffness {:.1} lbf/in",
            s.deflection, s.stiffness
        );
        s.stiffness
    };
    let (soft, hard) = (stiffness(50.0, 1.6), stiffness(150.0, 0.8));
    assert!(
        hard >= 1.5 * soft,
        "150 psi: {hard} lbf/in, 50 psi: {soft} lbf/in"
    );
}

/// A road answer is the tire at a pressure: the spec's other loads (here a spin) do
/// not enter it, as they do not enter the linear prepared contact.
#[test]
fn the_road_answer_is_the_tire_at_its_pressure_alone() {
    let grid = Grid::new(21, 36, "grid").unwrap();
    let setup = RoadSetup {
        grid,
        tread_offset: 0.0,
        max_deflection: 0.6,
        newton: Newton::DEFAULT,
        solver: LinearSolver::Reduced,
    };
    let build = |tire: &carcass_core::tire::Tire| {
        NonlinearRoad::build(tire, 95.0, &setup, &mut Silent)
            .expect("builds")
            .solve(Drive::Deflection(0.5))
            .expect("settles")
    };
    let plain = brewer();
    let mut spinning = brewer();
    spinning.loads.spin = Some(carcass_core::tire::Spin {
        omega: 200.0,
        areal_mass: 1e-4,
    });
    let (a, b) = (build(&plain), build(&spinning));
    assert_eq!(a.load, b.load, "spin changed the road answer");
    assert!(a.load > 0.0);
}

/// The vertical stiffness an answer reports is the tangent of its load-deflection
/// curve: the central difference of the load over a deflection step that keeps the
/// patch (the same active nodes on both sides), to the difference's own accuracy.
/// This holds the rates to the settled state's own tangent, though the factorization
/// Newton last made is of a tangent a few steps before it.
#[test]
fn the_vertical_stiffness_is_the_slope_of_the_load_deflection_curve() {
    stiffness_is_the_slope(&road(95.0, 1.2), 1.0);
}

/// The answer at deflection `d`, whose stiffness is asserted to be the central
/// difference of the load over `d -+ 1e-5` in (a step that keeps the patch, also
/// asserted) within 1e-4.
fn stiffness_is_the_slope(road: &NonlinearRoad, d: f64) -> LoadedState {
    let h = 1e-5;
    let (at, minus, plus) = (
        checked(road, Drive::Deflection(d)),
        checked(road, Drive::Deflection(d - h)),
        checked(road, Drive::Deflection(d + h)),
    );
    let patch = |s: &LoadedState| s.forces.iter().map(|f| *f > 0.0).collect::<Vec<bool>>();
    assert_eq!(patch(&minus), patch(&plus), "the step changed the patch");
    assert!(minus.load < at.load && at.load < plus.load);
    let slope = (plus.load - minus.load) / (2.0 * h);
    eprintln!(
        "at {d} in: stiffness {:.6} lbf/in, central difference {slope:.6} lbf/in",
        at.stiffness
    );
    assert!(
        (at.stiffness - slope).abs() < 1e-4 * at.stiffness,
        "stiffness {} against the slope {slope}",
        at.stiffness
    );
    at
}

/// At an axisymmetric state the node fields taken in space on the whole grid
/// (`nonlinear::fields`) are the nonlinear inflation's own, whose strains are taken on
/// harmonic 0: every quantity at every station, to round-off.
#[test]
fn fields_on_the_grid_of_the_inflated_state_are_the_inflations() {
    use carcass_core::nonlinear::fields::node_fields;
    use carcass_core::solution::QUANTITIES;
    let tire = brewer();
    let grid = Grid::new(21, 24, "grid").unwrap();
    let inflation = carcass_core::nonlinear::inflation::inflate(
        &tire,
        grid,
        95.0,
        &Newton::DEFAULT,
        &mut Silent,
    )
    .unwrap();
    let mesh = carcass_core::shell::Mesh::new(&tire, grid).unwrap();
    let q: Vec<f64> = (0..grid.n_xi)
        .flat_map(|_| inflation.state.iter().copied())
        .collect();
    let (ours, theirs) = (
        node_fields(&mesh, &q).to_grid(),
        inflation.solution.fields.to_grid(),
    );
    let (n_phi, nq) = (grid.n_phi, QUANTITIES.len());
    for (k, name) in QUANTITIES.iter().enumerate() {
        let at = |j: usize, i: usize| j * nq * n_phi + k * n_phi + i;
        let scale = max_abs((0..n_phi).map(|i| theirs[at(0, i)])).max(1e-300);
        for j in 0..grid.n_xi {
            for i in 0..n_phi {
                let (a, b) = (ours[at(j, i)], theirs[at(j, i)]);
                assert!(
                    (a - b).abs() <= 1e-9 * scale,
                    "{name} at node {i}, station {j}: {a} against {b}"
                );
            }
        }
    }
}

/// Around the circumference the fields' harmonic route is the spatial recipe: on a
/// state that is not axisymmetric (harmonics 0 to 3, rotations of order one), a
/// node's hoop strain is the mean of its two hoop edges' Green-Lagrange strains, and
/// its displacements are the state's own, at every station.
#[test]
fn fields_of_a_general_state_are_its_strains_in_space() {
    use carcass_core::nonlinear::fields::node_fields;
    use carcass_core::shell::{dof, field};
    use carcass_core::solution::{quantity, QUANTITIES};
    let tire = brewer();
    let grid = Grid::new(15, 12, "grid").unwrap();
    let mesh = carcass_core::shell::Mesh::new(&tire, grid).unwrap();
    let (n_xi, nd, n_phi) = (grid.n_xi, mesh.n_dof(), grid.n_phi);
    let q: Vec<f64> = (0..n_xi * nd)
        .map(|g| {
            let (j, p) = (g / nd, g % nd);
            let xi = mesh.circ.xi(j);
            0.3 * (0.37 * p as f64).sin()
                * (1.0 + 0.5 * (xi + p as f64).cos() + 0.2 * (3.0 * xi).sin())
        })
        .collect();
    let fields = node_fields(&mesh, &q).to_grid();
    let strains = field::strains(&mesh, &q);
    let scheme = &mesh.scheme;
    let (n_loc, nq) = (scheme.locations.len(), QUANTITIES.len());
    let value =
        |name: &str, j: usize, i: usize| fields[j * nq * n_phi + quantity(name) * n_phi + i];
    let mut largest: f64 = 0.0;
    for j in 0..n_xi {
        let prev = (j + n_xi - 1) % n_xi;
        for i in 0..n_phi {
            let hoop = scheme.first_hoop + i;
            let want = 0.5
                * (strains[j * n_loc + hoop].values[0] + strains[prev * n_loc + hoop].values[0]);
            let got = value("eps_xi", j, i);
            largest = largest.max(want.abs());
            assert!(
                (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "eps_xi at node {i}, station {j}: {got} against {want}"
            );
            for (c, name) in ["u", "v", "w"].into_iter().enumerate() {
                let (got, want) = (value(name, j, i), q[j * nd + dof(i, c)]);
                assert!(
                    (got - want).abs() <= 1e-12,
                    "{name} at node {i}, station {j}"
                );
            }
        }
    }
    assert!(largest > 1e-2, "a state of finite strain: {largest}");
}

/// The loaded profile of the nonlinear answer, through the contact centre (xi = 0), on
/// the converged deformed state: its contact-centre node sits on the road within the
/// solver's gap tolerance (1e-9 of the free radius), no node of it is beyond the road,
/// the road's deflection is the crown's radial displacement against the inflated
/// free shape, its hoop strain at the contact centre is the Green-Lagrange strain
/// of the deformed hoop radius, and on a laminate without B16, B26 it is symmetric
/// about the equatorial plane (u_r, the strains and the resultants even, u_z odd).
#[test]
fn the_loaded_profile_sits_on_the_road_and_is_symmetric() {
    let tire = uncoupled_brewer();
    let grid = Grid::new(21, 60, "grid").unwrap();
    let road = NonlinearRoad::build(
        &tire,
        95.0,
        &RoadSetup {
            grid,
            tread_offset: 0.0,
            max_deflection: 1.0,
            newton: Newton::DEFAULT,
            solver: LinearSolver::Reduced,
        },
        &mut Silent,
    )
    .expect("builds");
    let s = checked(&road, Drive::Deflection(0.8));
    let sol = road.solution(&s);
    assert!(
        sol.backward_error < 1e-9,
        "backward error {}",
        sol.backward_error
    );
    let n = grid.n_phi;
    let mesh = &road.mesh;
    let ur = sol.profile("u_r", 0.0);
    let uz = sol.profile("u_z", 0.0);
    let r: Vec<f64> = (0..n).map(|i| mesh.nodes[i].r + ur[i]).collect();
    let tol = 1e-9 * road.free_radius;
    let crown = n / 2;
    assert!(
        (r[crown] - s.loaded_radius).abs() <= tol,
        "contact centre at r = {} against the road at {}",
        r[crown],
        s.loaded_radius
    );
    for (i, x) in r.iter().enumerate() {
        assert!(*x <= s.loaded_radius + tol, "node {i} beyond the road: {x}");
    }
    // The inflated crown's own radius less the deflection is where the road put it.
    let inflated_ur = road.inflation.solution.profile("u_r", 0.0);
    let inflated = mesh.nodes[crown].r + inflated_ur[crown];
    assert!((inflated - r[crown] - s.deflection).abs() <= tol);
    // The hoop strain at the contact centre: the node's two hoop chords, from
    // station -1 to 0 and 0 to 1, are mirror images; each strains by
    // (|x_1 - x_0|^2 - |X_1 - X_0|^2) / (2 r^2 S^2), S = 2 sin(h / 2) the unit
    // circle's chord over a step (`circumferential`).
    let x = |j: usize| carcass_core::nonlinear::statics::position(mesh, &s.state, j, crown);
    let xr = |j: usize| {
        carcass_core::nonlinear::statics::position(mesh, &vec![0.0; s.state.len()], j, crown)
    };
    let (r0, chord) = (mesh.nodes[crown].r, 2.0 * (0.5 * mesh.circ.dxi).sin());
    let hoop = ((x(1) - x(0)).norm_squared() - (xr(1) - xr(0)).norm_squared())
        / (2.0 * (r0 * chord).powi(2));
    let eps_xi = sol.profile("eps_xi", 0.0)[crown];
    assert!(
        (eps_xi - hoop).abs() <= 1e-9 * hoop.abs(),
        "eps_xi {eps_xi} against the deformed chord's {hoop}"
    );
    // Symmetric about the equator, to what the section itself is: the case gives its
    // arcs' centres and ends to 1e-6 in, and its nodes are mirror images to 1.1e-6
    // in (measured); the loaded fields' asymmetry is up to 4.3e-6 of their largest
    // value (k_phi; the inflated state's 6.4e-6), the same with Newton converged
    // to 1e-13.
    for name in [
        "u_r", "eps_phi", "eps_xi", "k_phi", "n_phi", "n_xi", "m_phi",
    ] {
        let v = sol.profile(name, 0.0);
        let scale = max_abs(v.iter().copied());
        assert!(scale > 0.0, "{name} is zero");
        for i in 0..n {
            assert!(
                (v[i] - v[n - 1 - i]).abs() <= 1e-5 * scale,
                "{name} at nodes {i} and {}: {} against {}",
                n - 1 - i,
                v[i],
                v[n - 1 - i]
            );
        }
    }
    let scale = max_abs(uz.iter().copied());
    for i in 0..n {
        assert!(
            (uz[i] + uz[n - 1 - i]).abs() <= 1e-5 * scale,
            "u_z at node {i}"
        );
    }
    // Where the road carries the inflation pressure, the membrane no longer has to:
    // the hoop force at the contact centre drops well below the inflated one.
    let (loaded, free) = (
        sol.profile("n_xi", 0.0)[crown],
        road.inflation.solution.profile("n_xi", 0.0)[crown],
    );
    eprintln!(
        "contact centre: u_r {:.4} in, eps_xi {:.3e}, n_xi {:.1} lb/in (inflated {:.1})",
        ur[crown], eps_xi, loaded, free
    );
    assert!(
        loaded < 0.5 * free,
        "hoop force {loaded} against the inflated {free}"
    );
}

/// The default linear algebra against a second one on the same equations. The
/// default solves each Newton step on the reduced tangent's Cholesky, reuses a
/// factorization for chord steps, and finds a step's active set on it by trial
/// steps through a border of the normals whose status changed; the saddle-point LU
/// (the fallback where the reduced tangent is not positive definite, and the
/// reference) solves every step's system `[K A^T; A 0]` with pivoting and never
/// borders. Both settle to the same states, on the grid of the memory bound's test:
/// the load, the deflection and the stiffness within 1e-9 (measured, with the
/// reduced tangent factorized in single precision: the loads at most 6.2e-12
/// apart, the stiffnesses 3.2e-10, both at 0.9 in) and every contact force
/// within 1e-6 of the largest.
/// (In debug builds every reduced solve is also checked against the system it
/// solved, bordered or not.)
#[test]
fn the_saddle_point_lu_settles_where_the_bordered_cholesky_does() {
    let grid = Grid::new(21, 36, "grid").unwrap();
    let build = |solver| {
        let setup = RoadSetup {
            grid,
            tread_offset: 0.0,
            max_deflection: 1.0,
            newton: Newton::DEFAULT,
            solver,
        };
        NonlinearRoad::build(&brewer(), 95.0, &setup, &mut Silent).expect("builds")
    };
    let (cholesky, lu) = (
        build(LinearSolver::Reduced),
        build(LinearSolver::SaddlePoint),
    );
    assert!(
        cholesky.saddle_point_bytes().is_none() && lu.saddle_point_bytes().is_some(),
        "which factorization ran"
    );
    for drive in [
        Drive::Deflection(0.3),
        Drive::Deflection(0.6),
        Drive::Deflection(0.9),
        Drive::Load(1500.0),
    ] {
        let (a, b) = (checked(&cholesky, drive), checked(&lu, drive));
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
        eprintln!(
            "{drive:?}: LU against Cholesky: load {:.1e}, stiffness {:.1e} relative",
            (b.load - a.load).abs() / a.load,
            (b.stiffness - a.stiffness).abs() / a.stiffness
        );
        assert!(
            close(b.load, a.load),
            "{drive:?}: load {} by LU, {} by Cholesky",
            b.load,
            a.load
        );
        assert!(
            close(b.deflection, a.deflection),
            "{drive:?}: deflection {} by LU, {} by Cholesky",
            b.deflection,
            a.deflection
        );
        assert!(
            close(b.stiffness, a.stiffness),
            "{drive:?}: stiffness {} by LU, {} by Cholesky",
            b.stiffness,
            a.stiffness
        );
        let largest = a.forces.iter().fold(0.0f64, |m, f| m.max(*f));
        for (fa, fb) in a.forces.iter().zip(&b.forces) {
            assert!(
                (fa - fb).abs() <= 1e-6 * largest,
                "{drive:?}: force {fb} by LU, {fa} by Cholesky"
            );
        }
    }
}

/// A settled state of the table asked for again is its own answer: no Newton step,
/// and the rate kept with it is the slope of the load-deflection curve there (the
/// central difference of two answers settled from elsewhere).
#[test]
fn a_state_of_the_table_is_its_own_answer() {
    let road = road_on(Grid::new(21, 36, "grid").unwrap(), 95.0, 1.0);
    let table = road.table_deflections();
    let d = table[table.len() / 2];
    assert!(0.0 < d && d < 1.0, "an inner state of {table:?}");
    let at = stiffness_is_the_slope(&road, d);
    assert_eq!(at.history.len(), 1, "{:?}", at.history);
    assert_eq!(at.deflection, d);
}

/// A sweep whose answers each start from the one before (its settled state and last
/// factorization, `NonlinearRoad::solve_from`) reaches the answers each started
/// alone from the table reaches, to Newton's tolerance, on fewer factorizations.
#[test]
fn a_sweep_from_answer_to_answer_settles_where_each_alone_does() {
    // On 21 x 36 a node entering the patch changes the tangent too much for the
    // answer before's factorization to serve (the same count of factorizations
    // either way); on this grid it spares some (10 of 13 measured).
    let road = road(95.0, 2.0);
    let drives: Vec<Drive> = (1..=9)
        .map(|k| Drive::Deflection(0.1 * k as f64))
        .chain([Drive::Load(1500.0), Drive::Load(1600.0)])
        .collect();
    let factorized = |s: &LoadedState| {
        s.history
            .iter()
            .filter(|h| h.solve == StepSolve::Factorized)
            .count()
    };
    let (mut warm, mut alone, mut swept, mut started_warm) = (None, 0, 0, 0);
    for drive in drives {
        let a = checked(&road, drive);
        let b = road.solve_from(drive, &mut warm).expect("settles");
        assert!(warm.is_some(), "an answer leaves its state");
        assert!(b.residual < 1e-9 && b.equilibrium.error < 1e-8);
        assert!(b.max_penetration <= 1e-9 * road.free_radius);
        assert!(b.forces.iter().all(|f| *f >= 0.0));
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-8 * y.abs();
        eprintln!(
            "{drive:?}: swept against alone: load {:.1e}, stiffness {:.1e} relative; \
             factorizations {} against {}",
            (b.load - a.load).abs() / a.load,
            (b.stiffness - a.stiffness).abs() / a.stiffness,
            factorized(&b),
            factorized(&a)
        );
        assert!(
            close(b.load, a.load),
            "{drive:?}: load {} against {}",
            b.load,
            a.load
        );
        assert!(close(b.deflection, a.deflection), "{drive:?}: deflection");
        assert!(
            close(b.stiffness, a.stiffness),
            "{drive:?}: stiffness {} against {}",
            b.stiffness,
            a.stiffness
        );
        alone += factorized(&a);
        swept += factorized(&b);
        started_warm += usize::from(b.history[0].solve == StepSolve::Chord);
    }
    assert!(
        started_warm > 0,
        "no answer started on the one before's factorization"
    );
    assert!(
        swept < alone,
        "{swept} factorizations swept against {alone} alone"
    );
}
