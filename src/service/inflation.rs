//! The synchronous inflation solves of a stored tire and their plots.
//!
//! An inflation answer comes, cheapest first, from the rendered-report cache, from a
//! cached factorization plus one back-substitution, or from a new factorization
//! (shared with any concurrent request for the same system). Two response headers
//! say which: `x-carcass-cache` (`hit`: no factorization was needed; `miss`: this
//! request factorized; `joined`: it waited for another request's factorization) and
//! `x-carcass-report-cache` (`hit` or `miss`).
//!
//! `model=nonlinear` asks the nonlinear inflation: the axisymmetric Newton solve of
//! the pressure on the deformed shell (carcass_core::nonlinear::inflation), a banded
//! solve of harmonic 0 per iteration and no factorization to keep. On the Brewer
//! tire at 61 x 180 and 95 psi it takes 21 to 73 ms in release, median 37 ms (six
//! Newton iterations, the pressure in one level; `carcass solve --model nonlinear`,
//! sixteen runs on two busy cores), less than the linear route's factorization at
//! that grid (80-115 ms on the same cores), so it is answered on a compute slot like
//! the linear solve, and from the rendered-report cache when it is there.
//! `x-carcass-cache` is then always `miss` (each such request solves it whole). It
//! takes the `fourier` route only (harmonic 0 alone).

use super::answer::{answer, figure, figure_name};
use super::cache::{Lookup, ReportKey, SystemKey};
use super::error::{ApiError, Problem};
use super::extract::{Body, PathParams, Query};
use super::input::{inflation_bytes, positive, resolve_grid, RequestPart};
use super::tires::TireEntry;
use super::AppState;
use crate::figures::{inflation_figures, FIGURES, LOADED_FIGURES};
use crate::report::{Detail, SolveReport};
use crate::spec::{GridSpec, ModelSpec, RouteSpec};
use axum::extract::State;
use axum::response::Response;
use axum::Json;
use carcass_core::grid::{Grid, Route};
use carcass_core::nonlinear::inflation::{self as nonlinear, NonlinearInflation};
use carcass_core::nonlinear::Newton;
use carcass_core::progress::Silent;
use carcass_core::shell::Mesh;
use carcass_core::solution::Solution;
use carcass_core::tire::{Loads, Tire};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use utoipa::{IntoParams, ToSchema};

/// An inflation solve of a stored tire.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct InflationRequest {
    /// Inflation pressure in the tire's units (psi or Pa), positive.
    pub pressure: f64,
    /// Grid of the solve; the tire's own when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridSpec>,
    #[serde(default)]
    pub route: RouteSpec,
    #[serde(default)]
    pub detail: Detail,
    /// The shell theory: `linear` (small displacements about the unloaded shape) or
    /// `nonlinear` (finite rotations, the pressure on the deformed surface; Newton's
    /// method, the `fourier` route only). `linear` when absent.
    #[serde(default)]
    pub model: ModelSpec,
}

crate::objects::objects_only!(InflationRequest);

/// The same as [`InflationRequest`], as query parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct InflationQuery {
    /// Inflation pressure in the tire's units (psi or Pa), positive.
    pub pressure: f64,
    /// Meridian nodes; the tire's own grid when absent.
    pub n_phi: Option<usize>,
    /// Circumferential nodes; the tire's own grid when absent.
    pub n_xi: Option<usize>,
    #[param(inline)]
    pub route: Option<RouteSpec>,
    #[param(inline)]
    pub detail: Option<Detail>,
    /// Shell theory, `linear` when absent; see the request body's `model`.
    #[param(inline)]
    pub model: Option<ModelSpec>,
}

/// An inflation solve of a stored tire, checked.
pub struct Inflation {
    pressure: f64,
    grid: Grid,
    route: Route,
    detail: Detail,
    model: ModelSpec,
}

/// `model` checked against `route`: the nonlinear inflation solves harmonic 0 alone.
fn model(model: ModelSpec, route: Route, part: RequestPart) -> Result<ModelSpec, ApiError> {
    if model == ModelSpec::Nonlinear && route == Route::Direct {
        return Err(part.invalid(
            "route",
            "the nonlinear inflation is axisymmetric and solves harmonic 0 alone: give route=fourier (the default) with model=nonlinear",
        ));
    }
    Ok(model)
}

/// The nonlinear inflation of `tire` under `pressure` alone on `grid`, and the mesh
/// it was solved on.
fn nonlinear_inflation(
    tire: &Tire,
    grid: Grid,
    pressure: f64,
) -> Result<(Mesh, NonlinearInflation), ApiError> {
    let mut tire = tire.clone();
    tire.loads = Loads::pressure(pressure);
    let mesh = Mesh::new(&tire, grid)?;
    let inflation = nonlinear::inflate(&tire, grid, pressure, &Newton::DEFAULT, &mut Silent)?
        .within_strain_range(&tire.loads)?;
    Ok((mesh, inflation))
}

async fn inflate(
    state: AppState,
    tire: Arc<TireEntry>,
    inflation: Inflation,
) -> Result<Response, ApiError> {
    let key = SystemKey {
        tire: Arc::clone(&tire.id),
        grid: inflation.grid,
        route: inflation.route,
    };
    let report_key = ReportKey::inflation(
        key.clone(),
        inflation.pressure,
        inflation.detail,
        inflation.model,
    );
    let (units, pressure, detail) = (tire.tire.units, inflation.pressure, inflation.detail);
    if inflation.model == ModelSpec::Nonlinear {
        let grid = inflation.grid;
        return answer(
            &state,
            report_key,
            std::future::ready(Ok((tire, Lookup::Miss))),
            "nonlinear_inflation",
            move |tire: &TireEntry| nonlinear_inflation(&tire.tire, grid, pressure),
            move |_, (mesh, inflation)| SolveReport::nonlinear(&mesh, units, &inflation, detail),
        )
        .await;
    }
    answer(
        &state,
        report_key,
        state.system(&tire, key),
        "solve",
        move |system| {
            let loads = Loads::pressure(pressure);
            Ok(Solution::solve(system, &loads)?.within_strain_range(system, &loads)?)
        },
        move |system, solution| SolveReport::new(system, units, pressure, &solution, detail),
    )
    .await
}

/// Inflate a tire (query parameters; the form for curl and load tests).
#[utoipa::path(get, path = "/v1/tires/{id}/inflation", operation_id = "get_inflation", tag = "solves", params(("id" = String, Path, description = "Tire id"), InflationQuery),
    responses(
        (status = 200, description = "The solve report; `x-carcass-cache` and `x-carcass-report-cache` say what was cached", body = SolveReport),
        (status = 404, description = "No such tire", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad parameter, grid over the budget, or a physics error (unrestrained, singular, beyond the strain range; for model=nonlinear also not converged)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Took longer than the request timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn inflate_query(
    State(state): State<AppState>,
    PathParams(id): PathParams<String>,
    Query(q): Query<InflationQuery>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let inflation = q.check(&tire, state.settings.cache_bytes)?;
    inflate(state, tire, inflation).await
}

impl InflationQuery {
    /// The solve this query asks of `tire`, checked as the route checks it, its
    /// grid held to `budget` bytes.
    pub fn check(&self, tire: &TireEntry, budget: u64) -> Result<Inflation, ApiError> {
        let route: Route = self.route.unwrap_or_default().into();
        let detail = self.detail.unwrap_or_default();
        Ok(Inflation {
            pressure: positive(self.pressure, "pressure", RequestPart::Query)?,
            grid: resolve_grid(
                tire,
                self.n_phi,
                self.n_xi,
                route,
                RequestPart::Query,
                budget,
                |g| inflation_bytes(&tire.tire, g, route, detail),
            )?,
            route,
            detail,
            model: model(self.model.unwrap_or_default(), route, RequestPart::Query)?,
        })
    }
}

/// Inflate a tire.
#[utoipa::path(post, path = "/v1/tires/{id}/inflation", operation_id = "post_inflation", tag = "solves", params(("id" = String, Path, description = "Tire id")), request_body = InflationRequest,
    responses(
        (status = 200, description = "The solve report; `x-carcass-cache` and `x-carcass-report-cache` say what was cached", body = SolveReport),
        (status = 400, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such tire", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad field, grid over the budget, or a physics error (unrestrained, singular, beyond the strain range; for model=nonlinear also not converged)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Took longer than the request timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn inflate_body(
    State(state): State<AppState>,
    PathParams(id): PathParams<String>,
    Body(req): Body<InflationRequest>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let route: Route = req.route.into();
    let inflation = Inflation {
        pressure: positive(req.pressure, "pressure", RequestPart::Body)?,
        grid: resolve_grid(
            &tire,
            req.grid.map(|g| g.n_phi),
            req.grid.map(|g| g.n_xi),
            route,
            RequestPart::Body,
            state.settings.cache_bytes,
            |g| inflation_bytes(&tire.tire, g, route, req.detail),
        )?,
        route,
        detail: req.detail,
        model: model(req.model, route, RequestPart::Body)?,
    };
    inflate(state, tire, inflation).await
}

/// A figure of a tire, inflated or loaded.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct FigureLink {
    pub name: String,
    /// The SVG; add `?pressure=` (and optionally n_phi, n_xi, route), and for the
    /// loaded figures (under `axle-force`) also `vertical_load=` or `deflection=`.
    pub href: String,
}

#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct FigureList {
    pub figures: Vec<FigureLink>,
}

/// Query of a figure.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PlotQuery {
    /// Inflation pressure in the tire's units, positive.
    pub pressure: f64,
    pub n_phi: Option<usize>,
    pub n_xi: Option<usize>,
    #[param(inline)]
    pub route: Option<RouteSpec>,
    /// Shell theory, `linear` when absent; see the inflation request's `model`.
    #[param(inline)]
    pub model: Option<ModelSpec>,
}

impl PlotQuery {
    /// The inflation this query draws, checked as an inflation at profile detail
    /// (what the figures read) is.
    pub fn check(&self, tire: &TireEntry, budget: u64) -> Result<Inflation, ApiError> {
        InflationQuery {
            pressure: self.pressure,
            n_phi: self.n_phi,
            n_xi: self.n_xi,
            route: self.route,
            detail: Some(Detail::Profile),
            model: self.model,
        }
        .check(tire, budget)
    }
}

/// The figures a tire can be drawn as: its inflation's, then the loaded tire's.
#[utoipa::path(get, path = "/v1/tires/{id}/plots", operation_id = "list_plots", tag = "plots", params(("id" = String, Path, description = "Tire id")),
    responses(
        (status = 200, body = FigureList),
        (status = 404, description = "No such tire", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn plots(
    State(state): State<AppState>,
    PathParams(id): PathParams<String>,
) -> Result<Json<FigureList>, ApiError> {
    let tire = state.tires.require(&id)?;
    let link = |dir: &str, name: &str| FigureLink {
        name: name.to_string(),
        href: format!("/v1/tires/{}/{dir}/{name}.svg", tire.id),
    };
    let figures = FIGURES
        .iter()
        .map(|name| link("plots", name))
        .chain(
            LOADED_FIGURES
                .iter()
                .map(|name| link("axle-force/plots", name)),
        )
        .collect();
    Ok(Json(FigureList { figures }))
}

/// One figure of a tire's inflation, as SVG (cross-section, displacements, strains, forces, moments).
#[utoipa::path(get, path = "/v1/tires/{id}/plots/{file}", operation_id = "get_plot", tag = "plots",
    params(("id" = String, Path, description = "Tire id"), ("file" = String, Path, description = "Figure name with `.svg`, e.g. `cross-section.svg`"), PlotQuery),
    responses(
        (status = 200, description = "An SVG document", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such tire or figure", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad parameter", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Solver slots and backlog full; see Retry-After", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn plot(
    State(state): State<AppState>,
    PathParams((id, file)): PathParams<(String, String)>,
    Query(q): Query<PlotQuery>,
) -> Result<Response, ApiError> {
    let tire = state.tires.require(&id)?;
    let name = figure_name(&file, &FIGURES)?;
    let Inflation {
        pressure,
        grid,
        route,
        model,
        ..
    } = q.check(&tire, state.settings.cache_bytes)?;
    let key = SystemKey {
        tire: Arc::clone(&tire.id),
        grid,
        route,
    };
    let units = tire.tire.units;
    if model == ModelSpec::Nonlinear {
        return figure(
            &state,
            name,
            std::future::ready(Ok((tire, Lookup::Miss))),
            move |tire: &TireEntry| {
                let (mesh, inflation) = nonlinear_inflation(&tire.tire, grid, pressure)?;
                Ok(inflation_figures(&mesh, &inflation.solution, units))
            },
        )
        .await;
    }
    figure(&state, name, state.system(&tire, key), move |system| {
        let loads = Loads::pressure(pressure);
        let solution = Solution::solve(system, &loads)?.within_strain_range(system, &loads)?;
        Ok(inflation_figures(&system.mesh, &solution, units))
    })
    .await
}
