//! A run of one job to its end: the computation a job stands for, the same on a
//! thread of the server and in a worker process of its own (`super::worker`). It
//! reports its progress, each solver stage's time, and hears a stop, through
//! [`Reports`]; the store is not its business.
//!
//! A sweep reports its progress as points done out of points asked and hears a
//! stop between points as well as inside each build. That, the caches and a report
//! per point are why the sweeps are run point by point here rather than through the
//! core's `load_deflection` and `stiffness_vs_pressure`, which they follow.

use super::{
    Checked, JobRequest, JobResult, LoadDeflectionCurve, LoadDeflectionResult, Plan,
    StiffnessCurve, StiffnessVsPressureResult,
};
use crate::loaded::Prepared;
use crate::report::{Detail, SolveReport};
use crate::service::cache::{
    BuildCache, BuildKey, CacheValue, ContactCache, ContactKey, NonlinearCache, SystemCache,
    SystemKey,
};
use crate::service::error::ApiError;
use crate::service::input::{axle_bytes, nonlinear_axle_bytes};
use crate::service::store::{JobProgress, StageTimings};
use crate::spec::ModelSpec;
use carcass_core::contact::{ContactSetup, Drive, RoadContact};
use carcass_core::grid::Grid;
use carcass_core::nonlinear::contact::{NonlinearRoad, RoadSetup};
use carcass_core::nonlinear::inflation::inflate;
use carcass_core::nonlinear::Newton;
use carcass_core::progress::{Control, Progress};
use carcass_core::shell::Mesh;
use carcass_core::solution::Solution;
use carcass_core::solve::System;
use carcass_core::tire::{Loads, Tire};
use carcass_core::CoreError;
use std::sync::Arc;
use std::time::Instant;

/// Every solver stage a run times, by its metric name.
pub const STAGES: [&str; 7] = [
    "build",
    "solve",
    "nonlinear_inflation",
    "contact_build",
    "nonlinear_build",
    "contact_solve",
    "report",
];

/// Where a run reports, and whether it should stop.
pub trait Reports {
    /// The latest progress of the run.
    fn progress(&self, progress: JobProgress);
    /// Solver stage `stage` (one of [`STAGES`]) took `seconds`.
    fn stage(&self, stage: &'static str, seconds: f64);
    /// A build's progress report; whether the build goes on.
    fn build_report(&self, stage: &str, done: usize, total: usize) -> Control;
    /// Whether the run should stop where it is.
    fn should_stop(&self) -> bool;
}

/// The request path's caches, whose values a run on the server's own threads takes
/// when they hold them.
#[derive(Clone, Copy)]
pub struct Caches<'a> {
    pub systems: &'a SystemCache,
    pub contacts: &'a ContactCache,
    pub nonlinear: &'a NonlinearCache,
}

/// How a run ended.
pub enum JobEnd {
    Done {
        report_json: String,
        timings: StageTimings,
    },
    Failed {
        /// Boxed: runs pass their end back through `?`, and an error is the rare way.
        error: Box<ApiError>,
        timings: Option<StageTimings>,
    },
    Stopped,
}

impl JobEnd {
    fn failed(error: ApiError, timings: Option<StageTimings>) -> Self {
        JobEnd::Failed {
            error: Box::new(error),
            timings,
        }
    }
}

/// What a loaded tire is prepared for: a pressure, a contact setup, a shell theory.
#[derive(Clone, Copy)]
struct Preparing<'a> {
    pressure: f64,
    setup: &'a ContactSetup,
    model: ModelSpec,
}

/// A run of one job, and what it works with.
pub struct JobRun<'a> {
    /// The request path's caches (none in a worker process: everything is built).
    pub caches: Option<Caches<'a>>,
    pub reports: &'a dyn Reports,
    /// The job budget, bytes: a sweep was admitted on its bound before its contact
    /// window is known, and that bound with each linear prepared contact's window
    /// is held to the budget once the window is known, before the window's
    /// compliance is computed.
    pub budget: u64,
}

/// How a core error ends a run: a stop it heard, or a failure.
fn ended(e: CoreError, timings: Option<StageTimings>) -> JobEnd {
    match e {
        CoreError::Cancelled { .. } => JobEnd::Stopped,
        e => JobEnd::failed(e.into(), timings),
    }
}

/// A job computed as far as its result, or how it ended before.
type Computed = Result<(StageTimings, JobResult), JobEnd>;

/// A contact solve's refusal of the sweep's point `field`.
fn refused(e: CoreError, field: &str, timings: StageTimings) -> JobEnd {
    JobEnd::failed(ApiError::contact(e, field), Some(timings))
}

/// Timings before any stage, for a run that will AND in whether each prepared value
/// came from the cache.
fn fresh_timings() -> StageTimings {
    StageTimings {
        cached_factorization: true,
        ..StageTimings::default()
    }
}

impl JobRun<'_> {
    fn report(&self, stage: &str, done: usize, total: usize) {
        self.reports.progress(JobProgress {
            stage: stage.to_owned(),
            done: done as u64,
            total: total as u64,
        });
    }

    /// Passes a build's report on, then answers whether to go on.
    fn heed(&self, stage: &str, done: usize, total: usize) -> Control {
        self.reports.build_report(stage, done, total)
    }

    /// A progress sink for the core that passes its stages on and hears a stop.
    fn sink(&self) -> impl FnMut(&str, usize, usize) -> Control + '_ {
        |stage, done, total| {
            self.report(stage, done, total);
            self.heed(stage, done, total)
        }
    }

    /// Runs the job stored as `input_json` to its end.
    pub fn to_end(&self, input_json: &str) -> JobEnd {
        let req = match JobRequest::stored(input_json) {
            Ok(r) => r,
            Err(error) => return JobEnd::failed(error, None),
        };
        // Checked at submission; checked again because the physics' rules may have grown
        // stricter since, and the budget no longer matters once accepted.
        let Checked {
            tire,
            tire_id,
            grid,
            route,
            plan,
            ..
        } = match req.check(u64::MAX) {
            Ok(c) => c,
            Err(error) => return JobEnd::failed(error, None),
        };
        let ran = match plan {
            Plan::Solve {
                loads,
                detail,
                model: ModelSpec::Linear,
            } => {
                let key = SystemKey {
                    tire: tire_id,
                    grid,
                    route,
                };
                self.solve(&tire, &key, &loads, detail)
            }
            Plan::Solve {
                loads,
                detail,
                model: ModelSpec::Nonlinear,
            } => self.solve_nonlinear(&tire, grid, &loads, detail),
            Plan::LoadDeflection {
                pressure,
                setup,
                drives,
                model,
            } => self.load_deflection(&tire, &tire_id, pressure, &setup, &drives, model),
            Plan::StiffnessVsPressure {
                pressures,
                load,
                setup,
                model,
            } => self.stiffness_vs_pressure(&tire, &tire_id, &pressures, load, &setup, model),
        };
        match ran {
            Ok((timings, result)) => self.done(timings, result),
            Err(end) => end,
        }
    }

    /// Ends the run here when a stop was heard.
    fn go_on(&self) -> Result<(), JobEnd> {
        if self.reports.should_stop() {
            Err(JobEnd::Stopped)
        } else {
            Ok(())
        }
    }

    /// The request path's cached value for `key`, or one built here by `build`, timed
    /// into `timings` as solver stage `stage`.
    fn prepared<K: BuildKey, V: CacheValue>(
        &self,
        cache: Option<&BuildCache<K, V>>,
        key: &K,
        stage: &'static str,
        timings: &mut StageTimings,
        build: impl FnOnce() -> Result<V, CoreError>,
    ) -> Result<Arc<V>, CoreError> {
        let start = Instant::now();
        let (value, cached) = match cache.and_then(|c| c.peek(key)) {
            Some(v) => (v, true),
            None => (Arc::new(build()?), false),
        };
        let seconds = start.elapsed().as_secs_f64();
        timings.build_seconds += seconds;
        timings.cached_factorization &= cached;
        self.reports.stage(stage, seconds);
        tracing::info!(build_ms = seconds * 1e3, cached, stage, "prepared");
        Ok(value)
    }

    /// Times `solve` into `timings` as solver stage `stage`.
    fn timed<T>(
        &self,
        stage: &'static str,
        timings: &mut StageTimings,
        solve: impl FnOnce() -> T,
    ) -> T {
        let start = Instant::now();
        let out = solve();
        let seconds = start.elapsed().as_secs_f64();
        timings.solve_seconds += seconds;
        self.reports.stage(stage, seconds);
        out
    }

    /// Serialises `result` and ends the run, adding the time to the report stage.
    fn done(&self, mut timings: StageTimings, result: JobResult) -> JobEnd {
        self.report("report", 0, 1);
        let start = Instant::now();
        let report_json = match crate::finite::to_json_string(&result) {
            Ok(j) => j,
            Err(e) => return JobEnd::failed(ApiError::non_finite(e), Some(timings)),
        };
        timings.report_seconds += start.elapsed().as_secs_f64();
        self.reports.stage("report", timings.report_seconds);
        tracing::info!(
            solve_ms = timings.solve_seconds * 1e3,
            report_ms = timings.report_seconds * 1e3,
            bytes = report_json.len(),
            "solved"
        );
        JobEnd::Done {
            report_json,
            timings,
        }
    }

    /// A full solve.
    fn solve(&self, tire: &Tire, key: &SystemKey, loads: &Loads, detail: Detail) -> Computed {
        let mut timings = fresh_timings();
        let system = self
            .prepared(
                self.caches.map(|c| c.systems),
                key,
                "build",
                &mut timings,
                || System::build(tire, key.grid, key.route, &mut self.sink()),
            )
            .map_err(|e| ended(e, None))?;
        self.go_on()?;
        self.report("solve", 0, 1);
        let solution = self
            .timed("solve", &mut timings, || {
                Solution::solve(&system, loads)?.within_strain_range(&system, loads)
            })
            .map_err(|e| ended(e, Some(timings)))?;
        self.go_on()?;
        let start = Instant::now();
        let report = SolveReport::new(&system, tire.units, loads.pressure, &solution, detail);
        timings.report_seconds = start.elapsed().as_secs_f64();
        Ok((timings, JobResult::Solve(Box::new(report))))
    }

    /// A nonlinear inflation under `loads` (checked axisymmetric at submission).
    fn solve_nonlinear(&self, tire: &Tire, grid: Grid, loads: &Loads, detail: Detail) -> Computed {
        let mut timings = StageTimings::default();
        let loaded = Tire {
            loads: loads.clone(),
            ..tire.clone()
        };
        self.report("nonlinear inflation", 0, 1);
        let inflation = self
            .timed("nonlinear_inflation", &mut timings, || {
                inflate(
                    &loaded,
                    grid,
                    loads.pressure,
                    &Newton::DEFAULT,
                    &mut self.sink(),
                )
                .and_then(|i| i.within_strain_range(loads))
            })
            .map_err(|e| ended(e, Some(timings)))?;
        self.go_on()?;
        let mesh = Mesh::new(&loaded, grid).map_err(|e| ended(e, Some(timings)))?;
        let start = Instant::now();
        let report = SolveReport::nonlinear(&mesh, tire.units, &inflation, detail);
        timings.report_seconds = start.elapsed().as_secs_f64();
        Ok((timings, JobResult::Solve(Box::new(report))))
    }

    /// The prepared tire of `model` at `pressure` for `setup`: the request path's
    /// cached one or one built here (a nonlinear one then kept for the request path,
    /// which sends its builds here), its build's stages reported to `progress`.
    fn prepare(
        &self,
        tire: &Tire,
        tire_id: &Arc<str>,
        at: Preparing<'_>,
        timings: &mut StageTimings,
        progress: &mut dyn Progress,
    ) -> Result<Prepared, CoreError> {
        let Preparing {
            pressure,
            setup,
            model,
        } = at;
        Ok(match model {
            ModelSpec::Linear => {
                let key = ContactKey::new(Arc::clone(tire_id), pressure, setup);
                // The job was admitted on its bound before the window is known; with
                // the window's share added the whole is held to the budget, so the
                // contact may take the budget less the answer's own share.
                let (grid, route) = (setup.grid, setup.route);
                let answer =
                    axle_bytes(tire, &grid, route).saturating_sub(grid.contact_bytes(route));
                let budget = self.budget.saturating_sub(answer);
                Prepared::Linear(self.prepared(
                    self.caches.map(|c| c.contacts),
                    &key,
                    "contact_build",
                    timings,
                    || RoadContact::build_within(tire, pressure, setup, budget, progress),
                )?)
            }
            ModelSpec::Nonlinear => {
                let key = ContactKey::nonlinear(Arc::clone(tire_id), pressure, setup);
                // As the linear contact: the road may take the budget less the
                // answer's report, which holds it to that budget where its
                // saddle-point LU's share is known only once it is needed.
                let grid = setup.grid;
                let answer =
                    nonlinear_axle_bytes(tire, &grid).saturating_sub(grid.nonlinear_road_bytes());
                let budget = self.budget.saturating_sub(answer);
                let road = self.prepared(
                    self.caches.map(|c| c.nonlinear),
                    &key,
                    "nonlinear_build",
                    timings,
                    || {
                        NonlinearRoad::build_within(
                            tire,
                            pressure,
                            &RoadSetup::of(setup),
                            budget,
                            progress,
                        )
                    },
                )?;
                if let Some(caches) = self.caches {
                    caches.nonlinear.insert(key, Arc::clone(&road));
                }
                Prepared::Nonlinear(road)
            }
        })
    }

    /// Axle forces at one pressure over `drives` (loads or deflections), on one
    /// prepared tire; progress counts the points.
    fn load_deflection(
        &self,
        tire: &Tire,
        tire_id: &Arc<str>,
        pressure: f64,
        setup: &ContactSetup,
        drives: &[(Drive, String)],
        model: ModelSpec,
    ) -> Computed {
        let mut timings = fresh_timings();
        let road = self
            .prepare(
                tire,
                tire_id,
                Preparing {
                    pressure,
                    setup,
                    model,
                },
                &mut timings,
                &mut self.sink(),
            )
            .map_err(|e| ended(e, None))?;
        let n = drives.len();
        let mut curve = LoadDeflectionCurve {
            load: Vec::with_capacity(n),
            deflection: Vec::with_capacity(n),
            stiffness: Vec::with_capacity(n),
        };
        let mut reports = Vec::with_capacity(n);
        let mut sweep = road.sweep(tire.units);
        for (k, (drive, field)) in drives.iter().enumerate() {
            self.go_on()?;
            self.report("load-deflection", k, n);
            let report = self
                .timed("contact_solve", &mut timings, || sweep.answer(*drive))
                .map_err(|e| refused(e, field, timings))?;
            curve.load.push(report.load);
            curve.deflection.push(report.deflection);
            curve.stiffness.push(report.vertical_stiffness);
            reports.push(report);
        }
        self.report("load-deflection", n, n);
        let result = LoadDeflectionResult {
            units: tire.units.into(),
            pressure,
            curve,
            reports,
        };
        Ok((timings, JobResult::LoadDeflection(result)))
    }

    /// Vertical stiffness and deflection at one load over `pressures`, one prepared
    /// contact each; progress counts the pressures.
    fn stiffness_vs_pressure(
        &self,
        tire: &Tire,
        tire_id: &Arc<str>,
        pressures: &[f64],
        load: f64,
        setup: &ContactSetup,
        model: ModelSpec,
    ) -> Computed {
        let mut timings = fresh_timings();
        let n = pressures.len();
        let mut curve = StiffnessCurve {
            pressure: Vec::with_capacity(n),
            stiffness: Vec::with_capacity(n),
            deflection: Vec::with_capacity(n),
        };
        for (k, &pressure) in pressures.iter().enumerate() {
            self.go_on()?;
            self.report("stiffness-vs-pressure", k, n);
            // The build's own stages are not shown: the progress counts pressures.
            let road = self
                .prepare(
                    tire,
                    tire_id,
                    Preparing {
                        pressure,
                        setup,
                        model,
                    },
                    &mut timings,
                    &mut |stage: &str, done, total| self.heed(stage, done, total),
                )
                .map_err(|e| match ended(e, Some(timings)) {
                    // The inflation blames `pressure`; here it is this point of the sweep.
                    JobEnd::Failed { error, timings } => JobEnd::Failed {
                        error: Box::new((*error).renamed("pressure", &format!("pressures[{k}]"))),
                        timings,
                    },
                    stopped => stopped,
                })?;
            let answer = self
                .timed("contact_solve", &mut timings, || {
                    road.sweep(tire.units).answer(Drive::Load(load))
                })
                .map_err(|e| refused(e, &format!("pressures[{k}]"), timings))?;
            let contact = (answer.vertical_stiffness, answer.deflection);
            curve.pressure.push(pressure);
            curve.stiffness.push(contact.0);
            curve.deflection.push(contact.1);
        }
        self.report("stiffness-vs-pressure", n, n);
        let result = StiffnessVsPressureResult {
            units: tire.units.into(),
            vertical_load: load,
            curve,
        };
        Ok((timings, JobResult::StiffnessVsPressure(result)))
    }
}
