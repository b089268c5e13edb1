//! Fields around the circumference as Fourier harmonics.
//!
//! A real field `f_j` on the `n_xi` stations (each a vector of `n_dof` values) is kept
//! as its harmonics `F_n = 1/n_xi sum_j f_j e^{-i n xi_j}` for `n = 0 ..= n_xi/2`;
//! `f_j = sum_n w_n Re(F_n e^{i n xi_j})` with `w_0 = 1`, `w_n = 2` inside and `w = 1`
//! at the Nyquist harmonic of an even grid. Harmonics that are exactly zero are
//! not stored, so an axisymmetric field costs one vector.
//!
//! The transforms are rustfft's, planned once per number of stations ([`FftPlans`],
//! kept with the mesh) and run on batches of components at a time, by its SIMD
//! kernels where the CPU has them (AVX or SSE4.1 on x86_64, NEON on aarch64,
//! detected at run time). A transform rounds: a field whose harmonic 1 is zero, such
//! as a balanced point load on a free shell, may come back with a few units of
//! round-off there. The solve takes such round-off along a free rigid motion for
//! what it is and removes it ([`System::balance`](crate::solve::System::balance));
//! a larger component is a net force and refused.

use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The forward and inverse FFT of one number of stations, planned once: a plan is
/// immutable and thread-safe, and planning costs more than a transform of a few
/// hundred points. [`Mesh`](crate::shell::Mesh) keeps the plans of its grid.
#[derive(Clone)]
pub struct FftPlans {
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
}

impl FftPlans {
    pub fn new(n_xi: usize) -> Self {
        let mut planner = FftPlanner::new();
        Self {
            forward: planner.plan_fft_forward(n_xi),
            inverse: planner.plan_fft_inverse(n_xi),
        }
    }

    /// The number of stations the plans transform.
    pub fn n_xi(&self) -> usize {
        self.forward.len()
    }
}

impl std::fmt::Debug for FftPlans {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FftPlans")
            .field("n_xi", &self.n_xi())
            .finish()
    }
}

/// Components transformed in one call: enough for the kernels to stream through,
/// few enough that the buffer stays small on the finest grids.
const BATCH: usize = 64;

#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub n_xi: usize,
    pub n_dof: usize,
    /// Non-zero harmonics by index.
    pub harmonics: BTreeMap<usize, Vec<Complex64>>,
}

impl Spectrum {
    pub fn zero(n_xi: usize, n_dof: usize) -> Self {
        Self {
            n_xi,
            n_dof,
            harmonics: BTreeMap::new(),
        }
    }

    /// Weight of harmonic `n` in the real synthesis.
    pub fn weight(&self, n: usize) -> f64 {
        if n == 0 || 2 * n == self.n_xi {
            1.0
        } else {
            2.0
        }
    }

    pub fn n_harmonics(&self) -> usize {
        self.n_xi / 2 + 1
    }

    /// Adds a field that is the same at every station (harmonic 0).
    pub fn add_axisymmetric(&mut self, f: &[f64]) {
        let h = self
            .harmonics
            .entry(0)
            .or_insert_with(|| vec![Complex64::default(); f.len()]);
        for (a, b) in h.iter_mut().zip(f) {
            *a += b;
        }
    }

    /// Analyses a station-major grid field `grid[j * n_dof + p]` and adds it.
    pub fn add_grid(&mut self, grid: &[f64]) {
        self.add_grid_with(grid, &FftPlans::new(self.n_xi));
    }

    /// [`Spectrum::add_grid`] with plans made beforehand.
    pub fn add_grid_with(&mut self, grid: &[f64], plans: &FftPlans) {
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        debug_assert_eq!(plans.n_xi(), n_xi);
        let scale = 1.0 / n_xi as f64;
        let nonzero: Vec<usize> = (0..n_dof)
            .filter(|&p| (0..n_xi).any(|j| grid[j * n_dof + p] != 0.0))
            .collect();
        let mut scratch = vec![Complex64::default(); plans.forward.get_inplace_scratch_len()];
        let mut buf = Vec::with_capacity(BATCH.min(nonzero.len()) * n_xi);
        for batch in nonzero.chunks(BATCH) {
            buf.clear();
            for &p in batch {
                buf.extend((0..n_xi).map(|j| Complex64::new(grid[j * n_dof + p], 0.0)));
            }
            plans.forward.process_with_scratch(&mut buf, &mut scratch);
            for (row, &p) in buf.chunks_exact(n_xi).zip(batch) {
                for n in 0..self.n_harmonics() {
                    let v = row[n] * scale;
                    if v != Complex64::default() {
                        self.harmonics
                            .entry(n)
                            .or_insert_with(|| vec![Complex64::default(); n_dof])[p] += v;
                    }
                }
            }
        }
    }

    /// Adds harmonics `0 ..= highest` of a sparse grid field given as (station,
    /// unknown, value): the same as [`Spectrum::add_grid`] of a grid holding just
    /// these values (all of it when `highest` reaches the last harmonic), at a cost
    /// proportional to their number rather than to the grid's size.
    pub fn add_station_values(&mut self, values: &[(usize, usize, f64)], highest: usize) {
        if values.is_empty() {
            return;
        }
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        // e^{-i 2 pi k / n_xi}: the twiddle of harmonic n at station j is k = n j mod n_xi.
        let twiddle: Vec<Complex64> = (0..n_xi)
            .map(|k| Complex64::from_polar(1.0, -std::f64::consts::TAU * k as f64 / n_xi as f64))
            .collect();
        let scale = 1.0 / n_xi as f64;
        let mut dense = vec![
            vec![Complex64::default(); n_dof];
            self.n_harmonics().min(highest.saturating_add(1))
        ];
        for &(j, p, v) in values {
            let (mut k, v) = (0, v * scale);
            for h in dense.iter_mut() {
                h[p] += twiddle[k] * v;
                k += j % n_xi;
                if k >= n_xi {
                    k -= n_xi;
                }
            }
        }
        for (n, h) in dense.into_iter().enumerate() {
            if h.iter().all(|x| *x == Complex64::default()) {
                continue;
            }
            match self.harmonics.get_mut(&n) {
                Some(old) => old.iter_mut().zip(&h).for_each(|(a, b)| *a += b),
                None => {
                    self.harmonics.insert(n, h);
                }
            }
        }
    }

    /// Adds `w` times `other`, a field on the same grid.
    pub fn add_scaled(&mut self, other: &Spectrum, w: f64) {
        debug_assert_eq!((self.n_xi, self.n_dof), (other.n_xi, other.n_dof));
        for (&n, h) in &other.harmonics {
            let mine = self
                .harmonics
                .entry(n)
                .or_insert_with(|| vec![Complex64::default(); h.len()]);
            for (a, b) in mine.iter_mut().zip(h) {
                *a += b * w;
            }
        }
    }

    /// Synthesises the real field on every station, station-major.
    pub fn to_grid(&self) -> Vec<f64> {
        if self.harmonics.keys().all(|&n| n == 0) {
            return self.axisymmetric_grid();
        }
        self.to_grid_with(&FftPlans::new(self.n_xi))
    }

    /// [`Spectrum::to_grid`] with plans made beforehand.
    pub fn to_grid_with(&self, plans: &FftPlans) -> Vec<f64> {
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        debug_assert_eq!(plans.n_xi(), n_xi);
        if self.harmonics.keys().all(|&n| n == 0) {
            return self.axisymmetric_grid();
        }
        let mut out = vec![0.0; n_xi * n_dof];
        let mut scratch = vec![Complex64::default(); plans.inverse.get_inplace_scratch_len()];
        let mut buf = vec![Complex64::default(); BATCH.min(n_dof) * n_xi];
        for first in (0..n_dof).step_by(BATCH) {
            let batch = first..(first + BATCH).min(n_dof);
            let buf = &mut buf[..batch.len() * n_xi];
            buf.iter_mut().for_each(|b| *b = Complex64::default());
            for (row, p) in buf.chunks_exact_mut(n_xi).zip(batch.clone()) {
                for (&n, h) in &self.harmonics {
                    row[n] += h[p];
                    if n != 0 && 2 * n != n_xi {
                        row[n_xi - n] += h[p].conj();
                    } else if 2 * n == n_xi {
                        // The Nyquist harmonic of a real field is real.
                        row[n] = Complex64::new(row[n].re, 0.0);
                    }
                }
            }
            plans.inverse.process_with_scratch(buf, &mut scratch);
            for (row, p) in buf.chunks_exact(n_xi).zip(batch) {
                for j in 0..n_xi {
                    out[j * n_dof + p] = row[j].re;
                }
            }
        }
        out
    }

    /// The grid of a field with harmonic 0 alone (or none): the same at every station.
    fn axisymmetric_grid(&self) -> Vec<f64> {
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        let mut out = vec![0.0; n_xi * n_dof];
        if let Some(h0) = self.harmonics.get(&0) {
            for j in 0..n_xi {
                for p in 0..n_dof {
                    out[j * n_dof + p] = h0[p].re;
                }
            }
        }
        out
    }

    /// Values of the components `ps` at angle `xi`, the phases `e^{i n xi}` computed
    /// once for all of them (see [`Spectrum::value_at`]).
    pub fn values_at(&self, ps: std::ops::Range<usize>, xi: f64) -> Vec<f64> {
        let phases: Vec<Complex64> = self
            .harmonics
            .keys()
            .map(|&n| self.weight(n) * Complex64::from_polar(1.0, n as f64 * xi))
            .collect();
        ps.map(|p| {
            self.harmonics
                .values()
                .zip(&phases)
                .map(|(h, e)| (h[p] * e).re)
                .sum()
        })
        .collect()
    }

    /// Value of component `p` at angle `xi` (any angle, trigonometric interpolation).
    pub fn value_at(&self, p: usize, xi: f64) -> f64 {
        self.harmonics
            .iter()
            .map(|(&n, h)| self.weight(n) * (h[p] * Complex64::from_polar(1.0, n as f64 * xi)).re)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sparse station values analyse to the same harmonics as the full grid holding
    /// them (to round-off: a direct sum against the FFT).
    #[test]
    fn station_values_match_the_grid_analysis() {
        for n_xi in [7usize, 12, 180] {
            let n_dof = 4;
            let values = [
                (0, 1, 2.5),
                (3, 1, -1.0),
                (5, 0, 0.75),
                (n_xi - 1, 3, 4.0),
                (3, 1, 0.5),
            ];
            let mut grid = vec![0.0; n_xi * n_dof];
            for &(j, p, v) in &values {
                grid[j * n_dof + p] += v;
            }
            let (mut a, mut b) = (Spectrum::zero(n_xi, n_dof), Spectrum::zero(n_xi, n_dof));
            a.add_grid(&grid);
            b.add_station_values(&values, usize::MAX);
            assert_eq!(
                a.harmonics.keys().collect::<Vec<_>>(),
                b.harmonics.keys().collect::<Vec<_>>()
            );
            for (n, ha) in &a.harmonics {
                for (x, y) in ha.iter().zip(&b.harmonics[n]) {
                    assert!((x - y).norm() < 1e-14, "harmonic {n}: {x} vs {y}");
                }
            }
            let mut low = Spectrum::zero(n_xi, n_dof);
            low.add_station_values(&values, 1);
            assert_eq!(low.harmonics.keys().collect::<Vec<_>>(), [&0, &1]);
            assert_eq!(low.harmonics[&1], b.harmonics[&1]);
        }
    }

    /// Analysis then synthesis returns the grid field, odd and even grids alike, and
    /// with components enough for several batches (150 on 180 stations), the plans
    /// made once for both ways.
    #[test]
    fn round_trip_reproduces_the_grid() {
        for (n_xi, n_dof) in [(7usize, 3usize), (12, 3), (180, 150)] {
            let grid: Vec<f64> = (0..n_xi * n_dof)
                .map(|k| ((k * 37 % 11) as f64) - 4.5)
                .collect();
            let mut s = Spectrum::zero(n_xi, n_dof);
            s.add_grid(&grid);
            let back = s.to_grid();
            for (a, b) in grid.iter().zip(&back) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
            let plans = FftPlans::new(n_xi);
            let mut planned = Spectrum::zero(n_xi, n_dof);
            planned.add_grid_with(&grid, &plans);
            assert_eq!(planned, s);
            assert_eq!(planned.to_grid_with(&plans), back);
            // The last component (in the last batch) at a station, by a direct sum.
            let (j, p) = (n_xi - 2, n_dof - 1);
            let xi = std::f64::consts::TAU * j as f64 / n_xi as f64;
            assert!((s.value_at(p, xi) - grid[j * n_dof + p]).abs() < 1e-12);
            // value_at agrees with the synthesis at the stations.
            let xi = 2.0 * std::f64::consts::PI * 3.0 / n_xi as f64;
            assert!((s.value_at(1, xi) - grid[3 * n_dof + 1]).abs() < 1e-12);
            let all = s.values_at(0..n_dof, 0.7);
            for (p, v) in all.iter().enumerate() {
                assert!((v - s.value_at(p, 0.7)).abs() < 1e-12);
            }
        }
    }
}
