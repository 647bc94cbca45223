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
    // NaN if any force is: a NaN residual must not pass for converged.
    largest(
        force
            .iter()
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|(f, _)| f.norm()),
    )
}
