//! The wire format of a tire spec (JSON), and its one-way trip into core types.
//!
//! Parse, don't validate: JSON becomes a [`TireSpec`] by serde (unknown fields are
//! rejected, an array where the schema says object is refused (`objects`), and a
//! type error names its JSON path), and a [`TireSpec`] becomes a
//! validated [`carcass_core::tire::Tire`] by [`TireSpec::validate`], which names the
//! offending field in every error. Past that point nothing is re-checked.
//!
//! Coordinates: `r` is the distance from the axis, `z` the position along it; the
//! meridian runs from the start bead to the end bead; `s` is arc length from the
//! start bead; `xi_deg` the circumferential angle. Load components are
//! (meridional, circumferential, normal), normal pointing out of the tire.

use carcass_core::error::CoreError;
use carcass_core::geometry::meridian::{Meridian, SegmentInput, Turn};
use carcass_core::grid::spacing::{Place, Refinement, Spacing};
use carcass_core::grid::{Grid, PAPER_GRID};
use carcass_core::laminate::{
    check_abd, check_modulus, CordRubber, Lamina, Laminate, LaminateMap, PlyInput, PlyMaterial,
};
use carcass_core::tire::{
    EdgeLoad, End, EndSupport, Loads, PatchLoad, PointLoad, Spin, Supports, Tire, Units,
};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

/// A complete tire spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct TireSpec {
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text: sources and assumptions behind the numbers.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    pub units: UnitsSpec,
    pub meridian: MeridianSpec,
    /// Laminates by meridian region, tiling [0, 1] of the normalised arc length.
    pub laminate: Vec<RegionSpec>,
    pub supports: SupportsSpec,
    #[serde(default)]
    pub loads: LoadsSpec,
    /// Default grid for solves of this tire, and where its meridian nodes go; the
    /// paper's 61 x 180, uniform, when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<TireGridSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum UnitsSpec {
    /// in, lbf, psi; areal density in lbm/in^2.
    #[serde(rename = "inch-pound")]
    InchPound,
    /// m, N, Pa; areal density in kg/m^2.
    #[serde(rename = "SI")]
    Si,
}

/// The meridian: a chain of lines and arcs, or a spline through points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", rename_all = "lowercase", deny_unknown_fields)]
pub enum MeridianSpec {
    Chain {
        /// (r, z) of the start bead.
        start: [f64; 2],
        segments: Vec<SegmentSpec>,
    },
    Spline {
        /// (r, z) points from the start bead to the end bead.
        points: Vec<[f64; 2]>,
    },
}

/// One segment, starting where the previous one ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", rename_all = "lowercase", deny_unknown_fields)]
pub enum SegmentSpec {
    Line {
        to: [f64; 2],
    },
    Arc {
        to: [f64; 2],
        center: [f64; 2],
        /// "ccw" or "cw" in the (r right, z up) plane; inferred from tangent
        /// continuity when absent (required for a first segment).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        direction: Option<DirectionSpec>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum DirectionSpec {
    Ccw,
    Cw,
}

/// A laminate over `[from, to)` of the normalised meridian arc length. Give exactly
/// one of `abd`, `isotropic`, `plies`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct RegionSpec {
    pub from: f64,
    pub to: f64,
    /// The 6x6 ABD matrix, rows (N_phi, N_xi, N_phixi, M_phi, M_xi, M_phixi).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub abd: Option<[[f64; 6]; 6]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isotropic: Option<IsotropicSpec>,
    /// Plies from the inner surface outward.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plies: Option<Vec<PlySpec>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct IsotropicSpec {
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub thickness: f64,
}

/// One ply: give exactly one of `lamina` and `cord_rubber`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct PlySpec {
    /// Cord angle from the meridian direction toward increasing xi, degrees.
    pub angle_from_meridian_deg: f64,
    pub thickness: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lamina: Option<LaminaSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cord_rubber: Option<CordRubberSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct LaminaSpec {
    pub e1: f64,
    pub e2: f64,
    pub g12: f64,
    pub nu12: f64,
}

/// Cord and rubber constants, combined by the Halpin-Tsai equations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct CordRubberSpec {
    pub cord_modulus: f64,
    pub cord_poisson: f64,
    pub rubber_modulus: f64,
    pub rubber_poisson: f64,
    pub cord_volume_fraction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct SupportsSpec {
    pub start: EndSupportSpec,
    pub end: EndSupportSpec,
}

/// A preset ("clamped": all fixed; "hinged": rotation free; "free") or each
/// degree of freedom "fixed" or "free".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum EndSupportSpec {
    Preset(PresetSpec),
    Each(EachSupportSpec),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum PresetSpec {
    Clamped,
    Hinged,
    Free,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct EachSupportSpec {
    pub u: FixitySpec,
    pub v: FixitySpec,
    pub w: FixitySpec,
    /// The meridional rotation.
    pub rotation: FixitySpec,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum FixitySpec {
    Fixed,
    Free,
}

/// (meridional, circumferential, normal) components; absent ones are zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct ComponentsSpec {
    #[serde(default)]
    pub meridional: f64,
    #[serde(default)]
    pub circumferential: f64,
    #[serde(default)]
    pub normal: f64,
}

impl ComponentsSpec {
    fn array(&self) -> [f64; 3] {
        [self.meridional, self.circumferential, self.normal]
    }
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct LoadsSpec {
    /// Inflation pressure.
    #[serde(default)]
    pub pressure: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point: Vec<PointLoadSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patch: Vec<PatchLoadSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub edge: Vec<EdgeLoadSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin: Option<SpinSpec>,
}

/// A concentrated force at (s, xi).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct PointLoadSpec {
    /// Arc length from the start bead.
    pub s: f64,
    pub xi_deg: f64,
    pub force: ComponentsSpec,
}

/// A uniform traction (force per area) over s in [a, b], xi in [c, d] degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct PatchLoadSpec {
    pub s: [f64; 2],
    pub xi_deg: [f64; 2],
    pub traction: ComponentsSpec,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum EndSpec {
    Start,
    End,
}

/// A ring load along a bead, uniform around the circumference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct EdgeLoadSpec {
    pub at: EndSpec,
    #[serde(default)]
    pub force_per_length: ComponentsSpec,
    /// Meridional bending moment per length (conjugate to the meridional rotation).
    #[serde(default)]
    pub moment_per_length: f64,
}

/// Steady spin: centrifugal load `areal_density * speed^2 * r`, radial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct SpinSpec {
    pub speed_rad_s: f64,
    /// lbm/in^2 (inch-pound) or kg/m^2 (SI).
    pub areal_density: f64,
}

/// Node counts of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct GridSpec {
    pub n_phi: usize,
    pub n_xi: usize,
}

/// A tire's default grid: node counts, and the spacing of the meridian nodes, which
/// every grid of the tire keeps (a request that names its own counts included).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct TireGridSpec {
    pub n_phi: usize,
    pub n_xi: usize,
    /// Uniform in arc length when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<SpacingSpec>,
}

/// Meridian nodes denser at the beads and around given places, so that boundary
/// layers and point loads do not need a uniformly fine grid. Each refinement makes
/// the nodes `ratio` times denser than far from every refinement at its place, the
/// extra density fading over `width` (arc length, the spec's length unit); where
/// refinements overlap their densities add. A node sits at every refined point and
/// at both ends of every refined interval. A clamped edge's boundary layer is about
/// `sqrt(R t)` long: a width of that and a ratio of 5 to 20 suit it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct SpacingSpec {
    /// Refinement at both beads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beads: Option<GradingSpec>,
    /// Refinements around points or intervals of the meridian.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub refine: Vec<RefineSpec>,
}

/// How much denser, over what length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct GradingSpec {
    /// Node density at the place over the density far from it, 1 to 1000.
    pub ratio: f64,
    /// Arc length over which the extra density fades (to 65% of its peak).
    pub width: f64,
}

/// A refinement around `s`: one arc length (a load line, say) or an interval
/// `[a, b]` (a region).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct RefineSpec {
    pub s: PlaceSpec,
    pub ratio: f64,
    pub width: f64,
}

/// An arc length from the start bead, or an interval of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum PlaceSpec {
    Point(f64),
    Interval([f64; 2]),
}

impl TireGridSpec {
    /// The validated spacing on a meridian of `length`.
    pub fn spacing(&self, length: f64) -> Result<Spacing, CoreError> {
        let Some(spec) = &self.spacing else {
            return Ok(Spacing::uniform());
        };
        let mut refinements = Vec::new();
        if let Some(b) = spec.beads {
            for s in [0.0, length] {
                let r = Refinement {
                    place: Place::Point(s),
                    ratio: b.ratio,
                    width: b.width,
                };
                refinements.push((r, "grid.spacing.beads".to_string()));
            }
        }
        for (k, r) in spec.refine.iter().enumerate() {
            let place = match r.s {
                PlaceSpec::Point(s) => Place::Point(s),
                PlaceSpec::Interval([a, b]) => Place::Interval(a, b),
            };
            let r = Refinement {
                place,
                ratio: r.ratio,
                width: r.width,
            };
            refinements.push((r, format!("grid.spacing.refine[{k}]")));
        }
        Spacing::new(refinements, length)
    }
}

crate::objects::objects_only!(
    TireSpec,
    MeridianSpec,
    SegmentSpec,
    RegionSpec,
    IsotropicSpec,
    PlySpec,
    LaminaSpec,
    CordRubberSpec,
    SupportsSpec,
    EachSupportSpec,
    ComponentsSpec,
    LoadsSpec,
    PointLoadSpec,
    PatchLoadSpec,
    EdgeLoadSpec,
    SpinSpec,
    GridSpec,
    TireGridSpec,
    SpacingSpec,
    GradingSpec,
    RefineSpec,
);

/// A JSON document that does not parse as a spec: where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ParseError {
    /// JSON path of the offending field ("." for the document itself).
    pub path: String,
    pub message: String,
}

/// The path of the field an error at `path` is about. serde reports a missing or
/// duplicated field at the object that lacks or repeats it, and names the field in
/// its message ("missing field `pressure`"); the path then goes on to the field.
pub fn error_field(path: &str, message: &str) -> String {
    let named = ["missing field `", "duplicate field `"]
        .iter()
        .find_map(|p| message.split_once(p))
        .and_then(|(_, rest)| rest.split_once('`'))
        .map(|(name, _)| name);
    match named {
        Some(name) if path.is_empty() || path == "." => name.to_string(),
        Some(name) if path == name || path.ends_with(&format!(".{name}")) => path.to_string(),
        Some(name) => format!("{path}.{name}"),
        None if path.is_empty() => ".".to_string(),
        None => path.to_string(),
    }
}

/// Parses JSON into `T`, naming the path of the first error.
pub fn parse_json<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, ParseError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        // serde_json appends " at line L column C"; the path says where already, but
        // the position helps in a long document, so keep it.
        let message = inner.to_string();
        ParseError {
            path: error_field(&path, &message),
            message,
        }
    })
}

fn end_support(e: &EndSupportSpec) -> EndSupport {
    match e {
        EndSupportSpec::Preset(PresetSpec::Clamped) => EndSupport::CLAMPED,
        EndSupportSpec::Preset(PresetSpec::Hinged) => EndSupport::HINGED,
        EndSupportSpec::Preset(PresetSpec::Free) => EndSupport::FREE,
        EndSupportSpec::Each(s) => {
            let f = |x: FixitySpec| x == FixitySpec::Fixed;
            EndSupport {
                u: f(s.u),
                v: f(s.v),
                w: f(s.w),
                rotation: f(s.rotation),
            }
        }
    }
}

impl From<UnitsSpec> for Units {
    fn from(u: UnitsSpec) -> Self {
        match u {
            UnitsSpec::InchPound => Units::InchPound,
            UnitsSpec::Si => Units::Si,
        }
    }
}

impl TireSpec {
    /// Parses a JSON document.
    pub fn from_json(bytes: &[u8]) -> Result<Self, ParseError> {
        parse_json(bytes)
    }

    /// Content address: SHA-256 of the canonical JSON of the spec (the same spec,
    /// whatever its formatting or key order, gives the same id).
    pub fn id(&self) -> String {
        let canonical = serde_json::to_vec(self).expect("a spec always serialises");
        let digest = Sha256::digest(&canonical);
        digest.iter().take(16).map(|b| format!("{b:02x}")).collect()
    }

    /// The spec's grid, or the paper's.
    pub fn grid(&self) -> Result<Grid, CoreError> {
        match &self.grid {
            Some(g) => Grid::new(g.n_phi, g.n_xi, "grid"),
            None => Ok(PAPER_GRID),
        }
    }

    /// Validates into core types.
    pub fn validate(&self) -> Result<Tire, CoreError> {
        let units: Units = self.units.into();
        let meridian = match &self.meridian {
            MeridianSpec::Chain { start, segments } => {
                let segs: Vec<SegmentInput> = segments
                    .iter()
                    .map(|s| match s {
                        SegmentSpec::Line { to } => SegmentInput::Line { to: *to },
                        SegmentSpec::Arc {
                            to,
                            center,
                            direction,
                        } => SegmentInput::Arc {
                            to: *to,
                            center: *center,
                            turn: direction.map(|d| match d {
                                DirectionSpec::Ccw => Turn::CounterClockwise,
                                DirectionSpec::Cw => Turn::Clockwise,
                            }),
                        },
                    })
                    .collect();
                Meridian::chain(*start, &segs, "meridian.chain")?
            }
            MeridianSpec::Spline { points } => Meridian::spline(points, "meridian.spline")?,
        };
        let mut regions = Vec::with_capacity(self.laminate.len());
        for (k, r) in self.laminate.iter().enumerate() {
            let path = format!("laminate[{k}]");
            let given = [r.abd.is_some(), r.isotropic.is_some(), r.plies.is_some()]
                .iter()
                .filter(|x| **x)
                .count();
            if given != 1 {
                return Err(CoreError::spec(
                    path,
                    format!("give exactly one of abd, isotropic, plies (got {given})"),
                ));
            }
            let modulus = |value: f64, field: &str, what: &str| {
                check_modulus(value, units, &format!("{path}.{field}"), what)
            };
            // Regions out of order are for LaminateMap::new to refuse, by name.
            let span = ((0.0..1.0).contains(&r.from) && r.from < r.to && r.to <= 1.0)
                .then_some((r.from, r.to));
            let lam = if let Some(abd) = &r.abd {
                let field = format!("{path}.abd");
                if let Some(span) = span {
                    check_abd(abd, &meridian, span, units, &field)?;
                }
                Laminate::from_abd(*abd, &field)?
            } else if let Some(iso) = &r.isotropic {
                modulus(
                    iso.youngs_modulus,
                    "isotropic.youngs_modulus",
                    "Young's modulus",
                )?;
                Laminate::isotropic(
                    iso.youngs_modulus,
                    iso.poisson_ratio,
                    iso.thickness,
                    &format!("{path}.isotropic"),
                )?
            } else {
                let plies = r.plies.as_ref().expect("counted above");
                let mut inputs = Vec::with_capacity(plies.len());
                for (j, p) in plies.iter().enumerate() {
                    let ply = format!("plies[{j}]");
                    if let Some(l) = &p.lamina {
                        modulus(l.e1, &format!("{ply}.lamina.e1"), "E1")?;
                        modulus(l.e2, &format!("{ply}.lamina.e2"), "E2")?;
                        modulus(l.g12, &format!("{ply}.lamina.g12"), "G12")?;
                    }
                    if let Some(c) = &p.cord_rubber {
                        let cord = format!("{ply}.cord_rubber");
                        modulus(
                            c.cord_modulus,
                            &format!("{cord}.cord_modulus"),
                            "cord modulus",
                        )?;
                        let rubber = format!("{cord}.rubber_modulus");
                        modulus(c.rubber_modulus, &rubber, "rubber modulus")?;
                    }
                    let material = match (&p.lamina, &p.cord_rubber) {
                        (Some(l), None) => PlyMaterial::Lamina(Lamina {
                            e1: l.e1,
                            e2: l.e2,
                            g12: l.g12,
                            nu12: l.nu12,
                        }),
                        (None, Some(c)) => PlyMaterial::CordRubber(CordRubber {
                            cord_modulus: c.cord_modulus,
                            cord_poisson: c.cord_poisson,
                            rubber_modulus: c.rubber_modulus,
                            rubber_poisson: c.rubber_poisson,
                            cord_volume_fraction: c.cord_volume_fraction,
                        }),
                        _ => {
                            return Err(CoreError::spec(
                                format!("{path}.plies[{j}]"),
                                "give exactly one of lamina, cord_rubber",
                            ))
                        }
                    };
                    inputs.push(PlyInput {
                        angle_deg: p.angle_from_meridian_deg,
                        thickness: p.thickness,
                        material,
                    });
                }
                Laminate::plies(&inputs, &format!("{path}.plies"))?
            };
            let thickness = if r.isotropic.is_some() {
                format!("{path}.isotropic.thickness")
            } else {
                format!("{path}.plies")
            };
            if let Some(span) = span {
                lam.check_wall(&meridian, span, units, &thickness)?;
            }
            regions.push((r.from, r.to, lam));
        }
        let laminate = LaminateMap::new(regions, "laminate")?;
        let supports = Supports {
            start: end_support(&self.supports.start),
            end: end_support(&self.supports.end),
        };
        let loads = self.loads.to_loads(units);
        loads.validate(meridian.length(), "loads")?;
        let grid = self.grid()?;
        let spacing = match &self.grid {
            Some(g) => g.spacing(meridian.length())?,
            None => Spacing::uniform(),
        };
        // The spec's own grid must place its nodes.
        spacing.nodes(meridian.length(), grid.n_phi, "grid")?;
        Ok(Tire {
            name: self.name.clone(),
            units,
            meridian,
            spacing,
            laminate,
            supports,
            loads,
        })
    }
}

impl LoadsSpec {
    /// Core loads in the spec's units.
    pub fn to_loads(&self, units: Units) -> Loads {
        Loads {
            pressure: self.pressure,
            points: self
                .point
                .iter()
                .map(|p| PointLoad {
                    s: p.s,
                    xi: p.xi_deg.to_radians(),
                    force: p.force.array(),
                })
                .collect(),
            patches: self
                .patch
                .iter()
                .map(|p| PatchLoad {
                    s: p.s,
                    xi: [p.xi_deg[0].to_radians(), p.xi_deg[1].to_radians()],
                    traction: p.traction.array(),
                })
                .collect(),
            edges: self
                .edge
                .iter()
                .map(|e| EdgeLoad {
                    end: match e.at {
                        EndSpec::Start => End::Start,
                        EndSpec::End => End::End,
                    },
                    force: e.force_per_length.array(),
                    moment: e.moment_per_length,
                })
                .collect(),
            spin: self.spin.as_ref().map(|s| Spin {
                omega: s.speed_rad_s,
                areal_mass: units.areal_mass_to_force(s.areal_density),
            }),
        }
    }
}

/// Which way to solve: one banded system per harmonic, or the paper's full grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum RouteSpec {
    #[default]
    Fourier,
    Direct,
}

/// Which shell theory answers: the geometrically nonlinear shell (finite rotations,
/// small strain, the pressure on the deformed surface, the road's contact on it) or
/// the linear one (an inflation about the unloaded shape, a loaded tire linearised
/// about its inflated shape).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ModelSpec {
    #[default]
    Linear,
    Nonlinear,
}

impl From<RouteSpec> for carcass_core::grid::Route {
    fn from(r: RouteSpec) -> Self {
        match r {
            RouteSpec::Fourier => Self::Fourier,
            RouteSpec::Direct => Self::Direct,
        }
    }
}

impl From<carcass_core::grid::Route> for RouteSpec {
    fn from(r: carcass_core::grid::Route) -> Self {
        match r {
            carcass_core::grid::Route::Fourier => Self::Fourier,
            carcass_core::grid::Route::Direct => Self::Direct,
        }
    }
}
