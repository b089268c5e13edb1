//! The energy of a displacement field on the whole (phi, xi) grid: the nonlinear
//! residual and its consistent tangent at any state.
//!
//! The same strain locations and corners as the harmonic route (`energy`), taken in
//! space station by station: each location's kinematic vectors from the unknowns of
//! the stations around it (turned into the location's frame), its strains with their
//! derivatives, the corners' stresses, and then
//!
//! ```text
//!   internal force   f = sum_locations sum_s sigma_s de_s/dq
//!   tangent          K = sum_corners w G^T ABD G + sum_locations L^T (sum_s sigma_s H_s) L
//! ```
//!
//! with the follower pressure's force and load stiffness from `pressure` and the
//! centrifugal force of a spin on the deformed radius. A full-grid unknown is
//! `j * n_dof + p` (station `j`, per-station unknown `p`).
//!
//! The tangent couples station `j` with `j - 2 ..= j + 2` only, so it is kept as
//! five band blocks per station ([`StationMatrix`]).

use super::energy::{Corner, Scheme};
use super::mesh::Mesh;
use super::pressure::{cell_forces, cell_jacobian, volume_scale};
use super::strain::{reference_position, Kind, StrainValues, MAX_KINEMATICS};
use super::{dof, HALF_BANDWIDTH};
use crate::solve::band::Band;
use crate::tire::Spin;
use nalgebra::{Matrix3, Vector3};
use std::ops::Range;

/// A full-grid matrix that couples each station with the two on either side:
/// `blocks[j][d + 2]` holds `K[(j, p), (j + d, q)]`.
#[derive(Debug, Clone)]
pub struct StationMatrix {
    pub n_xi: usize,
    pub n_dof: usize,
    pub blocks: Vec<[Band<f64>; 5]>,
}

impl StationMatrix {
    pub fn zeros(n_xi: usize, n_dof: usize) -> Self {
        let band = || Band::zeros(n_dof, HALF_BANDWIDTH);
        Self {
            n_xi,
            n_dof,
            blocks: (0..n_xi)
                .map(|_| [band(), band(), band(), band(), band()])
                .collect(),
        }
    }

    /// Adds `v` at (station `j`, unknown `p`), (station `j + d`, unknown `q`).
    #[inline]
    pub fn add(&mut self, j: usize, d: i64, p: usize, q: usize, v: f64) {
        debug_assert!(d.abs() <= 2);
        self.blocks[j][(d + 2) as usize].add(p, q, v);
    }

    /// Largest sum of |entries| of a row (the max-row-sum norm).
    pub fn max_row_sum(&self) -> f64 {
        let mut largest: f64 = 0.0;
        for p in 0..self.n_dof {
            for j in 0..self.n_xi {
                let sum: f64 = self.blocks[j]
                    .iter()
                    .map(|b| b.row(p).1.iter().map(|v| v.abs()).sum::<f64>())
                    .sum();
                largest = largest.max(sum);
            }
        }
        largest
    }

    /// `y = K x` on the full grid.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let nd = self.n_dof;
        let mut y = vec![0.0; self.n_xi * nd];
        for (j, yj) in y.chunks_exact_mut(nd).enumerate() {
            for (p, y) in yj.iter_mut().enumerate() {
                *y = self.row_dot(j, p, x);
            }
        }
        y
    }

    /// Row `p` of station `j` times `x` (full grid): `(K x)` at that row.
    #[inline]
    pub fn row_dot(&self, j: usize, p: usize, x: &[f64]) -> f64 {
        let (n, nd) = (self.n_xi, self.n_dof);
        let mut sum = 0.0;
        for (k, block) in self.blocks[j].iter().enumerate() {
            let jj = (j as i64 + k as i64 - 2).rem_euclid(n as i64) as usize;
            let (lo, row) = block.row(p);
            sum += row
                .iter()
                .zip(&x[jj * nd + lo..])
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
        sum
    }

    /// Adds `a` times row `p` of station `j` into `y` (full grid): for a symmetric
    /// `K`, `K (a e)` with `e` that unknown's unit vector, from one row.
    pub fn add_row(&self, j: usize, p: usize, a: f64, y: &mut [f64]) {
        let (n, nd) = (self.n_xi, self.n_dof);
        for (k, block) in self.blocks[j].iter().enumerate() {
            let jj = (j as i64 + k as i64 - 2).rem_euclid(n as i64) as usize;
            let (lo, row) = block.row(p);
            for (y, v) in y[jj * nd + lo..].iter_mut().zip(row) {
                *y += a * v;
            }
        }
    }

    /// Every nonzero entry as (row, column, value), periodic aliases summed by the
    /// consumer.
    pub fn triplets(&self) -> Vec<(usize, usize, f64)> {
        let (n, nd) = (self.n_xi, self.n_dof);
        let mut out = Vec::new();
        for j in 0..n {
            for (k, block) in self.blocks[j].iter().enumerate() {
                let jj = (j as i64 + k as i64 - 2).rem_euclid(n as i64) as usize;
                for p in 0..nd {
                    let (lo, hi) = block.row_range(p);
                    for q in lo..=hi {
                        let v = block.get(p, q);
                        if v != 0.0 {
                            out.push((j * nd + p, jj * nd + q, v));
                        }
                    }
                }
            }
        }
        out
    }
}

/// What an evaluation of a field returns.
#[derive(Debug, Clone)]
pub struct FieldEvaluation {
    /// Strain energy of the whole grid.
    pub energy: f64,
    /// `dW/dq`: the internal nodal forces.
    pub internal: Vec<f64>,
    /// The tangent `d2W/dq2`, when asked.
    pub tangent: Option<StationMatrix>,
    /// Largest |Green-Lagrange membrane strain| `E_11`, `E_22` of the grid (at the
    /// meridional and hoop edges): what the small-strain verdict reads.
    pub max_membrane_strain: f64,
}

/// Most unknowns the kinematic vectors of one location touch: an interior node's
/// three nodes at its own station and itself at either neighbour, 15.
const MAX_COLUMNS: usize = 16;
/// Most unknowns the corners of one node touch: three stations of 12.
const MAX_GROUP: usize = 36;
/// Most strains of one corner.
const MAX_STRAINS: usize = 6;
/// Most distinct strains of one node's corners (four corners).
const MAX_GROUP_STRAINS: usize = 4 * MAX_STRAINS;

/// The kinematic vectors of a location as a map from the unknowns they are made
/// of: `kin = L x`, with `x` the location's distinct (station offset, unknown) pairs.
/// The same at every station.
struct Columns {
    /// (station offset, per-station unknown), increasing.
    unknowns: Vec<(i64, usize)>,
    /// `L` row-major, `3 nk` rows by `unknowns.len()` columns.
    l: Vec<f64>,
    /// The nonzeros of `L` (`3 nk` rows), column by column: (row, value), rows
    /// increasing; column `c` is `entries[starts[c]..starts[c + 1]]`.
    entries: Vec<(usize, f64)>,
    starts: Vec<usize>,
    /// Where `L^T H L` goes.
    scatter: Scatter,
}

impl Columns {
    /// The nonzeros of column `c` of `L`.
    #[inline]
    fn column(&self, c: usize) -> &[(usize, f64)] {
        &self.entries[self.starts[c]..self.starts[c + 1]]
    }
}

/// Where a symmetric local matrix over some unknowns (station offsets -1..=1) goes
/// in the rows of the three stations around its own: every coupled pair, both
/// triangles, as (entry of the local upper triangle, position in a band's storage),
/// in runs by (station, band). Found once, so that the sweeps add without searching.
struct Scatter {
    /// (station 0..=2 for offsets -1..=1, band, entries).
    runs: Vec<(usize, usize, Range<usize>)>,
    /// (local entry `p n + q`, `p <= q`; storage position).
    entries: Vec<(usize, usize)>,
}

impl Scatter {
    /// The pairs of `unknowns` for which `coupled(p, q)` (`p <= q`), into bands like
    /// `probe`.
    fn new(
        unknowns: &[(i64, usize)],
        coupled: impl Fn(usize, usize) -> bool,
        probe: &Band<f64>,
    ) -> Self {
        let n = unknowns.len();
        // Binned by (station, band), `5 station + band`: each storage position comes
        // once, so the order within a run is free.
        let mut all: Vec<(usize, usize, usize)> = Vec::with_capacity(n * n);
        for (p, &(op, dp)) in unknowns.iter().enumerate() {
            for (q, &(oq, dq)) in unknowns.iter().enumerate().skip(p) {
                if !coupled(p, q) {
                    continue;
                }
                let src = p * n + q;
                let (sp, sq) = ((op + 1) as usize, (oq + 1) as usize);
                all.push((sp * 5 + (oq - op + 2) as usize, src, probe.position(dp, dq)));
                if q != p {
                    all.push((sq * 5 + (op - oq + 2) as usize, src, probe.position(dq, dp)));
                }
            }
        }
        let mut starts = [0usize; 16];
        for &(bin, _, _) in &all {
            starts[bin + 1] += 1;
        }
        for k in 0..15 {
            starts[k + 1] += starts[k];
        }
        let runs = (0..15)
            .filter(|&k| starts[k + 1] > starts[k])
            .map(|k| (k / 5, k % 5, starts[k]..starts[k + 1]))
            .collect();
        let mut entries = vec![(0, 0); all.len()];
        for (bin, src, pos) in all {
            entries[starts[bin]] = (src, pos);
            starts[bin] += 1;
        }
        Self { runs, entries }
    }

    /// Adds the symmetric matrix whose upper triangle is `k` at window station `r`.
    #[inline]
    fn add(&self, window: &mut [[Band<f64>; 5]], r: usize, k: &[f64]) {
        for (st, band, range) in &self.runs {
            let data = window[r + st - 1][*band].storage_mut();
            for &(src, pos) in &self.entries[range.clone()] {
                data[pos] += k[src];
            }
        }
    }
}

/// (station offset, unknown) pairs sorted and each once: at most `max` of them, on
/// the three stations around their own (what the local arrays hold).
fn distinct(mut unknowns: Vec<(i64, usize)>, max: usize) -> Vec<(i64, usize)> {
    unknowns.sort_unstable();
    unknowns.dedup();
    assert!(
        unknowns.len() <= max && unknowns.iter().all(|u| (-1..=1).contains(&u.0)),
        "{} unknowns {unknowns:?}",
        unknowns.len()
    );
    unknowns
}

/// The [`Columns`] of location `l`, for bands like `probe`.
fn columns(scheme: &Scheme, l: usize, probe: &Band<f64>) -> Columns {
    let real = &scheme.real[l];
    let nk = real.len();
    let mut entries: Vec<(usize, (i64, usize), f64)> = Vec::new();
    for (k, rk) in real.iter().enumerate() {
        for (node, offset, m) in &rk.blocks {
            for r in 0..3 {
                for c in 0..3 {
                    if m[(r, c)] != 0.0 {
                        entries.push((3 * k + r, (*offset, dof(*node, c)), m[(r, c)]));
                    }
                }
            }
        }
        // A clamped bead's director, linear in its (held) rotation.
        if let Some((d, vec)) = rk.director {
            for r in 0..3 {
                if vec[r] != 0.0 {
                    entries.push((3 * k + r, (0, d), vec[r]));
                }
            }
        }
    }
    let unknowns = distinct(entries.iter().map(|e| e.1).collect(), MAX_COLUMNS);
    let u = unknowns.len();
    let mut lmat = vec![0.0; 3 * nk * u];
    for (row, key, v) in entries {
        let col = unknowns.binary_search(&key).expect("listed");
        lmat[row * u + col] += v;
    }
    let mut sparse = Vec::new();
    let mut starts = vec![0];
    for col in 0..u {
        for row in 0..3 * nk {
            let v = lmat[row * u + col];
            if v != 0.0 {
                sparse.push((row, v));
            }
        }
        starts.push(sparse.len());
    }
    let scatter = Scatter::new(&unknowns, |_, _| true, probe);
    Columns {
        unknowns,
        l: lmat,
        entries: sparse,
        starts,
        scatter,
    }
}

/// One corner of a node: what its energy and stresses need.
struct CornerPlan {
    /// `w (ABD + ABD^T) / 2`, row-major: the energy's Hessian in the corner's strains
    /// (`ABD` is symmetric to the laminate's check; this is its symmetric part exactly).
    stiffness: Vec<f64>,
}

/// A strain of a node's corners (a location's strain at a station shift), once
/// however many of the corners hold it.
struct GroupStrain {
    location: usize,
    strain: usize,
    shift: i64,
    /// Each column of the strain's location as a position among the group's unknowns.
    columns: Vec<usize>,
    /// The strains `A` this one (`B`) shares a corner with, and `C_AB`, the sum of
    /// the `stiffness` entries of the corners that hold both.
    coupled: Vec<(usize, f64)>,
    /// One past the last unknown of the group that any strain coupled with this one
    /// touches: where its row of `C G` ends.
    end: usize,
}

/// The corners of one node: their elastic tangent `sum_corners G^T stiffness G` is
/// one product `G^T C G` over their distinct strains (a node's four corners hold 14
/// strains, not 24), summed over the unknowns they touch and then scattered once.
struct Group {
    first: usize,
    /// (station offset, per-station unknown), increasing.
    unknowns: Vec<(i64, usize)>,
    corners: Vec<CornerPlan>,
    strains: Vec<GroupStrain>,
    /// For each unknown of the group, the strains whose rows touch it, as (strain,
    /// column): unknown `p`'s are `touching[touching_starts[p]..touching_starts[p + 1]]`.
    touching: Vec<(usize, usize)>,
    touching_starts: Vec<usize>,
    /// Where their tangent goes.
    scatter: Scatter,
}

impl Group {
    /// The strains touching unknown `p`, with the column of `p` in each.
    #[inline]
    fn touching(&self, p: usize) -> &[(usize, usize)] {
        &self.touching[self.touching_starts[p]..self.touching_starts[p + 1]]
    }
}

/// What an evaluation needs that is the same at every station and every state: the
/// structure of every location and corner, and so of every local product, with no
/// zeros in it. Made by [`evaluate`] for each call, or once by a caller that
/// evaluates one mesh many times ([`evaluate_with`]).
pub struct Plan {
    columns: Vec<Columns>,
    groups: Vec<Group>,
}

impl Plan {
    /// The plan of `mesh`'s scheme.
    pub fn of(mesh: &Mesh) -> Self {
        Self::new(&mesh.scheme, mesh.n_dof())
    }

    /// Bytes held, counted from every vector's capacity.
    pub fn bytes(&self) -> usize {
        use crate::grid::memory::held;
        let scatter = |s: &Scatter| held(&s.runs) + held(&s.entries);
        let columns: usize = self
            .columns
            .iter()
            .map(|c| {
                held(&c.unknowns)
                    + held(&c.l)
                    + held(&c.entries)
                    + held(&c.starts)
                    + scatter(&c.scatter)
            })
            .sum();
        let groups: usize = self
            .groups
            .iter()
            .map(|g| {
                held(&g.unknowns)
                    + held(&g.corners)
                    + g.corners.iter().map(|c| held(&c.stiffness)).sum::<usize>()
                    + held(&g.strains)
                    + g.strains
                        .iter()
                        .map(|s| held(&s.columns) + held(&s.coupled))
                        .sum::<usize>()
                    + held(&g.touching)
                    + held(&g.touching_starts)
                    + scatter(&g.scatter)
            })
            .sum();
        std::mem::size_of::<Self>() + held(&self.columns) + held(&self.groups) + columns + groups
    }

    fn new(scheme: &Scheme, n_dof: usize) -> Self {
        let probe = Band::zeros(n_dof, HALF_BANDWIDTH);
        let columns: Vec<Columns> = (0..scheme.locations.len())
            .map(|l| columns(scheme, l, &probe))
            .collect();
        let corner_unknowns = |c: &Corner| -> Vec<(i64, usize)> {
            let u = c.strains.iter().flat_map(|s| {
                columns[s.location]
                    .unknowns
                    .iter()
                    .map(move |&(o, d)| (o + s.shift, d))
            });
            distinct(u.collect(), MAX_GROUP)
        };
        let mut groups = Vec::new();
        let mut start = 0;
        for corners in scheme.node_corners() {
            let unknowns = distinct(
                corners.iter().flat_map(corner_unknowns).collect(),
                MAX_GROUP,
            );
            let ng = unknowns.len();
            let position = |key: (i64, usize)| unknowns.binary_search(&key).expect("listed");
            let mut strains: Vec<GroupStrain> = Vec::new();
            let mut plans = Vec::new();
            // The unknowns each corner touches, one bit each.
            let mut touched: Vec<u64> = Vec::new();
            for c in corners {
                let m = c.strains.len();
                assert!(m <= MAX_STRAINS);
                let stiffness: Vec<f64> = (0..m * m)
                    .map(|k| {
                        let (a, b) = (k / m, k % m);
                        c.weight * 0.5 * (c.abd[a * m + b] + c.abd[b * m + a])
                    })
                    .collect();
                let ids: Vec<usize> = c
                    .strains
                    .iter()
                    .map(|s| {
                        let key = (s.location, s.strain, s.shift);
                        strains
                            .iter()
                            .position(|g| (g.location, g.strain, g.shift) == key)
                            .unwrap_or_else(|| {
                                strains.push(GroupStrain {
                                    location: s.location,
                                    strain: s.strain,
                                    shift: s.shift,
                                    columns: columns[s.location]
                                        .unknowns
                                        .iter()
                                        .map(|&(o, d)| position((o + s.shift, d)))
                                        .collect(),
                                    coupled: Vec::new(),
                                    end: 0,
                                });
                                strains.len() - 1
                            })
                    })
                    .collect();
                for (b, &ib) in ids.iter().enumerate() {
                    for (a, &ia) in ids.iter().enumerate() {
                        let v = stiffness[a * m + b];
                        let list = &mut strains[ib].coupled;
                        match list.iter_mut().find(|e| e.0 == ia) {
                            Some(e) => e.1 += v,
                            None => list.push((ia, v)),
                        }
                    }
                }
                touched.push(
                    ids.iter()
                        .flat_map(|&i| &strains[i].columns)
                        .fold(0, |bits, &p| bits | 1 << p),
                );
                plans.push(CornerPlan { stiffness });
            }
            assert!(strains.len() <= MAX_GROUP_STRAINS && ng <= 64);
            for a in 0..strains.len() {
                strains[a].end = strains
                    .iter()
                    .filter(|b| b.coupled.iter().any(|e| e.0 == a))
                    .flat_map(|b| b.columns.iter().map(|&p| p + 1))
                    .max()
                    .expect("coupled with itself");
            }
            let mut touching = Vec::new();
            let mut touching_starts = vec![0];
            for p in 0..ng {
                for (a, g) in strains.iter().enumerate() {
                    if let Some(i) = g.columns.iter().position(|&c| c == p) {
                        touching.push((a, i));
                    }
                }
                touching_starts.push(touching.len());
            }
            // Two unknowns are coupled where one corner touches both.
            let scatter = Scatter::new(
                &unknowns,
                |p, q| touched.iter().any(|t| t >> p & t >> q & 1 == 1),
                &probe,
            );
            groups.push(Group {
                first: start,
                unknowns,
                corners: plans,
                strains,
                touching,
                touching_starts,
                scatter,
            });
            start += corners.len();
        }
        Self { columns, groups }
    }
}

/// A location's strains at one station and their rows over the location's columns:
/// `rows[s][c] = dE_s / dx_c`.
#[derive(Clone, Copy)]
struct Strained {
    values: [f64; 2],
    rows: [[f64; MAX_COLUMNS]; 2],
}

/// Kinematic deltas of location `l` at station `j` of the field `q` into `out`;
/// returns how many.
fn deltas_into(
    scheme: &Scheme,
    l: usize,
    j: usize,
    q: &[f64],
    n_xi: usize,
    nd: usize,
    out: &mut [Vector3<f64>; MAX_KINEMATICS],
) -> usize {
    let real = &scheme.real[l];
    for (v, rk) in out.iter_mut().zip(real) {
        *v = Vector3::zeros();
        for (node, offset, m) in &rk.blocks {
            let jj = (j as i64 + offset).rem_euclid(n_xi as i64) as usize;
            let b = jj * nd + dof(*node, 0);
            *v += m * Vector3::new(q[b], q[b + 1], q[b + 2]);
        }
        // The bead rotations are held at zero (see `shell`): no director change.
    }
    real.len()
}

/// Kinematic deltas of location `l` at station `j` of the field `q`.
pub(crate) fn deltas(
    scheme: &Scheme,
    l: usize,
    j: usize,
    q: &[f64],
    n_xi: usize,
    nd: usize,
) -> Vec<Vector3<f64>> {
    let mut out = [Vector3::zeros(); MAX_KINEMATICS];
    let n = deltas_into(scheme, l, j, q, n_xi, nd, &mut out);
    out[..n].to_vec()
}

/// The strains of every location at every station of the field `q` (station-major
/// per-station unknowns), with their gradients and Hessians: entry
/// `j * n_locations + l` is location `l` of `mesh.scheme` at station `j`.
pub fn strains(mesh: &Mesh, q: &[f64]) -> Vec<StrainValues> {
    let scheme = &mesh.scheme;
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n_loc = scheme.locations.len();
    (0..n_xi)
        .flat_map(|j| (0..n_loc).map(move |l| (j, l)))
        .map(|(j, l)| scheme.locations[l].strains(&deltas(scheme, l, j, q, n_xi, nd)))
        .collect()
}

/// Evaluates the strain energy of the field `q` (station-major per-station
/// unknowns), its gradient, and on request its tangent, on the caller's thread:
/// split between two threads ([`evaluate_split`]) the Brewer tire's 61 x 180 took
/// as long on two shared, busy cores (median 280 ms against 284 ms).
pub fn evaluate(mesh: &Mesh, q: &[f64], want_tangent: bool) -> FieldEvaluation {
    evaluate_split(mesh, q, want_tangent, 1)
}

/// [`evaluate`] with the stations split into `parts` runs of consecutive stations
/// (at least two stations each; fewer parts where the grid has too few), each on a
/// thread of its own. The parts differ only in the order of the sums where two
/// parts meet, so any split agrees with any other to round-off.
///
/// Three sweeps over the stations, each split the same way: every location's
/// strains and their rows `dE/dq` (turned into the location's columns); the corners
/// (energy, stresses, and the elastic tangent of each node's corners, `G^T C G`
/// over their distinct strains and the unknowns they touch, `C` the corners'
/// `w ABD` summed); the internal forces `sum sigma dE/dq` and the geometric tangent
/// `L^T (sum sigma H) L` of each location, from the nonzeros of `L`. A part writes the rows of its
/// stations and of the station on either side (the next part's first, the previous
/// part's last), kept apart and added in when the parts are joined.
pub fn evaluate_split(mesh: &Mesh, q: &[f64], want_tangent: bool, parts: usize) -> FieldEvaluation {
    evaluate_planned(mesh, &Plan::of(mesh), q, want_tangent, parts)
}

/// [`evaluate`] on `plan`, the plan of `mesh` made once ([`Plan::of`]): what a
/// Newton loop over one mesh calls, whose residual-only evaluations would otherwise
/// spend about a fifth of their time making it again (3.6 to 5.8 ms of 13.5 to
/// 15.6 at 61 x 180).
pub fn evaluate_with(mesh: &Mesh, plan: &Plan, q: &[f64], want_tangent: bool) -> FieldEvaluation {
    evaluate_planned(mesh, plan, q, want_tangent, 1)
}

fn evaluate_planned(
    mesh: &Mesh,
    plan: &Plan,
    q: &[f64],
    want_tangent: bool,
    parts: usize,
) -> FieldEvaluation {
    let scheme = &mesh.scheme;
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n_loc = scheme.locations.len();
    assert_eq!(plan.columns.len(), n_loc, "a plan of another mesh");
    let parts = (parts.min(n_xi / 2)).max(1);
    let ranges: Vec<Range<usize>> = (0..parts)
        .map(|k| k * n_xi / parts..(k + 1) * n_xi / parts)
        .collect();
    // Sweep 1: strains and rows.
    let mut strained = vec![
        Strained {
            values: [0.0; 2],
            rows: [[0.0; MAX_COLUMNS]; 2],
        };
        n_xi * n_loc
    ];
    let mut chunks = Vec::with_capacity(parts);
    let mut rest = strained.as_mut_slice();
    for r in &ranges {
        let (head, tail) = rest.split_at_mut(r.len() * n_loc);
        chunks.push((r.clone(), head));
        rest = tail;
    }
    let max_membrane_strain = each(chunks, |(range, out)| {
        let mut max: f64 = 0.0;
        for (k, j) in range.enumerate() {
            max = max.max(strain_station(
                mesh,
                plan,
                q,
                j,
                &mut out[k * n_loc..(k + 1) * n_loc],
            ));
        }
        max
    })
    .into_iter()
    .fold(0.0, f64::max);
    // Sweep 2: corners.
    let corner_parts = each(ranges.clone(), |range| {
        corner_part(mesh, plan, &strained, range, want_tangent)
    });
    let energy: f64 = corner_parts.iter().map(|p| p.energy).sum();
    let sigma = fold(
        n_xi,
        2 * n_loc,
        ranges.iter().zip(corner_parts.iter().map(|p| &p.sigma)),
    );
    // Sweep 3: internal forces and the geometric tangent.
    let items: Vec<(Range<usize>, Option<Window>)> = ranges
        .iter()
        .cloned()
        .zip(corner_parts.into_iter().map(|p| p.tangent))
        .collect();
    let done = each(items, |(range, tangent)| {
        location_part(mesh, plan, q, &strained, &sigma, range, tangent)
    });
    let internal = fold(n_xi, nd, ranges.iter().zip(done.iter().map(|d| &d.0)));
    let tangent = want_tangent.then(|| {
        let mut blocks: Vec<Option<[Band<f64>; 5]>> = (0..n_xi).map(|_| None).collect();
        let mut halos = Vec::new();
        for (range, (_, window)) in ranges.iter().zip(done) {
            let window = window.expect("asked for");
            let len = range.len();
            for (r, station) in window.into_iter().enumerate() {
                let j = (range.start + n_xi + r - 1) % n_xi;
                if r == 0 || r == len + 1 {
                    halos.push((j, station));
                } else {
                    blocks[j] = Some(station);
                }
            }
        }
        let mut blocks: Vec<[Band<f64>; 5]> = blocks
            .into_iter()
            .map(|b| b.expect("every station in one part"))
            .collect();
        for (j, halo) in halos {
            for (b, h) in blocks[j].iter_mut().zip(&halo) {
                b.add_band(h);
            }
        }
        StationMatrix {
            n_xi,
            n_dof: nd,
            blocks,
        }
    });
    FieldEvaluation {
        energy,
        internal,
        tangent,
        max_membrane_strain,
    }
}

/// Runs `f` on every item: the first on this thread, each other on one of its own.
fn each<I: Send, T: Send>(items: Vec<I>, f: impl Fn(I) -> T + Sync) -> Vec<T> {
    if items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    std::thread::scope(|scope| {
        let mut items = items.into_iter();
        let first = items.next().expect("two or more");
        let f = &f;
        let handles: Vec<_> = items.map(|i| scope.spawn(move || f(i))).collect();
        let mut out = vec![f(first)];
        out.extend(
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))),
        );
        out
    })
}

/// Sums windows of stations (`width` numbers each) into one full-grid vector: the
/// window of `range` starts one station before it.
fn fold<'a>(
    n_xi: usize,
    width: usize,
    windows: impl Iterator<Item = (&'a Range<usize>, &'a Vec<f64>)>,
) -> Vec<f64> {
    let mut out = vec![0.0; n_xi * width];
    for (range, w) in windows {
        for (r, chunk) in w.chunks_exact(width).enumerate() {
            let j = (range.start + n_xi + r - 1) % n_xi;
            for (o, x) in out[j * width..(j + 1) * width].iter_mut().zip(chunk) {
                *o += x;
            }
        }
    }
    out
}

/// Sweep 1 at station `j`: every location's strains and rows into `out`; returns the
/// largest |membrane strain| of the station.
fn strain_station(mesh: &Mesh, plan: &Plan, q: &[f64], j: usize, out: &mut [Strained]) -> f64 {
    let scheme = &mesh.scheme;
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let mut max: f64 = 0.0;
    let mut delta = [Vector3::zeros(); MAX_KINEMATICS];
    for (l, st) in out.iter_mut().enumerate() {
        let loc = &scheme.locations[l];
        let nk = deltas_into(scheme, l, j, q, n_xi, nd, &mut delta);
        let sv = loc.first(&delta[..nk]);
        let cols = &plan.columns[l];
        let u = cols.unknowns.len();
        st.values = sv.values;
        for s in 0..sv.count {
            let row = &mut st.rows[s][..u];
            row.iter_mut().for_each(|x| *x = 0.0);
            for (&g, lr) in sv.grad[s][..3 * nk].iter().zip(cols.l.chunks_exact(u)) {
                if g != 0.0 {
                    for (x, y) in row.iter_mut().zip(lr) {
                        *x += g * y;
                    }
                }
            }
        }
        if matches!(loc.kind, Kind::Meridional | Kind::Hoop) {
            max = max.max(sv.values[0].abs());
        }
    }
    max
}

/// The tangent's rows of a run of stations and of the station on either side.
type Window = Vec<[Band<f64>; 5]>;

/// What sweep 2 gives for a run of stations.
struct CornerPart {
    energy: f64,
    /// `sum w (ABD e)` of each strain of the locations of the stations from one
    /// before the run to its last (`2 n_loc` numbers a station).
    sigma: Vec<f64>,
    /// The rows of the stations from one before the run to one past it.
    tangent: Option<Window>,
}

fn window_blocks(stations: usize, nd: usize) -> Window {
    let band = || Band::zeros(nd, HALF_BANDWIDTH);
    (0..stations)
        .map(|_| [band(), band(), band(), band(), band()])
        .collect()
}

/// Sweep 2 on the stations `range`.
fn corner_part(
    mesh: &Mesh,
    plan: &Plan,
    strained: &[Strained],
    range: Range<usize>,
    want_tangent: bool,
) -> CornerPart {
    let scheme = &mesh.scheme;
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n_loc = scheme.locations.len();
    let len = range.len();
    let mut energy = 0.0;
    let mut sigma = vec![0.0; (len + 1) * 2 * n_loc];
    let mut tangent = want_tangent.then(|| window_blocks(len + 2, nd));
    let mut kn = [0.0f64; MAX_GROUP * MAX_GROUP];
    let mut y = [[0.0f64; MAX_GROUP]; MAX_GROUP_STRAINS];
    for (k, j) in range.enumerate() {
        for group in &plan.groups {
            for (ci, cp) in group.corners.iter().enumerate() {
                let corner = &scheme.corners[group.first + ci];
                let m = corner.strains.len();
                let mut e = [0.0f64; MAX_STRAINS];
                for (a, s) in corner.strains.iter().enumerate() {
                    let jj = (j as i64 + s.shift).rem_euclid(n_xi as i64) as usize;
                    e[a] = strained[jj * n_loc + s.location].values[s.strain];
                }
                let c = &cp.stiffness;
                for (a, s) in corner.strains.iter().enumerate() {
                    let ce: f64 = (0..m).map(|b| c[a * m + b] * e[b]).sum();
                    energy += 0.5 * e[a] * ce;
                    let r = (k as i64 + 1 + s.shift) as usize;
                    sigma[(r * n_loc + s.location) * 2 + s.strain] += ce;
                }
            }
            let Some(t) = tangent.as_mut() else {
                continue;
            };
            // Each strain's row over the group's unknowns (`G`), `y = C G` from the
            // rows' nonzeros, and the upper triangle of `G^T y`, a row of it at a
            // time from the strains touching that unknown.
            let ng = group.unknowns.len();
            let mut rows: [&[f64]; MAX_GROUP_STRAINS] = [&[]; MAX_GROUP_STRAINS];
            for (a, g) in group.strains.iter().enumerate() {
                let jj = (j as i64 + g.shift).rem_euclid(n_xi as i64) as usize;
                rows[a] = &strained[jj * n_loc + g.location].rows[g.strain][..g.columns.len()];
                y[a][..ng].fill(0.0);
            }
            for (g, row) in group.strains.iter().zip(rows) {
                for (&p, &v) in g.columns.iter().zip(row) {
                    for &(a, c) in &g.coupled {
                        y[a][p] += c * v;
                    }
                }
            }
            for (p, kr) in kn.chunks_exact_mut(ng).take(ng).enumerate() {
                // The upper triangle alone is scattered.
                kr[p..].fill(0.0);
                for &(a, i) in group.touching(p) {
                    let x = rows[a][i];
                    let end = group.strains[a].end;
                    for (r, ya) in kr[p..end].iter_mut().zip(&y[a][p..end]) {
                        *r += x * ya;
                    }
                }
            }
            group.scatter.add(t, k + 1, &kn[..ng * ng]);
        }
    }
    CornerPart {
        energy,
        sigma,
        tangent,
    }
}

/// Sweep 3 on the stations `range`: the internal forces (a window from one station
/// before the run to one past it) and the geometric tangent into `tangent`.
fn location_part(
    mesh: &Mesh,
    plan: &Plan,
    q: &[f64],
    strained: &[Strained],
    sigma: &[f64],
    range: Range<usize>,
    mut tangent: Option<Window>,
) -> (Vec<f64>, Option<Window>) {
    let scheme = &mesh.scheme;
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n_loc = scheme.locations.len();
    let mut internal = vec![0.0; (range.len() + 2) * nd];
    let mut delta = [Vector3::zeros(); MAX_KINEMATICS];
    let mut work = Geometric::new();
    for (k, j) in range.enumerate() {
        for l in 0..n_loc {
            let idx = j * n_loc + l;
            let sig = [sigma[2 * idx], sigma[2 * idx + 1]];
            if sig == [0.0; 2] {
                continue;
            }
            let cols = &plan.columns[l];
            let st = &strained[idx];
            for s in 0..scheme.locations[l].strain_count() {
                if sig[s] == 0.0 {
                    continue;
                }
                for (&(o, p), &v) in cols.unknowns.iter().zip(&st.rows[s]) {
                    internal[(k as i64 + 1 + o) as usize * nd + p] += sig[s] * v;
                }
            }
            if let Some(t) = tangent.as_mut() {
                let nk = deltas_into(scheme, l, j, q, n_xi, nd, &mut delta);
                work.h.fill(0.0);
                scheme.locations[l].add_weighted_hessian(&delta[..nk], sig, &mut work.h);
                work.add(cols, 3 * nk, k + 1, t);
            }
        }
    }
    (internal, tangent)
}

/// The geometric tangent of one location, `L^T (sum_s sigma_s H_s) L`, with room
/// for its products, made once a sweep: the caller clears `h` for each location,
/// each row of `hl` is cleared as it is formed and `kl`'s upper triangle is
/// written over.
struct Geometric {
    /// `sum_s sigma_s H_s` in the location's kinematic components (12 a row, as
    /// [`StrainValues::hess`]).
    h: [f64; 144],
    /// `(H L)^T`: row `c` is `H` times column `c` of `L`.
    hl: [[f64; 12]; MAX_COLUMNS],
    /// The upper triangle of `L^T H L`, row-major.
    kl: [f64; MAX_COLUMNS * MAX_COLUMNS],
}

impl Geometric {
    fn new() -> Self {
        Self {
            h: [0.0; 144],
            hl: [[0.0; 12]; MAX_COLUMNS],
            kl: [0.0; MAX_COLUMNS * MAX_COLUMNS],
        }
    }

    /// Adds `L^T h L` of a location with columns `cols` and `nk3` kinematic
    /// components at window station `r`, from the nonzeros of `L` alone (`h` is
    /// symmetric, so a column of `H L` is a sum of rows of `h`).
    fn add(&mut self, cols: &Columns, nk3: usize, r: usize, window: &mut [[Band<f64>; 5]]) {
        let u = cols.unknowns.len();
        for (c, out) in self.hl[..u].iter_mut().enumerate() {
            let out = &mut out[..nk3];
            out.fill(0.0);
            for &(row, v) in cols.column(c) {
                let hr = &self.h[row * 12..row * 12 + nk3];
                for (o, x) in out.iter_mut().zip(hr) {
                    *o += v * x;
                }
            }
        }
        for p in 0..u {
            let lp = cols.column(p);
            for q in p..u {
                let hq = &self.hl[q];
                self.kl[p * u + q] = lp.iter().map(|&(row, v)| v * hq[row]).sum();
            }
        }
        cols.scatter.add(window, r, &self.kl[..u * u]);
    }
}

/// Pressure forces on the field `q` per unit pressure (the volume scaling
/// included), and on request `-df/dq` per unit pressure.
///
/// A vertex of a cell is a node at the cell's station or the next: its map from
/// the node's unknowns to the cell's frame, `turn(o) B_node`, and its undeformed
/// position there are made once per node and offset, not once per cell.
pub fn pressure(mesh: &Mesh, q: &[f64], want_tangent: bool) -> (Vec<f64>, Option<StationMatrix>) {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let mut tangent = want_tangent.then(|| StationMatrix::zeros(n_xi, nd));
    let f = pressure_into(mesh, q, 1.0, tangent.as_mut());
    (f, tangent)
}

/// [`pressure`]'s forces per unit pressure, with `-df/dq` at `pressure` added into
/// `tangent` where one is given: a Newton step's tangent takes the load stiffness
/// in place, without a second full-grid matrix.
pub fn pressure_into(
    mesh: &Mesh,
    q: &[f64],
    pressure: f64,
    mut tangent: Option<&mut StationMatrix>,
) -> Vec<f64> {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let n_phi = mesh.grid.n_phi;
    let scale = volume_scale(mesh);
    let h = mesh.circ.dxi;
    let rot = |o: usize| {
        let (s, c) = (o as f64 * h).sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    };
    let turns = [rot(0), rot(1)];
    // [offset][node]: the vertex map, its transpose and the undeformed position.
    let maps: [Vec<Matrix3<f64>>; 2] = turns.map(|t| mesh.frames.iter().map(|b| t * b).collect());
    let maps_t: [Vec<Matrix3<f64>>; 2] =
        std::array::from_fn(|o| maps[o].iter().map(|m| m.transpose()).collect());
    let origins: [Vec<Vector3<f64>>; 2] = turns.map(|t| {
        (0..n_phi)
            .map(|i| t * reference_position(mesh, i))
            .collect()
    });
    let mut f = vec![0.0; n_xi * nd];
    for j in 0..n_xi {
        for m in 0..n_phi - 1 {
            let verts = [(m, 0usize), (m + 1, 0), (m + 1, 1), (m, 1)];
            let x: [Vector3<f64>; 4] = verts.map(|(node, o)| {
                let b = (j + o) % n_xi * nd + dof(node, 0);
                origins[o][node] + maps[o][node] * Vector3::new(q[b], q[b + 1], q[b + 2])
            });
            let cf = cell_forces(&x);
            for (k, &(node, o)) in verts.iter().enumerate() {
                let g = maps_t[o][node] * cf[k] * scale;
                let jj = (j + o) % n_xi;
                for c in 0..3 {
                    f[jj * nd + dof(node, c)] += g[c];
                }
            }
            if let Some(t) = tangent.as_mut() {
                let jac = cell_jacobian(&x);
                for (k, &(nk, ok)) in verts.iter().enumerate() {
                    let jk = (j + ok) % n_xi;
                    for (l, &(nl, ol)) in verts.iter().enumerate() {
                        let b = maps_t[ok][nk] * jac[k][l] * maps[ol][nl] * (-scale * pressure);
                        // The block's three rows, each three contiguous entries of
                        // the band's storage.
                        let band = &mut t.blocks[jk][ol + 2 - ok];
                        let at = band.position(dof(nk, 0), dof(nl, 0));
                        let stride = band.row_stride();
                        let data = band.storage_mut();
                        for r in 0..3 {
                            let row = &mut data[at + r * (stride - 1)..][..3];
                            for (x, c) in row.iter_mut().zip(0..3) {
                                *x += b[(r, c)];
                            }
                        }
                    }
                }
            }
        }
    }
    f
}

/// Centrifugal forces of `spin` on the deformed radius, and their stiffness
/// `-df/dq` (each node's tributary area, as the energy weights it) added into
/// `tangent` where one is given.
pub fn spin(
    mesh: &Mesh,
    q: &[f64],
    spin: &Spin,
    mut tangent: Option<&mut StationMatrix>,
) -> Vec<f64> {
    let (n_xi, nd) = (mesh.grid.n_xi, mesh.n_dof());
    let density = spin.areal_mass * spin.omega * spin.omega;
    let mut f = vec![0.0; n_xi * nd];
    let radial = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
    for j in 0..n_xi {
        for (i, node) in mesh.nodes.iter().enumerate() {
            let area = node.r * node.ell * mesh.circ.dxi;
            let b = &mesh.frames[i];
            let k = j * nd + dof(i, 0);
            let u = b * Vector3::new(q[k], q[k + 1], q[k + 2]);
            let x_perp = Vector3::new(node.r + u[0], u[1], 0.0);
            let g = b.transpose() * x_perp * (density * area);
            let s = b.transpose() * radial * b * (-density * area);
            for r in 0..3 {
                f[k + r] += g[r];
            }
            let Some(t) = tangent.as_mut() else {
                continue;
            };
            for r in 0..3 {
                for c in 0..3 {
                    if s[(r, c)] != 0.0 {
                        t.add(j, 0, dof(i, r), dof(i, c), s[(r, c)]);
                    }
                }
            }
        }
    }
    f
}
