//! Skipping the half of the net a symmetric scene does not need: where the net is mirror
//! symmetric in z = 0 (`net::Mirror`, found from the net itself) and the step's inputs keep
//! that symmetry — the opening's fixed knots mirror images of each other, no flow across the
//! plane, the loads at a symmetric shape mirror images too — the solve is over the symmetric
//! displacements only (`model::TotalEnergy::set_mirror`): half the unknowns, and a sparse
//! factorisation and triangular solves about half as dear or less. The equilibrium of such a
//! scene is symmetric (dead loads: the energy is convex, its minimiser unique), so the reduced
//! solve reaches the same one as the full solve; an input that breaks the symmetry (a flow
//! with a z component, a tilted or asymmetric opening) is solved on the full net. Never
//! assumed: checked on every solve, and the report says which was used (`mirrored`).
//!
//! The motion under an input change that breaks the symmetry (d/d flow.z, a tangent) is the
//! solve on the other half, the displacements the mirror reverses (`Parity::Odd`): at a
//! symmetric equilibrium the Jacobian maps each half onto itself (`tangent.rs`).

use super::{Inputs, Scene, Symmetry};
use crate::model::KnotBending;
use crate::net::{reflect, Mirror};
use nalgebra::Vector3;

/// Relative asymmetry (to the largest value compared) below which positions or loads count as
/// mirror images: they come from the same formulas at mirrored angles, equal to rounding.
const ROUNDING: f64 = 1e-12;

/// The mirror symmetry the scene may use: the net's, unless the settings turn it off or the
/// mesh-opening stiffness's corners are not mirror images of each other.
pub(super) fn usable_mirror(
    symmetry: Symmetry,
    net: &crate::net::Net,
    bending: Option<&KnotBending>,
) -> Option<Mirror> {
    match symmetry {
        Symmetry::Auto => {
            Mirror::of(net).filter(|m| bending.is_none_or(|b| b.is_mapped_by(|i| m.image(i))))
        }
        Symmetry::Off => None,
    }
}

impl Scene {
    /// Solves the next step on the symmetric half when `target` keeps the mirror symmetry, on
    /// the whole net otherwise; a change of either drops the workspaces sized for the other
    /// (they are rebuilt on use). The opening must already be at the target's size; the loads
    /// are compared at `shape` (m per node) made symmetric.
    pub(super) fn choose_reduction(&mut self, target: &Inputs, shape: &[Vector3<f64>]) {
        let keep = self.keeps_mirror(target, shape)
            && (self.energy.is_folded() || self.room_for_the_fold());
        if keep == self.energy.is_folded() {
            return;
        }
        self.energy
            .set_mirror(if keep { self.mirror.as_ref() } else { None });
        self.newton = None;
        self.cg = None;
        self.follower = None;
        self.warm = None;
        self.warm_odd = None;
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

    /// Whether the net, the opening and the loads at `target` are mirror symmetric.
    fn keeps_mirror(&mut self, target: &Inputs, shape: &[Vector3<f64>]) -> bool {
        let Some(mirror) = self.mirror.as_ref() else {
            return false;
        };
        if target.flow.z != 0.0 {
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

fn largest<'a>(v: impl Iterator<Item = &'a Vector3<f64>>) -> f64 {
    v.map(|p| p.norm()).fold(0.0, f64::max)
}
