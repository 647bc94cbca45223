//! The mirror reduction (`fold.rs`) as the energy's interface: folding and unfolding the
//! unknowns, the map between them and the nodes, the twines an evaluation runs over and the
//! stopping measure, each the plain one on an unfolded energy.

use super::fold::{Fold, Parity};
use super::{TotalEnergy, FIXED};
use crate::net::Mirror;
use nalgebra::Vector3;

/// The reduction as the energy's interface: the unknowns' map to nodes and their measure.
impl TotalEnergy {
    /// Restricts the unknowns to the displacements that keep `mirror`'s symmetry (`Some`: the
    /// scene keeps it; the reference is then symmetrised when set) or lifts the restriction
    /// (`None`). `mirror` must be a symmetry of this energy's net (`Mirror::of`).
    pub fn set_mirror(&mut self, mirror: Option<&Mirror>) {
        self.set_mirrors(mirror.map_or(&[], std::slice::from_ref));
    }

    /// As [`TotalEnergy::set_mirror`] for the displacements that keep every one of `mirrors`
    /// (none: no restriction; two: commuting mirrors in the planes y = 0 and z = 0, a quarter
    /// of the unknowns).
    pub fn set_mirrors(&mut self, mirrors: &[Mirror]) {
        self.fold = (!mirrors.is_empty()).then(|| {
            Box::new(Fold::new(
                mirrors,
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

    /// The twines an evaluation on the unknowns runs over, with their weights, where the
    /// energy is folded (`Fold::twines`: a representative of each orbit under the mirrors,
    /// weighted by the orbit's size; at a mirror-symmetric point the orbit's twines add the
    /// same to every folded quantity); `None` unfolded (every twine, weight 1).
    pub fn evaluated_twines(&self) -> Option<&[(usize, f64)]> {
        self.fold.as_ref().map(|f| &f.twines[..])
    }

    /// How many mirrors the unknowns keep: 0 (unfolded), 1 or 2.
    pub fn mirror_planes(&self) -> usize {
        self.fold.as_ref().map_or(0, |f| f.mirrors.len())
    }

    /// Whether the unknowns keep the mirror that reverses coordinate `axis` (1: y, 2: z).
    pub fn is_folded_in(&self, axis: usize) -> bool {
        self.fold.as_ref().is_some_and(|f| f.has_mirror(axis))
    }

    /// Makes the unknowns of a folded energy the part of the displacements of `parity`
    /// (`Even` after [`TotalEnergy::set_mirrors`]; an odd one only of a mirror the fold has);
    /// the pattern is the same for all. No effect unfolded.
    pub fn set_parity(&mut self, parity: Parity) {
        if let Some(f) = self.fold.as_mut() {
            f.set_parity(parity);
        }
    }

    /// Bytes the reduction of [`TotalEnergy::set_mirrors`] takes at most (two mirrors), known
    /// before it is built: per full unknown its reduced index, three signs, full displacement,
    /// gradient and at most one reduced column start and the node images of two mirrors (9
    /// words); per stored Hessian entry its place, three factors and at most one reduced row
    /// index (5 words); per twine at most its index and weight, and its sorted ends with its
    /// index while they are built (6 words).
    pub fn fold_bytes(&self) -> usize {
        let word = std::mem::size_of::<f64>();
        let (unknowns, entries) = (3 * self.free_nodes.len(), self.pattern.row_idx.len());
        word.saturating_mul(9)
            .saturating_mul(unknowns)
            .saturating_add(word.saturating_mul(5).saturating_mul(entries))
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

    /// Adds the force `force` (N) on node `node` alone to `out` as [`TotalEnergy::gather`]
    /// does (nothing for a fixed node).
    pub fn gather_node(&self, node: usize, force: &Vector3<f64>, out: &mut [f64]) {
        let f = self.node_unknown[node];
        if f == FIXED {
            return;
        }
        match &self.fold {
            Some(fold) => fold.add_folded_block(f, force, out),
            None => {
                for c in 0..3 {
                    out[3 * f + c] += force[c];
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
