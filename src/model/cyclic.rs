//! Cyclic symmetry of a generated cod-end: every family is invariant under the rotation `R_c`
//! by `c` mesh columns (`2πc/N` about the x axis), so with a circular opening and loads of the
//! same symmetry (axial flow) its equilibrium is too. This is the problem of one sector, for any
//! mesh family and with the mesh-opening stiffness: the initial guess of the families the
//! diamond-only axisymmetric problem (`axisymmetric.rs`) does not cover.
//!
//! Unknowns: the position `p_s` of each free knot of mesh column 0 (3 each, rows ≥ 1; row 0 is
//! held on the circle) and the cod-end node's x. Knot `(s, c)` sits at `R_c p_s`. The energy
//! per sector is that of the twines whose upstream end is in column 0 and of the mesh corners at
//! column-0 knots, minus the work of the column-0 loads and of `1/N` of the cod-end node's: on
//! symmetric shapes `1/N` of the net's energy, so its stationary point is the symmetric
//! equilibrium. Gradient and Hessian are the net's element derivatives pulled back through the
//! rotations (`J_gᵀ g_g`, `J_gᵀ H_gh J_h`, `J` the rotation, or `e_x` for the cod-end node).
//! Model only: the scene drives it with its Newton (`scene/sector_guess.rs`).

use super::bending::KnotBending;
use super::energy::{twine_stiffness, SlackStiffness};
use super::law::TwineLaw;
use crate::net::Codend;
use nalgebra::{Matrix3, Vector3};
use std::cell::Cell;
use std::f64::consts::PI;

/// A node the sector's elements touch: its unknown group (None when held on the circle), its
/// mesh column, and where it is held.
#[derive(Clone, Copy, Debug)]
struct Touched {
    group: Option<usize>,
    column: usize,
    held_at: Vector3<f64>,
}

/// The one-sector problem of a generated cod-end with a circular opening of radius `radius`.
#[derive(Clone, Debug)]
pub struct CyclicSector {
    meshes_around: usize,
    law: TwineLaw,
    slack: SlackStiffness,
    /// Multiplier in (0, 1] of the slack-twine stiffness, lowered by the solver where the
    /// regularisation would be the only stiffness (as `TotalEnergy::set_slack_scale`).
    slack_scale: Cell<f64>,
    touched: Vec<Touched>,
    /// Rotation of each mesh column.
    rotations: Vec<Matrix3<f64>>,
    /// The sector's twines (touched-node ids, rest length m).
    twines: Vec<(usize, usize, f64)>,
    /// The sector's corners (touched-node ids), if the net has mesh-opening stiffness.
    bending: Option<KnotBending>,
    /// Free knots of column 0 (groups 0 .. S−1, full node ids); the cod-end node is group S.
    free: Vec<usize>,
    /// Per free knot of column 0, its load, N; the cod-end node's axial load (whole node), N.
    pub loads: Vec<Vector3<f64>>,
    pub codend_load: f64,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Per group, the higher groups it couples to with the offset of their rows in its columns.
    higher: Vec<Vec<(usize, usize)>>,
}

impl CyclicSector {
    /// The sector of `codend` (its opening replaced by the circle of `radius` m) under `law`
    /// with mesh-opening stiffness `opening_stiffness` (N·m/rad; 0: none); loads zero.
    pub fn new(
        codend: &Codend,
        radius: f64,
        law: TwineLaw,
        slack: SlackStiffness,
        opening_stiffness: f64,
    ) -> Self {
        let n = codend.spec.meshes_around;
        let q = codend.mesh.knots_per_column();
        let per_row = codend.knots_per_row();
        let codend_node = codend.codend_node;
        let in_column_0 = |i: usize| i != codend_node && codend.column(i) == 0;
        let free: Vec<usize> = (per_row..codend_node).filter(|&i| in_column_0(i)).collect();
        let group_of = |i: usize| -> Option<usize> {
            if i == codend_node {
                return Some(free.len());
            }
            if codend.row(i) == 0 {
                return None;
            }
            let representative = codend.row(i) * per_row + (i % per_row) % q;
            free.binary_search(&representative).ok()
        };
        let mut id = vec![usize::MAX; codend.net.nodes.len()];
        let mut touched = Vec::new();
        let mut touch = |i: usize| {
            if id[i] == usize::MAX {
                id[i] = touched.len();
                let u = codend.angle[i];
                touched.push(Touched {
                    group: group_of(i),
                    column: codend.column(i),
                    held_at: Vector3::new(0.0, (2.0 * PI * u).cos(), (2.0 * PI * u).sin()) * radius,
                });
            }
            id[i]
        };
        let twines: Vec<(usize, usize, f64)> = codend
            .net
            .twines
            .iter()
            .filter(|t| in_column_0(t.a))
            .map(|t| (touch(t.a), touch(t.b), t.rest_length))
            .collect();
        let bending = (opening_stiffness > 0.0).then(|| {
            let all = KnotBending::new(&codend.net, &codend.corners, opening_stiffness)
                .expect("the generator's corners name its own twines");
            let corners = all
                .corners()
                .iter()
                .filter(|c| in_column_0(c.knot))
                .map(|c| {
                    let mut local = *c;
                    local.knot = touch(c.knot);
                    local.ends = c.ends.map(&mut touch);
                    local
                })
                .collect();
            KnotBending::with_corners(opening_stiffness, corners)
        });
        let rotations = (0..n)
            .map(|c| {
                let (sin, cos) = (2.0 * PI * c as f64 / n as f64).sin_cos();
                Matrix3::new(1.0, 0.0, 0.0, 0.0, cos, -sin, 0.0, sin, cos)
            })
            .collect();
        let mut sector = CyclicSector {
            meshes_around: n,
            law,
            slack,
            slack_scale: Cell::new(1.0),
            touched,
            rotations,
            twines,
            bending,
            loads: vec![Vector3::zeros(); free.len()],
            codend_load: 0.0,
            free,
            col_ptr: Vec::new(),
            row_idx: Vec::new(),
            higher: Vec::new(),
        };
        sector.build_pattern();
        sector
    }

    /// Number of unknowns: 3 per free column-0 knot, and the cod-end node's x.
    pub fn dim(&self) -> usize {
        3 * self.free.len() + 1
    }

    /// Lower-triangle CSC pattern of the Hessian.
    pub fn pattern(&self) -> (&[usize], &[usize]) {
        (&self.col_ptr, &self.row_idx)
    }

    /// Unknowns of group `g` (the cod-end node's group has one).
    fn unknowns(&self, g: usize) -> std::ops::Range<usize> {
        3 * g..(3 * g + 3).min(self.dim())
    }

    /// The element node pairs whose stiffness couples groups (both orders).
    fn element_pairs(&self) -> Vec<(usize, usize)> {
        let mut pairs: Vec<(usize, usize)> = self.twines.iter().map(|&(a, b, _)| (a, b)).collect();
        if let Some(b) = &self.bending {
            for c in b.corners() {
                let nodes = [c.ends[0], c.ends[1], c.knot];
                for p in nodes {
                    pairs.extend(nodes.iter().map(|&q| (p, q)));
                }
            }
        }
        pairs
    }

    fn build_pattern(&mut self) {
        let groups = self.free.len() + 1;
        let mut higher: Vec<Vec<usize>> = vec![Vec::new(); groups];
        for (a, b) in self.element_pairs() {
            if let (Some(s), Some(t)) = (self.touched[a].group, self.touched[b].group) {
                if s != t {
                    higher[s.min(t)].push(s.max(t));
                }
            }
        }
        self.col_ptr = vec![0];
        self.higher = Vec::with_capacity(groups);
        for (t, h) in higher.iter_mut().enumerate() {
            h.sort_unstable();
            h.dedup();
            let mut offset = 0;
            let with_offsets: Vec<(usize, usize)> = h
                .iter()
                .map(|&s| {
                    let start = offset;
                    offset += self.unknowns(s).len();
                    (s, start)
                })
                .collect();
            for col in self.unknowns(t) {
                self.row_idx.extend(col..self.unknowns(t).end);
                for &s in h.iter() {
                    self.row_idx.extend(self.unknowns(s));
                }
                self.col_ptr.push(self.row_idx.len());
            }
            self.higher.push(with_offsets);
        }
    }

    /// `J` of a touched node: its column's rotation, or `[e_x 0 0]` for the cod-end node.
    fn jacobian(&self, node: &Touched, group: usize) -> Matrix3<f64> {
        if group == self.free.len() {
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        } else {
            self.rotations[node.column]
        }
    }

    /// Positions of the touched nodes for unknowns `z`, m.
    fn touched_positions(&self, z: &[f64]) -> Vec<Vector3<f64>> {
        self.touched
            .iter()
            .map(|node| match node.group {
                None => node.held_at,
                Some(g) if g == self.free.len() => Vector3::new(z[3 * g], 0.0, 0.0),
                Some(g) => {
                    self.rotations[node.column] * Vector3::new(z[3 * g], z[3 * g + 1], z[3 * g + 2])
                }
            })
            .collect()
    }

    fn load_work(&self, z: &[f64]) -> f64 {
        let knots: f64 = self
            .loads
            .iter()
            .enumerate()
            .map(|(g, f)| f.x * z[3 * g] + f.y * z[3 * g + 1] + f.z * z[3 * g + 2])
            .sum();
        knots + self.codend_load / self.meshes_around as f64 * z[self.dim() - 1]
    }

    /// Scales the slack-twine stiffness of later Hessians by `scale` ∈ (0, 1].
    pub fn set_slack_scale(&self, scale: f64) {
        self.slack_scale.set(scale.clamp(f64::MIN_POSITIVE, 1.0));
    }

    /// Energy per sector, J.
    pub fn value(&self, z: &[f64]) -> f64 {
        let x = self.touched_positions(z);
        let twines: f64 = self
            .twines
            .iter()
            .map(|&(a, b, l0)| l0 * self.law.energy((x[b] - x[a]).norm() / l0))
            .sum();
        let corners: f64 = self.bending.as_ref().map_or(0.0, |b| {
            b.corners()
                .iter()
                .map(|c| {
                    let (arm_a, arm_b) = (x[c.ends[0]] - x[c.knot], x[c.ends[1]] - x[c.knot]);
                    b.corner_energy(c, &arm_a, &arm_b)
                })
                .sum()
        });
        twines + corners - self.load_work(z)
    }

    /// Energy per sector and its gradient into `g`.
    pub fn value_gradient(&self, z: &[f64], g: &mut [f64]) -> f64 {
        let x = self.touched_positions(z);
        let mut force = vec![Vector3::zeros(); x.len()];
        let mut energy = 0.0;
        for &(a, b, l0) in &self.twines {
            let d = x[b] - x[a];
            let length = d.norm();
            let t = length / l0;
            if t > 1.0 {
                energy += l0 * self.law.energy(t);
                let pull = d * (self.law.tension(t) / length);
                force[b] += pull;
                force[a] -= pull;
            }
        }
        if let Some(b) = &self.bending {
            for c in b.corners() {
                let (arm_a, arm_b) = (x[c.ends[0]] - x[c.knot], x[c.ends[1]] - x[c.knot]);
                let (value, gradient) = b.corner_value_gradient(c, &arm_a, &arm_b);
                energy += value;
                if let Some([ga, gb]) = gradient {
                    force[c.ends[0]] += ga;
                    force[c.ends[1]] += gb;
                    force[c.knot] -= ga + gb;
                }
            }
        }
        g.iter_mut().for_each(|v| *v = 0.0);
        for (node, f) in self.touched.iter().zip(&force) {
            if let Some(group) = node.group {
                let pulled = self.jacobian(node, group).transpose() * f;
                for (k, unknown) in self.unknowns(group).enumerate() {
                    g[unknown] += pulled[k];
                }
            }
        }
        for (k, f) in self.loads.iter().enumerate() {
            for (j, unknown) in self.unknowns(k).enumerate() {
                g[unknown] -= f[j];
            }
        }
        g[self.dim() - 1] -= self.codend_load / self.meshes_around as f64;
        energy - self.load_work(z)
    }

    /// Hessian values in pattern order (slack twines regularised as in the full model).
    pub fn hessian_values(&self, z: &[f64], values: &mut [f64]) {
        values.iter_mut().for_each(|v| *v = 0.0);
        let x = self.touched_positions(z);
        for &(a, b, l0) in &self.twines {
            let scale = self.slack_scale.get();
            let block = twine_stiffness(&self.law, &self.slack, scale, &(x[b] - x[a]), l0);
            for (p, q, sign) in [(a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)] {
                self.add_block(values, p, q, &(block * sign));
            }
        }
        if let Some(b) = &self.bending {
            for c in b.corners() {
                let (arm_a, arm_b) = (x[c.ends[0]] - x[c.knot], x[c.ends[1]] - x[c.knot]);
                if let Some(stiffness) = b.corner_stiffness(c, &arm_a, &arm_b) {
                    let nodes = [c.ends[0], c.ends[1], c.knot];
                    for (p, &np) in nodes.iter().enumerate() {
                        for (q, &nq) in nodes.iter().enumerate() {
                            self.add_block(values, np, nq, &stiffness.blocks[p][q]);
                        }
                    }
                }
            }
        }
    }

    /// Adds `J_pᵀ H_pq J_q` (H_pq: rows of touched node p, columns of q) to the lower
    /// triangle; called for both orders of every pair, so blocks above the diagonal are skipped.
    fn add_block(&self, values: &mut [f64], p: usize, q: usize, block: &Matrix3<f64>) {
        let (Some(s), Some(t)) = (self.touched[p].group, self.touched[q].group) else {
            return;
        };
        if s < t {
            return;
        }
        let m = self.jacobian(&self.touched[p], s).transpose()
            * block
            * self.jacobian(&self.touched[q], t);
        let (rows, cols) = (self.unknowns(s).len(), self.unknowns(t).len());
        let offset = if s == t {
            0
        } else {
            let h = &self.higher[t];
            h[h.binary_search_by_key(&s, |&(g, _)| g).expect("coupled")].1
        };
        for j in 0..cols {
            let start = self.col_ptr[self.unknowns(t).start + j];
            for i in 0..rows {
                if s == t {
                    if i >= j {
                        values[start + i - j] += m[(i, j)];
                    }
                } else {
                    values[start + (cols - j) + offset + i] += m[(i, j)];
                }
            }
        }
    }

    /// Largest residual force of a knot, N: the gradient of a group is the force on one knot
    /// (the cod-end node's is `1/N` of its own).
    pub fn max_knot_force(&self, g: &[f64]) -> f64 {
        let last = self.dim() - 1;
        let mut worst = (g[last] * self.meshes_around as f64).abs();
        for f in g[..last].chunks_exact(3) {
            worst = worst.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt());
        }
        worst
    }

    /// The unknowns of the net at `positions` (its column-0 knots and cod-end node x).
    pub fn unknowns_of(&self, positions: &[Vector3<f64>], codend_node: usize) -> Vec<f64> {
        let mut z: Vec<f64> = self
            .free
            .iter()
            .flat_map(|&i| [positions[i].x, positions[i].y, positions[i].z])
            .collect();
        z.push(positions[codend_node].x);
        z
    }

    /// The whole net's positions for unknowns `z`: knot `(s, c)` at `R_c p_s`, row 0 on the
    /// circle, the cod-end node on the axis.
    pub fn expand(&self, codend: &Codend, z: &[f64]) -> Vec<Vector3<f64>> {
        let per_row = codend.knots_per_row();
        let q = codend.mesh.knots_per_column();
        let radius = self
            .touched
            .iter()
            .find(|t| t.group.is_none())
            .map_or(0.0, |t| t.held_at.norm());
        (0..codend.net.nodes.len())
            .map(|i| {
                if i == codend.codend_node {
                    return Vector3::new(z[self.dim() - 1], 0.0, 0.0);
                }
                let u = codend.angle[i];
                if codend.row(i) == 0 {
                    return Vector3::new(0.0, (2.0 * PI * u).cos(), (2.0 * PI * u).sin()) * radius;
                }
                let representative = codend.row(i) * per_row + (i % per_row) % q;
                let g = self
                    .free
                    .binary_search(&representative)
                    .expect("a column-0 knot");
                self.rotations[codend.column(i)]
                    * Vector3::new(z[3 * g], z[3 * g + 1], z[3 * g + 2])
            })
            .collect()
    }

    /// Sets the sector's loads from loads on the whole net (N per node, symmetric or nearly):
    /// per column-0 knot the mean over its row's images rotated back, and the cod-end node's x.
    pub fn set_loads_from(&mut self, codend: &Codend, per_node: &[Vector3<f64>]) {
        let per_row = codend.knots_per_row();
        let q = codend.mesh.knots_per_column();
        let n = self.meshes_around;
        for (g, &i) in self.free.iter().enumerate() {
            let row_start = codend.row(i) * per_row + (i % per_row);
            let sum: Vector3<f64> = (0..n)
                .map(|c| self.rotations[c].transpose() * per_node[row_start + c * q])
                .sum();
            self.loads[g] = sum / n as f64;
        }
        self.codend_load = per_node[codend.codend_node].x;
    }
}
