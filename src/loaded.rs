//! The loaded tire of either shell theory, as the CLI and the job runner meet it: a
//! prepared tire (the linear prepared contact or the nonlinear road with its table of
//! settled states) and its answers as [`AxleReport`]s.
//!
//! The service's request path keeps each kind in a cache of its own and answers from
//! there; everything that sweeps a list of loads or deflections comes through here, so
//! the two models are answered alike.

use crate::report::{plies, report_bytes, AxleReport, Detail, JsonStyle};
use crate::spec::ModelSpec;
use carcass_core::contact::{Contact, ContactSetup, Drive, RoadContact};
use carcass_core::grid::memory::{sum, Loading};
use carcass_core::grid::{Grid, Route};
use carcass_core::nonlinear::contact::{NonlinearRoad, RoadSetup, Warm};
use carcass_core::progress::Progress;
use carcass_core::tire::{Tire, Units};
use carcass_core::CoreError;
use std::sync::Arc;

/// A tire inflated and prepared for road loads by one of the two models.
#[derive(Debug, Clone)]
pub enum Prepared {
    Linear(Arc<RoadContact>),
    Nonlinear(Arc<NonlinearRoad>),
}

/// Bound of the memory of a loaded answer before its contact window is known: the
/// prepared contact ([`Grid::contact_bytes`]) and the loaded profile's solve and its
/// report, written in `style`. The window's share is checked when the window is known
/// ([`RoadContact::build_within`]).
pub fn axle_bytes(tire: &Tire, grid: &Grid, route: Route, style: JsonStyle) -> u64 {
    sum(&[
        grid.contact_bytes(route),
        grid.solve_bytes(route, Loading::General),
        report_bytes(grid, Detail::Profile, Loading::General, plies(tire), style),
    ])
}

/// Bound of the memory of a nonlinear loaded answer: the nonlinear road built over
/// its window and one answer on it with its loaded fields
/// ([`Grid::nonlinear_road_bytes`]), and its report with the loaded profile, written
/// in `style`. The road's window is not counted apart: its candidates are bounded by
/// the grid's nodes.
pub fn nonlinear_axle_bytes(tire: &Tire, grid: &Grid, style: JsonStyle) -> u64 {
    sum(&[
        grid.nonlinear_road_bytes(),
        report_bytes(grid, Detail::Profile, Loading::General, plies(tire), style),
    ])
}

/// A figure as (name, SVG document).
pub type Figure = (&'static str, String);

impl Prepared {
    /// Inflates `tire` to `pressure` and prepares it for `setup`'s window by `model`;
    /// the linear prepared contact is refused ([`CoreError::GridTooLarge`]) once its
    /// window is known, before its compliance is computed, when its memory bound
    /// exceeds `budget` bytes ([`RoadContact::build_within`]); the nonlinear road
    /// when its bound does, or its saddle-point LU would take it past `budget`
    /// ([`NonlinearRoad::build_within`]).
    pub fn build(
        tire: &Tire,
        pressure: f64,
        setup: &ContactSetup,
        model: ModelSpec,
        budget: u64,
        progress: &mut dyn Progress,
    ) -> Result<Self, CoreError> {
        Ok(match model {
            ModelSpec::Linear => Self::Linear(Arc::new(RoadContact::build_within(
                tire, pressure, setup, budget, progress,
            )?)),
            ModelSpec::Nonlinear => Self::Nonlinear(Arc::new(NonlinearRoad::build_within(
                tire,
                pressure,
                &RoadSetup::of(setup),
                budget,
                progress,
            )?)),
        })
    }

    pub fn model(&self) -> ModelSpec {
        match self {
            Self::Linear(_) => ModelSpec::Linear,
            Self::Nonlinear(_) => ModelSpec::Nonlinear,
        }
    }

    /// A sweep of answers in `units`, each warm-started from the one before: a
    /// linear one from its patch, a nonlinear one from its settled state and last
    /// factorization ([`NonlinearRoad::solve_from`]).
    pub fn sweep(&self, units: Units) -> Sweep<'_> {
        Sweep {
            prepared: self,
            last: None,
            warm: None,
            units,
        }
    }
}

/// Answers one after another on one prepared tire.
pub struct Sweep<'a> {
    prepared: &'a Prepared,
    /// The linear model's last answer, its next one's starting patch.
    last: Option<Contact>,
    /// What the nonlinear model's last answer left for the next.
    warm: Option<Warm>,
    units: Units,
}

impl Sweep<'_> {
    /// The answer to `drive`, at summary detail.
    pub fn answer(&mut self, drive: Drive) -> Result<AxleReport, CoreError> {
        Ok(match self.prepared {
            Prepared::Linear(rc) => {
                let c = rc.solve_from(drive, self.last.as_ref())?;
                let report = AxleReport::new(rc, &c, self.units);
                self.last = Some(c);
                report
            }
            Prepared::Nonlinear(road) => {
                AxleReport::nonlinear(road, &road.solve_from(drive, &mut self.warm)?, self.units)
            }
        })
    }
    /// The answer to `drive` at summary detail, with its full report (with the
    /// loaded profile) and its figures: the contact patch and the loaded
    /// cross-section.
    pub fn answer_with_figures(
        &mut self,
        drive: Drive,
    ) -> Result<(AxleReport, AxleReport, Vec<Figure>), CoreError> {
        let units = self.units;
        Ok(match self.prepared {
            Prepared::Linear(rc) => {
                let c = rc.solve_from(drive, self.last.as_ref())?;
                let increment = rc.increment(&c)?;
                let summary = AxleReport::new(rc, &c, units);
                let full = summary.clone().with_profile(rc, &c, &increment);
                let figures = crate::figures::loaded_figures(rc, &c, &increment, units);
                self.last = Some(c);
                (summary, full, figures)
            }
            Prepared::Nonlinear(road) => {
                let s = road.solve_from(drive, &mut self.warm)?;
                let summary = AxleReport::nonlinear(road, &s, units);
                let full = summary
                    .clone()
                    .with_nonlinear_profile(road, &road.solution(&s));
                let figures = crate::figures::nonlinear_loaded_figures(road, &s, units);
                (summary, full, figures)
            }
        })
    }
}
