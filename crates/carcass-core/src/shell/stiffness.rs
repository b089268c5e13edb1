//! The stiffness operator: the Hessian of the discrete energy about an axisymmetric
//! state, by harmonics (the Fourier route) or as circulant blocks in space (the
//! direct route).
//!
//! Three states are used (see `energy`):
//! - [`Operator::new`]: the undeformed shell, the linear stiffness;
//! - [`Operator::prestressed`]: the classical linearised stiffness about an inflated
//!   state: the undeformed geometry, the initial stresses of a linear inflation, and
//!   the load stiffness of the follower pressure on the undeformed surface;
//! - [`Operator::tangent`]: the consistent tangent at any axisymmetric state, such as
//!   a nonlinear inflation: geometry, stresses and pressure all on that state.
//!
//! The harmonic system for `e^{i n xi}` is `K_n`, and the full-grid matrix couples
//! station `j` with `j + d` through block `d` for `|d| <= 2`.

use super::energy::{self, AxisymmetricState};
use super::mesh::Mesh;
use super::pressure;
use super::HALF_BANDWIDTH;
use crate::solve::band::Band;
use nalgebra::Vector3;
use num_complex::Complex64;

/// An inflated state that road loads are applied about, for the classical
/// linearised stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct Prestress {
    /// Inflation pressure (acting along the outward normal).
    pub pressure: f64,
    /// The inflation's per-station unknowns (a real harmonic-0 amplitude).
    pub inflation: Vec<f64>,
}

/// The assembled operator of one mesh about one axisymmetric state.
#[derive(Debug, Clone)]
pub struct Operator {
    pub n_dof: usize,
    /// False when a follower pressure on beads that are not held makes `K_n`
    /// non-Hermitian.
    pub hermitian: bool,
    pub state: AxisymmetricState,
    /// Follower pressure and the node displacements its geometry is taken at.
    pressure: Option<(f64, Vec<Vector3<f64>>)>,
}

impl Operator {
    /// The elastic stiffness about the unloaded shape.
    pub fn new(mesh: &Mesh) -> Self {
        let n_dof = mesh.n_dof();
        Self {
            n_dof,
            hermitian: true,
            state: AxisymmetricState::new(mesh, &vec![0.0; n_dof]),
            pressure: None,
        }
    }

    /// The classical linearised stiffness about an inflated state (module doc).
    pub fn prestressed(mesh: &Mesh, prestress: &Prestress) -> Self {
        let state = AxisymmetricState::linearised(mesh, &prestress.inflation);
        Self::with_pressure(
            mesh,
            state,
            prestress.pressure,
            vec![Vector3::zeros(); mesh.grid.n_phi],
        )
    }

    /// The consistent tangent at the axisymmetric state `q` under pressure `p`.
    pub fn tangent(mesh: &Mesh, q: &[f64], p: f64) -> Self {
        let state = AxisymmetricState::new(mesh, q);
        Self::with_pressure(mesh, state, p, energy::node_displacements(mesh, q))
    }

    fn with_pressure(mesh: &Mesh, state: AxisymmetricState, p: f64, at: Vec<Vector3<f64>>) -> Self {
        // The pressure's stiffness is Hermitian on every unknown whose fan of cells
        // lies in the shell; with every bead translation held, those are all the
        // unknowns that are solved for.
        let held = |e: &crate::tire::EndSupport| e.u && e.v && e.w;
        let s = &mesh.supports;
        Self {
            n_dof: mesh.n_dof(),
            hermitian: p == 0.0 || (held(&s.start) && held(&s.end)),
            state,
            pressure: (p != 0.0).then_some((p, at)),
        }
    }

    /// `K_n`, the stiffness of harmonic `n`.
    pub fn harmonic(&self, mesh: &Mesh, n: usize) -> Band<Complex64> {
        let mut k = Band::zeros(self.n_dof, HALF_BANDWIDTH);
        energy::harmonic_stiffness(mesh, &self.state, n, &mut k);
        if let Some((p, u)) = &self.pressure {
            pressure::add_harmonic_stiffness(mesh, u, *p, n, &mut k);
        }
        k
    }

    /// The full-grid matrix as circulant blocks: `blocks[d + 2]` couples station `j`
    /// to station `j + d`.
    pub fn circulant_blocks(&self, mesh: &Mesh) -> Vec<Band<f64>> {
        let mut blocks = energy::circulant_blocks(mesh, &self.state, self.n_dof);
        if let Some((p, u)) = &self.pressure {
            pressure::add_circulant_stiffness(mesh, u, *p, &mut blocks);
        }
        blocks
    }

    /// Bytes this operator holds (for cache budgets): the strain records, stresses and
    /// geometric stiffnesses of its state, and the pressure's node displacements.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        let st = &self.state;
        let boxes = st.geometric.iter().filter(|g| g.is_some()).count();
        st.strains.capacity() * size_of::<super::strain::StrainFirst>()
            + st.stress.capacity() * size_of::<[f64; 2]>()
            + st.geometric.capacity() * size_of::<Option<Box<[f64; 144]>>>()
            + boxes * size_of::<[f64; 144]>()
            + self
                .pressure
                .as_ref()
                .map_or(0, |(_, u)| u.capacity() * size_of::<Vector3<f64>>())
    }
}
