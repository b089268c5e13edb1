//! Fields around the circumference as Fourier harmonics.
//!
//! A real field `f_j` on the `n_xi` stations (each a vector of `n_dof` values) is kept
//! as its harmonics `F_n = 1/n_xi sum_j f_j e^{-i n xi_j}` for `n = 0 ..= n_xi/2`;
//! `f_j = sum_n w_n Re(F_n e^{i n xi_j})` with `w_0 = 1`, `w_n = 2` inside and `w = 1`
//! at the Nyquist harmonic of an even grid. Harmonics that are exactly zero are
//! not stored, so an axisymmetric field costs one vector.

use num_complex::Complex64;
use rustfft::FftPlanner;
use std::collections::BTreeMap;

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
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        let fft = FftPlanner::<f64>::new().plan_fft_forward(n_xi);
        let mut buf = vec![Complex64::default(); n_xi];
        let scale = 1.0 / n_xi as f64;
        for p in 0..n_dof {
            if (0..n_xi).all(|j| grid[j * n_dof + p] == 0.0) {
                continue;
            }
            for j in 0..n_xi {
                buf[j] = Complex64::new(grid[j * n_dof + p], 0.0);
            }
            fft.process(&mut buf);
            for n in 0..self.n_harmonics() {
                let v = buf[n] * scale;
                if v != Complex64::default() {
                    self.harmonics
                        .entry(n)
                        .or_insert_with(|| vec![Complex64::default(); n_dof])[p] += v;
                }
            }
        }
    }

    /// Synthesises the real field on every station, station-major.
    pub fn to_grid(&self) -> Vec<f64> {
        let (n_xi, n_dof) = (self.n_xi, self.n_dof);
        let mut out = vec![0.0; n_xi * n_dof];
        if self.harmonics.keys().all(|&n| n == 0) {
            if let Some(h0) = self.harmonics.get(&0) {
                for j in 0..n_xi {
                    for p in 0..n_dof {
                        out[j * n_dof + p] = h0[p].re;
                    }
                }
            }
            return out;
        }
        let ifft = FftPlanner::<f64>::new().plan_fft_inverse(n_xi);
        let mut buf = vec![Complex64::default(); n_xi];
        for p in 0..n_dof {
            buf.iter_mut().for_each(|b| *b = Complex64::default());
            for (&n, h) in &self.harmonics {
                buf[n] += h[p];
                if n != 0 && 2 * n != n_xi {
                    buf[n_xi - n] += h[p].conj();
                } else if 2 * n == n_xi {
                    // The Nyquist harmonic of a real field is real.
                    buf[n] = Complex64::new(buf[n].re, 0.0);
                }
            }
            ifft.process(&mut buf);
            for j in 0..n_xi {
                out[j * n_dof + p] = buf[j].re;
            }
        }
        out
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

    /// Analysis then synthesis returns the grid field, odd and even grids alike.
    #[test]
    fn round_trip_reproduces_the_grid() {
        for n_xi in [7usize, 12] {
            let n_dof = 3;
            let grid: Vec<f64> = (0..n_xi * n_dof)
                .map(|k| ((k * 37 % 11) as f64) - 4.5)
                .collect();
            let mut s = Spectrum::zero(n_xi, n_dof);
            s.add_grid(&grid);
            let back = s.to_grid();
            for (a, b) in grid.iter().zip(&back) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
            // value_at agrees with the synthesis at the stations.
            let xi = 2.0 * std::f64::consts::PI * 3.0 / n_xi as f64;
            assert!((s.value_at(1, xi) - grid[3 * n_dof + 1]).abs() < 1e-12);
        }
    }
}
