//! Banded matrices and a banded LU with partial pivoting (the LAPACK `gbtrf` scheme).
//!
//! Storage of an `n x n` matrix with half-bandwidth `kb`: row `i` keeps columns
//! `i - kb ..= i + kb` contiguously.
//!
//! ```text
//!   row i:  [ A(i, i-kb) ... A(i, i) ... A(i, i+kb) ]      (2 kb + 1 entries)
//! ```
//!
//! The LU keeps LAPACK's column layout instead, with `kb` extra super-diagonals for
//! the fill that row interchanges bring: `AB[kv + i - j, j] = A(i, j)`, `kv = 2 kb`.

use num_complex::Complex64;
use std::ops::{AddAssign, Mul};

/// A square band matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Band<T> {
    pub n: usize,
    pub kb: usize,
    data: Vec<T>,
}

impl<T: Copy + Default + AddAssign + Mul<Output = T>> Band<T> {
    pub fn zeros(n: usize, kb: usize) -> Self {
        Self {
            n,
            kb,
            data: vec![T::default(); n * (2 * kb + 1)],
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(
            i.abs_diff(j) <= self.kb,
            "({i}, {j}) outside band {}",
            self.kb
        );
        i * (2 * self.kb + 1) + (j + self.kb - i)
    }

    #[inline]
    pub fn get(&self, i: usize, j: usize) -> T {
        if i.abs_diff(j) > self.kb {
            T::default()
        } else {
            self.data[self.idx(i, j)]
        }
    }

    #[inline]
    pub fn add(&mut self, i: usize, j: usize, x: T) {
        let k = self.idx(i, j);
        self.data[k] += x;
    }

    /// Where entry `(i, j)` sits in [`Band::storage_mut`].
    pub fn position(&self, i: usize, j: usize) -> usize {
        assert!(
            i < self.n && j < self.n && i.abs_diff(j) <= self.kb,
            "({i}, {j}) outside the band"
        );
        self.idx(i, j)
    }

    /// How far `(i + 1, j + 1)` sits past `(i, j)` in [`Band::storage_mut`] (and
    /// `(i + 1, j)` one less).
    pub fn row_stride(&self) -> usize {
        2 * self.kb + 1
    }

    /// The stored entries, row by row (module doc): for adding at positions found
    /// once by [`Band::position`].
    pub fn storage_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// `self += other`, entry by entry (the same order and bandwidth).
    pub fn add_band(&mut self, other: &Self) {
        assert!(self.n == other.n && self.kb == other.kb, "bands differ");
        for (a, b) in self.data.iter_mut().zip(&other.data) {
            *a += *b;
        }
    }

    /// Columns `lo..=hi` stored for row `i`.
    #[inline]
    pub fn row_range(&self, i: usize) -> (usize, usize) {
        (i.saturating_sub(self.kb), (i + self.kb).min(self.n - 1))
    }

    /// Row `i`'s stored entries, columns `lo..=hi` of [`Band::row_range`], with `lo`.
    #[inline]
    pub fn row(&self, i: usize) -> (usize, &[T]) {
        let (lo, hi) = self.row_range(i);
        let start = self.idx(i, lo);
        (lo, &self.data[start..=start + (hi - lo)])
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[T]) -> Vec<T> {
        (0..self.n)
            .map(|i| {
                let (lo, row) = self.row(i);
                let hi = lo + row.len() - 1;
                let mut acc = T::default();
                for (a, b) in row.iter().zip(&x[lo..=hi]) {
                    acc += *a * *b;
                }
                acc
            })
            .collect()
    }
}

impl Band<f64> {
    /// `self += s * other` into a complex band (`other` real, `s` complex).
    pub fn add_scaled_into(&self, s: Complex64, out: &mut Band<Complex64>) {
        debug_assert_eq!((self.n, self.kb), (out.n, out.kb));
        for (o, &x) in out.data.iter_mut().zip(&self.data) {
            *o += s * x;
        }
    }

    /// Largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, x| m.max(x.abs()))
    }
}

impl Band<Complex64> {
    /// Replaces row and column `k` with the identity row (a fixed degree of freedom).
    pub fn pin(&mut self, k: usize) {
        let (lo, hi) = self.row_range(k);
        for j in lo..=hi {
            let a = self.idx(k, j);
            self.data[a] = Complex64::default();
            let b = self.idx(j, k);
            self.data[b] = Complex64::default();
        }
        let d = self.idx(k, k);
        self.data[d] = Complex64::new(1.0, 0.0);
    }

    /// Frobenius-like scale: largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, x| m.max(x.norm()))
    }
}

/// A banded LU factorization with row pivoting, reusable for many right-hand sides.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    kv: usize,
    ldab: usize,
    ab: Vec<Complex64>,
    pivots: Vec<usize>,
}

/// A pivot too small to trust: where it sits and how small it is relative to the matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallPivot {
    pub index: usize,
    pub relative: f64,
}

/// Relative pivot below which a band matrix counts as singular.
pub const SINGULAR_PIVOT: f64 = 1e-13;

impl BandLu {
    /// Factorizes `a`. Fails on a pivot below [`SINGULAR_PIVOT`] times the largest entry.
    pub fn factor(a: &Band<Complex64>) -> Result<Self, SmallPivot> {
        let (n, kl) = (a.n, a.kb);
        let ku = a.kb;
        let kv = kl + ku;
        let ldab = 2 * kl + ku + 1;
        let mut ab = vec![Complex64::default(); ldab * n];
        for i in 0..n {
            let (lo, hi) = a.row_range(i);
            for j in lo..=hi {
                ab[(kv + i - j) + j * ldab] = a.get(i, j);
            }
        }
        let scale = a.max_abs().max(f64::MIN_POSITIVE);
        let mut pivots = vec![0; n];
        let mut ju = 0usize;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            // Pivot: largest |A(i, j)| for i in j..=j+km.
            let mut p = 0;
            let mut best = -1.0;
            for r in 0..=km {
                let v = ab[(kv + r) + j * ldab].norm();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best <= SINGULAR_PIVOT * scale {
                return Err(SmallPivot {
                    index: j,
                    relative: best / scale,
                });
            }
            pivots[j] = j + p;
            ju = ju.max((j + ku + p).min(n - 1));
            if p != 0 {
                // Swap rows j and j+p over columns j..=ju.
                for c in j..=ju {
                    let a1 = (kv + j - c) + c * ldab;
                    let a2 = (kv + j + p - c) + c * ldab;
                    ab.swap(a1, a2);
                }
            }
            let inv = ab[kv + j * ldab].inv();
            for r in 1..=km {
                ab[(kv + r) + j * ldab] *= inv;
            }
            for c in j + 1..=ju {
                let u = ab[(kv + j - c) + c * ldab];
                if u == Complex64::default() {
                    continue;
                }
                for r in 1..=km {
                    let l = ab[(kv + r) + j * ldab];
                    ab[(kv + j + r - c) + c * ldab] -= l * u;
                }
            }
        }
        Ok(Self {
            n,
            kl,
            kv,
            ldab,
            ab,
            pivots,
        })
    }

    /// Solves `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [Complex64]) {
        let (n, kl, kv, ldab) = (self.n, self.kl, self.kv, self.ldab);
        for j in 0..n {
            let p = self.pivots[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if bj != Complex64::default() {
                for r in 1..=kl.min(n - 1 - j) {
                    b[j + r] -= self.ab[(kv + r) + j * ldab] * bj;
                }
            }
        }
        for j in (0..n).rev() {
            b[j] /= self.ab[kv + j * ldab];
            let bj = b[j];
            if bj != Complex64::default() {
                for i in j.saturating_sub(kv)..j {
                    b[i] -= self.ab[(kv + i - j) + j * ldab] * bj;
                }
            }
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.ab.len() * std::mem::size_of::<Complex64>()
            + self.pivots.len() * std::mem::size_of::<usize>()
    }
}

/// A banded Cholesky factorization `A = L L^H` of a Hermitian positive definite
/// band matrix: a quarter of the LU's work at this bandwidth, and no pivoting.
/// Only the lower band of `A` is read.
#[derive(Debug, Clone)]
pub struct BandCholesky {
    n: usize,
    kb: usize,
    /// Row `i` holds `L(i, i-kb ..= i)`; the diagonal is real and positive.
    l: Vec<Complex64>,
}

impl BandCholesky {
    /// Factorizes `a` with the unknowns marked in `pinned` replaced by identity rows
    /// and columns (fixed degrees of freedom), without copying `a`. Fails where a pivot
    /// is not positive beyond round-off, which means the matrix is not positive
    /// definite (singular or indefinite).
    pub fn factor(a: &Band<Complex64>, pinned: &[bool]) -> Result<Self, SmallPivot> {
        let (n, kb) = (a.n, a.kb);
        let w = kb + 1;
        let aw = 2 * kb + 1;
        let scale = a.max_abs().max(f64::MIN_POSITIVE);
        let mut l = vec![Complex64::default(); n * w];
        // L(i, j) lives at l[i * w + (j + kb - i)]; A(i, j) at a.data[i * aw + (j + kb - i)].
        for i in 0..n {
            let lo = i.saturating_sub(kb);
            let (done, row) = l.split_at_mut(i * w);
            let row = &mut row[..w];
            if pinned[i] {
                row[kb] = Complex64::new(1.0, 0.0);
                continue;
            }
            for j in lo..=i {
                let mut acc = if pinned[j] {
                    Complex64::default()
                } else {
                    a.data[i * aw + (j + kb - i)]
                };
                let klo = lo.max(j.saturating_sub(kb));
                if j < i {
                    let lj = &done[j * w..(j + 1) * w];
                    let (mut re, mut im) = (acc.re, acc.im);
                    for k in klo..j {
                        let x = row[k + kb - i];
                        let y = lj[k + kb - j];
                        // x * conj(y)
                        re -= x.re * y.re + x.im * y.im;
                        im -= x.im * y.re - x.re * y.im;
                    }
                    acc = Complex64::new(re, im);
                    row[j + kb - i] = acc / lj[kb].re;
                } else {
                    let mut d = acc.re;
                    for k in klo..i {
                        d -= row[k + kb - i].norm_sqr();
                    }
                    if d <= SINGULAR_PIVOT * scale {
                        return Err(SmallPivot {
                            index: i,
                            relative: d / scale,
                        });
                    }
                    row[kb] = Complex64::new(d.sqrt(), 0.0);
                }
            }
        }
        Ok(Self { n, kb, l })
    }

    /// Solves `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [Complex64]) {
        let (n, kb) = (self.n, self.kb);
        let w = kb + 1;
        for (i, row) in self.l.chunks_exact(w).enumerate().take(n) {
            let lo = i.saturating_sub(kb);
            let mut acc = b[i];
            for (x, y) in row[lo + kb - i..kb].iter().zip(&b[lo..i]) {
                acc -= x * y;
            }
            b[i] = acc / row[kb].re;
        }
        for (i, row) in self.l.chunks_exact(w).enumerate().take(n).rev() {
            let lo = i.saturating_sub(kb);
            let bi = b[i] / row[kb].re;
            b[i] = bi;
            for (y, x) in b[lo..i].iter_mut().zip(&row[lo + kb - i..kb]) {
                *y -= x.conj() * bi;
            }
        }
    }

    pub fn bytes(&self) -> usize {
        self.l.len() * std::mem::size_of::<Complex64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    /// The banded LU solves a non-symmetric complex band system that needs row pivoting,
    /// checked against the product A x.
    #[test]
    fn band_lu_solves_with_pivoting() {
        let (n, kb) = (40, 3);
        let mut a = Band::<Complex64>::zeros(n, kb);
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        };
        for i in 0..n {
            let (lo, hi) = a.row_range(i);
            for j in lo..=hi {
                // Small diagonal forces interchanges.
                let scale = if i == j { 0.01 } else { 1.0 };
                a.add(i, j, c(rnd() * scale, rnd() * scale));
            }
        }
        let x: Vec<Complex64> = (0..n).map(|i| c(i as f64, 1.0 - i as f64 * 0.5)).collect();
        let mut b = a.mul_vec(&x);
        let lu = BandLu::factor(&a).unwrap();
        lu.solve_in_place(&mut b);
        let err = x
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "max error {err}");
    }

    /// The banded Cholesky solves a Hermitian positive definite band system and
    /// refuses an indefinite one.
    #[test]
    fn band_cholesky_solves_hermitian_systems() {
        let (n, kb) = (30, 4);
        let mut a = Band::<Complex64>::zeros(n, kb);
        for i in 0..n {
            let (lo, hi) = a.row_range(i);
            for j in lo..=hi {
                if j < i {
                    let x = c(
                        ((i * 7 + j * 3) % 5) as f64 * 0.1,
                        ((i + 2 * j) % 3) as f64 * 0.1 - 0.1,
                    );
                    a.add(i, j, x);
                    a.add(j, i, x.conj());
                }
            }
            a.add(i, i, c(4.0, 0.0));
        }
        let x: Vec<Complex64> = (0..n).map(|i| c(1.0 + i as f64, -0.5 * i as f64)).collect();
        let mut b = a.mul_vec(&x);
        BandCholesky::factor(&a, &vec![false; n])
            .unwrap()
            .solve_in_place(&mut b);
        let err = x
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-11, "max error {err}");
        let mut indefinite = a.clone();
        indefinite.add(7, 7, c(-10.0, 0.0));
        assert_eq!(
            BandCholesky::factor(&indefinite, &vec![false; n])
                .unwrap_err()
                .index,
            7
        );
        // LU still solves the indefinite (but regular) system.
        let mut b = indefinite.mul_vec(&x);
        BandLu::factor(&indefinite).unwrap().solve_in_place(&mut b);
        assert!(
            x.iter()
                .zip(&b)
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max)
                < 1e-10
        );
    }

    /// A singular band matrix is reported with the pivot that failed.
    #[test]
    fn band_lu_reports_singular() {
        let mut a = Band::<Complex64>::zeros(5, 1);
        for i in 0..5 {
            a.add(i, i, c(1.0, 0.0));
        }
        a.pin(2);
        let mut z = a.clone();
        // Zero out row/column 3 entirely.
        z.pin(3);
        z.add(3, 3, c(-1.0, 0.0));
        let err = BandLu::factor(&z).unwrap_err();
        assert_eq!(err.index, 3);
    }
}
