//! The loaded tire on the request path: axle forces of a stored tire inflated and
//! pressed on a flat road, and their figures.
//!
//! An answer comes, cheapest first, from the rendered-report cache, from a cached
//! prepared contact (the tire inflated, its prestressed stiffness factorized and the
//! contact compliance built, for one pressure and [`ContactSetup`]) plus one contact
//! solve of milliseconds, or from a new prepared contact (100-250 ms at 61 x 180),
//! shared with any concurrent request for the same one. The headers say which, as
//! for inflation: `x-carcass-cache` for the prepared contact, `x-carcass-report-cache`
//! for the rendered answer. So a request at a cached pressure with any other load
//! builds nothing.
//!
//! A request gives the pressure and exactly one of `vertical_load` and `deflection`.
//! The setup defaults to the tire's grid, the Fourier route, the mid-surface as the
//! contact surface, and a window of 35% of the section height; every setup is a
//! prepared contact of its own, so clients that keep to the defaults share one. A
//! load whose patch outgrows the window is refused (422 naming the load), not
//! answered wrongly: a larger `max_deflection` prepares a larger window.
//!
//! `model=nonlinear` asks the geometrically nonlinear shell. Its prepared value (the
//! nonlinear inflation and a table of settled road states over the window) takes
//! seconds to minutes to build, so the request path never builds one: a request whose
//! road is cached answers from it (a Newton solve from the table's bracketing states);
//! one whose road is not answers 202 with a `load-deflection` job of its one point,
//! which builds the road, keeps it in this replica's nonlinear cache and holds the
//! answer in its result.

use super::access::Caller;
use super::answer::{answer, figure, figure_name};
use super::cache::{ContactKey, Lookup, ReportKey};
use super::error::{ApiError, Problem};
use super::extract::{Body, PathParams, Query};
use super::input::{axle_bytes, nonlinear_axle_bytes, positive, resolve_grid, RequestPart};
use super::jobs::{enqueue, Job, JobRequest};
use super::store::JobKind;
use super::tires::TireEntry;
use super::AppState;
use crate::figures::{loaded_figures, nonlinear_loaded_figures, LOADED_FIGURES};
use crate::report::{AxleReport, Detail};
use crate::spec::{GridSpec, ModelSpec, RouteSpec};
use axum::extract::State;
use axum::response::IntoResponse;
use axum::response::Response;
use carcass_core::contact::{Contact, ContactSetup, Drive, RoadContact, WindowBounds};
use carcass_core::grid::{Grid, Route};
use carcass_core::nonlinear::contact::NonlinearRoad;
use carcass_core::solution::Solution;
use carcass_core::CoreError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use utoipa::{IntoParams, ToSchema};

/// How much of a loaded answer to return.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum AxleDetail {
    /// Forces, patch, checks and validity.
    #[default]
    Summary,
    /// Also the loaded fields along the meridian through the patch (of the nonlinear
    /// model, from the finite strains of its converged state).
    Profile,
}

impl From<AxleDetail> for Detail {
    fn from(d: AxleDetail) -> Self {
        match d {
            AxleDetail::Summary => Detail::Summary,
            AxleDetail::Profile => Detail::Profile,
        }
    }
}

/// Axle forces of a tire inflated and pressed on a flat road.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct AxleForceRequest {
    /// Inflation pressure in the tire's units, positive.
    pub pressure: f64,
    /// Vertical load on the axle in the tire's force units, positive. Give this or
    /// `deflection`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_load: Option<f64>,
    /// Deflection from the inflated free shape in the tire's length units, positive.
    /// Give this or `vertical_load`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deflection: Option<f64>,
    /// Grid of the solve; the tire's own when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridSpec>,
    #[serde(default)]
    pub route: RouteSpec,
    /// Distance from the mid-surface out to the contact surface along the normal
    /// (the tread), not negative; 0 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tread_offset: Option<f64>,
    /// Largest deflection the contact window covers, positive, at most 87.5% of the
    /// section height; 35% of the section height when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deflection: Option<f64>,
    #[serde(default)]
    pub detail: AxleDetail,
    /// The shell theory: `linear` (linearised about the inflated shape; milliseconds,
    /// an upper bound on the load beyond a small deflection) or `nonlinear` (finite
    /// rotations, the road on the deformed shell; its first request at a pressure
    /// prepares the tire in a job and answers 202). `linear` when absent.
    #[serde(default)]
    pub model: ModelSpec,
}

crate::objects::objects_only!(AxleForceRequest);

/// The same as [`AxleForceRequest`], as query parameters; also the query of a loaded
/// figure, so that one query string names one loaded state for both.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct AxleForceQuery {
    /// Inflation pressure in the tire's units, positive.
    pub pressure: f64,
    /// Vertical load in the tire's force units, positive; or give `deflection`.
    pub vertical_load: Option<f64>,
    /// Deflection from the inflated free shape, positive; or give `vertical_load`.
    pub deflection: Option<f64>,
    /// Meridian nodes; the tire's own grid when absent.
    pub n_phi: Option<usize>,
    /// Circumferential nodes; the tire's own grid when absent.
    pub n_xi: Option<usize>,
    #[param(inline)]
    pub route: Option<RouteSpec>,
    /// Mid-surface to contact surface along the normal, not negative (default 0).
    pub tread_offset: Option<f64>,
    /// Largest deflection the contact window covers (default 35% of the section height).
    pub max_deflection: Option<f64>,
    /// Detail of the answer (a figure is the same at every detail).
    #[param(inline)]
    pub detail: Option<AxleDetail>,
    /// Shell theory, `linear` when absent; see the request body's `model`.
    #[param(inline)]
    pub model: Option<ModelSpec>,
}

/// The drive of a loaded solve: exactly one of a vertical load and a deflection.
fn drive(
    vertical_load: Option<f64>,
    deflection: Option<f64>,
    part: RequestPart,
) -> Result<Drive, ApiError> {
    match (vertical_load, deflection) {
        (Some(f), None) => Ok(Drive::Load(positive(f, "vertical_load", part)?)),
        (None, Some(d)) => Ok(Drive::Deflection(positive(d, "deflection", part)?)),
        (Some(_), Some(_)) => {
            Err(part.invalid("deflection", "give vertical_load or deflection, not both"))
        }
        (None, None) => Err(part.invalid(
            "vertical_load",
            "give vertical_load (the axle load) or deflection",
        )),
    }
}

/// The contact setup of a request on `grid` and `route`: the tread offset (0 when
/// absent) and the window (the tire's default when absent), checked against the
/// tire's [`WindowBounds`] and refused by the input that is out of them.
pub(super) fn contact_setup(
    grid: Grid,
    route: Route,
    tread_offset: Option<f64>,
    max_deflection: Option<f64>,
    window: WindowBounds,
    part: RequestPart,
) -> Result<ContactSetup, ApiError> {
    window
        .setup(grid, route, tread_offset, max_deflection)
        .map_err(|e| match e {
            CoreError::InvalidSpec { field, message } => part.invalid(&field, message),
            other => other.into(),
        })
}

/// The inputs every form of a loaded solve shares, as given.
struct Loading {
    pressure: f64,
    vertical_load: Option<f64>,
    deflection: Option<f64>,
    n_phi: Option<usize>,
    n_xi: Option<usize>,
    route: RouteSpec,
    tread_offset: Option<f64>,
    max_deflection: Option<f64>,
    model: ModelSpec,
}

/// A loaded solve, checked.
pub struct Loaded {
    pressure: f64,
    drive: Drive,
    setup: ContactSetup,
    model: ModelSpec,
}

impl From<&AxleForceQuery> for Loading {
    fn from(q: &AxleForceQuery) -> Self {
        Self {
            pressure: q.pressure,
            vertical_load: q.vertical_load,
            deflection: q.deflection,
            n_phi: q.n_phi,
            n_xi: q.n_xi,
            route: q.route.unwrap_or_default(),
            tread_offset: q.tread_offset,
            max_deflection: q.max_deflection,
            model: q.model.unwrap_or_default(),
        }
    }
}

impl AxleForceQuery {
    /// The loaded solve this query asks of `tire` (of the answer or of a figure),
    /// checked as the routes check it, its grid held to `budget` bytes.
    pub fn check(&self, tire: &TireEntry, budget: u64) -> Result<Loaded, ApiError> {
        Loading::from(self).check(tire, RequestPart::Query, budget)
    }
}

impl Loading {
    fn check(self, tire: &TireEntry, part: RequestPart, budget: u64) -> Result<Loaded, ApiError> {
        let pressure = positive(self.pressure, "pressure", part)?;
        let drive = drive(self.vertical_load, self.deflection, part)?;
        let route: Route = self.route.into();
        // A nonlinear answer's bound is its road's: held to the job budget when the
        // road is queued to be built, to this budget when it is kept (`kept_road`).
        let grid = resolve_grid(
            tire,
            self.n_phi,
            self.n_xi,
            route,
            part,
            budget,
            |g| match self.model {
                ModelSpec::Linear => axle_bytes(&tire.tire, g, route),
                ModelSpec::Nonlinear => 0,
            },
        )?;
        let setup = contact_setup(
            grid,
            route,
            self.tread_offset,
            self.max_deflection,
            tire.window,
            part,
        )?;
        Ok(Loaded {
            pressure,
            drive,
            setup,
            model: self.model,
        })
    }
}

impl Loaded {
    /// The contact solve of this drive on a prepared contact.
    fn solve(&self, road: &RoadContact) -> Result<Contact, ApiError> {
        Ok(road.solve(self.drive)?)
    }

    /// The contact solve and its whole loaded increment (every harmonic, for the
    /// loaded profile and the figures).
    fn solve_whole(&self, road: &RoadContact) -> Result<(Contact, Solution), ApiError> {
        let contact = self.solve(road)?;
        let increment = road.increment(&contact)?;
        Ok((contact, increment))
    }
}

async fn axle(
    state: AppState,
    caller: Caller,
    tire: Arc<TireEntry>,
    loaded: Loaded,
    detail: Detail,
) -> Result<Response, ApiError> {
    if loaded.model == ModelSpec::Nonlinear {
        return nonlinear_axle(state, caller, tire, loaded, detail).await;
    }
    let key = ReportKey::axle(
        ContactKey::new(Arc::clone(&tire.id), loaded.pressure, &loaded.setup),
        loaded.drive,
        detail,
    );
    let units = tire.tire.units;
    let prepare = state.contact(&tire, loaded.pressure, loaded.setup);
    answer(
        &state,
        key,
        prepare,
        "contact_solve",
        move |road| match detail {
            Detail::Summary => Ok((loaded.solve(road)?, None)),
            Detail::Profile | Detail::Full => loaded
                .solve_whole(road)
                .map(|(contact, inc)| (contact, Some(inc))),
        },
        move |road, (contact, increment)| {
            let report = AxleReport::new(road, &contact, units);
            match increment {
                Some(inc) => report.with_profile(road, &contact, &inc),
                None => report,
            }
        },
    )
    .await
}

/// The nonlinear answer: from the cached nonlinear road of this pressure and setup, a
/// Newton solve from its table's states; without one, a `load-deflection` job of this
/// one point, which prepares the road (seconds to minutes, beyond what a request
/// should hold a solver slot for) and keeps it for the next request: 202 with the job.
async fn nonlinear_axle(
    state: AppState,
    caller: Caller,
    tire: Arc<TireEntry>,
    loaded: Loaded,
    detail: Detail,
) -> Result<Response, ApiError> {
    let key = ContactKey::nonlinear(Arc::clone(&tire.id), loaded.pressure, &loaded.setup);
    let road = match kept_road(&state, &tire, &loaded, &key)? {
        Some(road) => road,
        None => return queued(&state, &caller, &tire, &loaded).await,
    };
    let units = tire.tire.units;
    let drive = loaded.drive;
    answer(
        &state,
        ReportKey::axle(key, drive, detail),
        std::future::ready(Ok((road, Lookup::Hit))),
        "nonlinear_solve",
        move |road: &NonlinearRoad| {
            let s = road.solve(drive)?;
            // The loaded fields from the finite strains of the converged state.
            let fields = (detail != Detail::Summary).then(|| road.solution(&s));
            Ok((s, fields))
        },
        move |road, (s, fields)| {
            let report = AxleReport::nonlinear(road, &s, units);
            match fields {
                Some(sol) => report.with_nonlinear_profile(road, &sol),
                None => report,
            }
        },
    )
    .await
}

/// The nonlinear road `loaded` asks, if this replica keeps it, its answer admitted
/// on the request path's budget by the nonlinear answer's own bound (the road's,
/// `Grid::nonlinear_road_bytes`, and its report's share), not the linear contact's.
fn kept_road(
    state: &AppState,
    tire: &TireEntry,
    loaded: &Loaded,
    key: &ContactKey,
) -> Result<Option<Arc<NonlinearRoad>>, ApiError> {
    let Some(road) = state.nonlinear.peek(key) else {
        return Ok(None);
    };
    let grid = &loaded.setup.grid;
    grid.check_bytes(
        carcass_core::nonlinear::contact::ROUTE,
        nonlinear_axle_bytes(&tire.tire, grid),
        state.settings.contact_cache_bytes,
    )?;
    Ok(Some(road))
}

/// A `load-deflection` job of the one point `loaded` asks, with the nonlinear model:
/// 202, `Location` the job, the job as body.
async fn queued(
    state: &AppState,
    caller: &Caller,
    tire: &TireEntry,
    loaded: &Loaded,
) -> Result<Response, ApiError> {
    let point = |d| Some(vec![d]);
    let (vertical_loads, deflections) = match loaded.drive {
        Drive::Load(f) => (point(f), None),
        Drive::Deflection(d) => (None, point(d)),
    };
    let request = JobRequest {
        kind: JobKind::LoadDeflection,
        spec: Some(tire.spec.clone()),
        tire_id: None,
        grid: Some(GridSpec {
            n_phi: loaded.setup.grid.n_phi,
            n_xi: loaded.setup.grid.n_xi,
        }),
        route: RouteSpec::default(),
        loads: None,
        detail: Detail::Summary,
        pressure: Some(loaded.pressure),
        vertical_loads,
        deflections,
        model: ModelSpec::Nonlinear,
        pressures: None,
        vertical_load: None,
        tread_offset: Some(loaded.setup.tread_offset),
        max_deflection: Some(loaded.setup.max_deflection),
    };
    Ok(enqueue(state, caller, request).await?.into_response())
}

/// Axle forces for a pressure and a vertical load or deflection (query parameters;
/// the form for curl and load tests).
#[utoipa::path(get, path = "/v1/tires/{id}/axle-force", operation_id = "get_axle_force", tag = "solves", params(("id" = String, Path, description = "Tire id"), AxleForceQuery),
    responses(
        (status = 200, description = "Axle forces, contact patch, checks; `x-carcass-cache` says whether the prepared contact (the pressure's factorization) was cached, `x-carcass-report-cache` whether the answer was", body = AxleReport),
        (status = 202, description = "model=nonlinear at a pressure and setup not prepared yet: a load-deflection job of this point prepares it; `Location` names the job, whose result holds the answer, and the same request answers 200 once it has succeeded", body = Job),
        (status = 404, description = "No such tire", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad parameter (both or neither of vertical_load and deflection, a load beyond the contact window), grid over the budget, or supports that leave the tire free", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Took longer than the request timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn axle_force_query(
    State(state): State<AppState>,
    caller: Caller,
    PathParams(id): PathParams<String>,
    Query(q): Query<AxleForceQuery>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let loaded = q.check(&tire, state.settings.contact_cache_bytes)?;
    axle(
        state,
        caller,
        tire,
        loaded,
        q.detail.unwrap_or_default().into(),
    )
    .await
}

/// Axle forces for a pressure and a vertical load or deflection.
#[utoipa::path(post, path = "/v1/tires/{id}/axle-force", operation_id = "post_axle_force", tag = "solves", params(("id" = String, Path, description = "Tire id")), request_body = AxleForceRequest,
    responses(
        (status = 200, description = "Axle forces, contact patch, checks; `x-carcass-cache` says whether the prepared contact (the pressure's factorization) was cached, `x-carcass-report-cache` whether the answer was", body = AxleReport),
        (status = 202, description = "model=nonlinear at a pressure and setup not prepared yet: a load-deflection job of this point prepares it; `Location` names the job, whose result holds the answer, and the same request answers 200 once it has succeeded", body = Job),
        (status = 400, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such tire", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad field (both or neither of vertical_load and deflection, a load beyond the contact window), grid over the budget, or supports that leave the tire free", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Took longer than the request timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn axle_force_body(
    State(state): State<AppState>,
    caller: Caller,
    PathParams(id): PathParams<String>,
    Body(req): Body<AxleForceRequest>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let loaded = Loading {
        pressure: req.pressure,
        vertical_load: req.vertical_load,
        deflection: req.deflection,
        n_phi: req.grid.map(|g| g.n_phi),
        n_xi: req.grid.map(|g| g.n_xi),
        route: req.route,
        tread_offset: req.tread_offset,
        max_deflection: req.max_deflection,
        model: req.model,
    }
    .check(&tire, RequestPart::Body, state.settings.contact_cache_bytes)?;
    axle(state, caller, tire, loaded, req.detail.into()).await
}

/// One figure of the loaded tire, as SVG: `contact-patch` (the contact pressure in
/// the road plane) or `loaded-cross-section` (the section through the patch). The
/// query is the axle-force answer's.
#[utoipa::path(get, path = "/v1/tires/{id}/axle-force/plots/{file}", operation_id = "get_axle_plot", tag = "plots",
    params(("id" = String, Path, description = "Tire id"), ("file" = String, Path, description = "Figure name with `.svg`: `contact-patch.svg` or `loaded-cross-section.svg`"), AxleForceQuery),
    responses(
        (status = 200, description = "An SVG document; `x-carcass-cache` says whether the prepared contact was cached", content_type = "image/svg+xml", body = String),
        (status = 202, description = "model=nonlinear at a pressure and setup not prepared yet: a job prepares it (see the axle-force route); `Location` names the job", body = Job),
        (status = 404, description = "No such tire or figure", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad parameter", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn plot(
    State(state): State<AppState>,
    caller: Caller,
    PathParams((id, file)): PathParams<(String, String)>,
    Query(q): Query<AxleForceQuery>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let name = figure_name(&file, &LOADED_FIGURES)?;
    let loaded = q.check(&tire, state.settings.contact_cache_bytes)?;
    let units = tire.tire.units;
    if loaded.model == ModelSpec::Nonlinear {
        let key = ContactKey::nonlinear(Arc::clone(&tire.id), loaded.pressure, &loaded.setup);
        let road = match kept_road(&state, &tire, &loaded, &key)? {
            Some(road) => road,
            None => return queued(&state, &caller, &tire, &loaded).await,
        };
        let drive = loaded.drive;
        return figure(
            &state,
            name,
            std::future::ready(Ok((road, Lookup::Hit))),
            move |road: &NonlinearRoad| {
                let s = road.solve(drive)?;
                Ok(nonlinear_loaded_figures(road, &s, units))
            },
        )
        .await;
    }
    let prepare = state.contact(&tire, loaded.pressure, loaded.setup);
    figure(&state, name, prepare, move |road| {
        let (contact, increment) = loaded.solve_whole(road)?;
        Ok(loaded_figures(road, &contact, &increment, units))
    })
    .await
}
