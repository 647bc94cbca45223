//! Skipping the half of the net a symmetric scene does not need: where the net is mirror
//! symmetric in z = 0 (`net::Mirror`, found from the net itself) and the step's inputs keep
//! that symmetry — the opening's fixed knots mirror images of each other, no flow across the
//! plane, the loads at a symmetric shape mirror images too — the solve is over the symmetric
//! displacements only (`model::TotalEnergy::set_mirrors`): half the unknowns, and a sparse
//! factorisation and triangular solves about half as dear or less. Where the net is mirror
//! symmetric in y = 0 too (the diamond net with an even number of meshes around) and the inputs
//! keep both (an axial flow on an ellipse), the solve is over one node of each orbit of the
//! two mirrors: a quarter of the unknowns. Each mirror is checked on its own: a flow yawed in
//! the x–y plane keeps the one in z = 0, a flow in the x–z plane the one in y = 0. The equilibrium of such a
//! scene is symmetric (dead loads: the energy is convex, its minimiser unique), so the reduced
//! solve reaches the same one as the full solve; an input that breaks the symmetry (a flow
//! with a z component, a tilted or asymmetric opening) is solved on the full net. Never
//! assumed: checked on every solve, and the report says which was used (`mirrored`).
//!
//! The motion under an input change that breaks the symmetry (d/d flow.z or d/d flow.y, a
//! tangent) is the solve on the displacements the mirror across it reverses (`Parity::Odd`,
//! `Parity::OddInY`): at a symmetric equilibrium the Jacobian maps each part onto itself
//! (`tangent.rs`).

use super::{Inputs, Scene, Symmetry};
use crate::model::KnotBending;
use crate::net::Mirror;
use nalgebra::Vector3;

/// Relative asymmetry (to the largest value compared) below which positions or loads count as
/// mirror images: they come from the same formulas at mirrored angles, equal to rounding.
pub(super) const ROUNDING: f64 = 1e-12;

/// The mirror symmetries the scene may use: the net's in z = 0 and in y = 0 (in that order),
/// unless the settings turn them off or the mesh-opening stiffness's corners are not mirror
/// images of each other.
pub(super) fn usable_mirrors(
    symmetry: Symmetry,
    net: &crate::net::Net,
    bending: Option<&KnotBending>,
) -> Vec<Mirror> {
    match symmetry {
        Symmetry::Auto => [2, 1]
            .into_iter()
            .filter_map(|axis| Mirror::in_plane(net, axis))
            .filter(|m| bending.is_none_or(|b| b.is_mapped_by(|i| m.image(i))))
            .collect(),
        Symmetry::Off => Vec::new(),
    }
}

impl Scene {
    /// Solves the next step on the part of the net the mirrors `target` keeps leave (a half or
    /// a quarter), on the whole net if it keeps none; a change of the reduction drops the
    /// workspaces sized for the old one (they are rebuilt on use). The opening must already be
    /// at the target's size; the loads are compared at `shape` (m per node) made symmetric.
    pub(super) fn choose_reduction(&mut self, target: &Inputs, shape: &[Vector3<f64>]) {
        let found = match self.mirrors.take() {
            Some(found) => found,
            None => usable_mirrors(
                self.settings.symmetry,
                self.geometry.net(),
                self.energy.bending(),
            ),
        };
        let kept: Vec<bool> = found
            .iter()
            .map(|m| self.keeps_mirror(m, target, shape))
            .collect();
        let same = found
            .iter()
            .zip(&kept)
            .all(|(m, &k)| self.energy.is_folded_in(m.axis()) == k);
        let found = self.mirrors.insert(found);
        if same {
            return;
        }
        let mut chosen: Vec<Mirror> = found
            .iter()
            .zip(&kept)
            .filter(|(_, &k)| k)
            .map(|(m, _)| m.clone())
            .collect();
        // A reduction without room beside the rest of the scene is skipped.
        if !chosen.is_empty() && !self.room_for_the_fold() {
            chosen.clear();
        }
        if chosen.is_empty() && !self.energy.is_folded() {
            return;
        }
        self.energy.set_mirrors(&chosen);
        self.newton = None;
        self.cg = None;
        self.follower = None;
        self.warm = None;
        self.warm_odd = None;
        self.warm_odd_y = None;
    }

    /// Whether `shape` (m per node) is an equilibrium of `target` to the step's tolerance, by
    /// the residual from absolute positions.
    pub(super) fn meets_the_tolerance(&mut self, target: &Inputs, shape: &[Vector3<f64>]) -> bool {
        self.loads
            .at(&self.geometry, shape, target, &mut self.node_loads)
            .is_ok()
            && self.residual_force_of(shape) <= self.tolerance
    }

    /// Whether the reduction fits in the memory limit beside the rest of the scene, its
    /// workspaces counted at their estimates (they are rebuilt for the reduced net): a
    /// reduction without room is skipped, the full net solved instead.
    fn room_for_the_fold(&self) -> bool {
        let limit = super::budget::limit_bytes(self.settings.memory_limit_mb);
        let others = self.memory.in_use(super::budget::Workspaces::default());
        others.saturating_add(self.energy.fold_bytes() as u64) <= limit
    }

    /// Whether the net, the opening and the loads at `target` are symmetric under `mirror`.
    fn keeps_mirror(&mut self, mirror: &Mirror, target: &Inputs, shape: &[Vector3<f64>]) -> bool {
        let reflect = |v: &Vector3<f64>| mirror.reflect(v);
        if target.flow[mirror.axis()] != 0.0 {
            return false;
        }
        let net = self.geometry.net();
        let extent = largest(net.nodes.iter());
        let opening_symmetric = (0..net.nodes.len()).filter(|&i| net.fixed[i]).all(|i| {
            (net.nodes[i] - reflect(&net.nodes[mirror.image(i)])).norm() <= ROUNDING * extent
        });
        if !opening_symmetric {
            return false;
        }
        // The loads at a symmetric shape.
        let mut symmetric = std::mem::take(&mut self.candidate);
        symmetric.clear();
        symmetric.extend_from_slice(shape);
        mirror.symmetrise(&mut symmetric);
        let loaded = self
            .loads
            .at(&self.geometry, &symmetric, target, &mut self.node_loads)
            .is_ok();
        self.candidate = symmetric;
        let f = &self.node_loads;
        let scale = largest(f.iter());
        loaded
            && (0..f.len())
                .all(|i| (f[i] - reflect(&f[mirror.image(i)])).norm() <= ROUNDING * scale)
    }
}

pub(super) fn largest<'a>(v: impl Iterator<Item = &'a Vector3<f64>>) -> f64 {
    v.map(|p| p.norm()).fold(0.0, f64::max)
}
