//! A fill-reducing order of the (phi, xi) grid's unknowns by nested dissection,
//! and the sparse Cholesky factorization that uses it.
//!
//! The grid's matrices couple a node to the nodes at most [`NODE_REACH`] away
//! along the meridian and [`STATION_REACH`] stations around the circumference
//! (the band of [`HALF_BANDWIDTH`] unknowns and the
//! five circumferential blocks). A band of that many consecutive nodes, or of that
//! many consecutive stations, therefore separates the grid: the unknowns on either
//! side do not couple, and ordering both sides before the band keeps the band's
//! fill to itself (George, "Nested dissection of a regular finite element mesh",
//! SIAM J. Numer. Anal. 10 (1973) 345). Each part is cut again across whichever
//! direction gives the smaller band, down to parts of a few dozen unknowns. The
//! ring of stations is first cut twice, at opposite stations, into two chains.
//!
//! The factor is computed in double precision, or in single precision on the
//! matrix scaled to a unit diagonal ([`Precision`]), for solvers that refine.
//!
//! Knowing the grid, this order needs no graph search. On the loaded tire's
//! 61 x 180 reduced tangent its factor holds 12.4 million entries against 15.6
//! million in faer's default order (approximate minimum degree), and factorizes in
//! about 0.7 of the time (README, Performance).

use crate::error::{CoreError, Result};
use crate::shell::HALF_BANDWIDTH;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

/// Nodes along the meridian that one node's rows reach.
pub const NODE_REACH: usize = HALF_BANDWIDTH.div_ceil(3);

/// Stations around the circumference that one station's rows reach.
pub const STATION_REACH: usize = 2;

/// Parts of at most this many unknowns are not cut further.
const LEAF: usize = 48;

/// The nested-dissection order of the unknowns of an `n_phi` x `n_xi` grid with
/// `n_dof` unknowns a station (`3 n_phi + 2`: the bead rotations go with the end
/// nodes), as `order[new] = old`.
pub fn nested_dissection(n_phi: usize, n_xi: usize, n_dof: usize) -> Vec<usize> {
    // Unknowns of node i at one station: its three displacements, and a bead
    // rotation with the first and the last node.
    let node_dofs = |i: usize| -> std::ops::Range<usize> {
        let lo = if i == 0 { 0 } else { 1 + 3 * i };
        let hi = if i + 1 == n_phi {
            n_dof
        } else {
            1 + 3 * (i + 1)
        };
        lo..hi
    };
    let mut order = Vec::with_capacity(n_xi * n_dof);
    let mut emit = |stations: &mut dyn Iterator<Item = usize>, nodes: std::ops::Range<usize>| {
        for j in stations {
            for i in nodes.clone() {
                order.extend(node_dofs(i).map(|p| j * n_dof + p));
            }
        }
    };
    if !cuts_ring(n_xi) {
        emit(&mut (0..n_xi), 0..n_phi);
    } else {
        let half = n_xi / 2;
        let mut parts = Vec::new();
        dissect(STATION_REACH..half, 0..n_phi, &mut parts);
        dissect(half + STATION_REACH..n_xi, 0..n_phi, &mut parts);
        parts.push((0..STATION_REACH, 0..n_phi));
        parts.push((half..half + STATION_REACH, 0..n_phi));
        for (stations, nodes) in parts {
            emit(&mut stations.clone(), nodes);
        }
    }
    debug_assert_eq!(order.len(), n_xi * n_dof);
    order
}

/// Whether the ring of `n_xi` stations is long enough to be cut first into two
/// chains; a shorter one is ordered as it is, station by station.
fn cuts_ring(n_xi: usize) -> bool {
    n_xi >= 4 * (STATION_REACH + 1)
}

/// How a block of `ns` stations by `nn` nodes is cut: across the stations
/// (`Some(true)`), across the nodes (`Some(false)`), or not (a leaf).
fn cut(ns: usize, nn: usize) -> Option<bool> {
    // A cut needs a side of at least one station or node on either hand.
    let by_station = (ns > STATION_REACH + 2).then_some(STATION_REACH * nn);
    let by_node = (nn > NODE_REACH + 2).then_some(NODE_REACH * ns);
    match (by_station, by_node) {
        _ if 3 * ns * nn <= LEAF => None,
        (Some(a), Some(b)) => Some(a <= b),
        (Some(_), None) => Some(true),
        (None, Some(_)) => Some(false),
        (None, None) => None,
    }
}

/// Appends the parts of the block `stations` x `nodes` in elimination order:
/// both sides of its cheaper separating band, then the band.
fn dissect(
    stations: std::ops::Range<usize>,
    nodes: std::ops::Range<usize>,
    parts: &mut Vec<(std::ops::Range<usize>, std::ops::Range<usize>)>,
) {
    let (ns, nn) = (stations.len(), nodes.len());
    if ns == 0 || nn == 0 {
        return;
    }
    match cut(ns, nn) {
        None => parts.push((stations, nodes)),
        Some(true) => {
            let mid = stations.start + (ns - STATION_REACH) / 2;
            dissect(stations.start..mid, nodes.clone(), parts);
            dissect(mid + STATION_REACH..stations.end, nodes.clone(), parts);
            parts.push((mid..mid + STATION_REACH, nodes));
        }
        Some(false) => {
            let mid = nodes.start + (nn - NODE_REACH) / 2;
            dissect(stations.clone(), nodes.start..mid, parts);
            dissect(stations.clone(), mid + NODE_REACH..nodes.end, parts);
            parts.push((stations, mid..mid + NODE_REACH));
        }
    }
}

/// Upper bound of the entries of the Cholesky factor, in the nested-dissection
/// order, of a matrix of the grid's couplings on an `n_phi` x `n_xi` grid with
/// `n_dof` unknowns a station, counted from the order alone (no matrix). Once the
/// parts before it are eliminated, a column of a part couples only to its own part
/// and to the separating bands of the blocks that enclose it (George 1973), so a
/// part of `u` unknowns under bands of `a` unknowns holds at most `u (u + a)`
/// entries: a dense block, as a supernode stores it. An uncut ring is one part.
pub fn fill_bound(n_phi: usize, n_xi: usize, n_dof: usize) -> u64 {
    // Unknowns of `ns` stations of `nodes`: three a node, and a bead rotation with
    // each end node (`n_dof = 3 n_phi + 2`).
    let unknowns = |ns: usize, nodes: &std::ops::Range<usize>| -> u64 {
        let ends = usize::from(nodes.start == 0) + usize::from(nodes.end == n_phi);
        (ns as u64).saturating_mul((3 * nodes.len() + ends) as u64)
    };
    let part = |u: u64, above: u64| u.saturating_mul(u.saturating_add(above));
    fn block(
        ns: usize,
        nodes: std::ops::Range<usize>,
        above: u64,
        unknowns: &dyn Fn(usize, &std::ops::Range<usize>) -> u64,
        part: &dyn Fn(u64, u64) -> u64,
    ) -> u64 {
        let nn = nodes.len();
        if ns == 0 || nn == 0 {
            return 0;
        }
        let (sides, band) = match cut(ns, nn) {
            None => return part(unknowns(ns, &nodes), above),
            Some(true) => {
                let mid = (ns - STATION_REACH) / 2;
                let sides = [
                    (mid, nodes.clone()),
                    (ns - mid - STATION_REACH, nodes.clone()),
                ];
                (sides, unknowns(STATION_REACH, &nodes))
            }
            Some(false) => {
                let mid = nodes.start + (nn - NODE_REACH) / 2;
                let sides = [(ns, nodes.start..mid), (ns, mid + NODE_REACH..nodes.end)];
                (sides, unknowns(ns, &(mid..mid + NODE_REACH)))
            }
        };
        let inner = above.saturating_add(band);
        sides
            .into_iter()
            .map(|(ns, nodes)| block(ns, nodes, inner, unknowns, part))
            .fold(part(band, above), u64::saturating_add)
    }
    let all = 0..n_phi;
    if !cuts_ring(n_xi) {
        return part(unknowns(n_xi, &all), 0);
    }
    let half = n_xi / 2;
    let ring = unknowns(2 * STATION_REACH, &all);
    let chains = [half - STATION_REACH, n_xi - half - STATION_REACH]
        .into_iter()
        .map(|ns| block(ns, all.clone(), ring, &unknowns, &part))
        .fold(0, u64::saturating_add);
    debug_assert_eq!(unknowns(n_xi, &all), (n_xi * n_dof) as u64);
    chains.saturating_add(part(ring, 0))
}

/// The symbolic sparse Cholesky factorization of a grid matrix's pattern (lower
/// triangle), in the nested-dissection order.
pub fn symbolic_cholesky(
    pattern: SymbolicSparseColMatRef<'_, usize>,
    n_phi: usize,
    n_xi: usize,
    n_dof: usize,
) -> Result<Arc<SymbolicCholesky<usize>>> {
    let fwd = nested_dissection(n_phi, n_xi, n_dof);
    let mut inv = vec![0; fwd.len()];
    for (new, &old) in fwd.iter().enumerate() {
        inv[old] = new;
    }
    let perm = faer::perm::PermRef::new_checked(&fwd, &inv, fwd.len());
    factorize_symbolic_cholesky(
        pattern,
        Side::Lower,
        SymmetricOrdering::Custom(perm),
        Default::default(),
    )
    .map(Arc::new)
    .map_err(|e| CoreError::Factorization(format!("symbolic Cholesky: {e:?}")))
}

/// The arithmetic a numeric factor is computed and stored in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// `f64`: a solve is backward stable to double-precision round-off.
    Double,
    /// `f32` on the matrix scaled to a unit diagonal (`D A D`, `D = diag(A)^-1/2`,
    /// which leaves the factorization's order and pivots' signs alone): half the
    /// memory and the memory traffic, about 0.6 of the time. A solve is then an
    /// approximation, backward stable to single-precision round-off of the scaled
    /// matrix, that iterative refinement in `f64` (or conjugate gradients
    /// preconditioned with it) makes exact (Higham, Accuracy and Stability of
    /// Numerical Algorithms, 2nd ed., ch. 12; Carson & Higham, SIAM J. Sci.
    /// Comput. 40 (2018) A817).
    Single,
}

impl Precision {
    /// Bytes of one entry of a factor (what the memory bounds count).
    pub fn entry_bytes(self) -> usize {
        match self {
            Precision::Double => 8,
            Precision::Single => 4,
        }
    }
}

/// A numeric sparse Cholesky factorization on a shared symbolic one.
#[derive(Debug, Clone)]
pub struct Cholesky {
    symbolic: Arc<SymbolicCholesky<usize>>,
    values: Values,
}

#[derive(Debug, Clone)]
enum Values {
    Double(Vec<f64>),
    /// The factor of `D A D`, and `D`.
    Single {
        values: Vec<f32>,
        scale: Vec<f64>,
    },
}

impl Cholesky {
    /// Factorizes `matrix` (lower triangle, of the symbolic factorization's
    /// pattern) in `precision`; `None` where it is not numerically positive
    /// definite (in single precision also where a diagonal entry is not positive,
    /// or a scaled entry does not fit in `f32`).
    pub fn new(
        symbolic: &Arc<SymbolicCholesky<usize>>,
        matrix: SparseColMatRef<'_, usize, f64>,
        precision: Precision,
    ) -> Result<Option<Self>> {
        Self::reusing(symbolic, matrix, precision, None)
    }

    /// [`Cholesky::new`] in the room of `spare`, a factorization no longer needed:
    /// its numeric factor's memory, already mapped, holds the new one where the
    /// precisions agree, instead of as many bytes mapped and faulted in afresh
    /// (and `spare` is freed first where they do not).
    pub fn reusing(
        symbolic: &Arc<SymbolicCholesky<usize>>,
        matrix: SparseColMatRef<'_, usize, f64>,
        precision: Precision,
        spare: Option<Cholesky>,
    ) -> Result<Option<Self>> {
        let (mut double, mut single) = (None, None);
        match spare.map(|c| c.values) {
            Some(Values::Double(v)) => double = Some(v),
            Some(Values::Single { values, .. }) => single = Some(values),
            None => {}
        }
        let values = match precision {
            Precision::Double => {
                drop(single);
                factorize(symbolic, matrix, double)?.map(Values::Double)
            }
            Precision::Single => {
                drop(double);
                let n = matrix.ncols();
                let mut scale = vec![0.0; n];
                for (c, d) in scale.iter_mut().enumerate() {
                    let diagonal = matrix
                        .row_idx_of_col(c)
                        .zip(matrix.val_of_col(c))
                        .find(|(r, _)| *r == c)
                        .map_or(0.0, |(_, v)| *v);
                    if !(diagonal > 0.0 && diagonal.is_finite()) {
                        return Ok(None);
                    }
                    *d = 1.0 / diagonal.sqrt();
                }
                let mut scaled = Vec::with_capacity(matrix.compute_nnz());
                for c in 0..n {
                    for (r, v) in matrix.row_idx_of_col(c).zip(matrix.val_of_col(c)) {
                        let x = (v * scale[r] * scale[c]) as f32;
                        if !x.is_finite() {
                            return Ok(None);
                        }
                        scaled.push(x);
                    }
                }
                let scaled_matrix = SparseColMatRef::new(matrix.symbolic(), &scaled);
                factorize(symbolic, scaled_matrix, single)?
                    .map(|values| Values::Single { values, scale })
            }
        };
        Ok(values.map(|values| Self {
            symbolic: symbolic.clone(),
            values,
        }))
    }

    /// The arithmetic of the factor.
    pub fn precision(&self) -> Precision {
        match self.values {
            Values::Double(_) => Precision::Double,
            Values::Single { .. } => Precision::Single,
        }
    }

    /// Solves `A x = b` in place for every column of `rhs`: to round-off in
    /// double precision, approximately in single ([`Precision::Single`]).
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        match &self.values {
            Values::Double(values) => solve(&self.symbolic, values, rhs),
            Values::Single { values, scale } => {
                let mut single = faer::Mat::<f32>::from_fn(rhs.nrows(), rhs.ncols(), |r, c| {
                    (rhs[(r, c)] * scale[r]) as f32
                });
                solve(&self.symbolic, values, single.as_mut());
                for c in 0..rhs.ncols() {
                    for (r, d) in scale.iter().enumerate() {
                        rhs[(r, c)] = f64::from(single[(r, c)]) * d;
                    }
                }
            }
        }
    }

    /// Bytes of the numeric factor (and its scaling).
    pub fn bytes(&self) -> usize {
        match &self.values {
            Values::Double(values) => values.len() * 8,
            Values::Single { values, scale } => values.len() * 4 + scale.len() * 8,
        }
    }
}

/// The numeric factor of `matrix` on `symbolic`, in `room` where one is given,
/// `None` where it is not numerically positive definite.
fn factorize<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
    matrix: SparseColMatRef<'_, usize, T>,
    room: Option<Vec<T>>,
) -> Result<Option<Vec<T>>> {
    let mut values = room.unwrap_or_default();
    values.clear();
    values
        .try_reserve_exact(symbolic.len_val())
        .map_err(|_| CoreError::Factorization("out of memory for the Cholesky factor".into()))?;
    values.resize(symbolic.len_val(), T::zero_impl());
    let par = Par::Seq;
    let mut scratch =
        MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<T>(par, Default::default()));
    let done = symbolic.factorize_numeric_llt(
        &mut values,
        matrix,
        Side::Lower,
        LltRegularization::default(),
        par,
        MemStack::new(&mut scratch),
        Default::default(),
    );
    Ok(done.is_ok().then_some(values))
}

fn solve<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
    values: &[T],
    rhs: MatMut<'_, T>,
) {
    let par = Par::Seq;
    let mut scratch = MemBuffer::new(symbolic.solve_in_place_scratch::<T>(rhs.ncols(), par));
    LltRef::new(symbolic, values).solve_in_place_with_conj(
        Conj::No,
        rhs,
        par,
        MemStack::new(&mut scratch),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// The lower triangle of a symmetric, diagonally dominant matrix with every
    /// coupling the grid's rules allow: node to node at most `NODE_REACH` along
    /// the meridian, station to station at most `STATION_REACH` around (cyclic),
    /// the bead rotations with the end nodes.
    fn grid_matrix(n_phi: usize, n_xi: usize) -> SparseColMat<usize, f64> {
        let nd = 3 * n_phi + 2;
        let node = |p: usize| ((p.max(1) - 1) / 3).min(n_phi - 1);
        let mut t = Vec::new();
        for j in 0..n_xi {
            for p in 0..nd {
                let row = j * nd + p;
                for d in 0..=2 * STATION_REACH {
                    let jj = (j + n_xi + d - STATION_REACH) % n_xi;
                    for c in 0..nd {
                        let col = jj * nd + c;
                        if col > row || node(p).abs_diff(node(c)) > NODE_REACH {
                            continue;
                        }
                        // A deterministic value in (-1, 0), and a dominant diagonal.
                        let v = if col == row {
                            4.0 * (2 * STATION_REACH + 1) as f64 * (2 * NODE_REACH + 2) as f64 * 4.0
                        } else {
                            -(((row * 7919 + col * 104_729) % 1000) as f64 + 1.0) / 1001.0
                        };
                        t.push(Triplet::new(row, col, v));
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(n_xi * nd, n_xi * nd, &t).unwrap()
    }

    /// `A x` for `A` given by its lower triangle.
    fn symmetric_product(a: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; a.nrows()];
        for col in 0..a.ncols() {
            for (row, v) in a.row_idx_of_col(col).zip(a.val_of_col(col)) {
                b[row] += v * x[col];
                if row != col {
                    b[col] += v * x[row];
                }
            }
        }
        b
    }

    /// The order is a permutation of every unknown, on grids with and without
    /// the first cut of the ring and with parts of every shape.
    #[test]
    fn nested_dissection_is_a_permutation() {
        for (n_phi, n_xi) in [(5, 3), (11, 8), (21, 60), (61, 180), (7, 361)] {
            let nd = 3 * n_phi + 2;
            let order = nested_dissection(n_phi, n_xi, nd);
            let mut seen = vec![false; n_xi * nd];
            for &g in &order {
                assert!(!seen[g], "{n_phi}x{n_xi}: unknown {g} twice");
                seen[g] = true;
            }
            assert!(
                seen.iter().all(|s| *s),
                "{n_phi}x{n_xi}: an unknown missing"
            );
        }
    }

    /// The factorization in this order solves a grid matrix to round-off: the
    /// residual of `A x = b` for a known `x`, with `A` applied from its lower
    /// triangle.
    #[test]
    fn cholesky_in_this_order_solves_a_grid_matrix() {
        let (n_phi, n_xi) = (11, 24);
        let nd = 3 * n_phi + 2;
        let a = grid_matrix(n_phi, n_xi);
        let n = a.nrows();
        let symbolic = symbolic_cholesky(a.symbolic(), n_phi, n_xi, nd).unwrap();
        let llt = Cholesky::new(&symbolic, a.as_ref(), Precision::Double)
            .unwrap()
            .expect("positive definite");
        let x: Vec<f64> = (0..n)
            .map(|g| ((g * 37) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let b = symmetric_product(&a, &x);
        let mut rhs = faer::Mat::from_fn(n, 1, |g, _| b[g]);
        llt.solve_in_place(rhs.as_mut());
        let err = (0..n)
            .map(|g| (rhs[(g, 0)] - x[g]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "largest error {err:e}");
    }

    /// A factor made in the memory of another (`Cholesky::reusing`, a factor of a
    /// matrix of the same pattern with other values, in either precision) is the
    /// factor made afresh, to the bit: nothing of the spare's values is left in it.
    #[test]
    fn a_factor_made_in_a_spares_memory_is_the_one_made_afresh() {
        let (n_phi, n_xi) = (11, 24);
        let nd = 3 * n_phi + 2;
        let a = grid_matrix(n_phi, n_xi);
        let n = a.nrows();
        // The same pattern, other values (still diagonally dominant).
        let b = {
            let mut t = Vec::new();
            for col in 0..n {
                for (row, v) in a.row_idx_of_col(col).zip(a.val_of_col(col)) {
                    let w = if row == col { 1.3 * v } else { -0.6 * v };
                    t.push(Triplet::new(row, col, w));
                }
            }
            SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
        };
        let symbolic = symbolic_cholesky(a.symbolic(), n_phi, n_xi, nd).unwrap();
        let rhs = faer::Mat::from_fn(n, 1, |g, _| ((g * 37) % 101) as f64 / 50.0 - 1.0);
        let solved = |llt: &Cholesky| {
            let mut x = rhs.clone();
            llt.solve_in_place(x.as_mut());
            (0..n).map(|g| x[(g, 0)]).collect::<Vec<f64>>()
        };
        for spare in [Precision::Double, Precision::Single] {
            for precision in [Precision::Double, Precision::Single] {
                let old = Cholesky::new(&symbolic, a.as_ref(), spare)
                    .unwrap()
                    .unwrap();
                let before = solved(&old);
                let fresh = Cholesky::new(&symbolic, b.as_ref(), precision)
                    .unwrap()
                    .unwrap();
                let reused = Cholesky::reusing(&symbolic, b.as_ref(), precision, Some(old))
                    .unwrap()
                    .unwrap();
                assert_eq!(reused.precision(), precision);
                assert_eq!(reused.bytes(), fresh.bytes());
                let (x, y) = (solved(&reused), solved(&fresh));
                assert!(
                    x == y,
                    "{spare:?} spare, {precision:?} factor: solutions differ"
                );
                // The two matrices' solutions differ, so a stale factor would show.
                let size = before.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(x
                    .iter()
                    .zip(&before)
                    .any(|(u, v)| (u - v).abs() > 0.1 * size));
            }
        }
    }

    /// In single precision the factor of the matrix scaled to a unit diagonal
    /// solves to single-precision round-off, and iterative refinement in double
    /// precision (Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed.,
    /// sec. 12.1: each step contracts the error by about `cond * u_single`) reaches
    /// double-precision round-off in a few steps; the same on the matrix with its
    /// unknowns in units six orders of magnitude apart, which the scaling undoes.
    #[test]
    fn a_single_precision_factor_refines_to_double_precision_round_off() {
        let (n_phi, n_xi) = (11, 24);
        let nd = 3 * n_phi + 2;
        let base = grid_matrix(n_phi, n_xi);
        let n = base.nrows();
        let units: Vec<f64> = (0..n).map(|g| 10f64.powi((g % 3) as i32 * 3 - 3)).collect();
        let scaled = {
            let mut t = Vec::new();
            for col in 0..n {
                for (row, v) in base.row_idx_of_col(col).zip(base.val_of_col(col)) {
                    t.push(Triplet::new(row, col, v * units[row] * units[col]));
                }
            }
            SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
        };
        for a in [&base, &scaled] {
            let symbolic = symbolic_cholesky(a.symbolic(), n_phi, n_xi, nd).unwrap();
            let llt = Cholesky::new(&symbolic, a.as_ref(), Precision::Single)
                .unwrap()
                .expect("positive definite");
            assert_eq!(llt.precision(), Precision::Single);
            let product = |x: &[f64]| symmetric_product(a, x);
            let x: Vec<f64> = (0..n)
                .map(|g| (((g * 37) % 101) as f64 / 50.0 - 1.0) / units[g])
                .collect();
            let b = product(&x);
            let norm = |v: &[f64]| v.iter().map(|y| y * y).sum::<f64>().sqrt();
            let mut z = vec![0.0; n];
            let mut residuals = Vec::new();
            for _ in 0..4 {
                let az = product(&z);
                let r: Vec<f64> = (0..n).map(|g| b[g] - az[g]).collect();
                residuals.push(norm(&r) / norm(&b));
                let mut rhs = faer::Mat::from_fn(n, 1, |g, _| r[g]);
                llt.solve_in_place(rhs.as_mut());
                for (g, zg) in z.iter_mut().enumerate() {
                    *zg += rhs[(g, 0)];
                }
            }
            // The first solve is single precision's, far from double's; each
            // refinement gains several digits down to double's round-off
            // (measured, on both matrices: 2.0e-7, 3.6e-14, 2.4e-16).
            assert!(
                residuals[1] < 1e-5 && residuals[1] > 1e-12,
                "single-precision solve: {residuals:?}"
            );
            assert!(residuals[3] < 1e-13, "refined: {residuals:?}");
            assert_eq!(llt.bytes(), symbolic.len_val() * 4 + n * 8);
        }
    }

    /// [`fill_bound`] covers the factor's entries in this order on every shape,
    /// and within eight times (it counts every enclosing band, not only those a
    /// part touches): the loaded tire's 61 x 180 (12.4 million entries, 99 MB
    /// in double precision, 50 MB in single), long meridians with short rings
    /// (cut, and too short to be cut), long circumferences, and grids between.
    #[test]
    fn the_fill_bound_covers_this_orders_factor_on_every_shape() {
        let mut rows = Vec::new();
        for (n_phi, n_xi) in [
            (61, 180),
            (401, 5),
            (401, 12),
            (1001, 24),
            (241, 24),
            (21, 13),
            (5, 1201),
            (21, 720),
            (121, 60),
            (31, 36),
            (201, 90),
        ] {
            let nd = 3 * n_phi + 2;
            let a = grid_matrix(n_phi, n_xi);
            let entries = symbolic_cholesky(a.symbolic(), n_phi, n_xi, nd)
                .unwrap()
                .len_val() as u64;
            rows.push((n_phi, n_xi, entries, fill_bound(n_phi, n_xi, nd)));
        }
        for &(n_phi, n_xi, entries, bound) in &rows {
            assert!(
                entries <= bound && bound <= 8 * entries,
                "{n_phi} x {n_xi}: {entries} entries, bound {bound}: {rows:?}"
            );
        }
    }

    /// On the loaded tire's grid (61 x 180), the order fills less than the
    /// approximate minimum degree order faer picks by default, which is why it
    /// is used (measured: 12.4 against 15.6 million entries on the tangent's
    /// own pattern, and a factorization 1.4 times faster).
    #[test]
    fn nested_dissection_fills_less_than_minimum_degree_on_the_tire_grid() {
        let (n_phi, n_xi) = (61, 180);
        let nd = 3 * n_phi + 2;
        let a = grid_matrix(n_phi, n_xi);
        let ours = symbolic_cholesky(a.symbolic(), n_phi, n_xi, nd).unwrap();
        let amd = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .unwrap();
        assert!(
            (ours.len_val() as f64) < 0.9 * amd.len_val() as f64,
            "nested dissection {} entries, minimum degree {}",
            ours.len_val(),
            amd.len_val()
        );
    }
}
