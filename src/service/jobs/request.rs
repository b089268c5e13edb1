//! A job as submitted: the request, and its check into core values and a plan.

use crate::report::Detail;
use crate::service::axle::contact_setup;
use crate::service::error::ApiError;
use crate::service::input::{
    axle_bytes, nonlinear_axle_bytes, positive, solve_job_bytes, RequestPart,
};
use crate::service::store::JobKind;
use crate::service::tires::Tires;
use crate::spec::{GridSpec, LoadsSpec, ModelSpec, RouteSpec, TireSpec};
use carcass_core::contact::{ContactSetup, Drive, WindowBounds};
use carcass_core::grid::{Grid, Route};
use carcass_core::tire::{Loads, Tire};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use utoipa::ToSchema;

/// Most points of a sweep: the result carries a report per point, and each point
/// of a sweep over pressures is a factorization.
pub const MAX_SWEEP_POINTS: usize = 200;

/// Work to run in the background: a full solve or a sweep of the loaded tire.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct JobRequest {
    /// What to compute; a full solve when absent.
    #[serde(default)]
    pub kind: JobKind,
    /// The tire; or give `tire_id`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<TireSpec>,
    /// A stored tire, whose spec the job copies at submission; or give `spec`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tire_id: Option<String>,
    /// Grid of the solve; the spec's own when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridSpec>,
    #[serde(default)]
    pub route: RouteSpec,
    /// `solve`: the loads; the spec's own when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loads: Option<LoadsSpec>,
    /// `solve`: the detail of the report (sweeps report at summary detail).
    #[serde(default)]
    pub detail: Detail,
    /// `load-deflection`: the inflation pressure, positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
    /// `load-deflection`: the vertical loads, positive, 1 to 200, answered in this
    /// order (each solve starts from the one before, so ascending is quickest). Or
    /// give `deflections`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_loads: Option<Vec<f64>>,
    /// `load-deflection`: the deflections from the inflated free shape, positive, 1 to
    /// 200, instead of `vertical_loads`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deflections: Option<Vec<f64>>,
    /// The shell theory, `linear` when absent: for a solve, the nonlinear inflation
    /// (pressure, spin and edge rings; axisymmetric); for a sweep, see the
    /// axle-force route.
    #[serde(default, skip_serializing_if = "is_linear")]
    pub model: ModelSpec,
    /// `stiffness-vs-pressure`: the inflation pressures, positive, 1 to 200.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressures: Option<Vec<f64>>,
    /// `stiffness-vs-pressure`: the vertical load, positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_load: Option<f64>,
    /// Sweeps: mid-surface to contact surface along the normal, not negative (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tread_offset: Option<f64>,
    /// Sweeps: the largest deflection the contact window covers (default 35% of the
    /// section height, at most 87.5%).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deflection: Option<f64>,
}

crate::objects::objects_only!(JobRequest);

fn is_linear(m: &ModelSpec) -> bool {
    *m == ModelSpec::Linear
}

/// What a nonlinear solve job cannot take: the nonlinear inflation is axisymmetric
/// (harmonic 0 alone) and takes the pressure, spin and edge rings.
fn nonlinear_solve_inputs(loads: &Loads, route: Route) -> Result<(), ApiError> {
    let refuse = |field: &str, what: &str| {
        ApiError::invalid_body(
            field,
            format!(
                "the nonlinear inflation is axisymmetric and takes the pressure, spin and edge rings, \
                 not {what}; use model linear for them"
            ),
        )
    };
    if !loads.points.is_empty() {
        return Err(refuse("loads.point", "point loads"));
    }
    if !loads.patches.is_empty() {
        return Err(refuse("loads.patch", "patch loads"));
    }
    if route == Route::Direct {
        return Err(ApiError::invalid_body(
            "route",
            "the nonlinear inflation solves harmonic 0 alone; use route fourier (the default)",
        ));
    }
    Ok(())
}

/// A job request checked and turned into core values.
pub struct Checked {
    pub tire: Tire,
    /// The spec's content id, under which the request path caches its values.
    pub tire_id: Arc<str>,
    pub grid: Grid,
    pub route: Route,
    pub plan: Plan,
    /// The bound of what its run allocates (`grid::memory`), bytes; for a sweep,
    /// before its contact window is known.
    pub need_bytes: u64,
}

/// What a checked job runs.
pub enum Plan {
    Solve {
        loads: Loads,
        detail: Detail,
        model: ModelSpec,
    },
    LoadDeflection {
        pressure: f64,
        setup: ContactSetup,
        /// A load or a deflection per point, with the request's field of each.
        drives: Vec<(Drive, String)>,
        model: ModelSpec,
    },
    StiffnessVsPressure {
        pressures: Vec<f64>,
        load: f64,
        setup: ContactSetup,
        model: ModelSpec,
    },
}

impl JobRequest {
    /// Copies the spec of the stored tire `tire_id` names into the request, so that
    /// the job keeps its own copy.
    pub(super) fn resolve(mut self, tires: &Tires) -> Result<Self, ApiError> {
        if let (None, Some(id)) = (&self.spec, &self.tire_id) {
            let tire = tires.get(id).ok_or_else(|| {
                ApiError::invalid_body("tire_id", format!("no tire with id {id}"))
            })?;
            self.spec = Some(tire.spec.clone());
            self.tire_id = None;
        }
        Ok(self)
    }

    pub(super) fn spec(&self) -> Result<&TireSpec, ApiError> {
        match (&self.spec, &self.tire_id) {
            (Some(_), Some(_)) => Err(ApiError::invalid_body(
                "tire_id",
                "give spec or tire_id, not both",
            )),
            (Some(spec), None) => Ok(spec),
            (None, _) => Err(ApiError::invalid_body(
                "spec",
                "give spec (a tire spec) or tire_id (a stored tire)",
            )),
        }
    }

    /// The first field given that this kind of job does not use.
    fn stray_field(&self) -> Option<&'static str> {
        let given = [
            ("loads", self.loads.is_some()),
            ("detail", self.detail != Detail::Summary),
            ("pressure", self.pressure.is_some()),
            ("vertical_loads", self.vertical_loads.is_some()),
            ("deflections", self.deflections.is_some()),
            ("model", self.model != ModelSpec::Linear),
            ("pressures", self.pressures.is_some()),
            ("vertical_load", self.vertical_load.is_some()),
            ("tread_offset", self.tread_offset.is_some()),
            ("max_deflection", self.max_deflection.is_some()),
        ];
        let uses: &[&str] = match self.kind {
            JobKind::Solve => &["loads", "detail", "model"],
            JobKind::LoadDeflection => &[
                "pressure",
                "vertical_loads",
                "deflections",
                "model",
                "tread_offset",
                "max_deflection",
            ],
            JobKind::StiffnessVsPressure => &[
                "pressures",
                "vertical_load",
                "model",
                "tread_offset",
                "max_deflection",
            ],
        };
        given
            .into_iter()
            .find(|(name, is_given)| *is_given && !uses.contains(name))
            .map(|(name, _)| name)
    }

    /// A field this kind of job needs.
    fn needed<T: Clone>(&self, value: &Option<T>, field: &str) -> Result<T, ApiError> {
        value.clone().ok_or_else(|| {
            ApiError::invalid_body(field, format!("a {} job needs {field}", self.kind.as_str()))
        })
    }

    /// The points of a sweep: 1 to [`MAX_SWEEP_POINTS`] positive numbers.
    fn points(&self, values: &Option<Vec<f64>>, field: &str) -> Result<Vec<f64>, ApiError> {
        let values = self.needed(values, field)?;
        if values.is_empty() || values.len() > MAX_SWEEP_POINTS {
            return Err(ApiError::invalid_body(
                field,
                format!(
                    "{field} must hold 1 to {MAX_SWEEP_POINTS} values, got {}",
                    values.len()
                ),
            ));
        }
        values
            .iter()
            .enumerate()
            .map(|(k, &v)| positive(v, &format!("{field}[{k}]"), RequestPart::Body))
            .collect()
    }

    /// The points of a load-deflection job: its vertical loads or its deflections.
    fn drives(&self) -> Result<Vec<(Drive, String)>, ApiError> {
        let (field, drive): (&str, fn(f64) -> Drive) =
            match (&self.vertical_loads, &self.deflections) {
                (Some(_), Some(_)) => {
                    return Err(ApiError::invalid_body(
                        "deflections",
                        "give vertical_loads or deflections, not both",
                    ))
                }
                (None, Some(_)) => ("deflections", Drive::Deflection),
                _ => ("vertical_loads", Drive::Load),
            };
        let values = if field == "deflections" {
            &self.deflections
        } else {
            &self.vertical_loads
        };
        Ok(self
            .points(values, field)?
            .into_iter()
            .enumerate()
            .map(|(k, v)| (drive(v), format!("{field}[{k}]")))
            .collect())
    }

    /// Validates the request as the worker will run it; `budget` bounds what its solve
    /// allocates (`grid::memory`).
    pub fn check(&self, budget: u64) -> Result<Checked, ApiError> {
        let spec = self.spec()?;
        if let Some(field) = self.stray_field() {
            return Err(ApiError::invalid_body(
                field,
                format!("{field} does not apply to a {} job", self.kind.as_str()),
            ));
        }
        let tire = spec
            .validate()
            .map_err(|e| ApiError::from(e).within("spec"))?;
        let grid = match self.grid {
            Some(g) => Grid::new(g.n_phi, g.n_xi, "grid")?,
            None => spec.grid().map_err(|e| ApiError::from(e).within("spec"))?,
        };
        let route: Route = self.route.into();
        let setup = || {
            contact_setup(
                grid,
                route,
                self.tread_offset,
                self.max_deflection,
                WindowBounds::of(&tire),
                RequestPart::Body,
            )
        };
        let plan = match self.kind {
            JobKind::Solve => {
                let loads = self
                    .loads
                    .as_ref()
                    .unwrap_or(&spec.loads)
                    .to_loads(tire.units);
                // The spec's own loads were validated with the spec.
                if self.loads.is_some() {
                    loads.validate(tire.meridian.length(), "loads")?;
                }
                if self.model == ModelSpec::Nonlinear {
                    nonlinear_solve_inputs(&loads, route)?;
                }
                Plan::Solve {
                    loads,
                    detail: self.detail,
                    model: self.model,
                }
            }
            JobKind::LoadDeflection => Plan::LoadDeflection {
                pressure: positive(
                    self.needed(&self.pressure, "pressure")?,
                    "pressure",
                    RequestPart::Body,
                )?,
                drives: self.drives()?,
                setup: setup()?,
                model: self.model,
            },
            JobKind::StiffnessVsPressure => Plan::StiffnessVsPressure {
                pressures: self.points(&self.pressures, "pressures")?,
                load: positive(
                    self.needed(&self.vertical_load, "vertical_load")?,
                    "vertical_load",
                    RequestPart::Body,
                )?,
                setup: setup()?,
                model: self.model,
            },
        };
        let need = match &plan {
            Plan::Solve { loads, detail, .. } => {
                solve_job_bytes(&tire, &grid, route, loads, *detail)
            }
            // A sweep prepares one contact at a time (a linear one's window is checked
            // when known; a nonlinear road's bound counts every node as a candidate).
            Plan::LoadDeflection { model, .. } | Plan::StiffnessVsPressure { model, .. } => {
                match model {
                    ModelSpec::Linear => axle_bytes(&tire, &grid, route),
                    ModelSpec::Nonlinear => nonlinear_axle_bytes(&tire, &grid),
                }
            }
        };
        // A refusal names what the bound is of: a nonlinear sweep's is the road's.
        let bounded = match &plan {
            Plan::LoadDeflection {
                model: ModelSpec::Nonlinear,
                ..
            }
            | Plan::StiffnessVsPressure {
                model: ModelSpec::Nonlinear,
                ..
            } => carcass_core::nonlinear::contact::ROUTE,
            _ => route.name(),
        };
        grid.check_bytes(bounded, need, budget)?;
        Ok(Checked {
            tire,
            tire_id: spec.id().into(),
            grid,
            route,
            plan,
            need_bytes: need,
        })
    }

    /// The request of a job as stored at its submission.
    pub fn stored(input_json: &str) -> Result<Self, ApiError> {
        crate::spec::parse_json(input_json.as_bytes())
            .map_err(|e| ApiError::internal(format!("stored job input does not parse: {e}")))
    }
}
