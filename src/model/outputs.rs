//! What an equilibrium tells a user: forces on the opening, stretches, tensions, extent.

use super::bending::KnotBending;
use super::energy::largest;
use super::law::TwineLaw;
use crate::net::Net;
use nalgebra::Vector3;

/// Twine forces of a configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct NetForces {
    /// Force the net exerts on the fixed (opening) nodes: the sum of the tensions of the twines
    /// pulling on them, N.
    pub opening_force: Vector3<f64>,
    /// Largest twine stretch `L/l0` (slack twines included).
    pub max_stretch: f64,
    /// Largest twine tension, N.
    pub max_tension: f64,
    /// Number of twines with `L ≤ l0`.
    pub slack_twines: usize,
    /// Elastic energy `Σ l0 W(L/l0)`, J.
    pub elastic_energy: f64,
}

/// Geometry and energy summary of an equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub forces: NetForces,
    /// Total energy `Σ l0 W − Σ f·x` over the free nodes, J.
    pub energy: f64,
    /// Largest knot x (net length along the axis), m.
    pub length: f64,
    /// Largest knot distance from the axis, m.
    pub max_radius: f64,
}

impl NetForces {
    /// Twine forces for `positions` (m).
    pub fn compute(net: &Net, law: &TwineLaw, positions: &[Vector3<f64>]) -> Self {
        Self::compute_with(net, law, None, positions)
    }

    /// As [`NetForces::compute`], with the knots' mesh-opening stiffness: its energy in the
    /// elastic energy and its forces on the fixed nodes in the opening force.
    pub fn compute_with(
        net: &Net,
        law: &TwineLaw,
        bending: Option<&KnotBending>,
        positions: &[Vector3<f64>],
    ) -> Self {
        Self::pass(net, law, bending, positions, None)
    }

    /// The pass over the twines of [`NetForces::compute_with`]; with `nodal`, each taut
    /// twine's pull also added to its ends there (`+` at `b`, `−` at `a`: the elastic
    /// energy's gradient, as [`largest_residual_force`] sums it; bending not added).
    fn pass(
        net: &Net,
        law: &TwineLaw,
        bending: Option<&KnotBending>,
        positions: &[Vector3<f64>],
        mut nodal: Option<&mut [Vector3<f64>]>,
    ) -> Self {
        let mut forces = NetForces {
            opening_force: Vector3::zeros(),
            max_stretch: 0.0,
            max_tension: 0.0,
            slack_twines: 0,
            elastic_energy: 0.0,
        };
        for t in &net.twines {
            let d = positions[t.b] - positions[t.a];
            let length = d.norm();
            let stretch = length / t.rest_length;
            forces.max_stretch = forces.max_stretch.max(stretch);
            if stretch <= 1.0 {
                forces.slack_twines += 1;
                continue;
            }
            let tension = law.tension(stretch);
            forces.max_tension = forces.max_tension.max(tension);
            forces.elastic_energy += t.rest_length * law.energy(stretch);
            let pull = d * (tension / length);
            if let Some(nodal) = nodal.as_deref_mut() {
                nodal[t.b] += pull;
                nodal[t.a] -= pull;
            }
            if net.fixed[t.a] {
                forces.opening_force += pull;
            }
            if net.fixed[t.b] {
                forces.opening_force -= pull;
            }
        }
        if let Some(b) = bending {
            forces.elastic_energy += b.energy(net, positions);
            let mut gradient = vec![Vector3::zeros(); positions.len()];
            b.add_gradient(net, positions, &mut gradient);
            for (g, _) in gradient.iter().zip(&net.fixed).filter(|(_, &fixed)| fixed) {
                // The force the net exerts on a held node is minus the energy's gradient there.
                forces.opening_force -= g;
            }
        }
        forces
    }
}

impl Summary {
    /// Summary for `positions` (m) under the per-node `loads` (N).
    pub fn compute(
        net: &Net,
        law: &TwineLaw,
        positions: &[Vector3<f64>],
        loads: &[Vector3<f64>],
    ) -> Self {
        Self::compute_with(net, law, None, positions, loads)
    }

    /// As [`Summary::compute`], with the knots' mesh-opening stiffness.
    pub fn compute_with(
        net: &Net,
        law: &TwineLaw,
        bending: Option<&KnotBending>,
        positions: &[Vector3<f64>],
        loads: &[Vector3<f64>],
    ) -> Self {
        let forces = NetForces::compute_with(net, law, bending, positions);
        Self::with_forces(forces, net, positions, loads)
    }

    /// [`Summary::compute_with`] without mesh-opening stiffness and [`largest_residual_force`]
    /// of the same positions and loads from one pass over the twines (a converged step needs
    /// both), each bit for bit what it is alone; with mesh-opening stiffness, the two apart.
    /// `nodal` is scratch, one force a node.
    pub fn compute_with_residual(
        net: &Net,
        law: &TwineLaw,
        bending: Option<&KnotBending>,
        positions: &[Vector3<f64>],
        loads: &[Vector3<f64>],
        nodal: &mut Vec<Vector3<f64>>,
    ) -> (Self, f64) {
        if bending.is_some() {
            let summary = Self::compute_with(net, law, bending, positions, loads);
            let residual = largest_residual_force(net, law, bending, positions, loads);
            return (summary, residual);
        }
        nodal.clear();
        nodal.extend(loads.iter().map(|f| -f));
        let forces = NetForces::pass(net, law, None, positions, Some(nodal));
        let residual = largest_free_force(net, nodal);
        (Self::with_forces(forces, net, positions, loads), residual)
    }

    /// The summary of `positions` under `loads` with their twine forces `forces`.
    fn with_forces(
        forces: NetForces,
        net: &Net,
        positions: &[Vector3<f64>],
        loads: &[Vector3<f64>],
    ) -> Self {
        let work: f64 = positions
            .iter()
            .zip(loads)
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|((x, f), _)| f.dot(x))
            .sum();
        let length = positions
            .iter()
            .map(|p| p.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let max_radius = positions.iter().map(|p| p.y.hypot(p.z)).fold(0.0, f64::max);
        Summary {
            energy: forces.elastic_energy - work,
            forces,
            length,
            max_radius,
        }
    }
}

/// Largest nodal residual force of absolute positions (m) under per-node `loads` (N): the twine
/// pulls and the mesh-opening stiffness's forces minus the loads, over the free nodes, N.
/// Independent of the solver's displacement bookkeeping.
pub fn largest_residual_force(
    net: &Net,
    law: &TwineLaw,
    bending: Option<&KnotBending>,
    positions: &[Vector3<f64>],
    loads: &[Vector3<f64>],
) -> f64 {
    let mut force: Vec<Vector3<f64>> = loads.iter().map(|f| -f).collect();
    for t in &net.twines {
        let d = positions[t.b] - positions[t.a];
        let length = d.norm();
        let stretch = length / t.rest_length;
        if stretch > 1.0 {
            let pull = d * (law.tension(stretch) / length);
            force[t.b] += pull;
            force[t.a] -= pull;
        }
    }
    if let Some(b) = bending {
        b.add_gradient(net, positions, &mut force);
    }
    largest_free_force(net, &force)
}

/// Largest norm of `force` (one a node, N) over the free nodes; NaN if any is (a NaN residual
/// must not pass for converged).
fn largest_free_force(net: &Net, force: &[Vector3<f64>]) -> f64 {
    largest(
        force
            .iter()
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|(f, _)| f.norm()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{Codend, CodendSpec, Opening};

    /// The fused pass gives the summary and the residual force bit for bit as the two
    /// computations apart (a shape with slack and taut twines, loads on every knot).
    #[test]
    fn the_summary_with_its_residual_is_the_two_apart() {
        let spec = CodendSpec {
            meshes_around: 12,
            meshes_along: 6,
            mesh_side: 0.2,
        };
        let net = Codend::new(spec, Opening::Ellipse { a: 0.5, b: 0.4 })
            .unwrap()
            .net;
        let positions: Vec<Vector3<f64>> = net
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as f64;
                p * 1.05 + Vector3::new((t * 1.3).sin(), (t * 2.1).cos(), (t * 0.7).sin()) * 0.03
            })
            .collect();
        let loads: Vec<Vector3<f64>> = (0..net.nodes.len())
            .map(|i| Vector3::new(0.01, 1e-3 * (i as f64).sin(), -2e-3))
            .collect();
        let law = TwineLaw::paper();
        let forces = NetForces::compute(&net, &law, &positions);
        assert!(forces.slack_twines > 0 && forces.slack_twines < net.twines.len());
        let apart = (
            Summary::compute(&net, &law, &positions, &loads),
            largest_residual_force(&net, &law, None, &positions, &loads),
        );
        let mut nodal = Vec::new();
        let fused =
            Summary::compute_with_residual(&net, &law, None, &positions, &loads, &mut nodal);
        assert_eq!(fused.0, apart.0);
        assert_eq!(fused.1.to_bits(), apart.1.to_bits());
    }
}
