//! Flow loads on the knots, as dead loads (Section 3.2 of the paper).
//!
//! - `Paper`: drag `D0 (|U|/U_ref)²` along `U/|U|` on every free knot; lift `L0 (|U|/U_ref)²`
//!   along the knot's radial direction `e_r` projected perpendicular to U and renormalised. The
//!   cod-end node (whose `e_r` is zero) gets drag only.
//! - `TwineDrag`: the per-twine formula (3.2) `F = ½ f ρ Cd d l0 |U| U`, split half to each end
//!   knot, plus the same radial lift as `Paper` (the paper pairs its drag formula with a radial
//!   dead lift "computed from similar formulas").
//!
//! Loads on fixed knots are irrelevant (they are reactions) and set to zero.

use crate::net::Net;
use nalgebra::Vector3;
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

    /// Writes the flow load on every node into `out` (N), for the flow velocity `flow` (m/s).
    /// `radial[i]` is the unit lift direction of node i (zero: no lift). Fixed nodes get zero.
    /// The net's own per-node loads, if any, are added.
    pub fn nodal_loads(
        &self,
        net: &Net,
        radial: &[Vector3<f64>],
        flow: Vector3<f64>,
        out: &mut [Vector3<f64>],
    ) {
        debug_assert_eq!(out.len(), net.nodes.len());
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
}
