//! [`TotalEnergy`] linearised at absolute positions, for the warm steps: a node relaxed to its
//! own equilibrium with its neighbours held (the predictor), and the stiffness's product with a
//! motion of every node (the tangent of the equilibrium path).

use super::{TotalEnergy, FIXED};
use crate::model::bending::KnotBending;
use nalgebra::{Matrix3, Vector3};

impl TotalEnergy {
    /// Moves the free node `node` of `positions` (m) to its own equilibrium under `load` (N)
    /// with its neighbours held: a few local Newton steps on the node's 3×3 problem. A
    /// predictor's positions are inconsistent by rounding-sized amounts that the stiff twines
    /// turn into large forces, the most at a node joined by many twines (the cod-end node
    /// holds 2N): this takes that part out before the global corrector sees it.
    pub fn relax_node(&self, positions: &mut [Vector3<f64>], node: usize, load: Vector3<f64>) {
        if self.node_unknown[node] == FIXED {
            return;
        }
        let twines: Vec<usize> = (0..self.ends.len())
            .filter(|&k| self.ends[k].0 == node || self.ends[k].1 == node)
            .collect();
        // The mesh corners the node is in (as their knot or at an arm's far end), each with the
        // node's place among the corner's three.
        let corners: Vec<(usize, usize)> = self.bending.as_ref().map_or(Vec::new(), |b| {
            b.knots
                .corners()
                .iter()
                .enumerate()
                .filter_map(|(i, c)| {
                    let place = KnotBending::corner_nodes(c)
                        .iter()
                        .position(|&n| n == node)?;
                    Some((i, place))
                })
                .collect()
        });
        for _ in 0..3 {
            let mut residual = -load;
            let mut stiffness = Matrix3::zeros();
            for &k in &twines {
                let (a, b) = self.ends[k];
                let other = if a == node { b } else { a };
                let d = positions[node] - positions[other];
                let length = d.norm();
                let l0 = self.rest[k];
                if length > l0 {
                    residual += d * (self.law.tension(length / l0) / length);
                }
                stiffness += self.twine_block(&d, l0);
            }
            if let Some(b) = &self.bending {
                let twine = |k: usize| positions[self.ends[k].1] - positions[self.ends[k].0];
                for &(i, place) in &corners {
                    let corner = &b.knots.corners()[i];
                    let [a, c] = KnotBending::arms(corner, twine);
                    if let (_, Some([ga, gc])) = b.knots.corner_value_gradient(corner, &a, &c) {
                        residual += [ga, gc, -(ga + gc)][place];
                    }
                    if let Some(k) = b.knots.corner_stiffness(corner, &a, &c) {
                        stiffness += k.blocks[place][place];
                    }
                }
            }
            let Some(step) = stiffness.lu().solve(&(-residual)) else {
                return;
            };
            if !step.iter().all(|v| v.is_finite()) {
                return;
            }
            positions[node] += step;
        }
    }

    /// Adds the change of the elastic forces `∂I/∂x` (N) on every free node when all nodes,
    /// fixed ones included, move by `v` (m per node) from `positions` (m): per taut twine
    /// `K (v_b − v_a)` with the exact stiffness `K = W''/l0 uuᵀ + (T/L)(I − uuᵀ)` (slack twines
    /// carry nothing), and the mesh-opening stiffness's exact corner Hessians when there is one.
    /// Fixed nodes' rows stay as they are.
    pub fn add_stiffness_product(
        &self,
        positions: &[Vector3<f64>],
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        for (k, &(a, b)) in self.ends.iter().enumerate() {
            let d = positions[b] - positions[a];
            let length = d.norm();
            let l0 = self.rest[k];
            let t = length / l0;
            if t <= 1.0 {
                continue;
            }
            let u = d / length;
            let (tension, stiffness) = self.law.tension_stiffness(t);
            let dv = v[b] - v[a];
            let along = u * u.dot(&dv);
            let change = along * (stiffness / l0) + (dv - along) * (tension / length);
            if self.node_unknown[b] != FIXED {
                out[b] += change;
            }
            if self.node_unknown[a] != FIXED {
                out[a] -= change;
            }
        }
        if let Some(b) = &self.bending {
            b.knots.add_hessian_product(
                |k| positions[self.ends[k].1] - positions[self.ends[k].0],
                v,
                |node| self.node_unknown[node] != FIXED,
                out,
            );
        }
    }
}
