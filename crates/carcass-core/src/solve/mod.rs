//! Solving the discrete equations: one assembled system, two routes that agree.
//!
//! [`System`] is the value the service caches: the mesh, the stiffness operator,
//! the harmonic stiffness matrices and a factorization by the chosen route. It is
//! built once per (tire, grid, route) and then answers any number of load cases by
//! back-substitution.
//!
//! - [`Route::Fourier`]: the geometry is axisymmetric, so every harmonic
//!   `e^{i n xi}` decouples into a banded meridian system `K_n` (see
//!   `circumferential`); one banded Cholesky per harmonic, LU where a harmonic is
//!   not Hermitian positive definite ([`fourier`]).
//! - [`Route::Direct`]: the paper's method, the whole (phi, xi) grid as one sparse
//!   system, factorized by faer's sparse Cholesky when it is symmetric (the elastic
//!   stiffness), its sparse LU otherwise (the prestressed one, [`direct`]).
//!
//! Both solve exactly the same equations and both answers go through the same checks
//! (`solution`): the backward error of the solve and global equilibrium of the bead
//! reactions against the applied load. [`System::solve_refined`] adds one step of
//! iterative refinement and reports the size of its correction.

pub mod band;
pub mod direct;
pub mod fourier;
pub mod lu;
pub mod ordering;
pub mod rigid;

use crate::error::{CoreError, FreeMotion, Result};
use crate::grid::{Grid, Route};
use crate::progress::Progress;
use crate::shell::{dof, rot_end, Mesh, Operator, ROT_START};
use crate::spectrum::Spectrum;
use crate::tire::{Supports, Tire};
use band::Band;
use num_complex::Complex64;
use rigid::FreeMode;

/// The unknowns the supports fix, the same at every station. A bead rotation is
/// always among them: a clamped bead holds its director there (the reaction is the
/// bead moment), and a bead free to rotate does not use it (see `shell`).
pub fn fixed_dofs(supports: &Supports, n_phi: usize) -> Vec<usize> {
    let mut fixed = vec![ROT_START, rot_end(n_phi)];
    for (end, node) in [(&supports.start, 0), (&supports.end, n_phi - 1)] {
        for (c, on) in [end.u, end.v, end.w].into_iter().enumerate() {
            if on {
                fixed.push(dof(node, c));
            }
        }
    }
    fixed.sort_unstable();
    fixed
}

/// A factorization by one of the two routes.
#[derive(Debug)]
pub enum Factor {
    Fourier(fourier::FourierFactor),
    Direct(Box<direct::DirectFactor>),
}

/// An assembled, factorized shell ready for load cases.
#[derive(Debug)]
pub struct System {
    pub mesh: Mesh,
    pub operator: Operator,
    pub route: Route,
    /// Fixed unknowns of every station.
    pub fixed: Vec<usize>,
    /// Rigid motions the supports leave free, harmonics 0 and 1.
    pub free_modes: Vec<FreeMode>,
    /// `K_n` for every harmonic, unconstrained (reactions and residuals use them).
    pub harmonics: Vec<Band<Complex64>>,
    /// `|K_n|` of every harmonic restricted to the unknowns that are solved for: the
    /// larger of its largest row and column sums of magnitudes, an upper bound of
    /// its 2-norm and within a factor `sqrt(17)` (the most entries of a row) of it.
    pub norms: Vec<f64>,
    pub factor: Factor,
}

impl System {
    /// Assembles and factorizes the shell of `tire` on `grid`.
    pub fn build(
        tire: &Tire,
        grid: Grid,
        route: Route,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let mesh = Mesh::new(tire, grid)?;
        let operator = Operator::new(&mesh);
        Self::from_operator(mesh, operator, &tire.supports, route, progress)
    }

    /// Assembles and factorizes the shell of `tire` on `grid` for axisymmetric loads
    /// (pressure, spin, ring loads along the beads) only: on the Fourier route just
    /// harmonic 0, a fraction of the cost. A load with other harmonics is refused
    /// with [`CoreError::NotAxisymmetric`].
    pub fn build_axisymmetric(
        tire: &Tire,
        grid: Grid,
        route: Route,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let mesh = Mesh::new(tire, grid)?;
        let operator = Operator::new(&mesh);
        let count = match route {
            Route::Fourier => 1,
            Route::Direct => grid.harmonics(),
        };
        Self::with_harmonics(mesh, operator, &tire.supports, route, count, progress)
    }

    /// Factorizes an assembled operator (elastic, or prestressed about an inflated state).
    pub fn from_operator(
        mesh: Mesh,
        operator: Operator,
        supports: &Supports,
        route: Route,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let count = mesh.grid.harmonics();
        Self::with_harmonics(mesh, operator, supports, route, count, progress)
    }

    /// Factorizes the first `count` harmonics of an assembled operator.
    fn with_harmonics(
        mesh: Mesh,
        operator: Operator,
        supports: &Supports,
        route: Route,
        count: usize,
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let grid = mesh.grid;
        let fixed = fixed_dofs(supports, grid.n_phi);
        let free_modes: Vec<FreeMode> = (0..=1.min(count - 1))
            .flat_map(|n| rigid::free_modes(&mesh, n, &fixed))
            .collect();
        let harmonics: Vec<Band<Complex64>> =
            (0..count).map(|n| operator.harmonic(&mesh, n)).collect();
        let norms = harmonics.iter().map(|k| free_norm(k, &fixed)).collect();
        let factor = match route {
            Route::Fourier => Factor::Fourier(fourier::FourierFactor::new(
                &harmonics,
                &fixed,
                &free_modes,
                operator.hermitian,
                progress,
            )?),
            Route::Direct => Factor::Direct(Box::new(direct::DirectFactor::new(
                &mesh,
                &operator,
                &fixed,
                &free_modes,
                progress,
            )?)),
        };
        Ok(Self {
            mesh,
            operator,
            route,
            fixed,
            free_modes,
            harmonics,
            norms,
            factor,
        })
    }

    pub fn grid(&self) -> Grid {
        self.mesh.grid
    }

    /// Bytes this system holds (for cache budgets): the mesh (its bound,
    /// `Grid::mesh_bytes`), the operator, the harmonic matrices and the factorization.
    pub fn bytes(&self) -> usize {
        let band = |b: &Band<Complex64>| b.n * (2 * b.kb + 1) * 16;
        let k: usize = self.harmonics.iter().map(band).sum();
        let m = self.operator.bytes();
        let mesh = usize::try_from(self.mesh.grid.mesh_bytes()).unwrap_or(usize::MAX);
        mesh + k
            + m
            + match &self.factor {
                Factor::Fourier(f) => f.bytes(),
                Factor::Direct(d) => d.bytes(),
            }
    }

    /// Solves for the displacements under the load vector `f`.
    ///
    /// Fails with [`CoreError::Unrestrained`] when the load has a component along a
    /// rigid motion the supports leave free; a component at the load's round-off is
    /// removed first ([`System::balance`]).
    pub fn solve(&self, f: &Spectrum) -> Result<Spectrum> {
        if let Some((&n, _)) = f.harmonics.range(self.harmonics.len()..).next() {
            return Err(CoreError::NotAxisymmetric { harmonic: n });
        }
        Ok(match self.balanced(f)? {
            Some(balanced) => self.solve_unchecked(&balanced),
            None => self.solve_unchecked(f),
        })
    }

    /// Removes from `f` its components along the free rigid motions that are no more
    /// than the round-off of a load of its size ([`ROUND_OFF`]), so that the answer
    /// and its checks see the balanced load the solve answers; refuses, with
    /// [`CoreError::Unrestrained`], a load with a larger net force or moment along
    /// one of them, as [`System::solve`] does.
    pub fn balance(&self, f: &mut Spectrum) -> Result<()> {
        if let Some(balanced) = self.balanced(f)? {
            *f = balanced;
        }
        Ok(())
    }

    /// As [`System::solve`], followed by one step of iterative refinement: the
    /// residual `r = f - K q` of the solve, evaluated with the assembled `K_n`, is
    /// solved for a correction `dq` and `q + dq` returned with `|dq| / |q + dq|`
    /// (Parseval-weighted 2-norms over the grid). The correction estimates the
    /// solve's error before refinement; the factorization's own instability (the
    /// sparse route's on fine meridian grids, 10 to 100 times the banded route's)
    /// leaves with it, while the round-off of the assembled equations themselves
    /// remains (module `grid`).
    pub fn solve_refined(&self, f: &Spectrum) -> Result<(Spectrum, f64)> {
        let balanced = self.balanced(f)?;
        let f = balanced.as_ref().unwrap_or(f);
        let mut q = self.solve(f)?;
        let mut r = Spectrum::zero(f.n_xi, f.n_dof);
        let zero = vec![Complex64::default(); f.n_dof];
        for (&n, qn) in &q.harmonics {
            let fn_ = f.harmonics.get(&n).unwrap_or(&zero);
            let mut rn: Vec<Complex64> = self.harmonics[n]
                .mul_vec(qn)
                .iter()
                .zip(fn_)
                .map(|(kq, f)| f - kq)
                .collect();
            for &d in &self.fixed {
                rn[d] = Complex64::default();
            }
            r.harmonics.insert(n, rn);
        }
        let dq = self.solve_unchecked(&r);
        q.add_scaled(&dq, 1.0);
        let size = parseval_norm(&q);
        let correction = if size > 0.0 {
            parseval_norm(&dq) / size
        } else {
            0.0
        };
        Ok((q, correction))
    }

    /// The route's solve and the projection off the free rigid motions, for a load
    /// already known to be balanced along them.
    fn solve_unchecked(&self, f: &Spectrum) -> Spectrum {
        let mut q = match &self.factor {
            Factor::Fourier(fac) => fac.solve(f, &self.fixed),
            Factor::Direct(fac) => fac.solve(f, &self.mesh),
        };
        for m in &self.free_modes {
            if let Some(h) = q.harmonics.get_mut(&m.harmonic) {
                rigid::project_out(h, std::slice::from_ref(m));
            }
        }
        q
    }

    /// `f` less its components along the free rigid motions that are round-off (none
    /// when it has no such component); an error if a component is a real net force
    /// or moment: more than `1e-9` of its harmonic's size and more than [`ROUND_OFF`]
    /// of the whole load's.
    fn balanced(&self, f: &Spectrum) -> Result<Option<Spectrum>> {
        let mut motions = Vec::new();
        let mut round_off = Vec::new();
        let mut whole = None;
        for m in &self.free_modes {
            let Some(h) = f.harmonics.get(&m.harmonic) else {
                continue;
            };
            let along: Complex64 = m.vector.iter().zip(h).map(|(x, y)| x.conj() * y).sum();
            if along == Complex64::default() {
                continue;
            }
            let whole = *whole.get_or_insert_with(|| parseval_norm(f));
            let norm_f = h.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
            if along.norm() <= ROUND_OFF * whole {
                round_off.push(m);
            } else if along.norm() > 1e-9 * norm_f {
                // Net generalised force: n_xi |rho^H F_n| for a unit-amplitude motion.
                let unit = m.vector.iter().map(|x| x.norm()).fold(0.0, f64::max);
                motions.push(FreeMotion {
                    motion: m.motion,
                    what: m.what,
                    amount: f.n_xi as f64 * along.norm() / unit.max(f64::MIN_POSITIVE),
                });
            }
        }
        if !motions.is_empty() {
            return Err(CoreError::Unrestrained { motions });
        }
        if round_off.is_empty() {
            return Ok(None);
        }
        let mut balanced = f.clone();
        // Twice over: the modes are orthogonal only to round-off, so removing one
        // leaves a trace along another, and that trace is all there is of a
        // harmonic that held nothing else.
        for m in round_off.iter().chain(&round_off) {
            if let Some(h) = balanced.harmonics.get_mut(&m.harmonic) {
                rigid::project_out(h, std::slice::from_ref(*m));
            }
        }
        Ok(Some(balanced))
    }
}

/// The largest component along a free rigid motion, relative to the whole load's
/// [`parseval_norm`], that [`System::balance`] takes for round-off and removes: 64
/// units of round-off. A fast Fourier transform errs in the 2-norm by a few units
/// of round-off times `log2 n_xi` (Higham, Theorem 24.2; docs/references.md), under
/// 10 up to 720 stations. A load whose net force is that small is balanced to the
/// precision its own numbers carry; past it, a component of more than `1e-9` of its
/// harmonic is a net force and refused.
pub const ROUND_OFF: f64 = 64.0 * f64::EPSILON;

/// The 2-norm of a field over the whole grid, through its harmonics (Parseval):
/// `sqrt(sum_n w_n |F_n|^2)`, the root mean square over the stations of each
/// unknown's value, summed over unknowns.
fn parseval_norm(f: &Spectrum) -> f64 {
    f.harmonics
        .iter()
        .map(|(&n, h)| f.weight(n) * h.iter().map(|x| x.norm_sqr()).sum::<f64>())
        .sum::<f64>()
        .sqrt()
}

/// `|K|` restricted to the unknowns not in `fixed`: the larger of the largest row
/// and column sums of magnitudes.
fn free_norm(k: &Band<Complex64>, fixed: &[usize]) -> f64 {
    let mut free = vec![true; k.n];
    for &d in fixed {
        free[d] = false;
    }
    let mut rows = vec![0.0f64; k.n];
    let mut cols = vec![0.0f64; k.n];
    for p in (0..k.n).filter(|&p| free[p]) {
        let (lo, hi) = k.row_range(p);
        for c in (lo..=hi).filter(|&c| free[c]) {
            let a = k.get(p, c).norm();
            rows[p] += a;
            cols[c] += a;
        }
    }
    rows.iter().chain(&cols).copied().fold(0.0, f64::max)
}
