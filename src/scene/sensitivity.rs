//! Derivatives of the outputs with respect to the inputs at the current equilibrium: the
//! tangents `dx = (dx/dp) dp` of the inputs in lockstep solves by groups (`tangent.rs`), then
//! each output's own first-order change in `dx` and in the loads
//! `df = (∂f/∂x) dx + (∂f/∂p) dp`: the matrix `d outputs / d inputs`, kept with the epoch of
//! its equilibrium, so that a directional derivative whose columns are known is a product
//! with it. For the FMU's `fmi2GetDirectionalDerivative` and
//! `codend solve --sensitivities`.
//!
//! The maxima (stretch, tension, length, radius) are differentiated through the twine or knot
//! that is the maximum now; where two tie the maximum has no derivative and this is one of its
//! one-sided ones.

use super::shape::ShapeChange;
use super::tangent::{Tangent, TANGENT_RTOL};
use super::{Inputs, Scene, SceneError};
use crate::model::SummaryBasis;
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

    /// `matrix × change`: the first-order change of the outputs when the inputs change by
    /// `change` (every derivative here is linear in the input change; the catch's is the
    /// one-sided derivative of growing catch, whatever the sign).
    pub fn times(&self, change: &Inputs) -> OutputChange {
        let d = entries(change);
        let v: [f64; 12] = std::array::from_fn(|i| {
            // Only the inputs that change: a zero entry adds nothing, not even a NaN's 0·∞.
            (0..6)
                .filter(|&j| d[j] != 0.0)
                .map(|j| self.matrix[i][j] * d[j])
                .sum()
        });
        OutputChange {
            codend: Vector3::new(v[0], v[1], v[2]),
            opening_force: Vector3::new(v[3], v[4], v[5]),
            max_stretch: v[6],
            max_tension: v[7],
            length: v[8],
            max_radius: v[9],
            catch_front_radius: v[10],
            energy: v[11],
        }
    }
}

/// The change of each input, in the order of [`Sensitivities::INPUTS`].
fn entries(change: &Inputs) -> [f64; 6] {
    [
        change.flow.x,
        change.flow.y,
        change.flow.z,
        change.opening_a,
        change.opening_b,
        change.blocked_meshes,
    ]
}

/// The columns of [`Sensitivities`] computed so far at the equilibrium of one scene epoch, the
/// tangents they came from (m per node per unit change of each input), and the shape outputs'
/// columns computed from those tangents when first asked (row by row, a few numbers a row).
pub(super) struct KeptSensitivities {
    epoch: u64,
    matrix: Sensitivities,
    tangents: [Option<Vec<Vector3<f64>>>; 6],
    shapes: [Option<ShapeChange>; 6],
    known: [bool; 6],
    /// What the outputs' changes need of the equilibrium (the maxima, the energy's gradient),
    /// computed at its first column.
    basis: Option<SummaryBasis>,
    /// Whether the reduction has been chosen for this equilibrium (once: the same inputs and
    /// the same symmetric shape give the same choice).
    reduced: bool,
}

impl KeptSensitivities {
    /// Bytes of the kept tangents and of the outputs' basis (for the memory limit).
    pub(super) fn tangent_bytes(&self) -> u64 {
        self.tangents
            .iter()
            .flatten()
            .map(|t| (t.len() * std::mem::size_of::<Vector3<f64>>()) as u64)
            .sum::<u64>()
            + self.basis.as_ref().map_or(0, SummaryBasis::bytes)
    }
}

impl Scene {
    /// The first-order change of the outputs at the current equilibrium when the inputs change
    /// by `change` (a difference of inputs): [`Scene::sensitivities`] times `change`, with the
    /// columns of the inputs that change. The first call at an equilibrium solves for its
    /// columns (with those solved together with them); the further ones are products.
    pub fn output_change(&mut self, change: &Inputs) -> Result<OutputChange, SceneError> {
        let d = entries(change);
        Ok(self
            .columns(std::array::from_fn(|j| d[j] != 0.0))?
            .times(change))
    }

    /// The first-order change of the shape outputs (`profile`, `catch.frontOpeningAngle`) at
    /// the current equilibrium when the inputs change by `change`, from the same tangents as
    /// [`Scene::output_change`] (solved once for both; the shape's columns computed from them
    /// when first asked).
    pub fn shape_change(&mut self, change: &Inputs) -> Result<ShapeChange, SceneError> {
        let d = entries(change);
        self.columns(std::array::from_fn(|j| d[j] != 0.0))?;
        let mut kept = self.sensitivities.take().expect("set by columns");
        for j in 0..6 {
            if d[j] == 0.0 || kept.shapes[j].is_some() {
                continue;
            }
            let dx = kept.tangents[j].as_ref().expect("kept with its column");
            let unit = Sensitivities::unit(j);
            let shape = self.shape_change_along(&self.state.positions, dx, unit.blocked_meshes);
            kept.shapes[j] = Some(shape);
        }
        let shapes = &self.sensitivities.insert(kept).shapes;
        let rows = shapes
            .iter()
            .flatten()
            .map(|c| c.profile.len())
            .max()
            .unwrap_or(0);
        let mut total = ShapeChange::zero(rows);
        for (j, column) in shapes.iter().enumerate() {
            if d[j] != 0.0 {
                total.add_scaled(d[j], column.as_ref().expect("computed above"));
            }
        }
        Ok(total)
    }

    /// The whole matrix `d outputs / d inputs` at the current equilibrium: the tangents of the
    /// six inputs in lockstep solves by groups (flow, opening, catch; on a symmetric half
    /// flow.z on the reversed half), then each output's change along each. Kept until the
    /// equilibrium changes.
    pub fn sensitivities(&mut self) -> Result<Sensitivities, SceneError> {
        Ok(self.columns([true; 6])?.clone())
    }

    /// The matrix with at least the `needed` columns computed.
    fn columns(&mut self, needed: [bool; 6]) -> Result<&Sensitivities, SceneError> {
        if !self.state.converged {
            return Err(SceneError::Config(
                "no equilibrium to differentiate: the scene holds an unsolved configuration".into(),
            ));
        }
        let epoch = self.epoch;
        if self.sensitivities.as_ref().is_none_or(|k| k.epoch != epoch) {
            self.sensitivities = Some(Box::new(KeptSensitivities {
                epoch,
                matrix: Sensitivities {
                    matrix: [[0.0; 6]; 12],
                },
                tangents: std::array::from_fn(|_| None),
                shapes: std::array::from_fn(|_| None),
                known: [false; 6],
                basis: None,
                reduced: false,
            }));
        }
        let known = self.sensitivities.as_ref().expect("set above").known;
        if (0..6).any(|j| needed[j] && !known[j]) {
            self.compute_columns(needed, known)?;
        }
        Ok(&self.sensitivities.as_ref().expect("set above").matrix)
    }

    /// Solves for the `needed` columns not `known` yet, by groups of inputs fixed whatever was
    /// asked (so that a column's bits do not depend on the order of the requests), each group
    /// one lockstep solve with the factorisation of the equilibrium: the flow (x, y and z on
    /// the whole net), the opening (a and b), the catch; on a folded scene the flow across each
    /// mirror's plane (flow.z, and flow.y on a quarter) alone on the displacements that mirror
    /// reverses, with its own factorisation. A master pays for the groups it asks
    /// (the door-spread loop: the opening's) and for all of them once.
    fn compute_columns(&mut self, needed: [bool; 6], known: [bool; 6]) -> Result<(), SceneError> {
        let (inputs, x) = (self.state.inputs, std::mem::take(&mut self.state.positions));
        // On the symmetric half when the equilibrium keeps the mirror, as `Scene::tangent`
        // (chosen once per equilibrium: ~1 ms a mirror on the paper net).
        let kept = self.sensitivities.as_mut().expect("set by the caller");
        if !std::mem::replace(&mut kept.reduced, true) {
            self.choose_reduction(&inputs, &x);
        }
        // The flow across a mirror's plane is a group of its own, on the displacements that
        // mirror reverses.
        let across: Vec<usize> = [2, 1]
            .into_iter()
            .filter(|&axis| self.energy.is_folded_in(axis))
            .collect();
        let flow: Vec<usize> = (0..3).filter(|j| !across.contains(j)).collect();
        let mut groups: Vec<Vec<usize>> = vec![flow, vec![3, 4], vec![5]];
        groups.extend(across.iter().map(|&j| vec![j]));
        let result = self.summary_basis(&x, &inputs).and_then(|basis| {
            let columns = self.solve_groups(&x, &inputs, &groups, needed, known, &basis);
            self.sensitivities
                .as_mut()
                .expect("set by the caller")
                .basis = Some(basis);
            columns
        });
        self.state.positions = x;
        let kept = self.sensitivities.as_mut().expect("set by the caller");
        for (j, column, tangent) in result? {
            for (row, v) in kept.matrix.matrix.iter_mut().zip(column) {
                row[j] = v;
            }
            kept.tangents[j] = Some(tangent);
            kept.known[j] = true;
        }
        Ok(())
    }

    /// The kept outputs' basis of the equilibrium `x` of `inputs` (taken out of the kept
    /// sensitivities; the caller puts it back), or a new one.
    fn summary_basis(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
    ) -> Result<SummaryBasis, SceneError> {
        let kept = self.sensitivities.as_mut().expect("set by the caller");
        if let Some(basis) = kept.basis.take() {
            return Ok(basis);
        }
        let mut loads = vec![Vector3::zeros(); x.len()];
        self.loads.at(&self.geometry, x, inputs, &mut loads)?;
        let net = self.geometry.net();
        SummaryBasis::at(net, self.energy.law(), self.energy.bending(), x, &loads)
            .ok_or_else(|| SceneError::Config("a net without knots has no outputs".into()))
    }

    /// The columns `(input, column, tangent)` of the `groups` with a `needed` column not
    /// `known`, at the equilibrium `x` of `inputs`, with its outputs' `basis`.
    fn solve_groups(
        &mut self,
        x: &[Vector3<f64>],
        inputs: &Inputs,
        groups: &[Vec<usize>],
        needed: [bool; 6],
        known: [bool; 6],
        basis: &SummaryBasis,
    ) -> Result<Vec<(usize, [f64; 12], Vec<Vector3<f64>>)>, SceneError> {
        let mut columns = Vec::with_capacity(6);
        for group in groups {
            if !group.iter().any(|&j| needed[j] && !known[j]) {
                continue;
            }
            let units: Vec<Inputs> = group.iter().map(|&j| Sensitivities::unit(j)).collect();
            let tangents = self.tangents_at(x, inputs, &units, TANGENT_RTOL)?;
            for ((&j, unit), tangent) in group.iter().zip(&units).zip(tangents) {
                let outputs = self.output_change_along(x, basis, unit, &tangent)?.values();
                columns.push((j, outputs, tangent.dx));
            }
        }
        Ok(columns)
    }

    /// The outputs' change along the `tangent` of `change` at the equilibrium `x` of the
    /// current inputs, with its outputs' `basis`: the loads change by their direct change
    /// (kept with the tangent, as its right-hand side had it) and their change with the motion.
    fn output_change_along(
        &mut self,
        x: &[Vector3<f64>],
        basis: &SummaryBasis,
        change: &Inputs,
        tangent: &Tangent,
    ) -> Result<OutputChange, SceneError> {
        let inputs = self.state.inputs;
        let dx = &tangent.dx[..];
        let mut dloads = vec![Vector3::zeros(); x.len()];
        self.loads
            .add_motion_product(&self.geometry, x, &inputs, dx, true, &mut dloads)?;
        for (d, direct) in dloads.iter_mut().zip(&tangent.direct_loads) {
            *d += direct;
        }
        let net = self.geometry.net();
        let summary = basis.change(net, x, dx, &dloads);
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
