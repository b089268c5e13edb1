//! Nonlinear road contact: the tire, inflated by [`inflate`](super::inflation::inflate),
//! pressed on a rigid flat frictionless road, with finite rotations throughout.
//!
//! # Setting
//! The spin axis is our `z`; the road is the plane `x = R_f - delta` below the
//! wheel centre, touching the tire at `xi = 0`. `R_f` is the largest `x` of the
//! inflated contact surface, so `delta` is the deflection from the inflated free
//! shape. The contact surface is the mid-surface moved out by `tread_offset` along
//! the inflated normal, which travels with its node: the normal's own turn in the
//! patch (a few degrees where the tread flattens) moves the contact point by
//! `tread_offset (1 - cos theta)`, which this model leaves out.
//!
//! # Why the constraint is linear
//! A node's deformed position is its reference position plus its displacement
//! turned into the global frame, `x = R_j (X_i + B_i u)`: linear in the unknowns,
//! however large the rotation. The gap to a flat road along its fixed normal is
//! therefore linear too,
//!
//! ```text
//!   g_k(q, delta) = R_f - delta - x_k(q),   x_k(q) = x0_k + a_k . (q - q0)
//! ```
//!
//! so all the nonlinearity is the shell's (its energy and the follower pressure),
//! and the contact force `-lambda_k e_x` has the fixed generalised direction
//! `-lambda_k a_k`.
//!
//! # Solution
//! Semi-smooth Newton (the primal-dual active set of Hintermueller, Ito & Kunisch,
//! SIAM J. Optim. 13 (2002) 865, applied to the nonlinear residual) on the whole
//! (phi, xi) grid: at each iteration the active set is `{k : lambda_k - c g_k > 0}`
//! and one linear saddle-point system
//!
//! ```text
//!   [ K(q)  A^T ] [ dq     ]   [ -(dW/dq - f(q)) ]
//!   [ A     0   ] [ lambda ] = [  R_f - delta - x_A(q) ]
//! ```
//!
//! (inactive multipliers held at zero). Since `a_k` is the first row of the
//! orthonormal `R_j B_i`, turning each candidate node's unknowns by it makes the
//! first one the node's displacement along the road normal: an active candidate's
//! constraint prescribes it, its multiplier is that unknown's reaction, and the
//! rest is the tangent on the remaining unknowns, symmetric and positive definite
//! at a stable state, factorized by faer's sparse Cholesky in the grid's
//! nested-dissection order ([`LinearSolver::Reduced`], the default; see
//! [`crate::solve::ordering`]), in single precision ([`FACTOR_PRECISION`]: a
//! Newton step's residual and gaps are computed in double precision, which is
//! what the answer is held to, and a step's solve is no more accurate than its
//! tangent is current anyway). The deflection enters linearly, so a
//! given load costs one more back-substitution. Where Cholesky finds the tangent not
//! positive definite, the saddle-point system itself is solved by sparse LU with
//! partial pivoting ([`LinearSolver::SaddlePoint`], [`crate::solve::lu`]). Either matrix keeps one pattern for
//! every state and active set (decoupled or inactive rows keep their entries as
//! zeros), so its fill-reducing ordering and symbolic factorization are computed
//! once per tire and reused by every iteration and request. A factorization
//! also serves the next steps while each step cuts the residual tenfold, or while
//! a few more at its rate would reach the tolerance (chord steps: one evaluation
//! of the internal forces and one back-substitution each),
//! for its own active set or, through a border of the few normals whose status
//! changed since (the Schur complement of the bordered system, see
//! [`ReducedFactor`]), for a nearby one, exactly; and the rates of a settled state
//! are solved on its own tangent by conjugate gradients preconditioned with it.
//!
//! # Continuation and the table of states
//! [`NonlinearRoad::build`] walks the deflection from 0 to the window's
//! `max_deflection` in even steps (a tangent predictor from the last settled state's
//! rate `d/d delta` with its patch held, a step halved when Newton does not settle
//! and grown back after) and
//! keeps every settled state with its rate. A request starts from the cubic Hermite
//! interpolation of the two states that bracket its load or deflection, and settles
//! in a few iterations where the patch changes little between them; a request for a
//! state of the table is that state, with its rate, at once. In a sweep
//! ([`NonlinearRoad::solve_from`]) the answer before is a settled state too, so it
//! brackets beside the table's, and its last factorization is tried for the first
//! step (kept only where that step lowers the residual).
//!
//! # Memory
//! [`NonlinearRoad::build_within`] holds the road to a budget: at once to its bound
//! ([`Grid::nonlinear_road_bytes`], which counts the reduced tangent's Cholesky
//! factor from the nested-dissection order), and, the first time the saddle-point
//! LU is needed (asked for, or where Cholesky finds the tangent not positive
//! definite), to that bound with the LU's share, counted from its symbolic
//! factorization ([`crate::solve::lu`]: the left-looking LU, whose factor's
//! entries George and Ng's bound holds before any value is factorized). Past the
//! budget the road, or the answer that needed the LU, is refused with
//! [`CoreError::GridTooLarge`] before the numeric factorization. One factorization
//! is held at a time: the last one is dropped before the next is made, the rates'
//! included.

use super::inflation::{inflate, NonlinearInflation};
use super::statics;
use super::{Newton, NewtonStep, StepSolve};
use crate::contact::{Candidate, Drive, Patch};
use crate::error::{CoreError, Result};
use crate::grid::Grid;
use crate::loads::load_vector;
use crate::progress::{check, Progress};
use crate::shell::field::{self, StationMatrix};
use crate::shell::{dof, Mesh, HALF_BANDWIDTH};
use crate::solution::{Equilibrium, Wrench};
use crate::solve::lu::{self, SymbolicLu};
use crate::solve::ordering::{self, Cholesky, Precision};
use crate::solve::{fixed_dofs, rigid};
use crate::tire::{Loads, Tire};
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::sparse::{Pair, SparseColMat, SparseColMatRef, SymbolicSparseColMat, Triplet};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

/// Most semi-smooth Newton iterations for one state.
const MAX_ITERATIONS: usize = 30;

/// A factorization is reused for the next Newton step (a chord step) while its
/// last step cut the relative residual by at least this factor.
const CHORD: f64 = 0.1;

/// A factorization is also reused while this many more chord steps at the last
/// step's rate would reach the tolerance: a tangent and a factorization cost
/// about as much as ten to fourteen chord steps at 61 x 180 (0.45-0.7 s against
/// 40-50 ms, a chord step solving for its residual alone). With eight, a
/// deflection between two states of the table took a second factorization.
const CHORD_STEPS: i32 = 10;

/// Most unknowns in the border of a factorization (the normals whose status
/// differs from the active set it was made for) before a new one is made: each
/// costs a back-substitution and a full-grid vector (`Grid::nonlinear_road_bytes`).
pub const MAX_BORDER: usize = 96;

/// Most trial steps on one factorization to find the active set of its
/// linearised problem.
const MAX_INNER: usize = 8;

/// The arithmetic of the reduced tangent's factorization: single precision on
/// the tangent scaled to a unit diagonal ([`Precision::Single`]). Newton's steps
/// need no more: a chord step's own tangent is a step or more old, which its
/// solve's error (about 2e-6 of the right-hand side, measured at every table
/// state at 61 x 180: one step of refinement then leaves 1e-10, two 1e-13) adds
/// to at that size, and the answer is held to the residual and the gaps, computed
/// in double precision. The rates, which the stiffness is, are solved on the
/// tangent itself by conjugate gradients preconditioned with the factorization,
/// to [`RATE_TOLERANCE`]. At 61 x 180 a factorization took 222 ms against 385
/// ms in double precision, a back-substitution 15 against 26 ms, and the factor
/// holds half the bytes.
pub const FACTOR_PRECISION: Precision = Precision::Single;

/// Relative residual to which the rates of a settled state are solved.
const RATE_TOLERANCE: f64 = 1e-10;

/// Most conjugate-gradient iterations for the rates on a factorization of a
/// nearby tangent before refactorizing.
const RATE_ITERATIONS: usize = 50;

/// Continuation steps of the build over the window, evenly spaced. A request starts
/// from the two states around it: with steps growing by half each time (five states
/// to 2 in) the nine requests of the README's profile at 61 x 180 took 14
/// factorizations, with eight even steps 8, for a build half again as long.
const BUILD_STEPS: usize = 8;

/// A gap below `-GAP_TOLERANCE * R_f` is a penetration.
const GAP_TOLERANCE: f64 = 1e-9;

/// The route a memory refusal names: the road (here and wherever a road's bound is
/// admitted, a job's or a request's), and its saddle-point LU.
pub const ROUTE: &str = "nonlinear";
const SADDLE_ROUTE: &str = "nonlinear saddle-point LU";

/// Nodes along the meridian that one node's tangent rows reach.
const HALF_NODES: usize = HALF_BANDWIDTH.div_ceil(3);

/// The nonlinear inflated tire ready for road loads, with its table of settled
/// states.
pub struct NonlinearRoad {
    pub pressure: f64,
    pub tread_offset: f64,
    /// Deflection the candidate window and the table cover.
    pub max_deflection: f64,
    /// The nonlinear inflated state the road load starts from.
    pub inflation: NonlinearInflation,
    pub mesh: Mesh,
    /// The evaluation plan of `mesh`, made once for every Newton step.
    plan: field::Plan,
    pub candidates: Vec<Candidate>,
    /// Largest x of the inflated contact surface: the free inflated radius.
    pub free_radius: f64,
    newton: Newton,
    /// x-row of `R_j B_i` of each candidate: `dx_k / du` of its node.
    rows: Vec<[f64; 3]>,
    /// `R_j B_i` of each candidate: its node's unknowns turned into global
    /// components, the first along the road normal.
    frames: Vec<Matrix3<f64>>,
    /// Candidate at (station, node), `j * n_phi + i`.
    slot: Vec<Option<usize>>,
    /// Inflated state on the full grid.
    q0: Vec<f64>,
    /// Full-grid unknowns the supports hold.
    fixed: Vec<bool>,
    loads: Loads,
    /// Dead ring loads on the full grid.
    edges: Vec<f64>,
    /// Inflated contact-surface offset of every node at station 0, `[r, z]`.
    offsets: Vec<[f64; 2]>,
    /// Symbolic factorizations of the reduced (Cholesky) and the saddle-point
    /// (LU) matrices, each of one pattern for every state and active set.
    symbolic_llt: Option<std::sync::Arc<SymbolicCholesky<usize>>>,
    /// The reduced matrix's pattern and the order its entries are visited in.
    reduced_pattern: Option<ReducedPattern>,
    /// The saddle-point matrix's symbolic LU and what its factorization adds to
    /// the road's bound, or why it is refused: over `budget`.
    symbolic_lu: OnceLock<Result<(Arc<SymbolicLu>, u64)>>,
    /// Which linear solver Newton's steps use.
    pub solver: LinearSolver,
    /// Bytes the road was admitted on: the saddle-point LU, whose fill is known only
    /// from its symbolic factorization, is refused past it.
    budget: u64,
    /// Settled states, by increasing deflection; the first is the inflated one.
    table: Vec<State>,
}

impl std::fmt::Debug for NonlinearRoad {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NonlinearRoad")
            .field("pressure", &self.pressure)
            .field("candidates", &self.candidates.len())
            .field("table", &self.table.len())
            .finish_non_exhaustive()
    }
}

/// A state: deflection, load, displacements and multipliers, and for a settled
/// one its rates `d/d delta` with the patch held (from the factorization at it).
#[derive(Debug, Clone)]
struct State {
    delta: f64,
    load: f64,
    q: Vec<f64>,
    lambda: Vec<f64>,
    rate: Option<Rate>,
}

#[derive(Debug, Clone)]
struct Rate {
    q: Vec<f64>,
    lambda: Vec<f64>,
    load: f64,
}

impl State {
    /// The state at deflection `delta` between settled states `a` and `b` by
    /// cubic Hermite interpolation of their values and rates (linear where a rate
    /// is missing).
    fn between(a: &State, b: &State, delta: f64) -> State {
        let h = b.delta - a.delta;
        let t = if h != 0.0 { (delta - a.delta) / h } else { 0.0 };
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = match (&a.rate, &b.rate) {
            (Some(_), Some(_)) => (
                2.0 * t3 - 3.0 * t2 + 1.0,
                (t3 - 2.0 * t2 + t) * h,
                -2.0 * t3 + 3.0 * t2,
                (t3 - t2) * h,
            ),
            _ => (1.0 - t, 0.0, t, 0.0),
        };
        let zero = Rate {
            q: vec![0.0; a.q.len()],
            lambda: vec![0.0; a.lambda.len()],
            load: 0.0,
        };
        let (ra, rb) = (
            a.rate.as_ref().unwrap_or(&zero),
            b.rate.as_ref().unwrap_or(&zero),
        );
        let mix = |x: &[f64], dx: &[f64], y: &[f64], dy: &[f64]| -> Vec<f64> {
            (0..x.len())
                .map(|k| h00 * x[k] + h10 * dx[k] + h01 * y[k] + h11 * dy[k])
                .collect()
        };
        State {
            delta,
            load: h00 * a.load + h10 * ra.load + h01 * b.load + h11 * rb.load,
            q: mix(&a.q, &ra.q, &b.q, &rb.q),
            lambda: mix(&a.lambda, &ra.lambda, &b.lambda, &rb.lambda),
            rate: None,
        }
    }

    /// The first-order prediction at deflection `delta` from this state's rate.
    fn predict(&self, delta: f64) -> State {
        let d = delta - self.delta;
        match &self.rate {
            Some(r) => State {
                delta,
                load: self.load + d * r.load,
                q: self.q.iter().zip(&r.q).map(|(x, v)| x + d * v).collect(),
                lambda: self
                    .lambda
                    .iter()
                    .zip(&r.lambda)
                    .map(|(x, v)| (x + d * v).max(0.0))
                    .collect(),
                rate: None,
            },
            None => State {
                delta,
                rate: None,
                ..self.clone()
            },
        }
    }
}

/// One nonlinear loaded answer.
#[derive(Debug, Clone)]
pub struct LoadedState {
    pub load: f64,
    pub deflection: f64,
    pub loaded_radius: f64,
    /// Tangent vertical stiffness `dF/d delta` of the converged state (its
    /// patch held).
    pub stiffness: f64,
    /// Road force on each candidate (zero off the patch).
    pub forces: Vec<f64>,
    /// Gap of each candidate (zero on the patch).
    pub gaps: Vec<f64>,
    /// Deformed road-plane coordinates of each candidate's contact point: along
    /// the rolling direction (our y) and along the axis (our z).
    pub points: Vec<[f64; 2]>,
    /// Displacements on the full grid (station-major, inflation included).
    pub state: Vec<f64>,
    /// Applied forces on the deformed shell (pressure, spin, rings, road) and the
    /// reactions of the supports, full grid.
    pub applied: Vec<f64>,
    pub reactions: Vec<f64>,
    /// Every Newton iteration of this answer (from its starting state).
    pub history: Vec<NewtonStep>,
    /// Final relative residual `|R| / |f|` over the free unknowns.
    pub residual: f64,
    /// Equilibrium of the deformed configuration.
    pub equilibrium: Equilibrium,
    /// Largest penetration of any node of the grid into the road (zero when the
    /// contact holds).
    pub max_penetration: f64,
    /// Force and moment the tire exerts on the wheel about the origin, in our axes:
    /// the beads' reactions reversed, plus the inflation pressure on the rim, which
    /// closes the cavity and so carries the reverse of the pressure's resultant on
    /// the deformed tire.
    pub axle: Wrench,
    /// Largest |Green-Lagrange membrane strain| of the grid.
    pub max_strain: f64,
}

/// What a settled answer leaves for the next one of a sweep
/// ([`NonlinearRoad::solve_from`]): its state with its rate, and its last
/// factorization (of the reduced tangent, none where that was the saddle-point
/// LU, which is made for one kind of drive) with the tangent it was made of.
/// One factorization is held, as during an answer: the road's bound counts it.
pub struct Warm {
    state: State,
    factor: Kept,
}

/// A factorization with the tangent it was made of, where one is kept.
type Kept = Option<(Factor, StationMatrix)>;

impl std::fmt::Debug for Warm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Warm")
            .field("deflection", &self.state.delta)
            .field("load", &self.state.load)
            .field("factorized", &self.factor.is_some())
            .finish()
    }
}

/// A settled state, the last factorization on the way to it with the tangent it
/// was made of where it is kept for a next answer (none where the state started
/// settled), and the tangent at the state for its rates (none where its rate came
/// with it).
struct Settled {
    state: State,
    /// The evaluation that found it settled.
    at: Forces,
    factor: Option<(Factor, Option<StationMatrix>)>,
    tangent: Option<StationMatrix>,
}

/// Everything besides the tire and the pressure that a [`NonlinearRoad`]
/// depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadSetup {
    pub grid: Grid,
    /// Distance from the mid-surface out to the contact surface along the normal.
    pub tread_offset: f64,
    /// Largest deflection the candidate window and the table must cover.
    pub max_deflection: f64,
    pub newton: Newton,
    pub solver: LinearSolver,
}

impl RoadSetup {
    /// The setup of the linear model's `setup` (its grid, contact surface and
    /// window; the route does not enter), with the default Newton settings and
    /// linear solver.
    pub fn of(setup: &crate::contact::ContactSetup) -> Self {
        Self {
            grid: setup.grid,
            tread_offset: setup.tread_offset,
            max_deflection: setup.max_deflection,
            newton: Newton::DEFAULT,
            solver: LinearSolver::Reduced,
        }
    }
}

/// How each Newton step's linear system is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearSolver {
    /// The default: each candidate's unknowns turned so that one is its normal
    /// displacement, an active candidate's prescribed, and the symmetric
    /// positive definite tangent on the rest factorized by sparse Cholesky
    /// (half the work of LU, in the grid's nested-dissection order);
    /// the saddle-point LU where the tangent is not positive definite.
    Reduced,
    /// The saddle-point system `[K A^T; A 0]` by sparse LU with pivoting, as
    /// reference.
    SaddlePoint,
}

/// The fixed pattern of the reduced matrix: its structure, and where each visited
/// entry goes in it.
struct ReducedPattern {
    symbolic: SymbolicSparseColMat<usize>,
    /// Where each entry, in the order they are visited, goes among the matrix's
    /// values (column by column): periodic aliases of one entry go to one place.
    slots: Vec<usize>,
}

/// A factorized Newton system.
enum Factor {
    /// Cholesky of the reduced tangent, with its border for a nearby active set.
    Reduced(ReducedFactor),
    /// LU of the saddle-point system, for `active`.
    SaddlePoint {
        lu: Box<lu::Lu>,
        symbolic: Arc<SymbolicLu>,
        active: Vec<bool>,
    },
}

impl Factor {
    /// The active set it solves for.
    fn active(&self) -> &[bool] {
        match self {
            Factor::Reduced(f) => f.solves_for(),
            Factor::SaddlePoint { active, .. } => active,
        }
    }
}

impl ReducedFactor {
    /// The active set it solves for: its target's, or its own.
    fn solves_for(&self) -> &[bool] {
        self.target.as_ref().map_or(&self.active, |t| &t.active)
    }
}

/// A Cholesky factorization `M` of the reduced tangent for one active set, and
/// what lets it solve exactly for another active set near it without a new
/// factorization: a border of the unknowns whose status differs.
///
/// A normal unknown that the other set releases (prescribed in `M`, free now)
/// borders `M` with its column `b` of the tangent; one that it adds (free in `M`,
/// prescribed now) with a unit vector `b` and a multiplier. With `W = M^-1 B`,
/// the solution of the other set's system for a right-hand side `h` is
/// `z = y - W w`, `y = M^-1 h`, where the border's unknowns `w` (the released
/// normals' values and the added normals' multipliers) solve the small dense
/// system `(B^T W - K_RR) w = B^T y - h_R` (`K_RR`: the tangent among the
/// released normals, zero elsewhere). That is the Schur complement of the
/// bordered system (Golub & Van Loan, Matrix Computations, 4th ed., sec. 2.1.4
/// and 12.4, on updating a factorization by bordering).
struct ReducedFactor {
    llt: Cholesky,
    /// The active set factorized.
    active: Vec<bool>,
    /// By unknown: its border column `b` (every entry, before restriction to the
    /// unknowns free in `M`) and `M^-1 b`, kept while the factorization is.
    border: HashMap<usize, Border>,
    /// The other active set and the factorized dense system of its border.
    target: Option<Box<Target>>,
    /// The step's response to the deflection for the active set it was solved
    /// for, which depends on the factorization and that set alone: solved once
    /// and kept, so that a chord step solves for its residual only.
    slope: Option<Slope>,
}

/// What [`NonlinearRoad::reduced_step`] keeps of its deflection column: for
/// `active`, the step per unit deflection `z1 - v1` and `K' (z1 - v1)` at the
/// active candidates' normal unknowns (the multipliers' rate), by candidate.
struct Slope {
    active: Vec<bool>,
    step: Vec<f64>,
    reaction: Vec<f64>,
}

struct Border {
    column: Vec<(usize, f64)>,
    solved: Vec<f64>,
}

struct Target {
    active: Vec<bool>,
    /// The border's unknowns: released normals first, then added ones.
    unknowns: Vec<usize>,
    released: usize,
    schur: nalgebra::linalg::FullPivLU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl NonlinearRoad {
    /// Inflates `tire` to `pressure` by Newton (under the pressure alone; the
    /// spec's other loads do not enter a road answer) and walks the road from touch
    /// to `max_deflection`, keeping the settled states.
    pub fn build(
        tire: &Tire,
        pressure: f64,
        setup: &RoadSetup,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        Self::build_within(tire, pressure, setup, u64::MAX, progress)
    }

    /// As [`NonlinearRoad::build`], held to `budget` bytes: refused with
    /// [`CoreError::GridTooLarge`] at once when the road's bound
    /// ([`Grid::nonlinear_road_bytes`]) exceeds it, and, by this road and every answer
    /// on it, where the saddle-point LU would take it past the budget (its share is
    /// known from its symbolic factorization, before any numeric one:
    /// [`NonlinearRoad::saddle_point_bytes`]).
    pub fn build_within(
        tire: &Tire,
        pressure: f64,
        setup: &RoadSetup,
        budget: u64,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let RoadSetup {
            grid,
            tread_offset,
            max_deflection,
            newton,
            solver,
        } = *setup;
        if !(max_deflection.is_finite() && max_deflection > 0.0) {
            return Err(CoreError::spec(
                "max_deflection",
                format!("must be a positive number, got {max_deflection}"),
            ));
        }
        grid.check_bytes(ROUTE, grid.nonlinear_road_bytes(), budget)?;
        // Inflated under its pressure alone, as the linear prepared contact is: a
        // road answer is the tire at a pressure, whatever other loads its spec holds.
        let inflating = Tire {
            loads: Loads::pressure(pressure),
            ..tire.clone()
        };
        let tire = &inflating;
        let inflation = inflate(tire, grid, pressure, &newton, progress)?;
        let mesh = Mesh::new(tire, grid)?;
        let (n_phi, n_xi, nd) = (grid.n_phi, grid.n_xi, mesh.n_dof());
        let fixed_station = fixed_dofs(&tire.supports, n_phi);
        for n in 0..2 {
            if !rigid::free_modes(&mesh, n, &fixed_station).is_empty() {
                return Err(CoreError::spec(
                    "supports",
                    "a loaded tire needs beads held on the rim: the supports leave it free to move",
                ));
            }
        }
        let mut fixed = vec![false; n_xi * nd];
        for j in 0..n_xi {
            for &p in &fixed_station {
                fixed[j * nd + p] = true;
            }
        }
        let q0: Vec<f64> = (0..n_xi)
            .flat_map(|_| inflation.state.iter().copied())
            .collect();
        let mut loads = tire.loads.clone();
        loads.pressure = pressure;
        let dead = Loads {
            pressure: 0.0,
            spin: None,
            ..loads.clone()
        };
        let ring: Vec<f64> = load_vector(&mesh, &dead)
            .harmonics
            .get(&0)
            .map(|h| h.iter().map(|x| x.re).collect())
            .unwrap_or_else(|| vec![0.0; nd]);
        let edges: Vec<f64> = (0..n_xi).flat_map(|_| ring.iter().copied()).collect();

        // The inflated contact surface at station 0: position plus the offset along
        // the deformed normal (from the deformed neighbours, oriented as the
        // reference normal).
        let pos0: Vec<Vector3<f64>> = (0..n_phi)
            .map(|i| statics::position(&mesh, &q0, 0, i))
            .collect();
        let offsets: Vec<[f64; 2]> = (0..n_phi)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n_phi - 1));
                let t = [pos0[b][0] - pos0[a][0], pos0[b][2] - pos0[a][2]];
                let len = (t[0] * t[0] + t[1] * t[1]).sqrt();
                let mut n = [-t[1] / len, t[0] / len];
                let n_ref = mesh.nodes[i].normal();
                if n[0] * n_ref[0] + n[1] * n_ref[1] < 0.0 {
                    n = [-n[0], -n[1]];
                }
                [tread_offset * n[0], tread_offset * n[1]]
            })
            .collect();
        let surface = |i: usize| {
            Vector3::new(
                pos0[i][0] + offsets[i][0],
                pos0[i][1],
                pos0[i][2] + offsets[i][1],
            )
        };
        let free_radius = (0..n_phi).map(|i| surface(i)[0]).fold(f64::MIN, f64::max);
        // Nodes that may reach the road: a generous window, since the sidewalls
        // bulge and the patch spreads; penetration is checked on every node after.
        let reach = free_radius - 1.5 * max_deflection;
        let dxi = mesh.circ.dxi;
        let mut candidates = Vec::new();
        let mut rows = Vec::new();
        let mut frames = Vec::new();
        let mut slot = vec![None; n_xi * n_phi];
        for i in 1..n_phi - 1 {
            let s = surface(i);
            if s[0] < reach {
                continue;
            }
            let d_across = 0.5
                * (mesh.nodes[i + 1].z - mesh.nodes[i - 1].z)
                    .abs()
                    .max(mesh.nodes[i].ell * 0.5);
            for j in 0..n_xi {
                let e = statics::station_frame(&mesh, j);
                let x = e * s;
                if x[0] < reach {
                    continue;
                }
                let m = e * mesh.frames[i];
                rows.push([m[(0, 0)], m[(0, 1)], m[(0, 2)]]);
                frames.push(m);
                slot[j * n_phi + i] = Some(candidates.len());
                candidates.push(Candidate {
                    i,
                    j,
                    x0: x[0],
                    along: x[1],
                    across: x[2],
                    d_along: s[0] * dxi,
                    d_across,
                    area: mesh.nodes[i].ell * mesh.nodes[i].r * dxi,
                });
            }
        }
        if candidates.is_empty() {
            return Err(CoreError::spec(
                "max_deflection",
                "no node of the tire comes within reach of the road",
            ));
        }
        let m = candidates.len();
        let mut road = Self {
            pressure,
            tread_offset,
            max_deflection,
            inflation,
            plan: field::Plan::of(&mesh),
            mesh,
            candidates,
            free_radius,
            newton,
            rows,
            frames,
            slot,
            q0: q0.clone(),
            fixed,
            loads,
            edges,
            offsets,
            symbolic_llt: None,
            reduced_pattern: None,
            symbolic_lu: OnceLock::new(),
            solver,
            budget,
            table: Vec::new(),
        };
        let start = State {
            delta: 0.0,
            load: 0.0,
            q: q0,
            lambda: vec![0.0; m],
            rate: None,
        };
        let k = road.forces(&start.q, true).tangent;
        let pattern = road.pattern(k.as_ref().expect("tangent asked"))?;
        road.symbolic_llt = Some(ordering::symbolic_cholesky(
            pattern.symbolic.as_ref(),
            n_phi,
            n_xi,
            nd,
        )?);
        road.reduced_pattern = Some(pattern);
        road.table.push(start);
        road.walk(progress)?;
        Ok(road)
    }

    /// Continuation in deflection from touch to the window's end.
    fn walk(&mut self, progress: &mut dyn Progress) -> Result<()> {
        let full = self.max_deflection;
        let nominal = full / BUILD_STEPS as f64;
        let mut step = nominal;
        let mut halvings = 0;
        let mut history = Vec::new();
        while self.table.last().map(|s| s.delta).unwrap_or(0.0) < full * (1.0 - 1e-12) {
            let last = self.table.last().expect("inflated state").clone();
            let target = (last.delta + step).min(full);
            // Tangent predictor from the last settled state; the first step starts
            // from the inflated state, the road just touching.
            let guess = last.predict(target);
            let drive = Drive::Deflection(target);
            // Each step starts without a factorization: the last step's, a
            // quarter inch or more away, saved nothing measurable at 61 x 180.
            match self.settle(drive, guess, &mut history, None, false) {
                Ok(settled) => {
                    let (state, _, _) = self.with_rate(settled, drive)?;
                    self.table.push(state);
                    // Back towards the even spacing after a halving.
                    step = (2.0 * step).min(nominal);
                }
                Err(CoreError::Cancelled { stage }) => return Err(CoreError::Cancelled { stage }),
                // A smaller step needs the same memory.
                Err(e @ CoreError::GridTooLarge { .. }) => return Err(e),
                Err(e) => {
                    halvings += 1;
                    if halvings > self.newton.max_halvings {
                        return Err(match e {
                            CoreError::NotConverged { residual, .. } => CoreError::NotConverged {
                                stage: "nonlinear contact".into(),
                                level: target,
                                reached: last.delta,
                                residual,
                            },
                            other => other,
                        });
                    }
                    step *= 0.5;
                }
            }
            let reached = self.table.last().map(|s| s.delta).unwrap_or(0.0);
            check(
                progress,
                "nonlinear contact table",
                (1000.0 * reached / full) as usize,
                1000,
            )?;
        }
        Ok(())
    }

    /// Bytes held, for cache budgets, counted from what the road keeps: the table
    /// of settled states with their rates, the inflated state and the nonlinear
    /// inflation's answer, the mesh (its bound, `Grid::mesh_bytes`, as a system's)
    /// and its evaluation plan ([`field::Plan::bytes`]), the candidates with their
    /// rows and frames, the reduced matrix's pattern and where each visited entry
    /// goes in it, the symbolic Cholesky (the index vectors faer exposes, and its
    /// row structure bounded by them) and the symbolic LU once the saddle-point LU
    /// was needed ([`SymbolicLu::bytes`]). No numeric factor is kept: each Newton
    /// step factorizes afresh.
    pub fn bytes(&self) -> usize {
        use crate::grid::memory::held;
        let spectrum =
            |s: &crate::spectrum::Spectrum| s.harmonics.values().map(held).sum::<usize>();
        let table: usize = self
            .table
            .iter()
            .map(|s| {
                std::mem::size_of::<State>()
                    + held(&s.q)
                    + held(&s.lambda)
                    + s.rate.as_ref().map_or(0, |r| held(&r.q) + held(&r.lambda))
            })
            .sum();
        let inflation = held(&self.inflation.state)
            + held(&self.inflation.history)
            + spectrum(&self.inflation.solution.loads)
            + spectrum(&self.inflation.solution.displacements)
            + spectrum(&self.inflation.solution.reactions)
            + spectrum(&self.inflation.solution.fields);
        let mesh =
            usize::try_from(self.mesh.grid.mesh_bytes()).unwrap_or(usize::MAX) + self.plan.bytes();
        let words = std::mem::size_of::<usize>();
        let pattern = self.reduced_pattern.as_ref().map_or(0, |p| {
            (p.slots.len() + p.symbolic.row_idx().len() + p.symbolic.col_ptr().len()) * words
        });
        let llt = self.symbolic_llt.as_ref().map_or(0, |c| {
            let perm = c.perm().map_or(0, |_| 2 * c.nrows());
            let structure = match c.raw() {
                SymbolicCholeskyRaw::Simplicial(s) => {
                    // The column pointers, row indices and elimination tree.
                    s.col_ptr().len() + s.row_idx().len() + s.nrows()
                }
                SymbolicCholeskyRaw::Supernodal(s) => {
                    let supernodes = s.n_supernodes() + 1;
                    // The supernodes' bounds, both column pointers and entry
                    // counts, the row indices, and the row-major structure of the
                    // supernodes (a pointer per column, at most an index per row
                    // index of theirs).
                    4 * supernodes + 2 * s.row_idx().len() + s.nrows() + 1
                }
            };
            (perm + structure) * words
        });
        let lu = match self.symbolic_lu.get() {
            Some(Ok((lu, _))) => usize::try_from(lu.bytes()).unwrap_or(usize::MAX),
            _ => 0,
        };
        table
            + inflation
            + mesh
            + held(&self.q0)
            + held(&self.fixed)
            + held(&self.edges)
            + held(&self.offsets)
            + held(&self.candidates)
            + held(&self.rows)
            + held(&self.frames)
            + held(&self.slot)
            + pattern
            + llt
            + lu
    }

    /// Deflections of the settled states of the table.
    pub fn table_deflections(&self) -> Vec<f64> {
        self.table.iter().map(|s| s.delta).collect()
    }

    /// Solves the road contact for a load or a deflection inside the window,
    /// starting from the table's states that bracket it.
    pub fn solve(&self, drive: Drive) -> Result<LoadedState> {
        Ok(self.solve_with(drive, None, false)?.0)
    }

    /// As [`NonlinearRoad::solve`], continuing from `warm`, what the answer before
    /// it in a sweep left ([`Warm`]): that answer's settled state brackets the drive
    /// beside the table's states where it is nearer, and its last factorization
    /// serves the first Newton steps (through a border where the patch changed
    /// little). `warm` is left holding this answer's, or nothing where it failed.
    /// The answer is the same to Newton's tolerance whichever state it started
    /// from.
    pub fn solve_from(&self, drive: Drive, warm: &mut Option<Warm>) -> Result<LoadedState> {
        let (answer, next) = self.solve_with(drive, warm.take(), true)?;
        *warm = Some(next);
        Ok(answer)
    }

    /// The answer from `warm`, and what it leaves for the next one, whose
    /// factorization is kept where `keep` says (it keeps the tangent it was made of
    /// beside the settled state's).
    fn solve_with(
        &self,
        drive: Drive,
        warm: Option<Warm>,
        keep: bool,
    ) -> Result<(LoadedState, Warm)> {
        let (field, value, key): (&str, f64, fn(&State) -> f64) = match drive {
            Drive::Load(f) => ("load", f, |s| s.load),
            Drive::Deflection(d) => ("deflection", d, |s| s.delta),
        };
        if !(value.is_finite() && value > 0.0) {
            return Err(CoreError::spec(
                field,
                format!("must be a positive number, got {value}"),
            ));
        }
        let last = self.table.last().expect("inflated state");
        if value > key(last) * (1.0 + 1e-12) {
            return Err(CoreError::spec(
                field,
                format!(
                    "{value} is beyond the prepared window, which reaches a deflection of {} (a load of {:.6e}); \
                     ask for a larger max_deflection",
                    last.delta, last.load
                ),
            ));
        }
        let (before, factor) = match warm {
            Some(w) => (Some(w.state), w.factor),
            None => (None, None),
        };
        // The settled states by increasing drive: the table's, and the answer
        // before this one where it falls between two of them.
        let mut states: Vec<&State> = self.table.iter().collect();
        if let Some(w) = &before {
            let at = states.partition_point(|s| key(s) < key(w));
            if states.get(at).is_none_or(|s| key(s) != key(w)) {
                states.insert(at, w);
            }
        }
        let b = states
            .iter()
            .position(|s| key(s) >= value)
            .unwrap_or(states.len() - 1)
            .max(1);
        let (sa, sb) = (states[b - 1], states[b]);
        let t = ((value - key(sa)) / (key(sb) - key(sa))).clamp(0.0, 1.0);
        // A settled state asked for again starts as itself, with its rate.
        let guess = if value == key(sb) {
            sb.clone()
        } else if value == key(sa) {
            sa.clone()
        } else {
            State::between(sa, sb, sa.delta + t * (sb.delta - sa.delta))
        };
        drop(before);
        let mut history = Vec::new();
        let settled = self.settle(drive, guess, &mut history, factor, keep)?;
        let (answer, state, factor) = self.answer(drive, settled, history)?;
        Ok((answer, Warm { state, factor }))
    }

    /// External forces (pressure on the deformed surface, spin on the deformed
    /// radius, dead rings), the residual `dW/dq - f`, on request the tangent, and the
    /// largest membrane strain.
    fn forces(&self, q: &[f64], want_tangent: bool) -> Forces {
        let ev = field::evaluate_with(&self.mesh, &self.plan, q, want_tangent);
        let mut ext = self.edges.clone();
        let mut tangent = ev.tangent;
        let mut pressure = None;
        if self.loads.pressure != 0.0 {
            let mut fp = field::pressure_into(&self.mesh, q, self.loads.pressure, tangent.as_mut());
            for (e, f) in ext.iter_mut().zip(fp.iter_mut()) {
                *f *= self.loads.pressure;
                *e += *f;
            }
            pressure = Some(fp);
        }
        if let Some(spin) = &self.loads.spin {
            let fs = field::spin(&self.mesh, q, spin, tangent.as_mut());
            for (e, f) in ext.iter_mut().zip(&fs) {
                *e += f;
            }
        }
        Forces {
            residual: ev.internal.iter().zip(&ext).map(|(g, f)| g - f).collect(),
            external: ext,
            pressure,
            tangent,
            max_strain: ev.max_membrane_strain,
        }
    }

    /// Full-grid index of a candidate's node unknown `c`.
    fn index(&self, k: usize, c: usize) -> usize {
        let cand = &self.candidates[k];
        cand.j * self.mesh.n_dof() + dof(cand.i, c)
    }

    /// x of candidate `k`'s contact point at state `q`.
    fn x(&self, q: &[f64], k: usize) -> f64 {
        let a = &self.rows[k];
        let dq: f64 = (0..3)
            .map(|c| {
                let g = self.index(k, c);
                a[c] * (q[g] - self.q0[g])
            })
            .sum();
        self.candidates[k].x0 + dq
    }

    /// The saddle-point matrix with a fixed pattern: every band entry of `K`,
    /// every candidate's row and column whether active or not, the deflection
    /// column and the drive's row.
    fn matrix(
        &self,
        k: &StationMatrix,
        active: &[bool],
        drive: Drive,
    ) -> Result<SparseColMat<usize, f64>> {
        let (n_xi, nd) = (self.mesh.grid.n_xi, self.mesh.n_dof());
        let n = n_xi * nd;
        let m = self.candidates.len();
        // Room for every entry at once, so that the triplets never move.
        let mut t = Vec::with_capacity(self.saddle_entries());
        for j in 0..n_xi {
            for (d, block) in k.blocks[j].iter().enumerate() {
                let jj = (j as i64 + d as i64 - 2).rem_euclid(n_xi as i64) as usize;
                for p in 0..nd {
                    let row = j * nd + p;
                    if self.fixed[row] {
                        continue;
                    }
                    let (lo, hi) = block.row_range(p);
                    for c in lo..=hi {
                        let col = jj * nd + c;
                        if !self.fixed[col] {
                            t.push(Triplet::new(row, col, block.get(p, c)));
                        }
                    }
                }
            }
        }
        for (g, f) in self.fixed.iter().enumerate() {
            if *f {
                t.push(Triplet::new(g, g, 1.0));
            }
        }
        let last = n + m;
        for kk in 0..m {
            let on = active[kk];
            let a = &self.rows[kk];
            for c in 0..3 {
                let g = self.index(kk, c);
                let v = if on { a[c] } else { 0.0 };
                t.push(Triplet::new(g, n + kk, v));
                t.push(Triplet::new(n + kk, g, v));
            }
            t.push(Triplet::new(n + kk, last, if on { 1.0 } else { 0.0 }));
            t.push(Triplet::new(n + kk, n + kk, if on { 0.0 } else { 1.0 }));
            t.push(Triplet::new(
                last,
                n + kk,
                if matches!(drive, Drive::Load(_)) {
                    1.0
                } else {
                    0.0
                },
            ));
        }
        t.push(Triplet::new(
            last,
            last,
            if matches!(drive, Drive::Load(_)) {
                0.0
            } else {
                1.0
            },
        ));
        SparseColMat::try_new_from_triplets(last + 1, last + 1, &t)
            .map_err(|e| CoreError::Factorization(format!("{e:?}")))
    }

    /// Most entries (triplets) of the saddle-point matrix: five banded station
    /// blocks a row, the supports' diagonal, each candidate's row, column,
    /// deflection column, diagonal and drive row, and the drive's diagonal.
    fn saddle_entries(&self) -> usize {
        let n = self.q0.len();
        let m = self.candidates.len();
        n * 5 * (2 * HALF_BANDWIDTH + 1) + n + 9 * m + 1
    }

    /// Upper bound of the heap the saddle-point matrix takes while it is made and
    /// held: its triplets (freed once it is made, counted anyway), the order faer
    /// sorts them in, the column pointers, and a row index and a value an entry.
    fn saddle_matrix_bytes(&self) -> u64 {
        let t = self.saddle_entries() as u64;
        let columns = (self.q0.len() + self.candidates.len() + 2) as u64;
        let triplet = std::mem::size_of::<Triplet<usize, usize, f64>>() as u64;
        crate::grid::memory::sum(&[
            t.saturating_mul(triplet + 8),
            t.saturating_mul(16),
            columns.saturating_mul(8),
        ])
    }

    /// What the saddle-point LU adds to the road's bound ([`Grid::nonlinear_road_bytes`],
    /// which counts the reduced tangent's Cholesky factor in its place): the
    /// matrix, the symbolic analysis and the numeric factor, bounded from its
    /// symbolic factorization ([`crate::solve::lu`]). `None` until that is computed
    /// (the first time the LU is needed), or where it was refused.
    pub fn saddle_point_bytes(&self) -> Option<u64> {
        self.symbolic_lu
            .get()
            .and_then(|r| r.as_ref().ok())
            .map(|(_, bytes)| *bytes)
    }

    /// The symbolic LU of the saddle-point pattern, computed the first time it is
    /// needed (COLAMD on that pattern costs as much as several factorizations),
    /// refused ([`CoreError::GridTooLarge`]) before the analysis where the matrix
    /// and the analysis would take the road past its budget, and after it where
    /// the factor would.
    fn symbolic_lu(&self, k: &StationMatrix) -> Result<(Arc<SymbolicLu>, u64)> {
        self.symbolic_lu
            .get_or_init(|| {
                let grid = self.mesh.grid;
                let road = grid.nonlinear_road_bytes();
                let columns = (self.q0.len() + self.candidates.len() + 1) as u64;
                let analysis = crate::grid::memory::sum(&[
                    self.saddle_matrix_bytes(),
                    SymbolicLu::analysis_bytes(columns, self.saddle_entries() as u64),
                ]);
                grid.check_bytes(
                    SADDLE_ROUTE,
                    crate::grid::memory::sum(&[road, analysis]),
                    self.budget,
                )?;
                let m = self.candidates.len();
                let pattern = self.matrix(k, &vec![false; m], Drive::Deflection(0.0))?;
                let symbolic = SymbolicLu::new(pattern.symbolic())?;
                let share = crate::grid::memory::sum(&[analysis, symbolic.factor_bytes()]);
                grid.check_bytes(
                    SADDLE_ROUTE,
                    crate::grid::memory::sum(&[road, share]),
                    self.budget,
                )?;
                Ok((Arc::new(symbolic), share))
            })
            .clone()
    }

    /// The LU of the saddle-point system at tangent `k` for `active` and `drive`,
    /// with its symbolic factorization.
    fn saddle_lu(
        &self,
        k: &StationMatrix,
        active: &[bool],
        drive: Drive,
    ) -> Result<(Box<lu::Lu>, Arc<SymbolicLu>)> {
        let (symbolic, _) = self.symbolic_lu(k)?;
        let mat = self.matrix(k, active, drive)?;
        let lu = lu::Lu::new(&symbolic, mat.as_ref()).map_err(|e| match e {
            CoreError::Factorization(m) => {
                CoreError::Factorization(format!("the contact system's {m}"))
            }
            other => other,
        })?;
        Ok((Box::new(lu), symbolic))
    }

    /// Factorizes the Newton system at tangent `k` for `active`: reduced by
    /// Cholesky, or the saddle point by LU (asked for, or where the tangent is not
    /// positive definite). `spare` is a factorization no longer needed: a
    /// Cholesky factor is made in its memory ([`Cholesky::reusing`]), and it is
    /// freed before an LU.
    fn factor(
        &self,
        k: &StationMatrix,
        active: &[bool],
        drive: Drive,
        spare: Option<Factor>,
    ) -> Result<Factor> {
        // Only a Cholesky factor's memory is used again; the rest goes now.
        let mut room = match spare {
            Some(Factor::Reduced(f)) => Some(f.llt),
            _ => None,
        };
        if self.solver == LinearSolver::Reduced {
            // The reduced matrix goes before an LU is made in its place.
            let llt = {
                let pattern = self.reduced_pattern.as_ref().expect("built with the road");
                let values = self.reduced_values(k, active);
                let mat = SparseColMatRef::new(pattern.symbolic.as_ref(), &values);
                let symbolic = self.symbolic_llt.as_ref().expect("built with the road");
                Cholesky::reusing(symbolic, mat, FACTOR_PRECISION, room.take())?
            };
            if let Some(llt) = llt {
                return Ok(Factor::Reduced(ReducedFactor {
                    llt,
                    active: active.to_vec(),
                    border: HashMap::new(),
                    target: None,
                    slope: None,
                }));
            }
        }
        drop(room);
        let (lu, symbolic) = self.saddle_lu(k, active, drive)?;
        Ok(Factor::SaddlePoint {
            lu,
            symbolic,
            active: active.to_vec(),
        })
    }

    /// The tangent with each candidate's unknowns turned into global components
    /// (`M K M^T` on its blocks, `M = R_j B_i`), an active candidate's normal
    /// unknown and the supports' unknowns decoupled to an identity row, lower
    /// triangle only, as the values of the road's pattern column by column. Every
    /// entry of the pattern is kept, zero or not, so the pattern (and where each
    /// visited entry goes in it) is computed once, with the road.
    fn reduced_values(&self, k: &StationMatrix, active: &[bool]) -> Vec<f64> {
        let pattern = self.reduced_pattern.as_ref().expect("built with the road");
        let mut values = vec![0.0; pattern.symbolic.row_idx().len()];
        let mut slots = pattern.slots.iter();
        self.reduced_entries(k, active, |_, _, v| {
            values[*slots.next().expect("the pattern's entries")] += v;
        });
        values
    }

    /// The pattern of [`reduced_values`](Self::reduced_values), from the entries
    /// it visits.
    fn pattern(&self, k: &StationMatrix) -> Result<ReducedPattern> {
        let mut indices = Vec::new();
        self.reduced_entries(k, &vec![false; self.candidates.len()], |row, col, _| {
            indices.push(Pair::new(row, col))
        });
        let n = self.q0.len();
        let (symbolic, _) = SymbolicSparseColMat::try_new_from_indices(n, n, &indices)
            .map_err(|e| CoreError::Factorization(format!("{e:?}")))?;
        // Each column's row indices are sorted and distinct.
        let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
        let slots = indices
            .iter()
            .map(|e| {
                let (start, end) = (col_ptr[e.col], col_ptr[e.col + 1]);
                start
                    + row_idx[start..end]
                        .binary_search(&e.row)
                        .expect("an entry of the pattern")
            })
            .collect();
        Ok(ReducedPattern { symbolic, slots })
    }

    /// Visits every entry of the reduced matrix as (row, column, value), in an
    /// order that depends on the grid and the candidates only.
    fn reduced_entries(
        &self,
        k: &StationMatrix,
        active: &[bool],
        mut visit: impl FnMut(usize, usize, f64),
    ) {
        let (n_xi, nd, n_phi) = (self.mesh.grid.n_xi, self.mesh.n_dof(), self.mesh.grid.n_phi);
        let frame = |j: usize, i: usize| self.slot[j * n_phi + i].map(|c| self.frames[c]);
        let decoupled = |j: usize, i: usize, c: usize| {
            self.fixed[j * nd + dof(i, c)]
                || (c == 0 && self.slot[j * n_phi + i].is_some_and(|kk| active[kk]))
        };
        let reach = HALF_NODES;
        for j in 0..n_xi {
            for (d, block) in k.blocks[j].iter().enumerate() {
                let jj = (j as i64 + d as i64 - 2).rem_euclid(n_xi as i64) as usize;
                for i1 in 0..n_phi {
                    for i2 in i1.saturating_sub(reach)..=(i1 + reach).min(n_phi - 1) {
                        let mut g = Matrix3::from_fn(|a, b| block.get(dof(i1, a), dof(i2, b)));
                        if let Some(m1) = frame(j, i1) {
                            g = m1 * g;
                        }
                        if let Some(m2) = frame(jj, i2) {
                            g *= m2.transpose();
                        }
                        for a in 0..3 {
                            let row = j * nd + dof(i1, a);
                            for b in 0..3 {
                                let col = jj * nd + dof(i2, b);
                                if row < col || self.fixed[row] || self.fixed[col] {
                                    continue;
                                }
                                let v = if decoupled(j, i1, a) || decoupled(jj, i2, b) {
                                    0.0
                                } else {
                                    g[(a, b)]
                                };
                                visit(row, col, v);
                            }
                        }
                    }
                }
            }
        }
        for j in 0..n_xi {
            for p in 0..nd {
                let g = j * nd + p;
                let node = (p >= 1 && p < 1 + 3 * n_phi).then(|| ((p - 1) / 3, (p - 1) % 3));
                let on = match node {
                    Some((i, c)) => decoupled(j, i, c),
                    None => self.fixed[g],
                };
                // Every diagonal is in the pattern; a decoupled one holds 1.
                visit(g, g, if on { 1.0 } else { 0.0 });
            }
        }
    }

    /// `w' = T^T w`: each candidate's node components turned into global ones.
    fn turn(&self, w: &mut [f64]) {
        for (kk, m) in self.frames.iter().enumerate() {
            let b = self.index(kk, 0);
            let v = m * Vector3::new(w[b], w[b + 1], w[b + 2]);
            w[b..b + 3].copy_from_slice(v.as_slice());
        }
    }

    /// `w = T w'`, the inverse of [`turn`](Self::turn).
    fn unturn(&self, w: &mut [f64]) {
        for (kk, m) in self.frames.iter().enumerate() {
            let b = self.index(kk, 0);
            let v = m.transpose() * Vector3::new(w[b], w[b + 1], w[b + 2]);
            w[b..b + 3].copy_from_slice(v.as_slice());
        }
    }

    /// `T^T K T w'`.
    fn turned_product(&self, k: &StationMatrix, w: &[f64]) -> Vec<f64> {
        let mut x = w.to_vec();
        self.unturn(&mut x);
        let mut y = k.mul_vec(&x);
        self.turn(&mut y);
        y
    }

    /// `T^T K T w'` for a `w'` that is `value(kk)` at each active candidate's
    /// normal unknown and zero elsewhere (the prescribed part of a step), from the
    /// tangent's rows at those nodes alone: by symmetry, `K` times the node's turned
    /// unit normal is its three rows combined by the normal's components.
    fn normal_product(
        &self,
        k: &StationMatrix,
        active: &[bool],
        value: impl Fn(usize) -> f64,
    ) -> Vec<f64> {
        let mut y = vec![0.0; self.q0.len()];
        for (kk, _) in active.iter().enumerate().filter(|(_, on)| **on) {
            let (cand, v) = (&self.candidates[kk], value(kk));
            for (c, a) in self.rows[kk].iter().enumerate() {
                k.add_row(cand.j, dof(cand.i, c), v * a, &mut y);
            }
        }
        self.turn(&mut y);
        y
    }

    /// `(T^T K T w')` at each active candidate's normal unknown, by candidate (zero
    /// at an inactive one): a prescribed unknown's reaction to `w'`, from the
    /// tangent's rows at those nodes alone.
    fn normal_rows(&self, k: &StationMatrix, w: &[f64], active: &[bool]) -> Vec<f64> {
        let mut x = w.to_vec();
        self.unturn(&mut x);
        active
            .iter()
            .enumerate()
            .map(|(kk, on)| match on {
                true => {
                    let cand = &self.candidates[kk];
                    (0..3)
                        .map(|c| self.rows[kk][c] * k.row_dot(cand.j, dof(cand.i, c), &x))
                        .sum()
                }
                false => 0.0,
            })
            .collect()
    }

    /// The unknowns the reduced system solves for: neither a support's nor an
    /// active candidate's normal unknown (those are prescribed, their rows
    /// decoupled to the identity).
    fn free(&self, active: &[bool]) -> Vec<bool> {
        let mut free: Vec<bool> = self.fixed.iter().map(|f| !f).collect();
        for (kk, on) in active.iter().enumerate() {
            if *on {
                free[self.index(kk, 0)] = false;
            }
        }
        free
    }

    /// Solves the reduced system for the active set `f` solves for (its own, or
    /// the target [`retarget`](Self::retarget) prepared), in place: the decoupled
    /// unknowns' right-hand side is zeroed first and their solution is zero.
    ///
    /// Returns, in debug builds (for [`Self::check_solved`]; empty otherwise), for
    /// each column the size of what its solution was made of: the solution's
    /// largest entry on the factorization alone, and through a border a bound of
    /// `|y| + |W w|` (largest entries), the parts whose difference `z = y - W w`
    /// is, so that its round-off is of their size, not of `z`'s.
    fn reduced_solve(&self, f: &ReducedFactor, cols: &mut [Vec<f64>]) -> Vec<f64> {
        let largest = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let Some(t) = &f.target else {
            self.factor_solve(&f.llt, &f.active, cols);
            return match cfg!(debug_assertions) {
                true => cols.iter().map(|c| largest(c)).collect(),
                false => Vec::new(),
            };
        };
        let free = self.free(&t.active);
        for v in cols.iter_mut() {
            for (x, on) in v.iter_mut().zip(&free) {
                if !*on {
                    *x = 0.0;
                }
            }
        }
        let h: Vec<Vec<f64>> = cols.to_vec();
        // y = M^-1 h on the unknowns free in M.
        self.factor_solve(&f.llt, &f.active, cols);
        let borders: Vec<&Border> = t.unknowns.iter().map(|g| &f.border[g]).collect();
        let free0 = self.free(&f.active);
        let mut parts = Vec::with_capacity(cols.len());
        for (y, h) in cols.iter_mut().zip(&h) {
            let rhs = nalgebra::DVector::from_fn(borders.len(), |i, _| {
                let by: f64 = borders[i]
                    .column
                    .iter()
                    .filter(|(r, _)| free0[*r])
                    .map(|(r, v)| v * y[*r])
                    .sum();
                by - if i < t.released {
                    h[t.unknowns[i]]
                } else {
                    0.0
                }
            });
            let w = t
                .schur
                .solve(&rhs)
                .expect("the border's system was found invertible when it was made");
            if cfg!(debug_assertions) {
                let corrections: f64 = borders
                    .iter()
                    .zip(w.iter())
                    .map(|(b, wi)| wi.abs() * largest(&b.solved))
                    .sum();
                parts.push(largest(y) + corrections + w.amax());
            }
            for (b, wi) in borders.iter().zip(w.iter()) {
                for (x, s) in y.iter_mut().zip(&b.solved) {
                    *x -= wi * s;
                }
            }
            for (i, &g) in t.unknowns.iter().enumerate() {
                y[g] = if i < t.released { w[i] } else { 0.0 };
            }
        }
        parts
    }

    /// Prepares `f` (factorized with tangent `k`) to solve for `active`: the
    /// border of the unknowns whose status differs, and its dense system. False
    /// where that border would pass [`MAX_BORDER`] unknowns or its system is
    /// singular (`f` then solves for what it solved for before): a new
    /// factorization is needed.
    fn retarget(&self, f: &mut ReducedFactor, k: &StationMatrix, active: &[bool]) -> bool {
        if f.target.as_ref().is_some_and(|t| t.active == active) {
            return true;
        }
        let (mut unknowns, mut added) = (Vec::new(), Vec::new());
        for (kk, (was, is)) in f.active.iter().zip(active).enumerate() {
            match (was, is) {
                (true, false) => unknowns.push(self.index(kk, 0)),
                (false, true) => added.push(self.index(kk, 0)),
                _ => {}
            }
        }
        if unknowns.is_empty() && added.is_empty() {
            f.target = None;
            return true;
        }
        let released = unknowns.len();
        unknowns.extend(added);
        let missing: Vec<usize> = unknowns
            .iter()
            .copied()
            .filter(|g| !f.border.contains_key(g))
            .collect();
        if f.border.len() + missing.len() > MAX_BORDER {
            return false;
        }
        let free0 = self.free(&f.active);
        let n = self.q0.len();
        let columns: Vec<Vec<(usize, f64)>> = missing
            .iter()
            .map(|&g| {
                if free0[g] {
                    vec![(g, 1.0)]
                } else {
                    self.turned_column(k, g)
                }
            })
            .collect();
        let mut solved: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| {
                let mut v = vec![0.0; n];
                for &(r, x) in c {
                    v[r] = x;
                }
                v
            })
            .collect();
        self.factor_solve(&f.llt, &f.active, &mut solved);
        for ((g, column), solved) in missing.into_iter().zip(columns).zip(solved) {
            f.border.insert(g, Border { column, solved });
        }
        let p = unknowns.len();
        let borders: Vec<&Border> = unknowns.iter().map(|g| &f.border[g]).collect();
        let schur = nalgebra::DMatrix::from_fn(p, p, |i, j| {
            let bw: f64 = borders[i]
                .column
                .iter()
                .filter(|(r, _)| free0[*r])
                .map(|(r, v)| v * borders[j].solved[*r])
                .sum();
            let k_rr = if i < released && j < released {
                borders[j]
                    .column
                    .iter()
                    .find(|(r, _)| *r == unknowns[i])
                    .map_or(0.0, |(_, v)| *v)
            } else {
                0.0
            };
            bw - k_rr
        });
        if !schur.iter().all(|x| x.is_finite()) {
            return false;
        }
        let schur = schur.full_piv_lu();
        if !schur.is_invertible() {
            return false;
        }
        f.target = Some(Box::new(Target {
            active: active.to_vec(),
            unknowns,
            released,
            schur,
        }));
        true
    }

    /// Column `g` of the turned tangent `T^T K T`, its nonzero entries: by
    /// symmetry, the rows of `K` at the (at most three) unknowns that `T e_g`
    /// touches, combined and turned.
    fn turned_column(&self, k: &StationMatrix, g: usize) -> Vec<(usize, f64)> {
        let nd = self.mesh.n_dof();
        let mut e = vec![0.0; self.q0.len()];
        e[g] = 1.0;
        self.unturn(&mut e);
        let mut y = vec![0.0; self.q0.len()];
        for (src, &a) in e.iter().enumerate().filter(|(_, a)| **a != 0.0) {
            k.add_row(src / nd, src % nd, a, &mut y);
        }
        self.turn(&mut y);
        (0..y.len())
            .filter(|r| !self.fixed[*r] && y[*r] != 0.0)
            .map(|r| (r, y[r]))
            .collect()
    }

    /// Solves `A x = b` in place with a reduced factorization for `active`, for
    /// the free unknowns (the decoupled ones' right-hand side zeroed first).
    fn factor_solve(&self, llt: &Cholesky, active: &[bool], cols: &mut [Vec<f64>]) {
        let n = self.q0.len();
        let free = self.free(active);
        let mut rhs = faer::Mat::<f64>::zeros(n, cols.len());
        for (c, v) in cols.iter().enumerate() {
            for g in (0..n).filter(|g| free[*g]) {
                rhs[(g, c)] = v[g];
            }
        }
        llt.solve_in_place(rhs.as_mut());
        for (c, v) in cols.iter_mut().enumerate() {
            for g in 0..n {
                v[g] = rhs[(g, c)];
            }
        }
    }

    /// One Newton step of the reduced system from state `s` (residual `r0`
    /// without the road): the prescribed normal displacements of the active
    /// candidates are `b - delta` (`b_k = R_f - x_k(q)`), the rest linear in the
    /// deflection's change `d = delta - delta_s` from the state's own,
    /// `dq' = z0 + v_b + d (z1 - v_1)` with `v_b` the prescribed `b - delta_s`;
    /// the multipliers are the reactions of the prescribed unknowns, and a given
    /// load fixes `d`. Both parts are of the step's size near a solution (the
    /// whole deflection's column, `delta (z1 - v1)`, would cancel against the
    /// rest to it), so a solve's relative error, single precision's included,
    /// stays relative to the step.
    /// The deflection's column (`z1`, and `K' (z1 - v1)`) is solved on the first
    /// step for an active set and kept with `f` for the steps after it.
    fn reduced_step(
        &self,
        f: &mut ReducedFactor,
        k: &StationMatrix,
        s: &mut State,
        r0: &[f64],
        drive: Drive,
    ) {
        let n = self.q0.len();
        let active = f.solves_for().to_vec();
        let (vb, v1) = self.prescribed(&active, |kk| self.free_radius - s.delta - self.x(&s.q, kk));
        let mut r0t = r0.to_vec();
        self.turn(&mut r0t);
        let kb = self.normal_product(k, &active, |kk| vb[self.index(kk, 0)]);
        let mut cols = vec![(0..n).map(|g| -r0t[g] - kb[g]).collect::<Vec<f64>>()];
        let kept = f.slope.as_ref().is_some_and(|sl| sl.active == active);
        if !kept {
            cols.push(self.normal_product(k, &active, |_| 1.0));
        }
        #[cfg(debug_assertions)]
        let given = cols.clone();
        let _parts = self.reduced_solve(f, &mut cols);
        #[cfg(debug_assertions)]
        self.check_solved(k, &active, &given, &cols, &_parts, f.llt.precision());
        if !kept {
            let step: Vec<f64> = (0..n).map(|g| cols[1][g] - v1[g]).collect();
            let reaction = self.normal_rows(k, &step, &active);
            f.slope = Some(Slope {
                active: active.clone(),
                step,
                reaction,
            });
        }
        let Slope {
            step: slope,
            reaction: c1,
            ..
        } = f.slope.as_ref().expect("solved above");
        let base: Vec<f64> = (0..n).map(|g| cols[0][g] + vb[g]).collect();
        // lambda_k(d) = -(r0' + K' dq')_{k0} = -(c0_k + d c1_k), by candidate.
        let c0: Vec<f64> = self
            .normal_rows(k, &base, &active)
            .into_iter()
            .enumerate()
            .map(|(kk, x)| x + r0t[self.index(kk, 0)])
            .collect();
        let change = match drive {
            Drive::Deflection(d) => d - s.delta,
            Drive::Load(f) => {
                let (mut a, mut b) = (0.0, 0.0);
                for (kk, on) in active.iter().enumerate() {
                    if *on {
                        a += c0[kk];
                        b += c1[kk];
                    }
                }
                -(f + a) / b
            }
        };
        let mut dq: Vec<f64> = (0..n).map(|g| base[g] + change * slope[g]).collect();
        self.unturn(&mut dq);
        for (x, d) in s.q.iter_mut().zip(&dq) {
            *x += d;
        }
        for (kk, on) in active.iter().enumerate() {
            s.lambda[kk] = if *on {
                -(c0[kk] + change * c1[kk])
            } else {
                0.0
            };
        }
        s.delta += change;
        s.load = s.lambda.iter().sum();
    }

    /// In debug builds (every test), that a reduced solve for `active`, on its
    /// factorization or through a border, solved the system of the factorized
    /// tangent `k`: the free unknowns' equations hold to near round-off of the
    /// right-hand side (largest entries) in the factor's `precision`, and the
    /// prescribed unknowns are zero.
    /// Beside that, the round-off of a backward-stable solve, `1e-12 |K'| parts`
    /// (`parts` from [`Self::reduced_solve`]: the solution, or through a border the
    /// parts it is the difference of; `|K'| <= 3 |K|` in the max-row-sum norm, the
    /// turning being orthonormal 3 x 3 blocks), which decides where the right-hand
    /// side is itself at round-off level (a step at a settled state).
    #[cfg(debug_assertions)]
    fn check_solved(
        &self,
        k: &StationMatrix,
        active: &[bool],
        given: &[Vec<f64>],
        solved: &[Vec<f64>],
        parts: &[f64],
        precision: Precision,
    ) {
        let free = self.free(active);
        let norm = 3.0 * k.max_row_sum();
        // A single-precision factor (`FACTOR_PRECISION`) solves to its own
        // round-off (2^-24 = 6e-8) of the scaled tangent: measured over the 1056
        // solves of `tests/nonlinear_contact.rs`, at most 1.1e-5 of the right-hand
        // side and 6.1e-8 of `|K'| parts`. A border's algebra gone wrong leaves
        // errors of the right-hand side's own size.
        let (relative, round_off) = match precision {
            Precision::Double => (1e-10, 1e-12),
            Precision::Single => (1e-4, 1e-6),
        };
        for ((h, z), part) in given.iter().zip(solved).zip(parts) {
            let kz = self.turned_product(k, z);
            let (mut err, mut scale) = (0.0f64, 0.0f64);
            for g in 0..z.len() {
                if free[g] {
                    err = err.max((kz[g] - h[g]).abs());
                    scale = scale.max(h[g].abs());
                } else {
                    assert_eq!(z[g], 0.0, "a prescribed unknown moved");
                }
            }
            // In double precision, measured on the tests' roads: at most 5e-14 of
            // the right-hand side, bordered or not.
            assert!(
                err <= relative * scale + round_off * norm * part,
                "a reduced solve left a residual of {err:e} against {scale:e} \
                 (of parts {part:e} through a tangent of norm {norm:e})"
            );
        }
    }

    /// The turned vectors with `b_k` and with 1 at the active candidates'
    /// normal unknowns.
    fn prescribed(&self, active: &[bool], b: impl Fn(usize) -> f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.q0.len();
        let (mut vb, mut v1) = (vec![0.0; n], vec![0.0; n]);
        for (kk, on) in active.iter().enumerate() {
            if *on {
                let g = self.index(kk, 0);
                vb[g] = b(kk);
                v1[g] = 1.0;
            }
        }
        (vb, v1)
    }

    /// Penalty weight of the active-set rule, force per length: the median
    /// translational diagonal of the tangent.
    fn weight(&self, k: &StationMatrix) -> f64 {
        let mut d: Vec<f64> = (0..self.candidates.len())
            .step_by(7)
            .map(|kk| {
                let cand = &self.candidates[kk];
                k.blocks[cand.j][2]
                    .get(dof(cand.i, 2), dof(cand.i, 2))
                    .abs()
            })
            .collect();
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2)
            .copied()
            .unwrap_or(1.0)
            .max(f64::MIN_POSITIVE)
    }

    /// Semi-smooth Newton from `start` for `drive`: returns the settled state
    /// with the tangent at it and the last factorization (of a tangent at most a
    /// few steps before it, prepared to solve for the settled active set).
    ///
    /// A factorization is kept while it serves: where its last step cut the
    /// residual by at least [`CHORD`], or [`CHORD_STEPS`] more steps at that rate
    /// would reach the tolerance, the next step reuses it with the new
    /// residual (a chord step, which costs one evaluation of the internal forces
    /// and one back-substitution instead of a tangent and a factorization), for
    /// the new active set exactly where that differs from the factorized one in
    /// at most [`MAX_BORDER`] normals (a back-substitution for each new one). Near the solution, where Newton's steps
    /// shrink quadratically, a tangent a step old is accurate to that step's size,
    /// so a chord step gains nearly as many digits as a Newton step. Only a
    /// settled state's own tangent is evaluated again, for its rates.
    fn settle(
        &self,
        drive: Drive,
        start: State,
        history: &mut Vec<NewtonStep>,
        factor: Kept,
        keep: bool,
    ) -> Result<Settled> {
        let m = self.candidates.len();
        let n = self.q0.len();
        let level = match drive {
            Drive::Load(f) => f,
            Drive::Deflection(d) => d,
        };
        let mut s = start;
        if let Drive::Deflection(d) = drive {
            s.delta = d;
        }
        let free_norm = |v: &[f64]| -> f64 {
            v.iter()
                .zip(&self.fixed)
                .filter(|(_, f)| !**f)
                .map(|(x, _)| x * x)
                .sum::<f64>()
                .sqrt()
        };
        // The factorization in use (a warm start's, or none yet), the tangent it
        // was made of, and the active set of the last step: a settled start's own.
        let mut current: Kept = factor;
        let mut active: Vec<bool> = match s.rate {
            Some(_) => s.lambda.iter().map(|l| *l > 0.0).collect(),
            None => vec![false; m],
        };
        let mut rel = f64::NAN;
        let mut previous = f64::INFINITY;
        // The residual without the road, with the tangent on request, and the
        // relative residual with it.
        let residual = |s: &State, tangent: bool| {
            let mut forces = self.forces(&s.q, tangent);
            let mut r = forces.residual.clone();
            for kk in 0..m {
                for c in 0..3 {
                    r[self.index(kk, c)] += s.lambda[kk] * self.rows[kk][c];
                }
            }
            let scale = free_norm(&forces.external).max(f64::MIN_POSITIVE);
            let fresh = forces.tangent.take();
            (forces, fresh, free_norm(&r) / scale)
        };
        // A warm start's factorization, made for another state, is tried blind on
        // the first step; where that step does not lower the residual it is not
        // taken (its record's step factor is 0), and Newton factorizes at the
        // start: a step on a poor tangent can reach a state where the tangent is
        // not positive definite.
        let mut blind = current.as_ref().map(|_| (s.clone(), active.clone()));
        for it in 1..=MAX_ITERATIONS {
            // The tangent only where no factorization is at hand yet; later, the
            // residual decides whether a new one is needed.
            let (mut at, mut fresh, now) = residual(&s, current.is_none());
            rel = now;
            if let Some((start, start_active)) = blind.take_if(|_| it == 2) {
                // Not lowered, or not a number.
                if rel >= previous || !rel.is_finite() {
                    if let Some(h) = history.last_mut() {
                        h.step = 0.0;
                    }
                    (s, active) = (start, start_active);
                    drop(current.take());
                    previous = f64::INFINITY;
                    (at, fresh, rel) = residual(&s, true);
                }
            }
            if !rel.is_finite() {
                break;
            }
            let gaps: Vec<f64> = (0..m)
                .map(|kk| self.free_radius - s.delta - self.x(&s.q, kk))
                .collect();
            // The first iteration evaluates the tangent, so one is always at hand.
            let c = fresh
                .as_ref()
                .or(current.as_ref().map(|(_, k)| k))
                .map_or(1.0, |k| self.weight(k));
            let next: Vec<bool> = (0..m).map(|kk| s.lambda[kk] - c * gaps[kk] > 0.0).collect();
            // A state is settled with its rate at hand, or a factorization to
            // solve for it.
            let settled = (current.is_some() || s.rate.is_some())
                && rel < self.newton.tolerance
                && next == active
                && (0..m).all(|kk| {
                    if active[kk] {
                        s.lambda[kk] >= 0.0
                    } else {
                        gaps[kk] >= -GAP_TOLERANCE * self.free_radius
                    }
                });
            // A factorization serves a changed active set through its border.
            let ratio = rel / previous;
            let pays = ratio < CHORD
                || (ratio < 1.0 && rel * ratio.powi(CHORD_STEPS) <= self.newton.tolerance);
            let chord = pays
                && current.as_mut().is_some_and(|(factor, k)| match factor {
                    Factor::Reduced(f) => self.retarget(f, k, &next),
                    Factor::SaddlePoint { active, .. } => *active == next,
                });
            if !chord {
                blind = None;
            }
            history.push(NewtonStep {
                level,
                iteration: it,
                residual: rel,
                step: if settled { 0.0 } else { 1.0 },
                solve: match (settled, chord) {
                    (true, _) => StepSolve::None,
                    (false, true) => StepSolve::Chord,
                    (false, false) => StepSolve::Factorized,
                },
            });
            if settled {
                // The factorization's own tangent stays only where the
                // factorization is kept for a next answer: beside the settled
                // state's it is a second tangent's memory.
                let current = current.map(|(f, k)| (f, keep.then_some(k)));
                let tangent = match s.rate {
                    Some(_) => None,
                    None => self.forces(&s.q, true).tangent,
                };
                return Ok(Settled {
                    state: s,
                    at,
                    factor: current,
                    tangent,
                });
            }
            previous = rel;
            // The state moves: a rate it started with is no longer its own.
            s.rate = None;
            if !chord {
                let k = match fresh {
                    Some(k) => k,
                    None => self.forces(&s.q, true).tangent.expect("tangent asked"),
                };
                // The old factorization makes room for the new one: two at once
                // would double the peak memory of a solve.
                let spare = current.take().map(|(f, _)| f);
                let factor = self.factor(&k, &next, drive, spare)?;
                current = Some((factor, k));
            }
            active = next;
            let (factor, k) = current.as_mut().expect("factorized above");
            let (lu, symbolic) = match factor {
                Factor::Reduced(f) => {
                    // The step's active set is its linearised problem's, found on
                    // this factorization through its border: the gaps are linear
                    // in the unknowns, so a trial step's gaps and multipliers are
                    // exact for that problem, and the primal-dual rule on them
                    // moves the set until it holds.
                    let from = s.clone();
                    for _ in 0..MAX_INNER {
                        s = from.clone();
                        self.reduced_step(f, k, &mut s, &at.residual, drive);
                        if !s.delta.is_finite() {
                            break;
                        }
                        let inner: Vec<bool> = (0..m)
                            .map(|kk| {
                                s.lambda[kk] - c * (self.free_radius - s.delta - self.x(&s.q, kk))
                                    > 0.0
                            })
                            .collect();
                        if inner == active || !self.retarget(f, k, &inner) {
                            break;
                        }
                        active = inner;
                    }
                    // A blind step goes back where it is not finite (above).
                    if !s.delta.is_finite() && blind.is_none() {
                        break;
                    }
                    continue;
                }
                Factor::SaddlePoint { lu, symbolic, .. } => (lu, symbolic),
            };
            let mut rhs = faer::Mat::<f64>::zeros(n + m + 1, 1);
            for g in 0..n {
                if !self.fixed[g] {
                    rhs[(g, 0)] = -at.residual[g];
                }
            }
            for kk in 0..m {
                if active[kk] {
                    rhs[(n + kk, 0)] = self.free_radius - self.x(&s.q, kk);
                }
            }
            rhs[(n + m, 0)] = level;
            lu.solve_in_place(symbolic, rhs.as_mut());
            for g in 0..n {
                s.q[g] += rhs[(g, 0)];
            }
            for kk in 0..m {
                s.lambda[kk] = if active[kk] { rhs[(n + kk, 0)] } else { 0.0 };
            }
            s.delta = rhs[(n + m, 0)];
            s.load = s.lambda.iter().sum();
            if !s.delta.is_finite() {
                break;
            }
        }
        Err(CoreError::NotConverged {
            stage: "nonlinear contact".into(),
            level,
            reached: 0.0,
            residual: rel,
        })
    }

    /// Solves the reduced system of tangent `k` for the free unknowns by conjugate
    /// gradients preconditioned with `llt` (a factorization of a nearby tangent
    /// for the same active set), from `llt`'s own solution. `None` where it does
    /// not reach [`RATE_TOLERANCE`] within [`RATE_ITERATIONS`].
    fn refined_solve(&self, f: &ReducedFactor, k: &StationMatrix, b: &[f64]) -> Option<Vec<f64>> {
        let n = self.q0.len();
        let free = self.free(f.solves_for());
        let mask = |v: &mut [f64]| {
            for (x, f) in v.iter_mut().zip(&free) {
                if !*f {
                    *x = 0.0;
                }
            }
        };
        let apply = |v: &[f64]| {
            let mut y = self.turned_product(k, v);
            mask(&mut y);
            y
        };
        let precondition = |v: &[f64]| {
            let mut cols = vec![v.to_vec()];
            self.reduced_solve(f, &mut cols);
            cols.pop().expect("one column")
        };
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut b = b.to_vec();
        mask(&mut b);
        let b_norm = dot(&b, &b).sqrt();
        let mut x = precondition(&b);
        if b_norm == 0.0 {
            return Some(x);
        }
        let ax = apply(&x);
        let mut res: Vec<f64> = b.iter().zip(&ax).map(|(p, q)| p - q).collect();
        let mut z = precondition(&res);
        let mut dir = z.clone();
        let mut rz = dot(&res, &z);
        for _ in 0..RATE_ITERATIONS {
            if dot(&res, &res).sqrt() <= RATE_TOLERANCE * b_norm {
                return Some(x);
            }
            let ad = apply(&dir);
            let curvature = dot(&dir, &ad);
            if curvature.is_nan() || curvature <= 0.0 {
                return None;
            }
            let alpha = rz / curvature;
            for g in 0..n {
                x[g] += alpha * dir[g];
                res[g] -= alpha * ad[g];
            }
            z = precondition(&res);
            let rz_next = dot(&res, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for g in 0..n {
                dir[g] = z[g] + beta * dir[g];
            }
        }
        (dot(&res, &res).sqrt() <= RATE_TOLERANCE * b_norm).then_some(x)
    }

    /// Rates `d/d delta` of a settled state with tangent `k`, its patch held;
    /// `factor` is the last factorization on the way to it, prepared for its
    /// active set, whose tangent may be a few steps old: the reduced system is then
    /// solved on `k` itself by conjugate gradients preconditioned with it (and
    /// refactorized where they do not converge), the saddle point refactorized.
    /// `factor` is dropped before any new factorization, so that two are never
    /// held at once. Returned with its tangent (`factored`, or `k` for a new one)
    /// where `factored` says it is kept.
    fn rate(
        &self,
        factor: Factor,
        factored: Option<StationMatrix>,
        k: StationMatrix,
        drive: Drive,
    ) -> Result<(Rate, Kept)> {
        let n = self.q0.len();
        let active = factor.active().to_vec();
        let f = match factor {
            Factor::Reduced(f) => f,
            Factor::SaddlePoint { lu, .. } => {
                drop(lu);
                let (lu, symbolic) = self.saddle_lu(&k, &active, drive)?;
                return Ok((self.saddle_rate(&lu, &symbolic, drive)?, None));
            }
        };
        // d dq' = z1 - v1 with the prescribed normals moving by -1.
        let (_, v1) = self.prescribed(&active, |_| 0.0);
        let b = self.normal_product(&k, &active, |_| 1.0);
        let keep = factored.is_some();
        let (z1, kept) = match self.refined_solve(&f, &k, &b) {
            Some(z) => (z, factored.map(|t| (f, t))),
            None => {
                drop(factored);
                match self.factor(&k, &active, drive, Some(Factor::Reduced(f)))? {
                    // Refined on `k`: the factorization may be approximate
                    // ([`FACTOR_PRECISION`]).
                    Factor::Reduced(fresh) => match self.refined_solve(&fresh, &k, &b) {
                        Some(z) => (z, keep.then(|| (fresh, k.clone()))),
                        None => {
                            return Err(CoreError::Factorization(
                                "the contact system's rate did not converge on its own tangent's factorization".into(),
                            ))
                        }
                    },
                    // A factorization of `k` itself, where its Cholesky failed.
                    Factor::SaddlePoint { lu, symbolic, .. } => {
                        return Ok((self.saddle_rate(&lu, &symbolic, drive)?, None))
                    }
                }
            }
        };
        let mut slope: Vec<f64> = (0..n).map(|g| z1[g] - v1[g]).collect();
        let lambda = self
            .normal_rows(&k, &slope, &active)
            .into_iter()
            .map(|c1| -c1)
            .collect();
        self.unturn(&mut slope);
        let rate = Self::checked_rate(slope, lambda)?;
        Ok((rate, kept.map(|(f, t)| (Factor::Reduced(f), t))))
    }

    /// The settled state with its rate (its own where it started settled), the
    /// evaluation that found it settled, and the factorization to keep for a next
    /// state near it.
    fn with_rate(&self, settled: Settled, drive: Drive) -> Result<(State, Forces, Kept)> {
        let Settled {
            mut state,
            at,
            factor,
            tangent,
        } = settled;
        if state.rate.is_some() {
            return Ok((state, at, factor.and_then(|(f, t)| t.map(|t| (f, t)))));
        }
        let (factor, factored) = factor.expect("settled on a factorization, or with its rate");
        let k = tangent.expect("the tangent of a state settled without its rate");
        let (rate, kept) = self.rate(factor, factored, k, drive)?;
        state.rate = Some(rate);
        Ok((state, at, kept))
    }

    /// The rates from an LU of the saddle-point system at the settled state's
    /// own tangent.
    fn saddle_rate(&self, lu: &lu::Lu, symbolic: &SymbolicLu, drive: Drive) -> Result<Rate> {
        let (m, n) = (self.candidates.len(), self.q0.len());
        let mut rhs = faer::Mat::<f64>::zeros(n + m + 1, 1);
        rhs[(n + m, 0)] = 1.0;
        lu.solve_in_place(symbolic, rhs.as_mut());
        // Per unit of the drive; a load drive's per unit load becomes per unit
        // deflection through d delta / dF.
        let per = match drive {
            Drive::Deflection(_) => 1.0,
            Drive::Load(_) => 1.0 / rhs[(n + m, 0)],
        };
        Self::checked_rate(
            (0..n).map(|g| per * rhs[(g, 0)]).collect(),
            (0..m).map(|kk| per * rhs[(n + kk, 0)]).collect(),
        )
    }

    fn checked_rate(q: Vec<f64>, lambda: Vec<f64>) -> Result<Rate> {
        if !lambda.iter().all(|x: &f64| x.is_finite()) {
            return Err(CoreError::Factorization(
                "the contact system's rate is not finite".into(),
            ));
        }
        Ok(Rate {
            load: lambda.iter().sum(),
            q,
            lambda,
        })
    }

    /// The settled state as an answer, with its stiffness and checks.
    /// With the state and its rate, and the factorization to keep.
    fn answer(
        &self,
        drive: Drive,
        settled: Settled,
        history: Vec<NewtonStep>,
    ) -> Result<(LoadedState, State, Kept)> {
        let (m, n) = (self.candidates.len(), self.q0.len());
        let (state, at, kept) = self.with_rate(settled, drive)?;
        let s = &state;
        let stiffness = s.rate.as_ref().expect("with its rate").load;
        let Forces {
            residual: r0,
            external: mut applied,
            pressure,
            max_strain,
            ..
        } = at;
        for kk in 0..m {
            for c in 0..3 {
                applied[self.index(kk, c)] -= s.lambda[kk] * self.rows[kk][c];
            }
        }
        let mut r = r0;
        for kk in 0..m {
            for c in 0..3 {
                r[self.index(kk, c)] += s.lambda[kk] * self.rows[kk][c];
            }
        }
        let (mut num, mut den) = (0.0, 0.0);
        let mut reactions = vec![0.0; n];
        for g in 0..n {
            if self.fixed[g] {
                reactions[g] = r[g];
            } else {
                num += r[g] * r[g];
                den += applied[g] * applied[g];
            }
        }
        let residual = (num / den.max(f64::MIN_POSITIVE)).sqrt();
        let equilibrium = statics::equilibrium(&self.mesh, &s.q, &applied, &reactions);
        let on_tire = pressure.map_or_else(Wrench::default, |fp| {
            statics::wrench(&self.mesh, &s.q, &fp, &|_| true)
        });
        let (sb, eb) = (&equilibrium.start_bead, &equilibrium.end_bead);
        let axle = Wrench {
            force: [0, 1, 2].map(|c| -(sb.force[c] + eb.force[c] + on_tire.force[c])),
            moment: [0, 1, 2].map(|c| -(sb.moment[c] + eb.moment[c] + on_tire.moment[c])),
        };
        let gaps: Vec<f64> = (0..m)
            .map(|kk| self.free_radius - s.delta - self.x(&s.q, kk))
            .collect();
        let points = (0..m)
            .map(|kk| {
                let cand = &self.candidates[kk];
                let p = self.contact_point(&s.q, cand.j, cand.i);
                [p[1], p[2]]
            })
            .collect();
        let road = self.free_radius - s.delta;
        let (n_xi, n_phi) = (self.mesh.grid.n_xi, self.mesh.grid.n_phi);
        let mut max_penetration: f64 = 0.0;
        for j in 0..n_xi {
            for i in 0..n_phi {
                let x = self.contact_point(&s.q, j, i)[0];
                max_penetration = max_penetration.max(x - road);
            }
        }
        let answer = LoadedState {
            load: s.lambda.iter().sum(),
            deflection: s.delta,
            loaded_radius: road,
            stiffness,
            forces: s.lambda.clone(),
            gaps,
            points,
            state: s.q.clone(),
            applied,
            reactions,
            history,
            residual,
            equilibrium,
            max_penetration,
            axle,
            max_strain,
        };
        Ok((answer, state, kept))
    }

    /// The contact patch of answer `s`, on the deformed contact points, with the
    /// force balance of road against axle.
    pub fn patch(&self, s: &LoadedState) -> Patch {
        Patch::of(&self.candidates, &s.forces, Some(&s.points), &s.axle)
    }

    /// Answer `s` as a [`Solution`](crate::solution::Solution): its displacements,
    /// forces and reactions, and its node fields from the finite strains of the
    /// converged state ([`super::fields`]).
    pub fn solution(&self, s: &LoadedState) -> crate::solution::Solution {
        super::fields::solution(
            &self.mesh,
            &s.state,
            &s.applied,
            &s.reactions,
            &self.fixed,
            s.residual,
            s.equilibrium,
        )
    }

    /// Deformed global position of node `i`'s contact point at station `j`.
    pub fn contact_point(&self, q: &[f64], j: usize, i: usize) -> Vector3<f64> {
        let o = self.offsets[i];
        statics::position(&self.mesh, q, j, i)
            + statics::station_frame(&self.mesh, j) * Vector3::new(o[0], 0.0, o[1])
    }
}

/// What one evaluation of a state gives.
struct Forces {
    /// `dW/dq - f`, without the road.
    residual: Vec<f64>,
    /// `f`: the pressure on the deformed surface, the spin, the dead rings.
    external: Vec<f64>,
    /// The pressure's share of `external` (none without a pressure).
    pressure: Option<Vec<f64>>,
    /// The tangent, when asked for.
    tangent: Option<StationMatrix>,
    /// Largest |Green-Lagrange membrane strain|.
    max_strain: f64,
}
