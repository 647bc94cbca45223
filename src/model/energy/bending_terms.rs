//! The mesh-opening stiffness's share of [`TotalEnergy`]'s gradient and Hessian, over the
//! corners' slots in the unknowns and the Hessian pattern (built with the pattern).

use super::{Bending, HessianSink, TotalEnergy, FIXED};
use crate::model::bending::KnotBending;

impl TotalEnergy {
    /// Adds the bending gradient at `z` to `grad`; returns the bending energy, J.
    pub(super) fn add_bending_gradient(&self, b: &Bending, z: &[f64], grad: &mut [f64]) -> f64 {
        let mut energy = 0.0;
        for (corner, slot) in b.knots.corners().iter().zip(&b.slots) {
            let [a, c] = KnotBending::arms(corner, |t| self.twine_vector(z, t));
            let (value, gradient) = b.knots.corner_value_gradient(corner, &a, &c);
            energy += value;
            let Some([ga, gc]) = gradient else { continue };
            for (u, g) in slot.unknowns.into_iter().zip([ga, gc, -(ga + gc)]) {
                if u != FIXED {
                    grad[3 * u] += g.x;
                    grad[3 * u + 1] += g.y;
                    grad[3 * u + 2] += g.z;
                }
            }
        }
        energy
    }

    /// Adds the bending Hessian at `z` to `sink`, entry by entry of the full pattern.
    pub(super) fn add_bending_hessian(&self, b: &Bending, z: &[f64], sink: &mut impl HessianSink) {
        let cp = &self.pattern.col_ptr;
        for (corner, slot) in b.knots.corners().iter().zip(&b.slots) {
            let [a, c] = KnotBending::arms(corner, |t| self.twine_vector(z, t));
            let Some(stiffness) = b.knots.corner_stiffness(corner, &a, &c) else {
                continue;
            };
            for (p, &up) in slot.unknowns.iter().enumerate() {
                for (q, &uq) in slot.unknowns.iter().enumerate() {
                    if up == FIXED || uq == FIXED || up < uq {
                        continue;
                    }
                    let block = &stiffness.blocks[p][q];
                    for col in 0..3 {
                        let base = cp[3 * uq + col];
                        if up == uq {
                            for row in col..3 {
                                sink.add(base + row - col, block[(row, col)]);
                            }
                        } else {
                            let base = base + (3 - col) + 3 * slot.neighbour[p][q];
                            for row in 0..3 {
                                sink.add(base + row, block[(row, col)]);
                            }
                        }
                    }
                }
            }
        }
    }
}
