//! The memory bounds (`carcass_core::grid::memory`, `carcass::report::report_bytes`,
//! the service's `input::*_bytes`) against what each route really allocates, on a
//! table of grid shapes: long meridian, long circumference and square grids, through
//! the inflation route at each detail, a solve job of point loads on both routes,
//! the axle force with its loaded profile, and the nonlinear road with an answer
//! and its loaded profile.
//!
//! This test binary counts every allocation (a global allocator over the system's
//! that keeps the bytes live and their peak), so "measured" is the heap's peak above
//! what was live before the route ran, exactly, whatever the machine; one test runs
//! the table, so no other test's allocations mix in. What the allocator itself adds
//! on top (its arenas and fragmentation) is the resident-set check of
//! `scripts/memory-churn.py`.

mod common;

use carcass::report::{AxleReport, Detail, SolveReport};
use carcass::service::input::{axle_bytes, inflation_bytes, nonlinear_axle_bytes, solve_job_bytes};
use carcass_core::contact::{ContactSetup, Drive, RoadContact, WindowBounds};
use carcass_core::grid::memory::{contact_window_bytes, sum};
use carcass_core::grid::{Grid, Route};
use carcass_core::nonlinear::contact::{LinearSolver, NonlinearRoad, RoadSetup};
use carcass_core::nonlinear::Newton;
use carcass_core::progress::Silent;
use carcass_core::solution::Solution;
use carcass_core::solve::System;
use carcass_core::tire::{Loads, PointLoad, Tire};
use carcass_core::CoreError;
use std::alloc::{GlobalAlloc, Layout, System as Heap};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let live = LIVE.fetch_add(bytes, Relaxed) + bytes;
    PEAK.fetch_max(live, Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { Heap.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { Heap.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { Heap.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        let q = unsafe { Heap.realloc(p, layout, size) };
        if !q.is_null() {
            // Counted as the new block allocated before the old one is freed, which
            // is what a moving realloc holds at its peak.
            grew(size);
            LIVE.fetch_sub(layout.size(), Relaxed);
        }
        q
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The tests of this binary measure one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The peak of the heap above what was live when `run` started, and `run`'s value.
fn measured<T>(run: impl FnOnce() -> T) -> (u64, T) {
    let start = LIVE.load(Relaxed);
    PEAK.store(start, Relaxed);
    let value = run();
    ((PEAK.load(Relaxed) - start) as u64, value)
}

/// Two radial point loads on the crown, opposite each other: every harmonic loaded.
fn pinched(tire: &Tire) -> Loads {
    let s = 0.5 * tire.meridian.length();
    let point = |xi: f64| PointLoad {
        s,
        xi,
        force: [0.0, 0.0, 100.0],
    };
    Loads {
        points: vec![point(0.0), point(std::f64::consts::PI)],
        ..Loads::default()
    }
}

struct Row {
    what: String,
    measured: u64,
    bound: u64,
}

fn mib(b: u64) -> f64 {
    b as f64 / (1 << 20) as f64
}

/// Every route on every shape allocates at most its bound. Shapes: long meridian
/// (801 x 3, 401 x 5), long circumference (5 x 4000, 5 x 1201 with a prime
/// factor the FFT does by Bluestein's algorithm), square (61 x 60, 31 x 36); the
/// direct route on grids of seconds in a debug build.
#[test]
fn every_route_allocates_within_its_memory_bound_on_every_grid_shape() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let tire = common::brewer();
    let pressure = Loads::pressure(95.0);
    let mut rows: Vec<Row> = Vec::new();
    let fourier = [(801, 3), (401, 5), (5, 4000), (5, 1201), (61, 60), (31, 36)];
    for &(n_phi, n_xi) in &fourier {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        for detail in [Detail::Summary, Detail::Profile, Detail::Full] {
            let (m, json) = measured(|| {
                let system = System::build(&tire, grid, Route::Fourier, &mut Silent).unwrap();
                let sol = Solution::solve(&system, &pressure)
                    .unwrap()
                    .within_strain_range(&system, &pressure)
                    .unwrap();
                let report = SolveReport::new(&system, tire.units, 95.0, &sol, detail);
                carcass::finite::to_json(&report).unwrap().len()
            });
            assert!(json > 0);
            rows.push(Row {
                what: format!("{n_phi} x {n_xi} fourier inflation {detail:?}"),
                measured: m,
                bound: inflation_bytes(&tire, &grid, Route::Fourier, detail),
            });
        }
    }
    let loads = pinched(&tire);
    let jobs = [
        (Route::Fourier, 401, 5),
        (Route::Fourier, 5, 1201),
        (Route::Fourier, 61, 60),
        (Route::Direct, 201, 5),
        (Route::Direct, 5, 400),
        (Route::Direct, 31, 36),
        (Route::Direct, 21, 72),
    ];
    for &(route, n_phi, n_xi) in &jobs {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        let (m, _) = measured(|| {
            let system = System::build(&tire, grid, route, &mut Silent).unwrap();
            let sol = Solution::solve(&system, &loads)
                .unwrap()
                .within_strain_range(&system, &loads)
                .unwrap();
            let report = SolveReport::new(&system, tire.units, 0.0, &sol, Detail::Profile);
            let json = carcass::finite::to_json_string(&report).unwrap();
            carcass::service::store::codec::encode(&json, usize::MAX)
                .unwrap()
                .len()
        });
        rows.push(Row {
            what: format!("{n_phi} x {n_xi} {} solve job, point loads", route.name()),
            measured: m,
            bound: solve_job_bytes(&tire, &grid, route, &loads, Detail::Profile),
        });
    }
    let window = WindowBounds::of(&tire);
    for &(n_phi, n_xi) in &[(121, 36), (31, 360), (61, 90)] {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        let setup = ContactSetup {
            grid,
            route: Route::Fourier,
            tread_offset: 0.0,
            max_deflection: window.default,
        };
        let (m, (candidates, nodes)) = measured(|| {
            let rc = RoadContact::build_within(&tire, 95.0, &setup, u64::MAX, &mut Silent).unwrap();
            let c = rc.solve(Drive::Load(3000.0)).unwrap();
            let increment = rc.increment(&c).unwrap();
            let report = AxleReport::new(&rc, &c, tire.units).with_profile(&rc, &c, &increment);
            assert!(!carcass::finite::to_json(&report).unwrap().is_empty());
            let mut nodes: Vec<usize> = rc.candidates.iter().map(|c| c.i).collect();
            nodes.sort_unstable();
            nodes.dedup();
            (rc.candidates.len() as u64, nodes.len() as u64)
        });
        rows.push(Row {
            what: format!("{n_phi} x {n_xi} axle force with profile, {candidates} candidates"),
            measured: m,
            bound: sum(&[
                axle_bytes(&tire, &grid, Route::Fourier),
                contact_window_bytes(&grid, candidates, nodes),
            ]),
        });
    }
    check(&rows);
}

/// Asserts every row within its bound, and the bound within eight times the row's
/// measure (of at least 4 MiB), printing the table when one is not.
fn check(rows: &[Row]) {
    let table: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{}: measured {:.2} MiB, bound {:.2} MiB ({:.2}x)",
                r.what,
                mib(r.measured),
                mib(r.bound),
                r.bound as f64 / r.measured as f64
            )
        })
        .collect();
    let table = table.join("\n");
    eprintln!("{table}");
    for r in rows {
        assert!(r.measured <= r.bound, "over its bound: {}\n{table}", r.what);
        // A bound many times what is used would refuse grids that fit: keep it tight.
        assert!(
            r.bound <= 8 * r.measured.max(4 << 20),
            "loose: {}\n{table}",
            r.what
        );
    }
}

/// A system's cache weight (`System::bytes`) covers what it really holds: the heap
/// still live once it is built, whatever the shape and route (before the mesh was
/// counted, a long meridian system weighed half of what it held).
#[test]
fn a_systems_cache_weight_covers_what_it_holds() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let tire = common::brewer();
    for (route, n_phi, n_xi) in [
        (Route::Fourier, 801, 3),
        (Route::Fourier, 5, 2000),
        (Route::Fourier, 61, 90),
        (Route::Direct, 201, 5),
        (Route::Direct, 31, 36),
    ] {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        // A first build leaves this thread's buffers behind (the dense kernels'
        // packing space), which belong to no system.
        drop(System::build(&tire, grid, route, &mut Silent).unwrap());
        let start = LIVE.load(Relaxed);
        let system = System::build(&tire, grid, route, &mut Silent).unwrap();
        let held = (LIVE.load(Relaxed) - start) as u64;
        let weight = system.bytes() as u64;
        // The direct factor's weight is counted from the matrix's entries (faer does
        // not report its fill): above what it holds, within a few times.
        let slack = match route {
            Route::Fourier => 2,
            Route::Direct => 5,
        };
        assert!(
            held <= weight && weight <= slack * held,
            "{n_phi} x {n_xi} {}: holds {held} B, weighs {weight} B",
            route.name()
        );
    }
}

/// The nonlinear road (the nonlinear inflation and the walk over its window with its
/// table of settled states) and one answer on it with its loaded fields and report
/// allocate within the bound a nonlinear sweep is admitted on, on a long meridian, a
/// long circumference and a square grid, by the default linear solver (Cholesky of
/// the reduced tangent). The factor's fill on larger grids, the loaded tire's
/// 61 x 180 among them, is bounded in `solve::ordering`'s tests. The saddle-point
/// LU, the fallback where the reduced tangent is not positive definite, adds its
/// own share, checked when it is first needed
/// (`a_nonlinear_road_by_its_saddle_point_lu_allocates_within_what_it_is_checked_against`).
#[test]
fn a_nonlinear_road_allocates_within_its_memory_bound() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let tire = common::brewer();
    let mut rows = Vec::new();
    for &(n_phi, n_xi) in &[(41, 24), (15, 90), (21, 36), (31, 60)] {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        let (m, table, _) = nonlinear_road_peak(&tire, grid, LinearSolver::Reduced);
        rows.push(Row {
            what: format!(
                "{n_phi} x {n_xi} nonlinear road ({table} states) and an answer with profile"
            ),
            measured: m,
            bound: nonlinear_axle_bytes(&tire, &grid),
        });
    }
    check(&rows);
}

/// The nonlinear road on `grid` by `solver` over the default window.
fn road_setup(tire: &Tire, grid: Grid, solver: LinearSolver) -> RoadSetup {
    RoadSetup {
        grid,
        tread_offset: 0.0,
        max_deflection: WindowBounds::of(tire).default,
        newton: Newton::DEFAULT,
        solver,
    }
}

/// The heap's peak of the nonlinear road on `grid` by `solver` and one answer on it
/// with its loaded fields and report; the states of its table, and the saddle-point
/// LU's share of memory where the LU was needed.
fn nonlinear_road_peak(tire: &Tire, grid: Grid, solver: LinearSolver) -> (u64, usize, Option<u64>) {
    let setup = road_setup(tire, grid, solver);
    let (m, (table, share)) = measured(|| {
        let road = NonlinearRoad::build(tire, 95.0, &setup, &mut Silent).unwrap();
        let s = road
            .solve(Drive::Deflection(0.5 * setup.max_deflection))
            .unwrap();
        let fields = road.solution(&s);
        let report =
            AxleReport::nonlinear(&road, &s, tire.units).with_nonlinear_profile(&road, &fields);
        assert!(!carcass::finite::to_json(&report).unwrap().is_empty());
        (road.table_deflections().len(), road.saddle_point_bytes())
    });
    (m, table, share)
}

/// The nonlinear road and an answer with its profile by the saddle-point LU (the
/// reference solver, and the fallback where the reduced tangent is not positive
/// definite), on a square, a long circumference and a long meridian grid, allocate
/// within what the road is held to once the LU is needed: the road's bound with its
/// report (`nonlinear_axle_bytes`) and the LU's share, bounded from its symbolic
/// factorization (`NonlinearRoad::saddle_point_bytes`, `solve::lu`). A budget one
/// byte short of that refuses the road with `grid-too-large` before the LU is
/// factorized.
#[test]
fn a_nonlinear_road_by_its_saddle_point_lu_allocates_within_what_it_is_checked_against() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let tire = common::brewer();
    let mut rows = Vec::new();
    for &(n_phi, n_xi) in &[(21, 36), (15, 90), (41, 12)] {
        let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
        let solver = LinearSolver::SaddlePoint;
        let (m, table, share) = nonlinear_road_peak(&tire, grid, solver);
        let share = share.expect("the LU was needed");
        rows.push(Row {
            what: format!(
                "{n_phi} x {n_xi} nonlinear road by its saddle-point LU ({table} states, \
                 LU share {:.2} MiB) and an answer with profile",
                mib(share)
            ),
            measured: m,
            bound: sum(&[nonlinear_axle_bytes(&tire, &grid), share]),
        });
        let short = sum(&[grid.nonlinear_road_bytes(), share]) - 1;
        let setup = road_setup(&tire, grid, solver);
        match NonlinearRoad::build_within(&tire, 95.0, &setup, short, &mut Silent) {
            Err(CoreError::GridTooLarge { route, .. }) => {
                assert_eq!(route, "nonlinear saddle-point LU")
            }
            other => panic!("{n_phi} x {n_xi}: {other:?}"),
        }
    }
    check(&rows);
}

/// What a built nonlinear road holds (the heap live after its build less before)
/// against its weight in the cache (`NonlinearRoad::bytes`): an upper bound, and
/// within 1.5 times, by either solver (the saddle-point LU's road keeps its symbolic LU).
#[test]
fn a_nonlinear_roads_weight_is_what_it_holds() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let tire = common::brewer();
    // What the process keeps from its first solve on (thread pools, buffers of the
    // allocator's users) is not the road's.
    let grid = Grid::new(21, 36, "grid").unwrap();
    drop(
        NonlinearRoad::build(
            &tire,
            95.0,
            &road_setup(&tire, grid, LinearSolver::Reduced),
            &mut Silent,
        )
        .unwrap(),
    );
    let mut rows = Vec::new();
    for (n_phi, n_xi) in [(21, 36), (15, 90), (41, 12)] {
        for solver in [LinearSolver::Reduced, LinearSolver::SaddlePoint] {
            let grid = Grid::new(n_phi, n_xi, "grid").unwrap();
            let setup = road_setup(&tire, grid, solver);
            let before = LIVE.load(Relaxed);
            let road = NonlinearRoad::build(&tire, 95.0, &setup, &mut Silent).unwrap();
            let held = (LIVE.load(Relaxed) - before) as u64;
            let weight = road.bytes() as u64;
            drop(road);
            rows.push(Row {
                what: format!("{n_phi} x {n_xi} road by {solver:?}, held against its weight"),
                measured: held,
                bound: weight,
            });
        }
    }
    let table: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{}: {} against {} bytes ({:.2}x)",
                r.what,
                r.measured,
                r.bound,
                r.bound as f64 / r.measured as f64
            )
        })
        .collect();
    let table = table.join("\n");
    eprintln!("{table}");
    for r in &rows {
        assert!(
            r.measured <= r.bound,
            "weighs less than it holds: {}\n{table}",
            r.what
        );
        // The LU fill it used to count (60 entries an unknown) weighed 1.9 times
        // what 15 x 90 holds.
        assert!(2 * r.bound <= 3 * r.measured, "loose: {}\n{table}", r.what);
    }
}
