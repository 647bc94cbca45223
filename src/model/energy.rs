//! Total energy `I = Σ_twines l0 W(L/l0) [+ Σ_corners ½ k_b (θ − θ0)²] − Σ_free f·x` of a net
//! under dead loads, its gradient and its exact sparse Hessian, as functions of the
//! displacements `z` of the free nodes from a reference configuration (`x = x_ref + z`). The
//! bracket is the optional mesh-opening stiffness (`bending.rs`); without it nothing of it is
//! built or evaluated.
//!
//! Displacements rather than absolute coordinates: the twine vector is formed as the stored
//! reference difference plus a difference of small displacements, so rounding does not limit
//! the attainable residual force (~1e-10 N instead of ~1e-7 N on the paper net).
//!
//! Unknowns are ordered node by node (3 per free node, free nodes in increasing id). The Hessian
//! is given as the lower triangle of a CSC matrix with a fixed pattern: per column of a node, its
//! diagonal block first, then one 3-row block per neighbouring free node of higher index.
//! Neighbours are the ends of a twine and, with the mesh-opening stiffness only, the two far
//! ends of a corner's twines (neighbours of neighbours). The pattern, the twines' stiffness
//! blocks and the assembly are in `energy/hessian.rs`.

use super::bending::KnotBending;
use super::law::TwineLaw;
use crate::net::Net;
use nalgebra::Vector3;
use std::cell::Cell;

mod bending_terms;
mod fold;
mod hessian;
mod kinks;
mod linearised;
mod reduction;

pub use fold::Parity;
pub(crate) use hessian::twine_stiffness;
pub use hessian::HessianPattern;
use hessian::HessianSink;

/// The largest of non-negative values, 0 for none, NaN if any is NaN.
pub fn largest(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m, v| {
        if v.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(v)
        }
    })
}

/// Marker for a fixed node in the node → unknown map.
const FIXED: usize = usize::MAX;

/// Stiffness given to slack twines in the Hessian only (the energy and gradient stay exact),
/// so that Newton steps stay sane where a twine carries nothing: an axial stiffness and a
/// sideways pseudo-tension, both as fractions of `k_1`. Both vanish once the twine is taut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlackStiffness {
    /// Axial stiffness of a slack twine, as a fraction of `k_1 / l0`.
    pub axial_fraction: f64,
    /// Sideways pseudo-tension of a slack twine, as a fraction of `k_1` (N per N).
    pub sideways_fraction: f64,
}

impl Default for SlackStiffness {
    fn default() -> Self {
        SlackStiffness {
            axial_fraction: 1e-3,
            sideways_fraction: 1e-4,
        }
    }
}

/// Where a twine's 3×3 blocks go in the Hessian values.
#[derive(Clone, Copy, Debug)]
struct TwineSlot {
    /// Free-node index of the lower and higher free end, FIXED if the end is fixed.
    lo: usize,
    hi: usize,
    /// Position of `hi` among the higher neighbours of `lo` (when both are free).
    neighbour: usize,
}

/// Where a corner's 3×3 blocks go: the free-node index of its `[a end, b end, knot]` (FIXED
/// for a fixed node) and, for each pair with the first of higher index, the position of that
/// node among the higher neighbours of the second.
#[derive(Clone, Copy, Debug)]
struct CornerSlot {
    unknowns: [usize; 3],
    neighbour: [[usize; 3]; 3],
}

/// The mesh-opening stiffness inside the energy.
#[derive(Clone, Debug)]
struct Bending {
    knots: KnotBending,
    slots: Vec<CornerSlot>,
}

/// The total energy of one net topology. Build once per topology; set the reference
/// configuration and the loads before each solve.
#[derive(Clone, Debug)]
pub struct TotalEnergy {
    law: TwineLaw,
    slack: SlackStiffness,
    /// Unknown block index of each node, or FIXED.
    node_unknown: Vec<usize>,
    /// Node id of each free-node block.
    free_nodes: Vec<usize>,
    ends: Vec<(usize, usize)>,
    rest: Vec<f64>,
    /// Reference positions of all nodes, m.
    reference: Vec<Vector3<f64>>,
    /// Reference twine vectors `x_ref[b] − x_ref[a]`, m.
    twine_reference: Vec<Vector3<f64>>,
    /// Dead loads per free-node block, N.
    loads: Vec<Vector3<f64>>,
    pattern: HessianPattern,
    slots: Vec<TwineSlot>,
    /// Multiplier in (0, 1] of the slack-twine stiffness, lowered by the solver when the
    /// regularisation makes its steps too short (see [`TotalEnergy::set_slack_scale`]).
    slack_scale: Cell<f64>,
    /// The mesh-opening stiffness, if any (k_b > 0).
    bending: Option<Bending>,
    /// The reduction to mirror-symmetric displacements, when set (`fold.rs`): the unknowns,
    /// pattern, gradient and Hessian are then the reduced ones.
    fold: Option<Box<fold::Fold>>,
}

impl TotalEnergy {
    /// Sets up the unknowns and the Hessian pattern of `net`; the reference configuration is
    /// `net.nodes` and the loads are zero.
    pub fn new(net: &Net, law: TwineLaw, slack: SlackStiffness) -> Self {
        Self::build(net, law, slack, None)
    }

    /// As [`TotalEnergy::new`], with the mesh-opening stiffness `bending` added to the energy
    /// and the couplings of its corners to the pattern. With `k_b = 0` this is exactly
    /// [`TotalEnergy::new`]: the same pattern and no work per evaluation.
    pub fn with_bending(
        net: &Net,
        law: TwineLaw,
        slack: SlackStiffness,
        bending: KnotBending,
    ) -> Self {
        if bending.stiffness() == 0.0 {
            return Self::new(net, law, slack);
        }
        Self::build(net, law, slack, Some(bending))
    }

    fn build(
        net: &Net,
        law: TwineLaw,
        slack: SlackStiffness,
        bending: Option<KnotBending>,
    ) -> Self {
        let mut node_unknown = vec![FIXED; net.nodes.len()];
        let mut free_nodes = Vec::with_capacity(net.nodes.len());
        for (i, &fixed) in net.fixed.iter().enumerate() {
            if !fixed {
                node_unknown[i] = free_nodes.len();
                free_nodes.push(i);
            }
        }
        let nf = free_nodes.len();
        // Higher free neighbours of each free node, sorted and deduplicated.
        let mut higher: Vec<Vec<usize>> = vec![Vec::new(); nf];
        let mut couple = |fa: usize, fb: usize| {
            if fa != FIXED && fb != FIXED && fa != fb {
                higher[fa.min(fb)].push(fa.max(fb));
            }
        };
        for t in &net.twines {
            couple(node_unknown[t.a], node_unknown[t.b]);
        }
        let corner_nodes = |c: &super::bending::BentCorner| {
            [c.ends[0], c.ends[1], c.knot].map(|node| node_unknown[node])
        };
        if let Some(b) = &bending {
            for corner in b.corners() {
                let u = corner_nodes(corner);
                couple(u[0], u[1]);
                couple(u[0], u[2]);
                couple(u[1], u[2]);
            }
        }
        for h in higher.iter_mut() {
            h.sort_unstable();
            h.dedup();
        }
        let neighbour = |lo: usize, hi: usize| {
            higher[lo]
                .binary_search(&hi)
                .expect("pattern holds every coupling")
        };
        let dim = 3 * nf;
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (f, h) in higher.iter().enumerate() {
            for b in 0..3 {
                for a in b..3 {
                    row_idx.push(3 * f + a);
                }
                for &g in h {
                    row_idx.extend([3 * g, 3 * g + 1, 3 * g + 2]);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let slots = net
            .twines
            .iter()
            .map(|t| {
                let (fa, fb) = (node_unknown[t.a], node_unknown[t.b]);
                // FIXED is the largest index, so a fixed end is always `hi`.
                let (lo, hi) = (fa.min(fb), fa.max(fb));
                let neighbour = if lo != FIXED && hi != FIXED && lo != hi {
                    neighbour(lo, hi)
                } else {
                    0
                };
                TwineSlot { lo, hi, neighbour }
            })
            .collect();
        let bending = bending.map(|knots| {
            let slots = knots
                .corners()
                .iter()
                .map(|corner| {
                    let unknowns = corner_nodes(corner);
                    let mut slot = CornerSlot {
                        unknowns,
                        neighbour: [[0; 3]; 3],
                    };
                    for (p, &up) in unknowns.iter().enumerate() {
                        for (q, &uq) in unknowns.iter().enumerate() {
                            if up != FIXED && uq != FIXED && up > uq {
                                slot.neighbour[p][q] = neighbour(uq, up);
                            }
                        }
                    }
                    slot
                })
                .collect();
            Bending { knots, slots }
        });
        let mut energy = TotalEnergy {
            law,
            slack,
            node_unknown,
            free_nodes,
            ends: net.twines.iter().map(|t| (t.a, t.b)).collect(),
            rest: net.twines.iter().map(|t| t.rest_length).collect(),
            reference: Vec::new(),
            twine_reference: Vec::new(),
            loads: vec![Vector3::zeros(); nf],
            pattern: HessianPattern {
                dim,
                col_ptr,
                row_idx,
            },
            slots,
            slack_scale: Cell::new(1.0),
            bending,
            fold: None,
        };
        energy.set_reference(&net.nodes);
        energy
    }

    /// The mesh-opening stiffness in this energy, if any.
    pub fn bending(&self) -> Option<&KnotBending> {
        self.bending.as_ref().map(|b| &b.knots)
    }

    /// Number of unknowns: 3 × free nodes, or 3 × the reduced blocks when folded.
    pub fn dim(&self) -> usize {
        self.fold
            .as_ref()
            .map_or(3 * self.free_nodes.len(), |f| f.pattern.dim)
    }

    /// The twine law.
    pub fn law(&self) -> &TwineLaw {
        &self.law
    }

    /// Replaces the twine law (same topology).
    pub fn set_law(&mut self, law: TwineLaw) {
        self.law = law;
    }

    /// The Hessian pattern (fixed for the topology; the reduced one when folded).
    pub fn pattern(&self) -> &HessianPattern {
        self.fold.as_ref().map_or(&self.pattern, |f| &f.pattern)
    }

    /// Node ids of the free nodes, in the order of the full unknowns (see
    /// [`TotalEnergy::scatter`] and [`TotalEnergy::gather`] for the unknowns as they are).
    pub fn free_nodes(&self) -> &[usize] {
        &self.free_nodes
    }

    /// Sets the reference configuration (positions of all nodes, m): `z = 0` is this
    /// configuration, and the fixed nodes stay at their reference positions.
    pub fn set_reference(&mut self, positions: &[Vector3<f64>]) {
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        // The free nodes made exactly symmetric; the fixed ones stay where the opening puts
        // them (symmetric to rounding: a restored state is checked against them bit for bit).
        if let Some(f) = &self.fold {
            let unknown = &self.node_unknown;
            for mirror in &f.mirrors {
                mirror.symmetrise_where(&mut self.reference, |i| unknown[i] != FIXED);
            }
        }
        let positions = &self.reference;
        self.twine_reference.clear();
        self.twine_reference
            .extend(self.ends.iter().map(|&(a, b)| positions[b] - positions[a]));
    }

    /// Sets the dead loads from a per-node array, N (entries of fixed nodes are ignored).
    pub fn set_loads(&mut self, per_node: &[Vector3<f64>]) {
        for (f, &node) in self.free_nodes.iter().enumerate() {
            self.loads[f] = per_node[node];
        }
    }

    /// `−Σ f·x_ref` over the free nodes, J: added to [`TotalEnergy::value`] it gives the
    /// absolute total energy `I(x)`.
    pub fn value_offset(&self) -> f64 {
        -self
            .free_nodes
            .iter()
            .zip(&self.loads)
            .map(|(&node, f)| f.dot(&self.reference[node]))
            .sum::<f64>()
    }

    /// Sum of the loads on the free nodes, N.
    pub fn total_load(&self) -> Vector3<f64> {
        self.loads.iter().sum()
    }

    /// Positions of all nodes for displacements `z`, m.
    pub fn positions(&self, z: &[f64], out: &mut Vec<Vector3<f64>>) {
        match &self.fold {
            Some(fold) => fold.at(z, |full| self.full_positions(full, out)),
            None => self.full_positions(z, out),
        }
    }

    fn full_positions(&self, z: &[f64], out: &mut Vec<Vector3<f64>>) {
        out.clear();
        out.extend_from_slice(&self.reference);
        for (f, &node) in self.free_nodes.iter().enumerate() {
            out[node] += Vector3::new(z[3 * f], z[3 * f + 1], z[3 * f + 2]);
        }
    }

    #[inline]
    fn displacement(&self, z: &[f64], unknown: usize) -> Vector3<f64> {
        if unknown == FIXED {
            Vector3::zeros()
        } else {
            Vector3::new(z[3 * unknown], z[3 * unknown + 1], z[3 * unknown + 2])
        }
    }

    #[inline]
    fn twine_vector(&self, z: &[f64], k: usize) -> Vector3<f64> {
        let (a, b) = self.ends[k];
        self.twine_reference[k] + self.displacement(z, self.node_unknown[b])
            - self.displacement(z, self.node_unknown[a])
    }

    /// The unit direction of twine `k` at `z` (from its first end to its second).
    pub fn twine_direction(&self, z: &[f64], k: usize) -> Vector3<f64> {
        let d = self.twine_vector_at(z, k);
        d / d.norm()
    }

    /// Node ends `(a, b)` of twine `k`.
    pub fn twine_ends(&self, k: usize) -> (usize, usize) {
        self.ends[k]
    }

    /// `I(z) − I(0)`'s load part dropped to a constant: `Σ l0 W(L/l0) − Σ f·z`, J.
    pub fn value(&self, z: &[f64]) -> f64 {
        match &self.fold {
            Some(fold) => fold.at(z, |full| self.full_value(full)),
            None => self.full_value(z),
        }
    }

    /// The value at full displacements `z` (folded: `z` symmetric, each mirror pair of twines
    /// evaluated once, see [`TotalEnergy::for_each_twine`]; likewise below).
    fn full_value(&self, z: &[f64]) -> f64 {
        let mut elastic = 0.0;
        self.for_each_twine(|k, weight| {
            let l0 = self.rest[k];
            elastic += weight * (l0 * self.law.energy(self.twine_vector(z, k).norm() / l0));
        });
        if let Some(b) = &self.bending {
            for corner in b.knots.corners() {
                let [a, c] = KnotBending::arms(corner, |t| self.twine_vector(z, t));
                elastic += b.knots.corner_energy(corner, &a, &c);
            }
        }
        elastic - self.load_work(z)
    }

    fn load_work(&self, z: &[f64]) -> f64 {
        self.loads
            .iter()
            .enumerate()
            .map(|(f, l)| l.x * z[3 * f] + l.y * z[3 * f + 1] + l.z * z[3 * f + 2])
            .sum()
    }

    /// Value (as [`TotalEnergy::value`]) and gradient `∂I/∂z` (N) into `grad`.
    pub fn value_gradient(&self, z: &[f64], grad: &mut [f64]) -> f64 {
        match &self.fold {
            Some(fold) => fold.gradient(z, grad, |full, g| self.full_value_gradient(full, g)),
            None => self.full_value_gradient(z, grad),
        }
    }

    fn full_value_gradient(&self, z: &[f64], grad: &mut [f64]) -> f64 {
        for (f, l) in self.loads.iter().enumerate() {
            grad[3 * f] = -l.x;
            grad[3 * f + 1] = -l.y;
            grad[3 * f + 2] = -l.z;
        }
        let mut elastic = 0.0;
        self.for_each_twine(|k, weight| {
            let l0 = self.rest[k];
            let d = self.twine_vector(z, k);
            let length = d.norm();
            let t = length / l0;
            if t <= 1.0 {
                return;
            }
            elastic += weight * (l0 * self.law.energy(t));
            // ∂e/∂x_b = T d/L, ∂e/∂x_a = −T d/L
            let force = d * (self.law.tension(t) / length) * weight;
            let (a, b) = self.ends[k];
            for (node, sign) in [(b, 1.0), (a, -1.0)] {
                let u = self.node_unknown[node];
                if u != FIXED {
                    grad[3 * u] += sign * force.x;
                    grad[3 * u + 1] += sign * force.y;
                    grad[3 * u + 2] += sign * force.z;
                }
            }
        });
        if let Some(b) = &self.bending {
            elastic += self.add_bending_gradient(b, z, grad);
        }
        elastic - self.load_work(z)
    }

    /// Largest nodal residual force `max_i |∂I/∂x_i|` of a gradient, N; NaN if any component
    /// is (`f64::max` would drop it, and a NaN residual would pass for converged).
    pub fn max_nodal_force(grad: &[f64]) -> f64 {
        largest(
            grad.chunks_exact(3)
                .map(|g| (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt()),
        )
    }

    /// Scales the slack-twine stiffness of later Hessians by `scale` ∈ (0, 1] (1: as set in
    /// [`SlackStiffness`]). Where twines stay slack at the solution the regularisation is the
    /// only stiffness in some directions and makes Newton steps too short; scaling it down
    /// there restores fast convergence.
    pub fn set_slack_scale(&self, scale: f64) {
        self.slack_scale.set(scale.clamp(f64::MIN_POSITIVE, 1.0));
    }

    /// The current multiplier of the slack-twine stiffness (see [`TotalEnergy::set_slack_scale`]).
    pub fn slack_scale(&self) -> f64 {
        self.slack_scale.get()
    }

    /// The unknown that full unknown `full` (`3 ×` a free node's block index + coordinate)
    /// is as the energy has them, and its sign: itself, or on a folded energy its orbit's
    /// representative's with the sign of the active parity's mirror image (`None`: a
    /// component the fold holds at 0). The map `P` of `Pᵀ H P`, for assembling other
    /// matrices on the unknowns (the Morison Jacobian, `scene/jacobian_lu.rs`).
    pub fn reduced_unknown(&self, full: usize) -> Option<(usize, f64)> {
        match &self.fold {
            Some(f) => f.reduced(full),
            None => Some((full, 1.0)),
        }
    }

    /// Free-node block index of a node, if it is free.
    pub fn unknown_of(&self, node: usize) -> Option<usize> {
        let u = self.node_unknown[node];
        (u != FIXED).then_some(u)
    }
}
