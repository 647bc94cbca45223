//! The Jacobian `J = H_el − ∂f/∂x` of a net under Morison drag assembled on the elastic
//! Hessian's pattern, for its LU factorisation (`SparseCholesky::factorise_lu`): the
//! preconditioner of the warm steps' and the tangents' Krylov solves where the loads follow the
//! net. The elastic Hessian alone lacks the load coupling, which is not small beside the net's
//! sideways stiffness (both scale with U²): preconditioned by it the corrector needed ~90
//! Krylov products and 9 Newton iterations a Morison towing step of the paper net, by the LU
//! of the whole Jacobian ~50 and 6 (BENCHMARKS.md, *The LU of the whole Jacobian*).
//!
//! Morison drag on a twine is a force `G(d)` of its vector `d = x_b − x_a`, half on each end:
//! its Jacobian block `B = ∂G/∂d` gives `−∂f/∂x` the blocks `½B` in the columns of `a` and
//! `−½B` in those of `b`, in the rows of both ends. The twine's ends are coupled in the
//! elastic Hessian, so every entry has its place in the pattern; on a folded energy each full
//! unknown maps to its reduced one with a sign (`TotalEnergy::reduced_unknown`), and the
//! entries add up as the Hessian's do (`Pᵀ J P`). The catch's pressure couples the knots of a
//! mesh beyond the pattern and is left to the Krylov method.

use crate::model::TotalEnergy;
use crate::net::Net;
use nalgebra::Matrix3;

/// No entry (a fixed end's row or column, or a component a fold holds at zero).
const NOWHERE: u32 = u32::MAX;

/// Where each twine's Morison block goes among the lower-triangle values of the pattern.
pub(crate) struct JacobianAssembly {
    /// Per twine, 36 slots: for the blocks (a, a), (a, b), (b, a), (b, b) in this order and
    /// row-major entries of each, `4 k + t` (`k` the stored lower entry; `t` 1 where the
    /// entry is its transposed value, 2 on the diagonal, which both value arrays hold) or
    /// [`NOWHERE`]; and the sign the fold gives it.
    slots: Vec<[(u32, i8); 36]>,
    /// The weight of each twine's block: 1, or on a folded energy the size of its orbit
    /// under the mirrors (`TotalEnergy::evaluated_twines`, in whose order the slots are).
    weights: Vec<f64>,
    /// The lower-triangle values `J(i, j)` and transposed ones `J(j, i)` (pattern order).
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl JacobianAssembly {
    /// Bytes the assembly of a net of `twines` twines on a pattern of `entries` stored
    /// entries takes (known before it is built).
    pub fn bytes_for(twines: usize, entries: usize) -> usize {
        twines * (std::mem::size_of::<[(u32, i8); 36]>() + std::mem::size_of::<f64>())
            + 2 * entries * std::mem::size_of::<f64>()
    }

    /// The assembly of `net`'s twines on `energy`'s unknowns and pattern; `None` where the
    /// pattern has too many entries for the slots' 32 bits.
    pub fn new(energy: &TotalEnergy, net: &Net) -> Option<Self> {
        let p = energy.pattern();
        u32::try_from(4 * p.row_idx.len() + 3).ok()?;
        let find = |i: usize, j: usize| -> u32 {
            let (r, c, t) = match i.cmp(&j) {
                std::cmp::Ordering::Greater => (i, j, 0),
                std::cmp::Ordering::Less => (j, i, 1),
                std::cmp::Ordering::Equal => (i, j, 2),
            };
            let column = &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]];
            match column.binary_search(&r) {
                Ok(at) => (4 * (p.col_ptr[c] + at) + t) as u32,
                // A twine's ends are coupled in the elastic Hessian's pattern.
                Err(_) => unreachable!("a twine's entry ({i}, {j}) outside the pattern"),
            }
        };
        let count = energy
            .evaluated_twines()
            .map_or(net.twines.len(), <[_]>::len);
        let twine = |i: usize| energy.evaluated_twines().map_or((i, 1.0), |t| t[i]);
        let slots = (0..count)
            .map(|i| {
                let (k, _) = twine(i);
                let t = &net.twines[k];
                let ends = [energy.unknown_of(t.a), energy.unknown_of(t.b)];
                let mut slots = [(NOWHERE, 0i8); 36];
                for (bi, ui) in ends.iter().enumerate() {
                    for (bj, uj) in ends.iter().enumerate() {
                        let (Some(ui), Some(uj)) = (ui, uj) else {
                            continue;
                        };
                        for r in 0..3 {
                            for c in 0..3 {
                                if let (Some((ti, si)), Some((tj, sj))) = (
                                    energy.reduced_unknown(3 * ui + r),
                                    energy.reduced_unknown(3 * uj + c),
                                ) {
                                    slots[(bi * 2 + bj) * 9 + r * 3 + c] =
                                        (find(ti, tj), (si * sj) as i8);
                                }
                            }
                        }
                    }
                }
                slots
            })
            .collect();
        let entries = p.row_idx.len();
        Some(JacobianAssembly {
            slots,
            weights: (0..count).map(|i| twine(i).1).collect(),
            lower: vec![0.0; entries],
            upper: vec![0.0; entries],
        })
    }

    /// Bytes it takes (see [`JacobianAssembly::bytes_for`]).
    pub fn bytes(&self) -> usize {
        Self::bytes_for(self.slots.len(), self.lower.len())
    }

    /// `J` from the elastic Hessian's lower-triangle values and the Morison blocks of the
    /// energy's evaluated twines (`LoadJacobian::blocks`; none under dead loads) into
    /// [`JacobianAssembly::lower`] and [`JacobianAssembly::upper`].
    pub fn assemble(&mut self, hessian: &[f64], blocks: &[Matrix3<f64>]) {
        self.lower.copy_from_slice(hessian);
        self.upper.copy_from_slice(hessian);
        for ((slots, block), &weight) in self.slots.iter().zip(blocks).zip(&self.weights) {
            for (q, chunk) in slots.chunks_exact(9).enumerate() {
                // −∂f/∂x: +½B in the columns of a (q = 0, 2), −½B in those of b (q = 1, 3).
                let half = if q % 2 == 0 { 0.5 } else { -0.5 } * weight;
                for (e, &(slot, sign)) in chunk.iter().enumerate() {
                    if slot == NOWHERE {
                        continue;
                    }
                    let value = half * f64::from(sign) * block[(e / 3, e % 3)];
                    let k = (slot >> 2) as usize;
                    match slot & 3 {
                        0 => self.lower[k] += value,
                        1 => self.upper[k] += value,
                        _ => {
                            self.lower[k] += value;
                            self.upper[k] += value;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The assembled Jacobian against the matrix-free one the Krylov solves apply
    //! (`Equilibrium::jacobian_product`: the Hessian's symmetric product and the Morison
    //! blocks' product through the fold): the same matrix, on the whole net and on the half a
    //! mirror folds.
    use super::*;
    use crate::model::{LoadModel, Parity};
    use crate::net::{CodendSpec, Opening};
    use crate::scene::corrector::Equilibrium;
    use crate::scene::{NetSource, Scene, SceneConfig};
    use crate::solver::FactoredSystem;

    /// The largest entry of `a − b`.
    fn largest_gap(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
    }

    /// `J v` at the last linearisation from every twine of the net: the elastic Hessian's
    /// product and the loads' Jacobian at `x`, scattered and gathered through the fold.
    fn every_twine_product(
        system: &mut Equilibrium,
        x: &[nalgebra::Vector3<f64>],
        inputs: &crate::scene::Inputs,
        v: &[f64],
    ) -> Vec<f64> {
        let mut product = vec![0.0; v.len()];
        system
            .energy
            .pattern()
            .add_symmetric_product(system.hessian(), v, &mut product);
        let mut direction = vec![nalgebra::Vector3::zeros(); x.len()];
        system.energy.scatter(v, &mut direction);
        let mut change = vec![nalgebra::Vector3::zeros(); x.len()];
        system
            .loads
            .add_jacobian_product(system.geometry, x, inputs, &direction, &mut change)
            .expect("Morison drag alone");
        system.energy.gather(&change, -1.0, &mut product);
        product
    }

    fn solved(flow: [f64; 3]) -> Scene {
        let config = SceneConfig {
            net: NetSource::Codend(CodendSpec {
                meshes_around: 12,
                meshes_along: 6,
                mesh_side: 0.1,
            }),
            opening: Opening::Ellipse { a: 0.25, b: 0.2 },
            loads: LoadModel::morison(),
            flow,
            ..Default::default()
        };
        Scene::new(&config, None).expect("the scene solves")
    }

    #[test]
    fn the_assembled_jacobian_is_the_one_the_krylov_solves_apply() {
        // Axial flow keeps the mirrors (folded unknowns); a yawed and pitched one none.
        for (flow, folded) in [([1.0, 0.0, 0.0], true), ([1.0, 0.3, 0.2], false)] {
            let mut scene = solved(flow);
            let (inputs, x) = (scene.state.inputs, scene.state.positions.clone());
            scene.choose_reduction(&inputs, &x);
            assert_eq!(scene.energy.is_folded(), folded, "flow {flow:?}");
            scene.ensure_warm_step().expect("workspace");
            scene.energy.set_reference(&x);
            let warm = scene.warm.as_mut().expect("built");
            let mut system = Equilibrium::new(
                &mut scene.energy,
                &mut scene.loads,
                &scene.geometry,
                &inputs,
                &mut warm.linear,
            );
            let dim = system.dim();
            system.linearise(&vec![0.0; dim], 0.0);
            let mut assembly =
                JacobianAssembly::new(system.energy, system.geometry.net()).expect("fits");
            assembly.assemble(system.hessian(), system.load_jacobian.blocks());
            let v: Vec<f64> = (0..dim).map(|i| (0.7 * i as f64).sin()).collect();
            let mut free = vec![0.0; dim];
            system.jacobian_product(&v, &mut free);
            let p = system.energy.pattern();
            let mut assembled = vec![0.0; dim];
            for j in 0..dim {
                for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                    let i = p.row_idx[k];
                    assembled[i] += assembly.lower[k] * v[j];
                    if i != j {
                        assembled[j] += assembly.upper[k] * v[i];
                    }
                }
            }
            let scale = free.iter().fold(0.0f64, |m, f| m.max(f.abs()));
            let difference = largest_gap(&free, &assembled);
            // The same products summed in another order: rounding of the sums alone.
            assert!(
                difference <= 1e-12 * scale,
                "flow {flow:?}: {difference:e} against {scale:e}"
            );
            // And the load part is there: the product differs from the Hessian's alone.
            let mut elastic = vec![0.0; dim];
            p.add_symmetric_product(system.hessian(), &v, &mut elastic);
            // Folded, both run over one twine of each mirror orbit, weighted: against the
            // loads' Jacobian of every twine, scattered and gathered through the fold.
            let difference = largest_gap(&free, &every_twine_product(&mut system, &x, &inputs, &v));
            // The same terms, an orbit's twines added as one: rounding of the sums alone.
            assert!(
                difference <= 1e-12 * scale,
                "flow {flow:?}: {difference:e} against every twine's, {scale:e}"
            );
            if folded {
                // The displacements the mirror reverses (the tangents' odd part): the same.
                system.energy.set_parity(Parity::Odd);
                system.linearise(&vec![0.0; dim], 0.0);
                let mut free = vec![0.0; dim];
                system.jacobian_product(&v, &mut free);
                let scale = free.iter().fold(0.0f64, |m, f| m.max(f.abs()));
                let difference =
                    largest_gap(&free, &every_twine_product(&mut system, &x, &inputs, &v));
                // As above: rounding of the sums alone.
                assert!(
                    difference <= 1e-12 * scale,
                    "odd part: {difference:e} against every twine's, {scale:e}"
                );
                system.energy.set_parity(Parity::Even);
            }
            let load_part = largest_gap(&elastic, &free);
            assert!(load_part > 1e-6 * scale, "flow {flow:?}: no load coupling");
        }
    }
}
