//! The energy on the mirror-symmetric displacements only: a scene that keeps the net's mirror
//! symmetry in z = 0 (`net::Mirror`) solves for one node of each mirror pair and for the
//! in-plane motion of the nodes on the plane — half the unknowns, a factorisation several times
//! cheaper — while the energy, its gradient and its Hessian stay those of the whole net.
//!
//! With `P` the map from reduced to full displacements (`z = P y`: a pair's second node moves
//! as the mirror image of the first, a node on the plane keeps z = 0), the reduced energy is
//! `E(P y)`, its gradient `Pᵀ ∇E` and its Hessian `Pᵀ H P`, exactly (the chain rule, not an
//! approximation): every minimiser and the corrector work on it unchanged. The z unknown of a
//! node on the plane maps to nothing; it is kept (so that every node is a block of three) with
//! a zero gradient and its own diagonal entry of `H` alone, so it stays at 0.
//!
//! The stopping measure is the largest nodal force of the whole net: a pair's reduced force is
//! the sum of two mirror-image forces of equal size, so it is halved.

use super::{HessianPattern, HessianSink, TotalEnergy, FIXED};
use crate::net::Mirror;
use nalgebra::Vector3;
use std::cell::RefCell;
use std::cmp::Ordering;

/// Which half of the displacements the unknowns are: those the mirror keeps (`Even`: the
/// equilibrium of a symmetric scene and its motion under symmetric input changes) or those it
/// reverses (`Odd`: the motion under a flow across the plane, d/d flow.z, at a symmetric
/// equilibrium). At a symmetric point the Hessian and the load Jacobian map each half onto
/// itself, so a linear solve splits exactly into one per half.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parity {
    Even,
    Odd,
}

/// The reduced Hessian values as the sink of a full assembly (see [`Fold::hessian`]).
pub(super) struct FoldedValues<'a> {
    values: &'a mut [f64],
    places: &'a [usize],
    factors: &'a [f64],
}

impl HessianSink for FoldedValues<'_> {
    #[inline]
    fn add(&mut self, entry: usize, value: f64) {
        self.values[self.places[entry]] += self.factors[entry] * value;
    }
}

/// The reduction of one energy's unknowns to its mirror-symmetric ones.
#[derive(Clone, Debug)]
pub(super) struct Fold {
    /// Reduced unknown of each full unknown.
    target: Vec<usize>,
    /// Sign of each full unknown in terms of its reduced one, per parity: 1, −1 (even: a
    /// pair's second z; odd: its second x and y), or 0 (held at 0 on the plane: even, a plane
    /// node's z; odd, its x and y).
    signs: [Vec<f64>; 2],
    /// The active parity's index in `signs` and `factors`.
    parity: usize,
    /// Nodes each reduced block stands for (2 for a pair, 1 on the plane).
    multiplicity: Vec<f64>,
    /// Lower-triangle pattern of the reduced Hessian (same layout as the full one).
    pub pattern: HessianPattern,
    /// Where each stored full Hessian entry goes in the reduced values, and with what factor
    /// per parity (0: nowhere).
    places: Vec<usize>,
    factors: [Vec<f64>; 2],
    /// Scratch: full displacements and gradient.
    full_z: RefCell<Vec<f64>>,
    full_g: RefCell<Vec<f64>>,
    /// The node map, for symmetrising references.
    pub mirror: Mirror,
    /// The twines an evaluation runs over, with their weights: one of each mirror pair of
    /// twines, counted twice, and once each twine the mirror maps onto itself (at a symmetric
    /// point a pair's two twines add the same to every folded quantity).
    pub twines: Vec<(usize, f64)>,
}

impl Fold {
    /// The fold of the unknowns `node_unknown` / `free_nodes` (3 per free node) with the full
    /// Hessian pattern `full` under `mirror`, for the twines of node ends `ends` and rest
    /// lengths `rest`.
    pub fn new(
        mirror: &Mirror,
        node_unknown: &[usize],
        free_nodes: &[usize],
        full: &HessianPattern,
        ends: &[(usize, usize)],
        rest: &[f64],
    ) -> Fold {
        let nf = free_nodes.len();
        // Reduced block of each full block: the pair's lower block is its representative.
        let mut block = vec![FIXED; nf];
        let mut multiplicity = Vec::with_capacity(nf / 2 + 1);
        for (f, &node) in free_nodes.iter().enumerate() {
            let g = node_unknown[mirror.image(node)];
            if g >= f {
                block[f] = multiplicity.len();
                multiplicity.push(if g == f { 1.0 } else { 2.0 });
            }
        }
        let mut target = vec![0; 3 * nf];
        let mut signs = [vec![0.0; 3 * nf], vec![0.0; 3 * nf]];
        for (f, &node) in free_nodes.iter().enumerate() {
            let g = node_unknown[mirror.image(node)];
            let r = block[f.min(g)];
            for c in 0..3 {
                target[3 * f + c] = 3 * r + c;
                // The mirror reverses z; an odd motion is reversed by it.
                let reversed = c == 2;
                for (parity, sign) in signs.iter_mut().enumerate() {
                    let flips = reversed != (parity == 1);
                    sign[3 * f + c] = match (g == f, g > f, flips) {
                        (true, _, true) => 0.0,
                        (false, false, true) => -1.0,
                        _ => 1.0,
                    };
                }
            }
        }
        let nr = multiplicity.len();
        let reduced = |f: usize| target[3 * f] / 3;
        // The full pattern's layout (`HessianPattern`): a block's first column holds its
        // diagonal block's three rows, then three rows per higher neighbour block.
        let neighbours = |f: usize| {
            full.row_idx[full.col_ptr[3 * f] + 3..full.col_ptr[3 * f + 1]]
                .iter()
                .step_by(3)
                .map(|&i| i / 3)
        };
        let mut higher: Vec<Vec<usize>> = vec![Vec::new(); nr];
        for f in 0..nf {
            let rf = reduced(f);
            for g in neighbours(f) {
                let rg = reduced(g);
                if rf != rg {
                    higher[rf.min(rg)].push(rf.max(rg));
                }
            }
        }
        let dim = 3 * nr;
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (r, h) in higher.iter_mut().enumerate() {
            h.sort_unstable();
            h.dedup();
            for b in 0..3 {
                row_idx.extend((b..3).map(|a| 3 * r + a));
                for &g in h.iter() {
                    row_idx.extend([3 * g, 3 * g + 1, 3 * g + 2]);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let index_in = |list: &[usize], r: usize| {
            list.binary_search(&r)
                .expect("the reduced pattern holds every coupling")
        };
        let entries = full.row_idx.len();
        let mut places = Vec::with_capacity(entries);
        let mut factors = [Vec::with_capacity(entries), Vec::with_capacity(entries)];
        let mut push = |place: usize, i: usize, j: usize, same: bool| {
            places.push(place);
            for (factor, sign) in factors.iter_mut().zip(&signs) {
                let product = sign[i] * sign[j];
                factor.push(if i == j {
                    // A component held on the plane keeps its own diagonal entry alone.
                    1.0
                } else if same {
                    // The entry and its transpose both land on the diagonal.
                    2.0 * product
                } else {
                    product
                });
            }
        };
        // Full entries in their stored order, each placed by the block layout of both
        // patterns (one search per coupled block pair, not per entry).
        let mut couplings: Vec<(usize, usize, Ordering, usize)> = Vec::new();
        for f in 0..nf {
            let rf = reduced(f);
            couplings.clear();
            couplings.extend(neighbours(f).map(|g| {
                let rg = reduced(g);
                let order = rg.cmp(&rf);
                let at = match order {
                    Ordering::Greater => index_in(&higher[rf], rg),
                    Ordering::Less => index_in(&higher[rg], rf),
                    Ordering::Equal => 0,
                };
                (g, rg, order, at)
            }));
            for b in 0..3 {
                let j = 3 * f + b;
                debug_assert_eq!(
                    full.col_ptr[j + 1] - full.col_ptr[j],
                    3 - b + 3 * couplings.len()
                );
                for a in b..3 {
                    push(col_ptr[3 * rf + b] + (a - b), 3 * f + a, j, a == b);
                }
                for &(g, rg, order, at) in &couplings {
                    for a in 0..3 {
                        let place = match order {
                            Ordering::Equal => {
                                let (hi, lo) = (a.max(b), a.min(b));
                                col_ptr[3 * rf + lo] + (hi - lo)
                            }
                            Ordering::Greater => col_ptr[3 * rf + b] + (3 - b) + 3 * at + a,
                            Ordering::Less => col_ptr[3 * rg + a] + (3 - a) + 3 * at + b,
                        };
                        push(place, 3 * g + a, j, order == Ordering::Equal && a == b);
                    }
                }
            }
        }
        Fold {
            target,
            signs,
            parity: 0,
            multiplicity,
            pattern: HessianPattern {
                dim,
                col_ptr,
                row_idx,
            },
            places,
            factors,
            full_z: RefCell::new(vec![0.0; 3 * nf]),
            full_g: RefCell::new(vec![0.0; 3 * nf]),
            mirror: mirror.clone(),
            twines: representative_twines(mirror, ends, rest),
        }
    }

    /// Makes `parity` the active half.
    pub fn set_parity(&mut self, parity: Parity) {
        self.parity = parity as usize;
    }

    fn sign(&self) -> &[f64] {
        &self.signs[self.parity]
    }

    /// `full = P y`.
    pub fn expand(&self, y: &[f64], full: &mut [f64]) {
        for ((f, &t), &s) in full.iter_mut().zip(&self.target).zip(self.sign()) {
            *f = s * y[t];
        }
    }

    /// `y += scale Pᵀ full`.
    pub fn add_folded(&self, full: &[f64], scale: f64, y: &mut [f64]) {
        for ((f, &t), &s) in full.iter().zip(&self.target).zip(self.sign()) {
            y[t] += scale * s * f;
        }
    }

    /// `y += scale Pᵀ f` for the per-node forces `per_node` of the free nodes `free_nodes`
    /// (in full unknown order).
    pub fn add_folded_nodal(
        &self,
        free_nodes: &[usize],
        per_node: &[Vector3<f64>],
        scale: f64,
        y: &mut [f64],
    ) {
        for (f, &node) in free_nodes.iter().enumerate() {
            for (c, &force) in per_node[node].iter().enumerate() {
                let k = 3 * f + c;
                y[self.target[k]] += scale * self.sign()[k] * force;
            }
        }
    }

    /// Runs `full(z, g)` on the expanded `y` and folds its gradient into `grad`.
    pub fn gradient<R>(
        &self,
        y: &[f64],
        grad: &mut [f64],
        full: impl FnOnce(&[f64], &mut [f64]) -> R,
    ) -> R {
        let mut z = self.full_z.borrow_mut();
        let mut g = self.full_g.borrow_mut();
        self.expand(y, &mut z);
        let result = full(&z, &mut g);
        grad.iter_mut().for_each(|v| *v = 0.0);
        self.add_folded(&g, 1.0, grad);
        result
    }

    /// Runs `full(z)` on the expanded `y`.
    pub fn at<R>(&self, y: &[f64], full: impl FnOnce(&[f64]) -> R) -> R {
        let mut z = self.full_z.borrow_mut();
        self.expand(y, &mut z);
        full(&z)
    }

    /// Runs `assemble(z, sink)` on the expanded `y`, each full Hessian entry it adds going
    /// straight to its place in `values` (reduced pattern) times its factor: the folded
    /// Hessian `Pᵀ H P` without the full one.
    pub fn hessian(
        &self,
        y: &[f64],
        values: &mut [f64],
        assemble: impl FnOnce(&[f64], &mut FoldedValues<'_>),
    ) {
        let mut z = self.full_z.borrow_mut();
        self.expand(y, &mut z);
        values.iter_mut().for_each(|v| *v = 0.0);
        let mut sink = FoldedValues {
            values,
            places: &self.places,
            factors: &self.factors[self.parity],
        };
        assemble(&z, &mut sink);
    }

    /// The largest nodal force of the whole net from a reduced gradient, N (NaN if any is).
    pub fn largest_nodal_force(&self, grad: &[f64]) -> f64 {
        super::largest(
            grad.chunks_exact(3)
                .zip(&self.multiplicity)
                .map(|(g, m)| (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() / m),
        )
    }
}

/// One twine of each mirror pair (the lower index) with weight 2, and each twine the mirror
/// maps onto itself (on the plane, or across it) with weight 1, in increasing order, for the
/// twines of node ends `ends` and rest lengths `rest`. Twines with the same two ends (the
/// last row's two twines into the cod-end node) are told apart by rank: the i-th twine (by
/// index) of the ends (a, b) and rest length l maps to the i-th of (σa, σb) and l. A twine
/// whose image is no twine cannot occur (`Mirror::of` checks the net maps onto itself).
fn representative_twines(
    mirror: &Mirror,
    ends: &[(usize, usize)],
    rest: &[f64],
) -> Vec<(usize, f64)> {
    let key = |a: usize, b: usize, l: f64| (a.min(b), a.max(b), l.to_bits());
    // (ends, rest length, index), sorted: a group of equal keys is contiguous, by index.
    let mut sorted: Vec<((usize, usize, u64), usize)> = ends
        .iter()
        .zip(rest)
        .enumerate()
        .map(|(k, (&(a, b), &l))| (key(a, b, l), k))
        .collect();
    sorted.sort_unstable();
    let first_of = |group: (usize, usize, u64)| sorted.partition_point(|(g, _)| *g < group);
    ends.iter()
        .zip(rest)
        .enumerate()
        .filter_map(|(k, (&(a, b), &l))| {
            let own = key(a, b, l);
            let rank = sorted
                .binary_search(&(own, k))
                .expect("every twine is in the list")
                - first_of(own);
            let image = key(mirror.image(a), mirror.image(b), l);
            let (at, other) = sorted[first_of(image) + rank];
            assert_eq!(at, image, "the mirror maps every twine onto a twine");
            match other.cmp(&k) {
                Ordering::Greater => Some((k, 2.0)),
                Ordering::Equal => Some((k, 1.0)),
                Ordering::Less => None,
            }
        })
        .collect()
}

/// The reduction as the energy's interface: the unknowns' map to nodes and their measure.
impl TotalEnergy {
    /// Restricts the unknowns to the displacements that keep `mirror`'s symmetry (`Some`: the
    /// scene keeps it; the reference is then symmetrised when set) or lifts the restriction
    /// (`None`). `mirror` must be a symmetry of this energy's net (`Mirror::of`).
    pub fn set_mirror(&mut self, mirror: Option<&Mirror>) {
        self.fold = mirror.map(|m| {
            Box::new(Fold::new(
                m,
                &self.node_unknown,
                &self.free_nodes,
                &self.pattern,
                &self.ends,
                &self.rest,
            ))
        });
        if self.fold.is_some() {
            let reference = std::mem::take(&mut self.reference);
            self.set_reference(&reference);
        }
    }

    /// Whether the unknowns are the mirror-symmetric ones (see [`TotalEnergy::set_mirror`]).
    pub fn is_folded(&self) -> bool {
        self.fold.is_some()
    }

    /// Makes the unknowns of a folded energy the half of the displacements of `parity`
    /// (`Even` after [`TotalEnergy::set_mirror`]); the pattern is the same for both. No effect
    /// unfolded.
    pub fn set_parity(&mut self, parity: Parity) {
        if let Some(f) = self.fold.as_mut() {
            f.set_parity(parity);
        }
    }

    /// Bytes the reduction of [`TotalEnergy::set_mirror`] takes, known before it is built:
    /// per full unknown its reduced index, two signs, full displacement, gradient and at most
    /// one reduced column start and node image (7 words); per stored Hessian entry its place,
    /// two factors and at most one reduced row index (4 words); per twine at most its index
    /// and weight, and its sorted ends with its index while they are built (5 words).
    pub fn fold_bytes(&self) -> usize {
        let word = std::mem::size_of::<f64>();
        let (unknowns, entries) = (3 * self.free_nodes.len(), self.pattern.row_idx.len());
        word.saturating_mul(7)
            .saturating_mul(unknowns)
            .saturating_add(word.saturating_mul(4).saturating_mul(entries))
            .saturating_add(word.saturating_mul(6).saturating_mul(self.ends.len()))
    }

    /// Calls `each(k, weight)` for the twines an evaluation runs over: every twine with weight
    /// 1, or, folded, the representatives of the mirror pairs (`Fold::twines`).
    #[inline]
    pub(super) fn for_each_twine(&self, mut each: impl FnMut(usize, f64)) {
        match &self.fold {
            Some(fold) => fold.twines.iter().for_each(|&(k, w)| each(k, w)),
            None => (0..self.ends.len()).for_each(|k| each(k, 1.0)),
        }
    }

    /// Sets `out[node]` (m) of every free node to its displacement in the unknowns `v`.
    pub fn scatter(&self, v: &[f64], out: &mut [Vector3<f64>]) {
        let put = |z: &[f64], out: &mut [Vector3<f64>]| {
            for (f, &node) in self.free_nodes.iter().enumerate() {
                out[node] = Vector3::new(z[3 * f], z[3 * f + 1], z[3 * f + 2]);
            }
        };
        match &self.fold {
            Some(fold) => fold.at(v, |z| put(z, out)),
            None => put(v, out),
        }
    }

    /// Adds `scale` × the per-node forces `per_node` (N) of the free nodes to `out`, in the
    /// unknowns' coordinates (folded: the forces' share on the symmetric displacements).
    pub fn gather(&self, per_node: &[Vector3<f64>], scale: f64, out: &mut [f64]) {
        match &self.fold {
            Some(fold) => fold.add_folded_nodal(&self.free_nodes, per_node, scale, out),
            None => {
                for (f, &node) in self.free_nodes.iter().enumerate() {
                    for c in 0..3 {
                        out[3 * f + c] += scale * per_node[node][c];
                    }
                }
            }
        }
    }

    /// The stopping measure of a gradient in the unknowns: the largest nodal force of the
    /// whole net, N (see [`TotalEnergy::max_nodal_force`]; folded, a pair's share halved).
    pub fn nodal_force_measure(&self, grad: &[f64]) -> f64 {
        match &self.fold {
            Some(fold) => fold.largest_nodal_force(grad),
            None => Self::max_nodal_force(grad),
        }
    }
}
