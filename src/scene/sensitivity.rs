//! Derivatives of the outputs with respect to the inputs at the current equilibrium: the
//! tangent `dx = (dx/dp) dp` (`tangent.rs`), then each output's own first-order change in
//! `dx` and in the loads `df = (∂f/∂x) dx + (∂f/∂p) dp`. For the FMU's
//! `fmi2GetDirectionalDerivative` and `codend solve --sensitivities`.
//!
//! The maxima (stretch, tension, length, radius) are differentiated through the twine or knot
//! that is the maximum now; where two tie the maximum has no derivative and this is one of its
//! one-sided ones.

use super::{Inputs, Scene, SceneError};
use crate::model::SummaryChange;
use nalgebra::Vector3;

/// First-order change of the outputs (units of [`super::Outputs`] per unit input change).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputChange {
    pub codend: Vector3<f64>,
    pub opening_force: Vector3<f64>,
    pub max_stretch: f64,
    pub max_tension: f64,
    pub length: f64,
    pub max_radius: f64,
    pub catch_front_radius: f64,
    pub energy: f64,
}

impl OutputChange {
    /// The values in the order of [`Sensitivities::OUTPUTS`].
    pub fn values(&self) -> [f64; 12] {
        [
            self.codend.x,
            self.codend.y,
            self.codend.z,
            self.opening_force.x,
            self.opening_force.y,
            self.opening_force.z,
            self.max_stretch,
            self.max_tension,
            self.length,
            self.max_radius,
            self.catch_front_radius,
            self.energy,
        ]
    }
}

/// The matrix `d outputs / d inputs` at an equilibrium, rows [`Sensitivities::OUTPUTS`],
/// columns [`Sensitivities::INPUTS`] (the FMU's variable names).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivities {
    pub matrix: [[f64; 6]; 12],
}

impl Sensitivities {
    /// Output names, with the FMU's variable names.
    pub const OUTPUTS: [&'static str; 12] = [
        "codend.x",
        "codend.y",
        "codend.z",
        "drag.x",
        "drag.y",
        "drag.z",
        "stretch.max",
        "tension.max",
        "net.length",
        "net.maxRadius",
        "catch.frontRadius",
        "energy",
    ];
    /// Input names, with the FMU's variable names.
    pub const INPUTS: [&'static str; 6] = [
        "flow.x",
        "flow.y",
        "flow.z",
        "opening.a",
        "opening.b",
        "catch.blockedMeshes",
    ];

    /// The unit change of input `j` (in the order of [`Sensitivities::INPUTS`]).
    pub fn unit(j: usize) -> Inputs {
        let mut d = Inputs::no_change();
        match j {
            0..=2 => d.flow[j] = 1.0,
            3 => d.opening_a = 1.0,
            4 => d.opening_b = 1.0,
            _ => d.blocked_meshes = 1.0,
        }
        d
    }
}

impl Scene {
    /// The first-order change of the outputs at the current equilibrium when the inputs change
    /// by `change` (a difference of inputs).
    pub fn output_change(&mut self, change: &Inputs) -> Result<OutputChange, SceneError> {
        let dx = self.tangent(change)?;
        let positions = std::mem::take(&mut self.state.positions);
        let result = self.output_change_along(&positions, change, &dx);
        self.state.positions = positions;
        result
    }

    /// The whole matrix `d outputs / d inputs` (six tangent solves).
    pub fn sensitivities(&mut self) -> Result<Sensitivities, SceneError> {
        let mut matrix = [[0.0; 6]; 12];
        for j in 0..6 {
            let column = self.output_change(&Sensitivities::unit(j))?.values();
            for (row, v) in matrix.iter_mut().zip(column) {
                row[j] = v;
            }
        }
        Ok(Sensitivities { matrix })
    }

    fn output_change_along(
        &mut self,
        x: &[Vector3<f64>],
        change: &Inputs,
        dx: &[Vector3<f64>],
    ) -> Result<OutputChange, SceneError> {
        let inputs = self.state.inputs;
        let n = x.len();
        let mut loads = vec![Vector3::zeros(); n];
        self.loads.at(&self.geometry, x, &inputs, &mut loads)?;
        let moves_opening = change.opening_a != 0.0 || change.opening_b != 0.0;
        let (_, dradial) = self
            .geometry
            .opening_motion(change.opening_a, change.opening_b);
        let mut dloads = vec![Vector3::zeros(); n];
        self.loads
            .add_motion_product(&self.geometry, x, &inputs, dx, true, &mut dloads)?;
        self.loads.add_input_derivative(
            &self.geometry,
            x,
            &inputs,
            change,
            moves_opening.then_some(&dradial[..]),
            &mut dloads,
        )?;
        let net = self.geometry.net();
        let summary = SummaryChange::compute(
            net,
            self.energy.law(),
            self.energy.bending(),
            x,
            &loads,
            dx,
            &dloads,
        );
        // The force on the opening equals the applied load at equilibrium (the elastic forces
        // of a net sum to zero), and along the tangent the balance is kept: its change is the
        // change of the loads. Differentiated through the stiff twines at the opening instead,
        // a relative error ε of dx would come back multiplied by k1/l0 over the twines'
        // sideways stiffness.
        let opening_force: Vector3<f64> = dloads
            .iter()
            .zip(&net.fixed)
            .filter(|(_, &fixed)| !fixed)
            .map(|(d, _)| d)
            .sum();
        let catch_front_radius =
            self.loads
                .front_radius_change(&self.geometry, x, &inputs, dx, change.blocked_meshes);
        Ok(OutputChange {
            codend: dx[self.geometry.codend_node()],
            opening_force,
            max_stretch: summary.max_stretch,
            max_tension: summary.max_tension,
            length: summary.length,
            max_radius: summary.max_radius,
            catch_front_radius,
            energy: summary.energy,
        })
    }
}
