//! Flow loads on the knots, as dead loads (Section 3.2 of the paper).
//!
//! - `Paper`: drag `D0 (|U|/U_ref)²` along `U/|U|` on every free knot; lift `L0 (|U|/U_ref)²`
//!   along the knot's radial direction `e_r` projected perpendicular to U and renormalised. The
//!   cod-end node (whose `e_r` is zero) gets drag only.
//! - `TwineDrag`: the per-twine formula (3.2) `F = ½ f ρ Cd d l0 |U| U`, split half to each end
//!   knot, plus the same radial lift as `Paper` (the paper pairs its drag formula with a radial
//!   dead lift "computed from similar formulas").
//!
//! - `Morison`: drag on every twine from the flow's normal and tangential components relative to
//!   the twine's *current* direction and length (see [`super::morison`]), half to each end knot;
//!   no lift. These loads follow the net: they are not the gradient of an energy, and the scene
//!   solves the non-conservative equilibrium (`scene/follower.rs`).
//!
//! Loads on fixed knots are irrelevant (they are reactions) and set to zero.

use super::morison::TwineDrag;
use crate::net::Net;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// How the flow loads the net. Forces in N, speeds in m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum LoadModel {
    /// The paper's dead loads per knot.
    Paper {
        /// Drag per knot at the reference speed, N (paper: 0.03).
        drag_per_knot: f64,
        /// Lift per knot at the reference speed, N (paper: 0.016).
        lift_per_knot: f64,
        /// Speed at which the per-knot values hold, m/s (paper: 1).
        reference_speed: f64,
    },
    /// Per-twine drag (3.2) plus the paper's radial lift per knot.
    TwineDrag {
        /// Twine friction coefficient f (paper: 0.08).
        friction_coefficient: f64,
        /// Water density ρ, kg/m³ (1025).
        water_density: f64,
        /// Twine drag coefficient Cd (1.8).
        drag_coefficient: f64,
        /// Twine diameter d, m (0.004).
        twine_diameter: f64,
        /// Lift per knot at the reference speed, N (0.016).
        lift_per_knot: f64,
        /// Reference speed of the lift, m/s (1).
        reference_speed: f64,
    },
    /// Morison drag on every twine, from its current length and direction.
    Morison {
        /// Water density ρ, kg/m³ (1025).
        water_density: f64,
        /// Twine diameter D, m (0.004).
        twine_diameter: f64,
        /// Normal drag coefficient C_n (1.2).
        normal_coefficient: f64,
        /// Tangential drag coefficient C_t (0.1).
        tangential_coefficient: f64,
    },
}

impl Default for LoadModel {
    fn default() -> Self {
        LoadModel::paper()
    }
}

impl LoadModel {
    /// The paper's values: 0.03 N drag, 0.016 N lift per knot at 1 m/s.
    pub fn paper() -> Self {
        LoadModel::Paper {
            drag_per_knot: 0.03,
            lift_per_knot: 0.016,
            reference_speed: 1.0,
        }
    }

    /// Formula (3.2) with f = 0.08, ρ = 1025 kg/m³, Cd = 1.8, d = 4 mm, and the paper's lift.
    pub fn twine_drag() -> Self {
        LoadModel::TwineDrag {
            friction_coefficient: 0.08,
            water_density: 1025.0,
            drag_coefficient: 1.8,
            twine_diameter: 0.004,
            lift_per_knot: 0.016,
            reference_speed: 1.0,
        }
    }

    /// Morison drag with ρ = 1025 kg/m³, D = 4 mm, C_n = 1.2, C_t = 0.1.
    pub fn morison() -> Self {
        LoadModel::Morison {
            water_density: 1025.0,
            twine_diameter: 0.004,
            normal_coefficient: 1.2,
            tangential_coefficient: 0.1,
        }
    }

    /// Whether the loads depend on the net's configuration (then the equilibrium is not an
    /// energy minimum and the scene iterates on the loads).
    pub fn follows_the_net(&self) -> bool {
        matches!(self, LoadModel::Morison { .. })
    }

    /// Checks every parameter is finite, non-negative, and the reference speed positive.
    pub fn validate(&self) -> Result<(), String> {
        let (values, reference_speed): (Vec<(&str, f64)>, f64) = match *self {
            LoadModel::Paper {
                drag_per_knot,
                lift_per_knot,
                reference_speed,
            } => (
                vec![
                    ("drag per knot", drag_per_knot),
                    ("lift per knot", lift_per_knot),
                ],
                reference_speed,
            ),
            LoadModel::TwineDrag {
                friction_coefficient,
                water_density,
                drag_coefficient,
                twine_diameter,
                lift_per_knot,
                reference_speed,
            } => (
                vec![
                    ("friction coefficient", friction_coefficient),
                    ("water density", water_density),
                    ("drag coefficient", drag_coefficient),
                    ("twine diameter", twine_diameter),
                    ("lift per knot", lift_per_knot),
                ],
                reference_speed,
            ),
            LoadModel::Morison {
                water_density,
                twine_diameter,
                normal_coefficient,
                tangential_coefficient,
            } => (
                vec![
                    ("water density", water_density),
                    ("twine diameter", twine_diameter),
                    ("normal drag coefficient", normal_coefficient),
                    ("tangential drag coefficient", tangential_coefficient),
                ],
                1.0,
            ),
        };
        for (name, v) in values {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}; it must be finite and >= 0"));
            }
        }
        if !(reference_speed.is_finite() && reference_speed > 0.0) {
            return Err(format!(
                "reference speed = {reference_speed} m/s; it must be finite and > 0"
            ));
        }
        Ok(())
    }

    /// Writes the flow load on every node into `out` (N), for the flow velocity `flow` (m/s),
    /// at the net's own node positions (what the dead-load models use anyway).
    pub fn nodal_loads(
        &self,
        net: &Net,
        radial: &[Vector3<f64>],
        flow: Vector3<f64>,
        out: &mut [Vector3<f64>],
    ) {
        self.nodal_loads_at(net, radial, &net.nodes, flow, out)
    }

    /// Writes the flow load on every node into `out` (N) with the net at `positions` (m), for
    /// the flow velocity `flow` (m/s). `radial[i]` is the unit lift direction of node i (zero:
    /// no lift). Fixed nodes get zero. The net's own per-node loads, if any, are added.
    pub fn nodal_loads_at(
        &self,
        net: &Net,
        radial: &[Vector3<f64>],
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        out: &mut [Vector3<f64>],
    ) {
        debug_assert_eq!(out.len(), net.nodes.len());
        debug_assert_eq!(positions.len(), net.nodes.len());
        out.iter_mut().for_each(|f| *f = Vector3::zeros());
        let speed = flow.norm();
        if speed > 0.0 {
            let along = flow / speed;
            let (lift, reference_speed) = match *self {
                LoadModel::Paper {
                    lift_per_knot,
                    reference_speed,
                    ..
                }
                | LoadModel::TwineDrag {
                    lift_per_knot,
                    reference_speed,
                    ..
                } => (lift_per_knot, reference_speed),
                LoadModel::Morison { .. } => (0.0, 1.0),
            };
            let scale = (speed / reference_speed).powi(2);
            match *self {
                LoadModel::Paper { drag_per_knot, .. } => {
                    let drag = along * (drag_per_knot * scale);
                    for (f, _) in out.iter_mut().zip(&net.fixed).filter(|(_, &fx)| !fx) {
                        *f += drag;
                    }
                }
                LoadModel::TwineDrag {
                    friction_coefficient,
                    water_density,
                    drag_coefficient,
                    twine_diameter,
                    ..
                } => {
                    let per_length = 0.5
                        * friction_coefficient
                        * water_density
                        * drag_coefficient
                        * twine_diameter
                        * speed;
                    for t in &net.twines {
                        let half = flow * (0.5 * per_length * t.rest_length);
                        out[t.a] += half;
                        out[t.b] += half;
                    }
                }
                LoadModel::Morison { .. } => {
                    let drag = self.morison_factors().expect("Morison");
                    for t in &net.twines {
                        let half = drag.force(positions[t.b] - positions[t.a], flow) * 0.5;
                        out[t.a] += half;
                        out[t.b] += half;
                    }
                }
            }
            if lift > 0.0 {
                for (i, f) in out.iter_mut().enumerate() {
                    let e = radial[i] - along * radial[i].dot(&along);
                    if let Some(e) = e.try_normalize(1e-12) {
                        *f += e * (lift * scale);
                    }
                }
            }
        }
        if let Some(extra) = &net.loads {
            for (f, g) in out.iter_mut().zip(extra) {
                *f += g;
            }
        }
        for (f, &fixed) in out.iter_mut().zip(&net.fixed) {
            if fixed {
                *f = Vector3::zeros();
            }
        }
    }

    /// Adds the change of the nodal loads (N) at `positions` when the flow changes by `dflow`
    /// (m/s) and the lift directions by `dradial` (per node; `None`: unchanged), to first order:
    /// `∂f/∂U · dU + ∂f/∂r̂ · dr̂`. Fixed nodes get nothing; the net's own dead loads do not
    /// depend on either.
    pub fn add_input_derivative(
        &self,
        net: &Net,
        radial: &[Vector3<f64>],
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        dflow: Vector3<f64>,
        dradial: Option<&[Vector3<f64>]>,
        out: &mut [Vector3<f64>],
    ) {
        let speed = flow.norm();
        if speed == 0.0 {
            // |U| U and |U|² are flat at U = 0: no first-order change.
            return;
        }
        let along = flow / speed;
        let d_along = (dflow - along * along.dot(&dflow)) / speed;
        // d(|U| U) = |U| dU + U (û·dU).
        let d_speed_flow = dflow * speed + flow * along.dot(&dflow);
        let (lift, reference_speed) = match *self {
            LoadModel::Paper {
                drag_per_knot,
                lift_per_knot,
                reference_speed,
            } => {
                let d = d_speed_flow * (drag_per_knot / (reference_speed * reference_speed));
                for (f, _) in out.iter_mut().zip(&net.fixed).filter(|(_, &fx)| !fx) {
                    *f += d;
                }
                (lift_per_knot, reference_speed)
            }
            LoadModel::TwineDrag {
                friction_coefficient,
                water_density,
                drag_coefficient,
                twine_diameter,
                lift_per_knot,
                reference_speed,
            } => {
                let per_length =
                    0.5 * friction_coefficient * water_density * drag_coefficient * twine_diameter;
                for t in &net.twines {
                    let half = d_speed_flow * (0.5 * per_length * t.rest_length);
                    for end in [t.a, t.b] {
                        if !net.fixed[end] {
                            out[end] += half;
                        }
                    }
                }
                (lift_per_knot, reference_speed)
            }
            LoadModel::Morison { .. } => {
                let drag = self.morison_factors().expect("Morison");
                for t in &net.twines {
                    let half =
                        drag.flow_jacobian(positions[t.b] - positions[t.a], flow) * dflow * 0.5;
                    for end in [t.a, t.b] {
                        if !net.fixed[end] {
                            out[end] += half;
                        }
                    }
                }
                (0.0, 1.0)
            }
        };
        if lift <= 0.0 {
            return;
        }
        // lift = L0 s² ê, s = |U|/U_ref, ê = g/|g|, g = r̂ − û (û·r̂).
        let scale = (speed / reference_speed).powi(2);
        let d_scale = 2.0 * along.dot(&dflow) * speed / (reference_speed * reference_speed);
        for (i, f) in out.iter_mut().enumerate() {
            if net.fixed[i] {
                continue;
            }
            let r = radial[i];
            let g = r - along * along.dot(&r);
            let norm = g.norm();
            if norm <= 1e-12 {
                continue;
            }
            let e = g / norm;
            let dr = dradial.map_or_else(Vector3::zeros, |d| d[i]);
            let dg = dr - d_along * along.dot(&r) - along * (d_along.dot(&r) + along.dot(&dr));
            let de = (dg - e * e.dot(&dg)) / norm;
            *f += (e * d_scale + de * scale) * lift;
        }
    }

    /// The Morison factors of this model, if it is `Morison`.
    fn morison_factors(&self) -> Option<TwineDrag> {
        match *self {
            LoadModel::Morison {
                water_density,
                twine_diameter,
                normal_coefficient,
                tangential_coefficient,
            } => Some(TwineDrag {
                half_rho_diameter: 0.5 * water_density * twine_diameter,
                normal: normal_coefficient,
                tangential: tangential_coefficient,
            }),
            _ => None,
        }
    }

    /// Adds `(∂f/∂x) v` to `out` (N): the derivative of the nodal loads at `positions` in the
    /// direction `v` (m, per node; fixed nodes' entries are ignored, their rows stay zero).
    /// Zero for the dead-load models.
    pub fn add_jacobian_product(
        &self,
        net: &Net,
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        self.add_motion_product(net, positions, flow, v, false, out)
    }

    /// As [`LoadModel::add_jacobian_product`], with the fixed nodes moving by their entries of
    /// `v` too (an opening that changes): the loads on the free nodes next to them change.
    pub fn add_motion_product(
        &self,
        net: &Net,
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        v: &[Vector3<f64>],
        fixed_move: bool,
        out: &mut [Vector3<f64>],
    ) {
        let Some(drag) = self.morison_factors() else {
            return;
        };
        add_block_products(net, v, fixed_move, out, |_, t| {
            drag.jacobian(positions[t.b] - positions[t.a], flow)
        });
    }

    /// The Morison blocks `∂G/∂d` of every twine (N/m) at `positions` in `flow`, in the order of
    /// `net.twines`, into `blocks` (emptied first; left empty for the dead-load models): for
    /// [`LoadModel::add_linearised_product`], which applies them to many directions without
    /// computing them again.
    pub fn twine_jacobians(
        &self,
        net: &Net,
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        blocks: &mut Vec<Matrix3<f64>>,
    ) {
        blocks.clear();
        if let Some(drag) = self.morison_factors() {
            blocks.extend(
                net.twines
                    .iter()
                    .map(|t| drag.jacobian(positions[t.b] - positions[t.a], flow)),
            );
        }
    }

    /// [`LoadModel::twine_jacobians`] of the twines `twines` alone (`(index, weight)`, the
    /// weight not applied), in their order.
    pub fn twine_jacobians_of(
        &self,
        net: &Net,
        positions: &[Vector3<f64>],
        flow: Vector3<f64>,
        twines: &[(usize, f64)],
        blocks: &mut Vec<Matrix3<f64>>,
    ) {
        blocks.clear();
        if let Some(drag) = self.morison_factors() {
            blocks.extend(twines.iter().map(|&(k, _)| {
                let t = &net.twines[k];
                drag.jacobian(positions[t.b] - positions[t.a], flow)
            }));
        }
    }

    /// [`LoadModel::add_linearised_product`] over the twines `twines` alone, each
    /// `(index, weight)` with its block of [`LoadModel::twine_jacobians_of`] (same order)
    /// scaled by its weight. Nothing for empty `blocks` (dead loads).
    pub fn add_weighted_linearised_product(
        net: &Net,
        twines: &[(usize, f64)],
        blocks: &[Matrix3<f64>],
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        if blocks.is_empty() {
            return;
        }
        assert_eq!(blocks.len(), twines.len(), "one block per twine");
        let moving = |i: usize| {
            if net.fixed[i] {
                Vector3::zeros()
            } else {
                v[i]
            }
        };
        for (&(k, weight), block) in twines.iter().zip(blocks) {
            let t = &net.twines[k];
            let half = block * (moving(t.b) - moving(t.a)) * (0.5 * weight);
            if !net.fixed[t.a] {
                out[t.a] += half;
            }
            if !net.fixed[t.b] {
                out[t.b] += half;
            }
        }
    }

    /// [`LoadModel::add_jacobian_product`] with the blocks of [`LoadModel::twine_jacobians`]
    /// at the same positions and flow: the same sums of the same products, bit for bit.
    /// Nothing for empty `blocks` (dead loads).
    pub fn add_linearised_product(
        net: &Net,
        blocks: &[Matrix3<f64>],
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        if blocks.is_empty() {
            return;
        }
        assert_eq!(blocks.len(), net.twines.len(), "one block per twine");
        add_block_products(net, v, false, out, |k, _| blocks[k]);
    }
}

/// Adds to each free end of each twine half of `block(k, twine) (v_b − v_a)` (`k` the twine's
/// index), the twines in their order; with `fixed_move` the fixed ends move by their entries
/// of `v` too.
fn add_block_products(
    net: &Net,
    v: &[Vector3<f64>],
    fixed_move: bool,
    out: &mut [Vector3<f64>],
    block: impl Fn(usize, &crate::net::Twine) -> Matrix3<f64>,
) {
    let moving = |i: usize| {
        if net.fixed[i] && !fixed_move {
            Vector3::zeros()
        } else {
            v[i]
        }
    };
    for (k, t) in net.twines.iter().enumerate() {
        let half = block(k, t) * (moving(t.b) - moving(t.a)) * 0.5;
        if !net.fixed[t.a] {
            out[t.a] += half;
        }
        if !net.fixed[t.b] {
            out[t.b] += half;
        }
    }
}
