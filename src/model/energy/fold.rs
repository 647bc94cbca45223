//! The energy on the mirror-symmetric displacements only: a scene that keeps the net's mirror
//! symmetry in z = 0 (`net::Mirror`) solves for one node of each mirror pair and for the
//! in-plane motion of the nodes on the plane — half the unknowns, a factorisation several times
//! cheaper — while the energy, its gradient and its Hessian stay those of the whole net. A
//! scene that also keeps the mirror in y = 0 (the diamond net with an even number of meshes
//! around, an opening and a flow symmetric in both planes: the axial flow on an ellipse) solves
//! for one node of each orbit of the two mirrors: a quarter of the unknowns.
//!
//! With `P` the map from reduced to full displacements (`z = P y`: a node moves as the mirror
//! image of its orbit's representative, a node on a plane keeps its coordinate across it at
//! 0), the reduced energy is `E(P y)`, its gradient `Pᵀ ∇E` and its Hessian `Pᵀ H P`, exactly
//! (the chain rule, not an approximation): every minimiser and the corrector work on it
//! unchanged. A component held at 0 on a plane maps to nothing; it is kept (so that every node
//! is a block of three) with a zero gradient and its own diagonal entries of `H` alone, so it
//! stays at 0.
//!
//! The stopping measure is the largest nodal force of the whole net: an orbit's reduced force
//! is the sum of its nodes' mirror-image forces of equal size, so it is divided by their number.

use super::{HessianPattern, HessianSink, FIXED};
use crate::net::Mirror;
use nalgebra::Vector3;
use std::cell::RefCell;
use std::cmp::Ordering;

/// Which part of the displacements the unknowns are: those every mirror of the fold keeps
/// (`Even`: the equilibrium of a symmetric scene and its motion under symmetric input
/// changes), those the mirror in z = 0 reverses (`Odd`: the motion under a flow across that
/// plane, d/d flow.z, at a symmetric equilibrium) or those the mirror in y = 0 reverses
/// (`OddInY`: d/d flow.y), each kept by the other mirror if the fold has both. At a symmetric
/// point the Hessian and the load Jacobian map each part onto itself, so a linear solve splits
/// exactly into one per part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parity {
    Even,
    Odd,
    OddInY,
}

impl Parity {
    /// The coordinate of the mirror that reverses the displacements of this parity (none for
    /// `Even`).
    pub fn reversed_axis(self) -> Option<usize> {
        match self {
            Parity::Even => None,
            Parity::Odd => Some(2),
            Parity::OddInY => Some(1),
        }
    }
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
    /// Sign of each full unknown in terms of its reduced one, per parity the fold has (see
    /// `parities`): 1, −1 (a mirror image's reversed component), or 0 (held at 0 on a plane).
    signs: Vec<Vec<f64>>,
    /// The parities the fold has (`Even`, and the odd part of each of its mirrors), in the
    /// order of `signs` and `factors`.
    parities: Vec<Parity>,
    /// The active parity's index in `signs` and `factors`.
    parity: usize,
    /// Nodes each reduced block stands for (4, 2 or 1: the size of its orbit).
    multiplicity: Vec<f64>,
    /// Lower-triangle pattern of the reduced Hessian (same layout as the full one).
    pub pattern: HessianPattern,
    /// Where each stored full Hessian entry goes in the reduced values, and with what factor
    /// per parity (0: nowhere).
    places: Vec<usize>,
    factors: Vec<Vec<f64>>,
    /// Scratch: full displacements and gradient.
    full_z: RefCell<Vec<f64>>,
    full_g: RefCell<Vec<f64>>,
    /// The node maps (one or two commuting mirrors), for symmetrising references.
    pub mirrors: Vec<Mirror>,
    /// The twines an evaluation runs over, with their weights: one of each orbit of twines
    /// under the mirrors, counted as many times as the orbit has twines (at a symmetric point
    /// an orbit's twines add the same to every folded quantity).
    pub twines: Vec<(usize, f64)>,
}

/// The group the mirrors generate, its elements numbered by the set of mirrors composed (bit
/// `m` of an element: mirror `m` applied).
struct Group<'a> {
    mirrors: &'a [Mirror],
}

impl Fold {
    /// The reduced unknown of full unknown `k` and its sign in the active parity (`None`: held
    /// at 0 on a plane).
    pub(super) fn reduced(&self, k: usize) -> Option<(usize, f64)> {
        let s = self.signs[self.parity][k];
        (s != 0.0).then_some((self.target[k], s))
    }
}

impl Group<'_> {
    fn elements(&self) -> usize {
        1 << self.mirrors.len()
    }

    /// The image of node `i` under element `g`.
    fn image(&self, g: usize, mut i: usize) -> usize {
        for (m, mirror) in self.mirrors.iter().enumerate() {
            if g & (1 << m) != 0 {
                i = mirror.image(i);
            }
        }
        i
    }

    /// The sign element `g` gives coordinate `c` of a displacement of `parity`: −1 where it
    /// reverses the coordinate (a mirror across it) or the parity (the mirror the parity is
    /// odd under), but not both.
    fn sign(&self, g: usize, c: usize, parity: Parity) -> f64 {
        let mut sign = 1.0;
        for (m, mirror) in self.mirrors.iter().enumerate() {
            if g & (1 << m) != 0 {
                if mirror.axis() == c {
                    sign = -sign;
                }
                if parity.reversed_axis() == Some(mirror.axis()) {
                    sign = -sign;
                }
            }
        }
        sign
    }
}

impl Fold {
    /// The fold of the unknowns `node_unknown` / `free_nodes` (3 per free node) with the full
    /// Hessian pattern `full` under `mirrors` (one, or two commuting ones in different planes),
    /// for the twines of node ends `ends` and rest lengths `rest`.
    pub fn new(
        mirrors: &[Mirror],
        node_unknown: &[usize],
        free_nodes: &[usize],
        full: &HessianPattern,
        ends: &[(usize, usize)],
        rest: &[f64],
    ) -> Fold {
        assert!(
            (1..=2).contains(&mirrors.len()),
            "a fold under one or two mirrors"
        );
        let group = Group { mirrors };
        let parities: Vec<Parity> = [Parity::Even, Parity::Odd, Parity::OddInY]
            .into_iter()
            .filter(|p| {
                p.reversed_axis()
                    .is_none_or(|axis| mirrors.iter().any(|m| m.axis() == axis))
            })
            .collect();
        let nf = free_nodes.len();
        // The full block of a node's orbit representative: the orbit's lowest.
        let representative = |f: usize| {
            (0..group.elements())
                .map(|g| node_unknown[group.image(g, free_nodes[f])])
                .min()
                .expect("the identity is an element")
        };
        // Reduced block of each full block: its orbit's representative's.
        let mut block = vec![FIXED; nf];
        let mut multiplicity = Vec::with_capacity(nf / 2 + 1);
        for f in 0..nf {
            if representative(f) == f {
                block[f] = multiplicity.len();
                let mut orbit: Vec<usize> = (0..group.elements())
                    .map(|g| group.image(g, free_nodes[f]))
                    .collect();
                orbit.sort_unstable();
                orbit.dedup();
                multiplicity.push(orbit.len() as f64);
            }
        }
        let mut target = vec![0; 3 * nf];
        let mut signs = vec![vec![0.0; 3 * nf]; parities.len()];
        for (f, &node) in free_nodes.iter().enumerate() {
            let r = representative(f);
            let from = free_nodes[r];
            // The element taking the representative to this node, and those that keep it.
            let to = (0..group.elements())
                .find(|&g| group.image(g, from) == node)
                .expect("a node is in its representative's orbit");
            let keeping: Vec<usize> = (1..group.elements())
                .filter(|&g| group.image(g, from) == from)
                .collect();
            for c in 0..3 {
                target[3 * f + c] = 3 * block[r] + c;
                for (sign, &parity) in signs.iter_mut().zip(&parities) {
                    // A component some element keeping the node would reverse is 0.
                    let held = keeping.iter().any(|&g| group.sign(g, c, parity) < 0.0);
                    sign[3 * f + c] = if held { 0.0 } else { group.sign(to, c, parity) };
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
        let mut factors = vec![Vec::with_capacity(entries); parities.len()];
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
            parities,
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
            mirrors: mirrors.to_vec(),
            twines: representative_twines(&group, ends, rest),
        }
    }

    /// Makes `parity` the active part; it must be one the fold has (a mirror of the fold
    /// reverses it).
    pub fn set_parity(&mut self, parity: Parity) {
        self.parity = self
            .parities
            .iter()
            .position(|&p| p == parity)
            .expect("a parity of the fold's mirrors");
    }

    /// Whether one of the fold's mirrors reverses coordinate `axis`.
    pub fn has_mirror(&self, axis: usize) -> bool {
        self.mirrors.iter().any(|m| m.axis() == axis)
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

    /// `y += Pᵀ f` for the force `force` on free node block `f` alone.
    pub fn add_folded_block(&self, f: usize, force: &Vector3<f64>, y: &mut [f64]) {
        for (c, &v) in force.iter().enumerate() {
            let k = 3 * f + c;
            y[self.target[k]] += self.sign()[k] * v;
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

/// One twine of each orbit under the mirrors' group (the lowest index) with the orbit's size
/// as its weight (4, 2, or 1 for a twine every mirror maps onto itself), in increasing order,
/// for the twines of node ends `ends` and rest lengths `rest`. Twines with the same two ends
/// (the last row's two twines into the cod-end node) are told apart by rank: the i-th twine
/// (by index) of the ends (a, b) and rest length l maps to the i-th of (σa, σb) and l. A
/// twine whose image is no twine cannot occur (`Mirror::of` checks the net maps onto itself).
fn representative_twines(
    group: &Group<'_>,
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
    let mut orbit = Vec::with_capacity(group.elements());
    ends.iter()
        .zip(rest)
        .enumerate()
        .filter_map(|(k, (&(a, b), &l))| {
            let own = key(a, b, l);
            let rank = sorted
                .binary_search(&(own, k))
                .expect("every twine is in the list")
                - first_of(own);
            orbit.clear();
            for g in 0..group.elements() {
                let image = key(group.image(g, a), group.image(g, b), l);
                let (at, other) = sorted[first_of(image) + rank];
                assert_eq!(at, image, "the mirrors map every twine onto a twine");
                orbit.push(other);
            }
            orbit.sort_unstable();
            orbit.dedup();
            (orbit[0] == k).then_some((k, orbit.len() as f64))
        })
        .collect()
}
