//! A sparse LU with partial pivoting whose memory is bounded before its numeric
//! factorization: faer's left-looking (simplicial, Gilbert-Peierls) LU in a COLAMD
//! column order, with a bound of its factor's entries from the symbolic analysis.
//!
//! # The bound
//! Whatever rows partial pivoting picks, the structure of `L` is contained in that
//! of the Householder vectors `H`, and the structure of `U` in that of `R`, of the
//! QR factorization of `A` in the same column order (George & Ng, "Symbolic
//! factorization for sparse Gaussian elimination with partial pivoting", SIAM J.
//! Sci. Stat. Comput. 8 (1987) 877). Both have column counts computable from the
//! pattern alone: `R`'s are those of the Cholesky factor of `A^T A`, `H`'s those of
//! the row-merge along `A`'s column elimination tree, each row entering at its first
//! column (what faer's own symbolic LU computes to choose its kernel). So
//! `nnz(L) + nnz(U) <= sum_j (h_j + r_j)`, known before any value is factorized.
//!
//! The left-looking kernel holds its factor in four vectors (values and row
//! indices of `L` and `U`) that grow by doubling, each to a length of at most that
//! sum plus one, so at most twice that capacity, and three times while one of them
//! moves; the rest is `O(n)` (permutations, column pointers, a dense column of
//! workspace). The supernodal kernel is not used: its dense fronts and their
//! contribution blocks have no bound from what faer exposes.

use crate::error::{CoreError, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu};
use faer::sparse::linalg::qr::{
    col_etree, col_etree_scratch, column_counts_aat_scratch, column_counts_ata, postorder,
    postorder_scratch,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// Words the symbolic analysis of a pattern of `nnz` entries and `n` columns holds
/// at its peak, per entry and per column, with room: COLAMD's workspace
/// (`2.2 nnz + n` words, its column and row records of six and four words, a
/// column pointer), the transposed pattern, and the elimination tree, its
/// postorder, the column counts and their workspace (3.2 words an entry and 27 a
/// column, added as if all were held at once).
const SYMBOLIC_WORDS_PER_ENTRY: u64 = 4;
/// See [`SYMBOLIC_WORDS_PER_ENTRY`].
const SYMBOLIC_WORDS_PER_COLUMN: u64 = 40;

/// The symbolic LU of a square pattern, with the bound of its factor's entries.
#[derive(Debug)]
pub struct SymbolicLu {
    inner: faer::sparse::linalg::lu::SymbolicLu<usize>,
    /// `sum_j (h_j + r_j)`: at least `nnz(L) + nnz(U)` (module doc).
    entries: u64,
}

impl SymbolicLu {
    /// Upper bound of the heap the symbolic analysis of a pattern of `nnz` entries
    /// and `n` columns holds, the pattern apart.
    pub fn analysis_bytes(n: u64, nnz: u64) -> u64 {
        let words = nnz
            .saturating_mul(SYMBOLIC_WORDS_PER_ENTRY)
            .saturating_add(n.saturating_mul(SYMBOLIC_WORDS_PER_COLUMN));
        words.saturating_mul(8)
    }

    /// Bytes held once built: the value itself and faer's column order both ways
    /// (its simplicial analysis, forced here, keeps no structure of the factor).
    pub fn bytes(&self) -> u64 {
        let words = 2 * self.inner.ncols() * std::mem::size_of::<usize>();
        (std::mem::size_of::<Self>() + words) as u64
    }

    /// The column order (COLAMD) and the bound of the factor's entries of `pattern`.
    pub fn new(pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Self> {
        let fail = |what: &str, e: &dyn std::fmt::Debug| {
            CoreError::Factorization(format!("symbolic LU: {what}: {e:?}"))
        };
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let inner = factorize_symbolic_lu(pattern, params).map_err(|e| fail("order", &e))?;
        let n = pattern.ncols();
        let col_perm = inner.col_perm();
        let at = pattern
            .transpose()
            .to_col_major()
            .map_err(|e| fail("transpose", &e))?;
        let mut etree = vec![0usize; n];
        let mut post = vec![0usize; n];
        let mut r = vec![0usize; n];
        let mut min_col = vec![0usize; n];
        let scratch = StackReq::any_of(&[
            col_etree_scratch::<usize>(n, n),
            postorder_scratch::<usize>(n),
            column_counts_aat_scratch::<usize>(n, n),
        ]);
        let mut mem = MemBuffer::try_new(scratch).map_err(|e| fail("workspace", &e))?;
        let stack = MemStack::new(&mut mem);
        let tree = col_etree(pattern, Some(col_perm), &mut etree, stack);
        postorder(&mut post, tree, stack);
        column_counts_ata(
            &mut r,
            &mut min_col,
            at.as_ref(),
            Some(col_perm),
            tree,
            &post,
            stack,
        );
        // The row-merge counts of H: each row enters at its first column, and what
        // a column does not pivot moves on to its parent (a root's is -1).
        let parents = tree.into_inner();
        let mut h = vec![0u64; n];
        for &c in &min_col {
            if (c as isize) >= 0 {
                h[c] += 1;
            }
        }
        for j in 0..n {
            if let Ok(parent) = usize::try_from(parents[j]) {
                h[parent] += h[j].saturating_sub(1);
            }
        }
        let entries = h.iter().zip(&r).fold(0u64, |a, (h, r)| {
            a.saturating_add(*h).saturating_add(*r as u64)
        });
        Ok(Self { inner, entries })
    }

    /// At least the entries of `L` and `U` together, for any pivoting.
    pub fn entries(&self) -> u64 {
        self.entries
    }

    /// Upper bound of the heap of the numeric factorization and its solves (module
    /// doc): the four factor vectors, at most twice their longest length each and
    /// one of them three times while it moves, and `O(n)` words besides.
    pub fn factor_bytes(&self) -> u64 {
        let n = self.inner.ncols() as u64;
        let longest = self.entries.saturating_add(1);
        sum(&[
            longest.saturating_mul(9 * 8),
            // Row permutation both ways, two column pointers, the kernel's dense
            // column and its three index vectors, a solve's right-hand side copy.
            n.saturating_add(8).saturating_mul(12 * 8),
        ])
    }
}

fn sum(parts: &[u64]) -> u64 {
    parts.iter().fold(0u64, |a, &b| a.saturating_add(b))
}

/// A numeric LU on a symbolic one.
#[derive(Debug)]
pub struct Lu {
    numeric: NumericLu<usize, f64>,
}

impl Lu {
    /// Factorizes `matrix` (of `symbolic`'s pattern) with partial pivoting.
    pub fn new(symbolic: &SymbolicLu, matrix: SparseColMatRef<'_, usize, f64>) -> Result<Self> {
        let mut numeric = NumericLu::new();
        let par = Par::Seq;
        let req = symbolic
            .inner
            .factorize_numeric_lu_scratch::<f64>(par, Default::default());
        let mut mem = MemBuffer::try_new(req)
            .map_err(|_| CoreError::Factorization("out of memory for the LU's workspace".into()))?;
        symbolic
            .inner
            .factorize_numeric_lu(
                &mut numeric,
                matrix,
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| CoreError::Factorization(format!("sparse LU: {e:?}")))?;
        Ok(Self { numeric })
    }

    /// Solves `A x = b` in place for every column of `rhs`.
    pub fn solve_in_place(&self, symbolic: &SymbolicLu, rhs: MatMut<'_, f64>) {
        let par = Par::Seq;
        let mut mem = MemBuffer::new(
            symbolic
                .inner
                .solve_in_place_scratch::<f64>(rhs.ncols(), par),
        );
        // `numeric` was factorized on `symbolic` (`Lu::new`).
        let lu = LuRef::new_unchecked(&symbolic.inner, &self.numeric);
        lu.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
    }
}
