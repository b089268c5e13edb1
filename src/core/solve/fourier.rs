//! The fast route: one banded LU per circumferential harmonic.

use super::band::{Band, BandLu};
use super::rigid::{self, FreeMode};
use crate::core::error::{CoreError, Result};
use crate::core::progress::{check, Progress};
use crate::core::spectrum::Spectrum;
use num_complex::Complex64;

/// Factorized harmonic systems, fixed and pinned unknowns replaced by identity rows.
#[derive(Debug)]
pub struct FourierFactor {
    lus: Vec<BandLu>,
    /// Pinned unknowns of each harmonic (only 0 and 1 can have any).
    pins: Vec<Vec<usize>>,
}

impl FourierFactor {
    pub fn new(harmonics: &[Band<Complex64>], fixed: &[usize], modes: &[FreeMode], progress: &mut dyn Progress) -> Result<Self> {
        let total = harmonics.len();
        let mut lus = Vec::with_capacity(total);
        let mut pins = Vec::with_capacity(total);
        for (n, k) in harmonics.iter().enumerate() {
            let own: Vec<FreeMode> = modes.iter().filter(|m| m.harmonic == n).cloned().collect();
            let p = rigid::pins(&own);
            let mut a = k.clone();
            for &d in fixed.iter().chain(&p) {
                a.pin(d);
            }
            let lu = BandLu::factor(&a).map_err(|e| CoreError::Singular { harmonic: n, pivot: e.index, size: e.relative })?;
            lus.push(lu);
            pins.push(p);
            check(progress, "factorize harmonics", n + 1, total)?;
        }
        Ok(Self { lus, pins })
    }

    /// Displacement harmonics for load harmonics `f`.
    pub fn solve(&self, f: &Spectrum, fixed: &[usize]) -> Spectrum {
        let mut q = Spectrum::zero(f.n_xi, f.n_dof);
        for (&n, fh) in &f.harmonics {
            let mut x = fh.clone();
            for &d in fixed.iter().chain(&self.pins[n]) {
                x[d] = Complex64::default();
            }
            self.lus[n].solve_in_place(&mut x);
            q.harmonics.insert(n, x);
        }
        q
    }

    pub fn bytes(&self) -> usize {
        self.lus.iter().map(BandLu::bytes).sum()
    }
}
