//! The paper's route: the whole (phi, xi) grid as one sparse system (faer sparse
//! Cholesky for the symmetric elastic stiffness, sparse LU for the prestressed one).
//!
//! Unknown `(j, p)` (station `j`, per-station index `p`) is numbered `j * n_dof + p`.
//! The matrix is `K[(j,p), (j+d,q)] = B_d[p,q]` with the circulant blocks `B_d`
//! (`d = -2..=2`, periodic) of the operator assembled in space from the same strain
//! locations and corners whose harmonic symbols the Fourier route factorizes.

use super::rigid::{self, FreeMode};
use crate::error::{CoreError, Result};
use crate::progress::{check, Progress};
use crate::shell::{Mesh, Operator};
use crate::solve::band::Band;
use crate::spectrum::Spectrum;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu};
use faer::sparse::{SparseColMat, Triplet};
use num_complex::Complex64;
use std::collections::BTreeMap;

pub struct DirectFactor {
    factor: SparseFactor,
    /// Map from global unknown to its row in the reduced system.
    index: Vec<Option<usize>>,
    n_free: usize,
    nnz: usize,
}

/// Sparse Cholesky for the symmetric elastic stiffness (half the work of LU and a
/// fill-reducing ordering on the symmetric pattern); LU with pivoting for the
/// unsymmetric prestressed one.
enum SparseFactor {
    Cholesky(Box<Llt<usize, f64>>),
    Lu(Box<Lu<usize, f64>>),
}

impl std::fmt::Debug for DirectFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DirectFactor")
            .field("n_free", &self.n_free)
            .field("nnz", &self.nnz)
            .finish()
    }
}

/// Real grid vectors of the free rigid motions (harmonic 1 gives two per mode).
fn grid_modes(mesh: &Mesh, modes: &[FreeMode]) -> Vec<FreeMode> {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let mut out = Vec::new();
    for m in modes {
        let phases: Vec<Complex64> = if m.harmonic == 0 {
            let k = (0..nd)
                .max_by(|&a, &b| m.vector[a].norm().total_cmp(&m.vector[b].norm()))
                .unwrap_or(0);
            vec![m.vector[k].conj() / m.vector[k].norm()]
        } else {
            vec![Complex64::new(1.0, 0.0), Complex64::new(0.0, -1.0)]
        };
        for ph in phases {
            let mut v = vec![Complex64::default(); n_xi * nd];
            for j in 0..n_xi {
                let e = ph * mesh.circ.phase((m.harmonic * j) as i64);
                for p in 0..nd {
                    v[j * nd + p] = Complex64::new((m.vector[p] * e).re, 0.0);
                }
            }
            out.push(FreeMode {
                vector: v,
                ..m.clone()
            });
        }
    }
    out
}

impl DirectFactor {
    pub fn new(
        mesh: &Mesh,
        op: &Operator,
        fixed: &[usize],
        modes: &[FreeMode],
        progress: &mut dyn Progress,
    ) -> Result<Self> {
        let hermitian = op.hermitian;
        let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
        let n = n_xi * nd;
        let mut pinned = vec![false; n];
        for j in 0..n_xi {
            for &d in fixed {
                pinned[j * nd + d] = true;
            }
        }
        for p in rigid::pins(&grid_modes(mesh, modes)) {
            pinned[p] = true;
        }
        let mut index = vec![None; n];
        let mut n_free = 0;
        for (g, slot) in index.iter_mut().enumerate() {
            if !pinned[g] {
                *slot = Some(n_free);
                n_free += 1;
            }
        }
        // Circulant blocks by circumferential shift (offsets alias on small grids).
        let mut blocks: BTreeMap<usize, Band<f64>> = BTreeMap::new();
        for (k, src) in op.circulant_blocks(mesh).into_iter().enumerate() {
            let shift = (k as i64 - 2).rem_euclid(n_xi as i64) as usize;
            match blocks.entry(shift) {
                std::collections::btree_map::Entry::Vacant(e) => {
                    e.insert(src);
                }
                std::collections::btree_map::Entry::Occupied(mut e) => {
                    let block = e.get_mut();
                    for p in 0..nd {
                        let (lo, hi) = src.row_range(p);
                        for q in lo..=hi {
                            let v = src.get(p, q);
                            if v != 0.0 {
                                block.add(p, q, v);
                            }
                        }
                    }
                }
            }
        }
        check(progress, "assemble sparse system", 1, 3)?;
        let mut triplets = Vec::with_capacity(n_free * 17 * blocks.len());
        for j in 0..n_xi {
            for p in 0..nd {
                let Some(row) = index[j * nd + p] else {
                    continue;
                };
                for (&shift, block) in &blocks {
                    let jj = (j + shift) % n_xi;
                    let (lo, hi) = block.row_range(p);
                    for q in lo..=hi {
                        let v = block.get(p, q);
                        if v == 0.0 {
                            continue;
                        }
                        if let Some(col) = index[jj * nd + q] {
                            triplets.push(Triplet::new(row, col, v));
                        }
                    }
                }
            }
        }
        let nnz = triplets.len();
        let mat = SparseColMat::<usize, f64>::try_new_from_triplets(n_free, n_free, &triplets)
            .map_err(|e| CoreError::Factorization(format!("{e:?}")))?;
        drop(triplets);
        check(progress, "sparse factorization", 2, 3)?;
        let factor = if hermitian {
            // The elastic stiffness is symmetric; Cholesky reads its lower half.
            mat.sp_cholesky(faer::Side::Lower)
                .map(|c| SparseFactor::Cholesky(Box::new(c)))
                .map_err(|e| CoreError::Factorization(format!("sparse Cholesky: {e:?}")))?
        } else {
            mat.sp_lu()
                .map(|l| SparseFactor::Lu(Box::new(l)))
                .map_err(|e| CoreError::Factorization(format!("sparse LU: {e:?}")))?
        };
        check(progress, "sparse factorization", 3, 3)?;
        Ok(Self {
            factor,
            index,
            n_free,
            nnz,
        })
    }

    pub fn solve(&self, f: &Spectrum, mesh: &Mesh) -> Spectrum {
        let grid = f.to_grid_with(&mesh.fft);
        let mut rhs = faer::Mat::<f64>::zeros(self.n_free, 1);
        for (g, slot) in self.index.iter().enumerate() {
            if let Some(r) = slot {
                rhs[(*r, 0)] = grid[g];
            }
        }
        match &self.factor {
            SparseFactor::Cholesky(c) => c.solve_in_place(rhs.as_mut()),
            SparseFactor::Lu(l) => l.solve_in_place(rhs.as_mut()),
        }
        let mut q = vec![0.0; grid.len()];
        for (g, slot) in self.index.iter().enumerate() {
            if let Some(r) = slot {
                q[g] = rhs[(*r, 0)];
            }
        }
        let mut out = Spectrum::zero(mesh.grid.n_xi, mesh.n_dof());
        out.add_grid_with(&q, &mesh.fft);
        out
    }

    /// Bytes held: an estimate from the matrix size (faer does not report its fill).
    pub fn bytes(&self) -> usize {
        self.nnz * 8 * 12 + self.index.len() * 16
    }
}
