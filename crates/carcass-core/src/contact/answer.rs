//! One loaded answer: the patch solved for a load or a deflection, its checks, and
//! the road forces as a load case on the prestressed system (the axle's force and
//! moment, or the whole loaded increment).

use super::{Drive, RoadContact};
use crate::error::{CoreError, Result};
use crate::shell::{dof, Mesh};
use crate::solution::{Solution, Wrench};
use crate::spectrum::Spectrum;

/// One loaded answer.
#[derive(Debug, Clone)]
pub struct Contact {
    pub load: f64,
    pub deflection: f64,
    pub loaded_radius: f64,
    /// dF/d delta at this state (patch held fixed).
    pub stiffness: f64,
    /// Road force on each candidate (zero off the patch).
    pub forces: Vec<f64>,
    /// Gap of each candidate after loading (zero on the patch).
    pub gaps: Vec<f64>,
    pub iterations: usize,
    /// `|C_AA lambda_A - (delta - b_A)| / |delta - b_A|`: the residual of the patch
    /// solve (its gaps closed).
    pub contact_residual: f64,
    /// The road load as a load case on the prestressed system, harmonics 0 and 1:
    /// the bead reactions' net force and moment (the axle's), with the residual and
    /// equilibrium of that solve. Not the loaded field: see [`RoadContact::increment`].
    pub axle: Solution,
}

impl RoadContact {
    /// Solves the contact problem for a load or a deflection.
    pub fn solve(&self, drive: Drive) -> Result<Contact> {
        self.solve_from(drive, None)
    }

    /// Solves starting from a nearby answer (the previous point of a sweep), which
    /// usually settles the patch in one or two iterations.
    ///
    /// Without one, the solve starts from the build-time table: the settled patch of
    /// the smallest tabulated load (or deflection) at least the one asked; beyond the
    /// table, from the rigid overlap.
    pub fn solve_from(&self, drive: Drive, warm: Option<&Contact>) -> Result<Contact> {
        let base = self.base();
        let rigid = |d: f64| -> Vec<bool> { base.iter().map(|b| *b < d).collect() };
        let warm_set = warm.map(|c| c.forces.iter().map(|f| *f > 0.0).collect::<Vec<bool>>());
        let start = match drive {
            Drive::Deflection(d) => {
                if !(d.is_finite() && d > 0.0) {
                    return Err(CoreError::spec(
                        "deflection",
                        format!("must be a positive number, got {d}"),
                    ));
                }
                warm_set
                    .or_else(|| self.tabulated(|(d1, _, _)| *d1 >= d))
                    .unwrap_or_else(|| rigid(d))
            }
            Drive::Load(f) => {
                if !(f.is_finite() && f > 0.0) {
                    return Err(CoreError::spec(
                        "load",
                        format!("must be a positive number, got {f}"),
                    ));
                }
                warm_set
                    .or_else(|| self.tabulated(|(_, f1, _)| *f1 >= f))
                    .unwrap_or_else(|| rigid(0.05 * self.max_deflection))
            }
        };
        let settled = self.active_set(drive, start, &base)?;
        let (delta, active) = (settled.delta, &settled.active);
        if delta > self.max_deflection * 1.1 || self.touches_window_edge(active) {
            return Err(CoreError::WindowExceeded {
                drive,
                max_deflection: self.max_deflection,
            });
        }
        let idx: Vec<usize> = (0..active.len()).filter(|&k| active[k]).collect();
        let gaps = self.gaps(&settled.lambda, &idx, delta, &base);
        let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
        let closing = norm(&mut idx.iter().map(|&k| delta - base[k]));
        let contact_residual =
            norm(&mut idx.iter().map(|&k| gaps[k])) / closing.max(f64::MIN_POSITIVE);
        let axle = self.apply(&settled.lambda, Some(1))?;
        Ok(Contact {
            load: settled.lambda.iter().sum(),
            deflection: delta,
            loaded_radius: self.free_radius - delta,
            stiffness: settled.stiffness,
            forces: settled.lambda,
            gaps,
            iterations: settled.iterations,
            contact_residual,
            axle,
        })
    }

    /// The whole loaded increment of an answer: its road forces as a load case on the
    /// prestressed system, every harmonic, with the node fields (displacements from
    /// the inflated state, strains, resultants) and its own checks.
    pub fn increment(&self, c: &Contact) -> Result<Solution> {
        Ok(self.apply(&c.forces, None)?.with_fields(&self.system))
    }

    /// The road forces `lambda` as a load case on the prestressed system, harmonics up
    /// to `highest` (all when `None`).
    fn apply(&self, lambda: &[f64], highest: Option<usize>) -> Result<Solution> {
        let mesh = &self.system.mesh;
        let mut values = Vec::with_capacity(3 * lambda.len());
        for (c, &l) in self.candidates.iter().zip(lambda) {
            if l != 0.0 {
                road_force(mesh, c.i, c.j, l, &mut values);
            }
        }
        let mut f = Spectrum::zero(mesh.grid.n_xi, mesh.n_dof());
        f.add_station_values(&values, highest.unwrap_or(usize::MAX));
        self.system.balance(&mut f)?;
        let q = self.system.solve(&f)?;
        let mut prestress = Spectrum::zero(f.n_xi, f.n_dof);
        for (n, ke) in self.elastic_axle.iter().enumerate() {
            if let Some(qn) = q.harmonics.get(&n) {
                let (k, e) = (self.system.harmonics[n].mul_vec(qn), ke.mul_vec(qn));
                prestress
                    .harmonics
                    .insert(n, k.iter().zip(&e).map(|(a, b)| a - b).collect());
            }
        }
        Ok(Solution::checked_with(&self.system, f, q, Some(&prestress)))
    }

    /// Force and moment the tire exerts on the wheel, about the wheel centre, in our axes.
    pub fn axle_wrench(&self, c: &Contact) -> Wrench {
        let e = &c.axle.equilibrium;
        Wrench {
            force: [0, 1, 2].map(|k| -(e.start_bead.force[k] + e.end_bead.force[k])),
            moment: [0, 1, 2].map(|k| -(e.start_bead.moment[k] + e.end_bead.moment[k])),
        }
    }
}

/// The nodal loads of a road force `lambda` (along -x) at node `i`, station `j`, as
/// (station, unknown, value).
fn road_force(mesh: &Mesh, i: usize, j: usize, lambda: f64, out: &mut Vec<(usize, usize, f64)>) {
    let xi = mesh.circ.xi(j);
    // -x in the station's cylindrical frame.
    let (fr, fx) = (-lambda * xi.cos(), lambda * xi.sin());
    let node = &mesh.nodes[i];
    let (t, n) = (node.tangent(), node.normal());
    out.extend([
        (j, dof(i, 0), fr * t[0]),
        (j, dof(i, 1), fx),
        (j, dof(i, 2), fr * n[0]),
    ]);
}
