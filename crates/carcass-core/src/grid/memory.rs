//! What a solve on a grid allocates: upper bounds of its heap, part by part, from the
//! sizes of the values it builds.
//!
//! Each part is counted from the types it is made of (`size_of`) and how many of them
//! the grid makes, at the most each can hold:
//!
//! - the **mesh**: per meridian node its node, half station, frame and curvatures, and
//!   four strain locations (meridional edge, hoop edge, cell, node), each with at most
//!   [`KINEMATICS`] kinematic vectors of at most [`TERMS`] terms, their real-space
//!   stencils of at most [`BLOCKS`] blocks, and four quadrature corners of at most six
//!   strains; per station the cosine and sine tables and the FFT plans of both
//!   directions (a length without small factors is done by Bluestein's algorithm on a
//!   power of two of at least `2 n - 1`: at most [`FFT_WORDS`] complex words a station);
//! - the **operator**: a strain record (values and gradients) and the stresses
//!   of every location; about a prestressed state also the geometric stiffness of each
//!   location, and while it is built the reference and linearised strain records;
//! - the **harmonic matrices**: `K_n` of every harmonic, banded, complex;
//! - the **factorization**: on the Fourier route a banded LU of every harmonic (the
//!   larger of Cholesky and LU with its pivots), plus the copy of one `K_n` the LU
//!   makes; on the direct route the triplets, the compressed matrix and the sparse
//!   factor;
//! - the **solve**: load, displacements, residual, correction and reactions as
//!   spectra of the loaded harmonics, with their per-harmonic temporaries, and the
//!   node fields (twenty quantities per node); a solve that is refused past the strain
//!   range solves a unit pressure once more;
//! - the **grid fields**, when asked: twenty quantities at every node and station.
//!
//! The parts are added, not maximised over the phases of a solve, so the sum is an
//! upper bound of any phase's peak. One term is not a count: the fill of the direct
//! route's sparse Cholesky under faer's approximate minimum degree ordering has no
//! closed form. It is bounded by [`DIRECT_FILL_BYTES`] per `N log2 N` (`N` unknowns),
//! the largest ratio of the factorization's heap to `N log2 N` measured over long
//! meridian, long circumference and square grids, with a margin (`tests/memory.rs`
//! measures every part against a counting allocator).

use super::{Grid, Route};
use crate::shell::energy::{Corner, CornerStrain, RealKinematic};
use crate::shell::mesh::{Half, Node};
use crate::shell::strain::{Kinematic, Location, StrainFirst, Term};
use crate::shell::HALF_BANDWIDTH;
use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;
use std::mem::size_of;

/// Most kinematic vectors a strain location has (a node's: tangent, circumferential
/// derivative, meridional and circumferential second derivatives).
pub const KINEMATICS: u64 = 4;
/// Most terms a kinematic vector has (a node's second meridional derivative: two chords).
pub const TERMS: u64 = 4;
/// Most real-space blocks of one kinematic vector: its terms times the widest
/// circumferential stencil (three stations).
pub const BLOCKS: u64 = TERMS * 3;
/// Most strains of a quadrature corner.
const CORNER_STRAINS: u64 = 6;
/// Complex words per station of one FFT plan: Bluestein's inner transform of at most
/// `4 n` points, its twiddles and the chirp, with room for the inner plan's own.
pub const FFT_WORDS: u64 = 12;
/// Bytes of the direct route's sparse factorization per `N log2 N` (module doc).
pub const DIRECT_FILL_BYTES: u64 = 640;
/// What every solve holds besides, whatever the grid: laminates, headers, small tables.
pub const FIXED_BYTES: u64 = 1 << 20;
/// Quantities kept at every node (`solution::QUANTITIES`).
pub const NODE_QUANTITIES: u64 = 20;

const fn words<T>(n: u64) -> u64 {
    n.saturating_mul(size_of::<T>() as u64)
}

/// Whether a solve's loads have every harmonic (point and patch loads, a road) or
/// harmonic 0 alone (pressure, spin, ring loads).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loading {
    Axisymmetric,
    General,
}

/// Bytes a built vector holds, its capacity's: what a value's weight counts where
/// it is measured rather than bounded.
pub(crate) fn held<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// A product of counts, saturating.
fn product(factors: &[u64]) -> u64 {
    factors
        .iter()
        .try_fold(1u64, |a, &b| a.checked_mul(b))
        .unwrap_or(u64::MAX)
}

/// Sum of parts, saturating.
pub fn sum(parts: &[u64]) -> u64 {
    parts.iter().fold(0u64, |a, &b| a.saturating_add(b))
}

impl Grid {
    fn nodes(&self) -> u64 {
        self.n_phi as u64
    }
    fn stations(&self) -> u64 {
        self.n_xi as u64
    }
    fn dofs(&self) -> u64 {
        (self.n_phi as u64).saturating_mul(3).saturating_add(2)
    }
    /// Strain locations of one station: `4 n_phi - 2`, counted as `4 n_phi`.
    fn locations(&self) -> u64 {
        self.nodes().saturating_mul(4)
    }
    /// Nodes times stations.
    pub fn points(&self) -> u64 {
        self.nodes().saturating_mul(self.stations())
    }

    /// Heap of the mesh (module doc).
    pub fn mesh_bytes(&self) -> u64 {
        let per_node = words::<Node>(1)
            + words::<Half>(1)
            + words::<Matrix3<f64>>(1)
            + words::<[f64; 2]>(1)
            + 4 * (words::<Corner>(1)
                + words::<CornerStrain>(CORNER_STRAINS)
                + words::<f64>(CORNER_STRAINS * CORNER_STRAINS));
        let per_location = words::<Location>(1)
            + KINEMATICS
                * (words::<Kinematic>(1)
                    + words::<Term>(TERMS)
                    + words::<Vector3<f64>>(1)
                    + words::<RealKinematic>(1)
                    + words::<(usize, i64, Matrix3<f64>)>(BLOCKS))
            + words::<Vec<RealKinematic>>(1);
        let per_station = 2 * words::<f64>(1) + 2 * words::<Complex64>(FFT_WORDS);
        sum(&[
            self.nodes().saturating_mul(per_node),
            self.locations().saturating_mul(per_location),
            self.stations().saturating_mul(per_station),
        ])
    }

    /// Heap of the stiffness operator about the undeformed state, or about a
    /// prestressed one with what building it holds at its peak (module doc).
    pub fn operator_bytes(&self, prestressed: bool) -> u64 {
        let record = words::<StrainFirst>(1);
        let per_location = record + words::<[f64; 2]>(1) + words::<Option<Box<[f64; 144]>>>(1);
        let extra = if prestressed {
            // Geometric stiffness of every location, and the reference and linearised
            // records while the state is made.
            words::<[f64; 144]>(1) + 2 * record
        } else {
            0
        };
        sum(&[
            self.locations().saturating_mul(per_location + extra),
            words::<Vector3<f64>>(self.nodes()),
        ])
    }

    /// Heap of `K_n` for `harmonics` harmonics.
    pub fn harmonic_matrix_bytes(&self, harmonics: u64) -> u64 {
        let band = 2 * HALF_BANDWIDTH as u64 + 1;
        product(&[harmonics, self.dofs(), band, size_of::<Complex64>() as u64])
    }

    /// Heap of a factorization of `harmonics` harmonics on `route`, at its peak.
    pub fn factor_bytes(&self, route: Route, harmonics: u64) -> u64 {
        let kb = HALF_BANDWIDTH as u64;
        match route {
            Route::Fourier => {
                let lu = words::<Complex64>(3 * kb + 1) + words::<usize>(1);
                let cholesky = words::<Complex64>(kb + 1);
                sum(&[
                    product(&[harmonics, self.dofs(), lu.max(cholesky)]),
                    // The copy of one K_n the LU pins, and the mask of pinned unknowns.
                    self.harmonic_matrix_bytes(1),
                    self.dofs(),
                ])
            }
            Route::Direct => {
                let n = self.dofs().saturating_mul(self.stations());
                // Every unknown couples to at most 2 kb + 1 of five stations' unknowns:
                // the triplets (freed before the factorization, counted anyway) and
                // the compressed matrix (value and row index per entry).
                let nnz = product(&[n, 2 * kb + 1, 5]);
                let triplet = 2 * size_of::<usize>() as u64 + size_of::<f64>() as u64;
                let fill = (DIRECT_FILL_BYTES as f64 * n as f64 * (n.max(2) as f64).log2()) as u64;
                sum(&[
                    nnz.saturating_mul(triplet),
                    nnz.saturating_mul(16),
                    fill,
                    // Unknown to row, pins, and the rigid modes' grid vectors.
                    n.saturating_mul(16 + 1 + 6 * 16),
                ])
            }
        }
    }

    /// Heap of a solve with its checks and node fields (module doc), for `loading`.
    pub fn solve_bytes(&self, route: Route, loading: Loading) -> u64 {
        let loaded = match loading {
            Loading::Axisymmetric => 1,
            Loading::General => self.harmonics() as u64,
        };
        let complex = size_of::<Complex64>() as u64;
        // Load, displacements, residual, correction, reactions, and per harmonic the
        // product K q, the residual and the solve's copy; a BTreeMap node each.
        let spectra = product(&[
            8,
            loaded,
            self.dofs().saturating_mul(complex).saturating_add(64),
        ]);
        // Node fields, and their per-harmonic temporaries.
        let fields = product(&[2, loaded, NODE_QUANTITIES, self.nodes(), complex]);
        // The direct route solves on the grid: the load, the right-hand side and the
        // answer in space.
        let grid = match route {
            Route::Fourier => 0,
            Route::Direct => product(&[3, self.dofs(), self.stations(), 8]),
        };
        // A refusal past the strain range solves a unit pressure once more.
        sum(&[spectra, fields, grid]).saturating_mul(2)
    }

    /// Heap of the node fields synthesised at every node and station, with the
    /// synthesis's buffers.
    pub fn grid_field_bytes(&self) -> u64 {
        let n_xi = self.stations();
        sum(&[
            product(&[NODE_QUANTITIES, self.points(), 8]),
            // Batches of 64 rows, the FFT's scratch and its plans.
            product(&[64 + 2 * FFT_WORDS, n_xi, size_of::<Complex64>() as u64]),
        ])
    }

    /// Upper bound of the heap of a system built and factorized on this grid by
    /// `route` (every harmonic), and of one solve of `loading` on it: what the budget
    /// checks hold a request or a job to, the report apart.
    pub fn memory_bytes(&self, route: Route, loading: Loading) -> u64 {
        let h = self.harmonics() as u64;
        sum(&[
            FIXED_BYTES,
            self.mesh_bytes(),
            self.operator_bytes(false),
            self.harmonic_matrix_bytes(h),
            self.factor_bytes(route, h),
            self.solve_bytes(route, loading),
        ])
    }

    /// Upper bound of the heap of a prepared contact on this grid (the tire inflated
    /// on harmonic 0, the prestressed system of every harmonic by `route`) before its
    /// candidate window is known; [`contact_window_bytes`] adds the window's share.
    pub fn contact_bytes(&self, route: Route) -> u64 {
        let h = self.harmonics() as u64;
        sum(&[
            FIXED_BYTES,
            // The elastic system of harmonic 0 and the inflation.
            self.mesh_bytes(),
            self.operator_bytes(false),
            self.harmonic_matrix_bytes(1),
            self.factor_bytes(Route::Fourier, 1),
            self.solve_bytes(Route::Fourier, Loading::Axisymmetric),
            // Harmonics 0 and 1 of the elastic stiffness, kept for the axle solve.
            self.harmonic_matrix_bytes(2),
            // The prestressed system and one road solve on it.
            self.mesh_bytes(),
            self.operator_bytes(true),
            self.harmonic_matrix_bytes(h),
            self.factor_bytes(route, h),
            self.solve_bytes(route, Loading::General),
        ])
    }
}

impl Grid {
    /// Upper bound of the heap of a nonlinear road on this grid
    /// (`nonlinear::contact::NonlinearRoad`: the nonlinear inflation, the walk over
    /// its window with its table of settled states) and of one answer on it with its
    /// loaded fields: what a nonlinear sweep, and so the axle force by
    /// `model=nonlinear`, is admitted on. Its parts, for `N` unknowns on the full
    /// grid:
    ///
    /// - the **inflation** on harmonic 0 (a mesh, the prestressed operator, banded
    ///   factors and solves, as [`Grid::contact_bytes`] counts them) and the road's
    ///   own mesh;
    /// - the **tangents** on the full grid: the energy's and the follower
    ///   pressure's, each five banded station blocks a station
    ///   (`shell::field::StationMatrix`), and the tangent's reduced lower triangle
    ///   with its pattern and the order of its entries;
    /// - the **Cholesky factor** of the reduced tangent in the grid's
    ///   nested-dissection order, in its precision
    ///   (`nonlinear::contact::FACTOR_PRECISION`), its entries bounded from the
    ///   order alone ([`crate::solve::ordering::fill_bound`]);
    /// - **grid vectors**: [`ROAD_VECTORS`] of `N` (the table of settled states and
    ///   their rates, Newton's residuals, steps and forces) and the answer's node
    ///   fields on every station.
    ///
    /// It bounds the default linear solver's steps (the reduced tangent by
    /// Cholesky). The saddle-point LU, the reference and the fallback where that
    /// tangent is not positive definite, fills several times more, in an order
    /// (COLAMD) with no closed form: its share is bounded from its symbolic
    /// factorization once that is computed, the first time the LU is needed
    /// (`nonlinear::contact::NonlinearRoad::saddle_point_bytes`, `solve::lu`), and
    /// the road is held to its budget with it before the numeric factorization.
    pub fn nonlinear_road_bytes(&self) -> u64 {
        let n = self.dofs().saturating_mul(self.stations());
        let kb = HALF_BANDWIDTH as u64;
        let band = product(&[n, 5, 2 * kb + 1]);
        // In the road's precision, and the scaling of a single-precision factor
        // (a number a row; counted either way).
        let precision = crate::nonlinear::contact::FACTOR_PRECISION;
        let fill = crate::solve::ordering::fill_bound(self.n_phi, self.n_xi, self.dofs() as usize)
            .saturating_mul(precision.entry_bytes() as u64)
            .saturating_add(n.saturating_mul(8));
        sum(&[
            FIXED_BYTES,
            // The nonlinear inflation, and the road's mesh.
            self.mesh_bytes(),
            self.operator_bytes(true),
            self.harmonic_matrix_bytes(1),
            self.factor_bytes(Route::Fourier, 1),
            self.solve_bytes(Route::Fourier, Loading::Axisymmetric),
            self.mesh_bytes(),
            // Two tangents' station blocks; the reduced triangle's values, row
            // indices and entry order (half the band's entries, counted whole).
            band.saturating_mul(2 * 8),
            band.saturating_mul(3 * 8),
            fill,
            product(&[n, ROAD_VECTORS, 8]),
            // A factorization's border: per unknown, a full-grid vector and the
            // tangent's column (a node's three rows over five stations' bands).
            product(&[
                crate::nonlinear::contact::MAX_BORDER as u64,
                n.saturating_mul(8)
                    .saturating_add(3 * 5 * (2 * kb + 1) * 16),
            ]),
            self.grid_field_bytes(),
        ])
    }
}

/// Full-grid vectors a nonlinear road holds at its peak: room for 40 settled states
/// of its table with their rates (two vectors each; the build aims for eight steps
/// and its tables hold five to a dozen), Newton's residuals, steps and forces
/// (`tests/memory.rs`), and the deflection's step that a factorization keeps
/// (its reaction is kept at the candidates alone).
pub const ROAD_VECTORS: u64 = 97;

/// Heap of a contact window of `candidates` nodes on `nodes` meridian nodes of
/// `grid`: their compliance (a square matrix), the responses of its unit loads (the
/// radial and circumferential displacement of every node at every station, two loads
/// per node) with the loads' spectra, and the table of settled patches (an active
/// flag per candidate, one patch every 5% of the window).
pub fn contact_window_bytes(grid: &Grid, candidates: u64, nodes: u64) -> u64 {
    let complex = size_of::<Complex64>() as u64;
    sum(&[
        product(&[candidates, candidates, 8]),
        product(&[nodes, 2, grid.points(), 16]),
        product(&[
            4,
            grid.harmonics() as u64,
            grid.dofs().saturating_mul(complex).saturating_add(64),
        ]),
        product(&[candidates, 24, 1 + 8]),
        words::<crate::contact::Candidate>(candidates),
    ])
}
